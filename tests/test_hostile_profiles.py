"""Hostile inputs, profiles (issue 20, items 1 and 5): every case ends in a clear error or a
documented policy, never a traceback, a hang or a silent wrong number.

Item 1: a point-file profile must pickle (a build with workers > 1 sends it to the worker
processes). Item 5: an implausible profile (microns taken as mm, a z of 1e308, non-finite
values) is refused with a message that names the unit and only options the CLI has.
"""

from __future__ import annotations

import pickle
from pathlib import Path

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
    # this process has run numba's parallel code first (its GNU OpenMP threads are up): the
    # workers must not be forked from it (they died: "fork() called from a process already
    # using GNU OpenMP")
    from tablegen.mechanics.fastsim import fastsim_normalised_batch
    fastsim_normalised_batch(np.ones(64), np.ones(64), np.ones(64), np.ones(64), 16, 8)
    out = tmp_path / "t.zarr"
    summary = build(config, out, workers=2, progress=False)
    assert summary.tasks_run > 1
    table = open_table(out)
    assert table.attrs["rail"] == "MBench_UIC60"
    assert np.count_nonzero(table.pose_valid) > 0


# -- item 5: implausible profiles refused, naming the unit -------------------------------------
LIB = Path(__file__).resolve().parents[1] / "profiles"


def _points(name: str) -> tuple[np.ndarray, np.ndarray]:
    from tablegen.profiles.io import read_points

    pts = read_points(LIB / name)
    return pts.y * 1e3, pts.z * 1e3  # mm, as in the file


def _write_xyz(path: Path, y: np.ndarray, z: np.ndarray) -> Path:
    path.write_text("".join(f"{float(a)!r} {float(b)!r}\n" for a, b in zip(y, z, strict=True)))
    return path


def _big_z(y, z):
    z = z.copy()
    z[10] = 1e308
    return y, z


IMPLAUSIBLE = {  # case -> (transform of the rail's points in mm, words the message must hold)
    "microns taken as mm": (lambda y, z: (y * 1000, z * 1000), ("71500 mm", "micrometres")),
    "metres taken as mm": (lambda y, z: (y / 1000, z / 1000), ("metres",)),
    "inches taken as mm": (lambda y, z: (y / 25.4, z / 25.4), ("inches",)),
    "one z = 1e308": (_big_z, ("line 11", "1e+308", "in height")),
    "one z 1 m off": (lambda y, z: (y, np.where(np.arange(y.size) == 5, 1000.0, z)),
                      ("line 6",)),
}


@pytest.mark.parametrize("case", list(IMPLAUSIBLE))
def test_an_implausible_point_file_is_refused_naming_the_unit(tmp_path, case):
    from tablegen.profiles import ProfileFileError

    transform, words = IMPLAUSIBLE[case]
    f = _write_xyz(tmp_path / "rail.txt", *transform(*_points("SUIC519A.dat")))
    with pytest.raises(ProfileFileError, match="mm") as info:
        load(f, kind="rail")
    for w in words:
        assert w in str(info.value), info.value


def test_microns_in_a_wheel_file_name_the_unit_through_the_cli(tmp_path):
    """The issue's case: S1002 (here the EN 15302 wheel's points) x 1000 built a complete
    table with conicity 0.035; now one line naming the unit, before any work."""
    from click.testing import CliRunner

    from tablegen.cli import main

    y, z = _points("RUIC519A.dat")
    f = _write_xyz(tmp_path / "wheel.txt", y * 1000, -z * 1000)
    res = CliRunner().invoke(main, ["build", str(f), "UIC60", "--quick", "--out",
                                    str(tmp_path / "t.zarr")])
    assert res.exit_code == 1 and isinstance(res.exception, SystemExit), res.output
    assert res.output.count("\n") == 1 and "micrometres" in res.output
    assert "z_scale" not in res.output and "y_scale" not in res.output
    assert not (tmp_path / "t.zarr").exists()


def test_a_simpack_file_with_units_len_f_1_names_the_key(tmp_path):
    text = (LIB / "MBench_S1002_v3.prw").read_text()
    bad = text.replace("units.len.f    = +1.000000000000000e+03", "units.len.f    = 1")
    assert bad != text
    (tmp_path / "w.prw").write_text(bad)
    from tablegen.profiles import ProfileFileError

    with pytest.raises(ProfileFileError, match="units.len.f .*1000 for mm"):
        load(tmp_path / "w.prw")


@pytest.mark.parametrize("key,value", [("shift.y", "nan"), ("shift.z", "inf"),
                                       ("bound.y.max", "-inf")])
def test_non_finite_simpack_keys_are_refused(tmp_path, key, value):
    text = (LIB / "MBench_S1002_v3.prw").read_text()
    lines = [f"    {key} = {value}" if line.strip().startswith(key + " ") else line
             for line in text.splitlines()]
    (tmp_path / "w.prw").write_text("\n".join(lines) + "\n")
    from tablegen.profiles import ProfileFileError

    with pytest.raises(ProfileFileError, match="not a finite number"):
        load(tmp_path / "w.prw")


@pytest.mark.parametrize("text", ["nan 1", "1 inf", "-inf 2", "1e309 0"])
def test_non_finite_points_are_refused_naming_the_line(tmp_path, text):
    from tablegen.profiles import ProfileFileError

    y, z = _points("SUIC519A.dat")
    f = _write_xyz(tmp_path / "r.txt", y, z)
    lines = f.read_text().splitlines()
    lines[3] = text
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(ProfileFileError, match="line 4: non-finite"):
        load(f, kind="rail")


@pytest.mark.parametrize("valid_range,words", [([-69900, 60000], "micrometres"),
                                               ([-0.0699, 0.06], "metres"),
                                               (["a", 2], "two numbers"),
                                               ([60, -69.9], "increasing")])
def test_an_implausible_analytic_profile_is_refused(tmp_path, valid_range, words):
    import json

    from tablegen.profiles import ProfileFileError

    d = json.loads((LIB / "S1002.json").read_text())
    d["valid_range"] = valid_range
    (tmp_path / "w.json").write_text(json.dumps(d))
    with pytest.raises(ProfileFileError, match=words):
        load(tmp_path / "w.json")


def test_hints_name_no_option_the_cli_lacks(tmp_path):
    """A mirrored wheel file: the hint says what to do with the file (and which Python keyword
    does it), not a `y_scale` the command line does not have."""
    from click.testing import CliRunner

    from tablegen.cli import main

    y, z = _points("RUIC519A.dat")
    f = _write_xyz(tmp_path / "wheel.txt", -y, -z)  # flange at y > 0
    res = CliRunner().invoke(main, ["build", str(f), "UIC60", "--quick", "--out",
                                    str(tmp_path / "t.zarr")])
    assert res.exit_code == 1 and isinstance(res.exception, SystemExit), res.output
    assert "negate its y values" in res.output and "in Python" in res.output
