"""Shared fixtures: one small S1002/UIC60 table built once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

from lookup.numba_cache import use_keyed_cache

use_keyed_cache()  # before numba is imported: .numba_cache/<key of the sources>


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
