"""Shared fixtures: one small S1002/UIC60 table built once per test session; the xdist groups
(`make test` runs ``--dist loadgroup``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from lookup.numba_cache import use_keyed_cache

use_keyed_cache()  # before numba is imported: .numba_cache/<key of the sources>

#: Files that compile the same numba specialisations, run in one xdist worker so that each is
#: compiled once (on a cold cache the kernels take minutes; the second worker would compile
#: them again at the same time instead of loading them from the cache). Every other file is a
#: group of its own (as ``--dist loadfile``: its module fixtures are built once).
XDIST_GROUPS = {
    # the per-point kernels on a writable buffer (a C host's, lookup.cabi's carray), with the
    # side and the policies run-time bools
    "numba-host-buffer": ("test_cabi.py", "test_equivalence.py", "test_layout_check.py",
                          "test_lookup_holes.py"),
    # the examples' loops: the per-point kernels with the side a literal
    "numba-examples": ("test_example_hunting.py", "test_lookup_numba.py"),
}
#: Scheduled first, in this order (``--no-loadscope-reorder``; the longest first, so that the
#: two workers end together); the other files follow in file order.
XDIST_FIRST = ("numba-host-buffer", "numba-examples", "test_build.py", "test_hostile_tables.py",
               "test_wheelset.py")
_GROUP_OF = {name: group for group, names in XDIST_GROUPS.items() for name in names}


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Every test gets an ``xdist_group`` (its file's group, else its file name) and the
    groups of `XDIST_FIRST` come first (stable: a file's tests keep their order)."""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            name = item.path.name
            item.add_marker(pytest.mark.xdist_group(_GROUP_OF.get(name, name)))
    rank = {g: i for i, g in enumerate(XDIST_FIRST)}

    def key(item):
        return rank.get(item.get_closest_marker("xdist_group").args[0], len(rank))

    items.sort(key=key)


@pytest.fixture(scope="session")
def quick_table(tmp_path_factory) -> Path:
    """The `tablegen build S1002 UIC60 --quick` table (zarr), built serially once per session."""
    from tablegen.profiles import load
    from tablegen.table.build import BuildConfig, build
    from tablegen.table.grid import QUICK_CREEP, QUICK_POSE

    out = tmp_path_factory.mktemp("quick") / "S1002_UIC60.zarr"
    config = BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=QUICK_POSE,
                         creep=QUICK_CREEP)
    build(config, out, progress=False)
    return out
