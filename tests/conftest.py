"""Shared fixtures: one small S1002/UIC60 table built once per test session."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

_ROOT = Path(__file__).resolve().parents[1]


def _source_key() -> str:
    """Hash of the sources numba compiles: its on-disk cache does not notice a change in a
    module that a cached function calls, so the cache folder is keyed on all of them and on the
    pinned versions (the Makefile does the same)."""
    h = hashlib.sha1()
    for pattern in ("constraints.txt", "lookup/*.py", "tablegen/**/*.py",
                    "examples/*.py"):
        for path in sorted(_ROOT.glob(pattern)):
            h.update(path.read_bytes())
    return h.hexdigest()[:12]


os.environ.setdefault("NUMBA_CACHE_DIR", str(_ROOT / ".numba_cache" / _source_key()))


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
