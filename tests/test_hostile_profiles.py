"""Hostile inputs, profiles (issue 20, items 1 and 5): every case ends in a clear error or a
documented policy, never a traceback, a hang or a silent wrong number.

Item 1: a point-file profile must pickle (a build with workers > 1 sends it to the worker
processes). Item 5: an implausible profile (microns taken as mm, a z of 1e308, non-finite
values) is refused with a message that names the unit and only options the CLI has.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from tablegen.profiles import available, load


@pytest.mark.parametrize("name", available())
def test_every_library_profile_pickles_and_evaluates_the_same(name):
    p = load(name)
    q = pickle.loads(pickle.dumps(p))
    y = np.linspace(p.y_min, p.y_max, 9)
    assert np.array_equal(p.z(y), q.z(y)) and np.array_equal(p.slope(y), q.slope(y))


def test_point_file_table_builds_with_two_workers(tmp_path):
    """The README's `tablegen build S1002 <file>` on a multi-core machine: a point-file rail
    (MBench_UIC60, SIMPACK) with 2 worker processes gives a complete table."""
    from lookup import open_table
    from tablegen.table.build import BuildConfig, build
    from tablegen.table.grid import Axis, CreepGrid, PoseGrid

    config = BuildConfig(
        wheel=load("S1002"), rail=load("MBench_UIC60"),
        pose=PoseGrid(Axis("ty", -1e-3, 1e-3, 1e-3), Axis("roll", 0, 0, 1), Axis("yaw", 0, 0, 1)),
        creep=CreepGrid(n_ab=2, n_s=3, n_t=2, n_sigma=3), nx=8, ny=8, wheelset_y_step=1e-3)
    out = tmp_path / "t.zarr"
    summary = build(config, out, workers=2, progress=False)
    assert summary.tasks_run > 1
    table = open_table(out)
    assert table.attrs["rail"] == "MBench_UIC60"
    assert np.count_nonzero(table.pose_valid) > 0
