"""tablegen.check on the --quick table: statistics, injected errors, JSON schema, CLI gate."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from click.testing import CliRunner

from lookup import layout, open_table
from tablegen.check import (
    POSE_ERROR_FIELDS,
    TARGETS,
    CheckError,
    check_table,
    direct_model,
    failures,
    jump_cells,
    stats,
    write_json,
)
from tablegen.check.report import report
from tablegen.check.sections import SWEEP_AB, SWEEPS, check_sweeps
from tablegen.cli import main

STATS_KEYS = {"max", "p99", "median", "n"}


@pytest.fixture(scope="module")
def table(quick_table):
    return open_table(quick_table)


@pytest.fixture(scope="module")
def at_nodes(table):
    return check_table(table, samples=300, end_to_end_samples=12, seed=1, at_nodes=True)


def _with_creep_offset(table, offset: float):
    """A copy of the open table whose creep array has ``offset`` added to fx everywhere."""
    t = copy.copy(table)
    F = table.F.copy()
    F[..., 0] += offset
    t._pk = layout.pack(table.ty_eff, table.roll, table.yaw, table.pose_values, table.pose_codes,
                         table.log_ab, table.s, table.t, table.sigma, F, table.creep_scale,
                         table.G, table.kalker_log_ab, table.kalker_c, table.shear,
                         table.creep_spin_exponent, table.creep_magnitude_exponent,
                         table.creep_s_power, table.creep_s_split, table.creep_s_warp)
    parts = layout.unpack(t._pk)
    t.F, t.creep_resolution = parts["F"], 0.5 * parts["F_scale"]
    return t


def test_stats_ignores_non_finite_and_reports_empty():
    s = stats(np.array([3.0, np.nan, 1.0, 2.0, np.inf]))
    assert s == {"max": 3.0, "p99": pytest.approx(2.98), "median": 2.0, "n": 3}
    assert stats(np.array([])) == {"max": None, "p99": None, "median": None, "n": 0}


def _rounding(table) -> tuple[float, float]:
    """Largest error of a creep node value in |F| = hypot(fx, fy) and in mz: the int16 rounding
    of the block (`Table.creep_resolution`) and the float32 sums of the interpolation."""
    r = table.creep_resolution
    return float(np.hypot(r[0], r[1])) + 2e-6, float(r[2]) + 2e-6


def test_table_equals_direct_path_at_nodes(table, at_nodes):
    """At grid nodes the table holds exactly what the direct path computes (the creep forces
    to the int16 rounding of the packed block, `Table.creep_resolution`)."""
    assert at_nodes["creep"]["force"]["n"] == 300
    force, mz = _rounding(table)
    assert at_nodes["creep"]["force"]["max"] <= force
    assert at_nodes["creep"]["mz"]["max"] <= mz
    for section in (at_nodes["pose"], at_nodes["near_jumps"]["pose"]):
        assert section["unmatched_direct"] == 0 and section["unmatched_table"] == 0
        for name, s in section["fields"].items():
            if s["n"]:
                assert s["max"] < 1e-9, name


def test_off_grid_errors_are_positive_and_ordered(table):
    r = check_table(table, samples=200, end_to_end_samples=0, seed=2)
    f = r["creep"]["force"]
    assert 0 < f["median"] <= f["p99"] <= f["max"]
    assert r["creep"]["force"]["n"] == 200
    assert r["pose"]["n_poses"] + r["near_jumps"]["pose"]["n_poses"] == 200 + 200 // 4


def test_injected_creep_error_is_detected_with_its_magnitude(table):
    bad = _with_creep_offset(table, 0.01)
    r = check_table(bad, samples=300, end_to_end_samples=0, seed=1, at_nodes=True)
    f = r["creep"]["force"]
    # the table's node values rounded twice: into the table's block, then into bad's
    force, mz = np.add(_rounding(table), _rounding(bad))
    assert f["median"] == pytest.approx(0.01, abs=force)  # int16 nodes
    assert f["max"] == pytest.approx(0.01, abs=force)
    assert r["creep"]["mz"]["max"] <= mz  # only fx was changed
    assert failures(r, 0.005) and not failures({**r, "end_to_end": {"force": {"p99": 0.0}}}, 0.02)


def test_creep_sweeps_follow_the_pure_creepage_curves(table):
    """Section 1b along pure xi, eta, spin and eta with spin. Pure longitudinal and lateral
    creep in reduced creepages do not depend on a/b (the similarity of FASTSIM: a/b enters
    only with the spin), so their errors are the same at every a/b, to the int16 rounding; a
    constant fx offset of the table shifts each pure-xi error by that offset (fy is 0 there in
    both paths)."""
    model = direct_model(table)
    good, gs = check_sweeps(table, model, points=12)
    assert good["a_over_b"] == list(SWEEP_AB) and good["sweeps"] == list(SWEEPS)
    worst = np.array(good["max"])
    assert worst.shape == (len(SWEEP_AB), len(SWEEPS)) and np.all(worst > 0)
    assert good["force"]["max"] == pytest.approx(worst.max())
    force, _ = _rounding(table)
    assert np.ptp(worst[:, :2], axis=0).max() <= 2 * force
    assert worst[:, 2].max() > 5 * worst[:, 0].max()  # the spin curve bends where xi's is flat
    bad, bs = check_sweeps(_with_creep_offset(table, 0.01), model, points=12)
    xi = np.array(gs["sweep"]) == "xi"
    e_good, e_bad = np.array(gs["error"])[xi], np.array(bs["error"])[xi]
    assert np.all(np.abs(e_bad - 0.01) <= e_good + 2 * force)
    assert check_sweeps(table, model, points=0)[0]["force"]["n"] == 0


def test_the_creep_sweeps_are_reported_and_judged(table):
    r = check_table(table, samples=50, end_to_end_samples=0, seed=3, sweep_points=6)
    w = r["creep_sweeps"]
    assert w["points"] == 6 and len(r["samples"]["creep_sweeps"]["error"]) == 6 * 4 * 5
    assert "creep sweeps (reduced creepage 0.01 to 10000, 6 points each)" in report(r)
    assert "creep_sweeps_max" not in r["targets"]  # a quick table: creep and end to end only
    assert TARGETS["creep_sweeps_max"] == 0.003
    from tablegen.check.report import targets
    t = targets(r["creep"], r["end_to_end"], sweeps=w)["creep_sweeps_max"]
    assert t == {"value": w["force"]["max"], "target": 0.003,
                 "met": w["force"]["max"] <= 0.003}


def test_jump_cells_cover_the_flange_contact(table):
    cells = jump_cells(table)
    assert cells.shape == (table.ty_eff.size - 1, table.roll.size - 1, table.yaw.size - 1)
    # the two-point / flange contact of S1002 on UIC60 starts between 6 and 7 mm of shift
    i = int(np.searchsorted(table.ty_eff, 6.5e-3)) - 1
    assert cells[i].all()


def test_changed_profile_is_refused(table):
    t = copy.copy(table)
    t.attrs = {**table.attrs, "rail_sha256": "0" * 64}
    with pytest.raises(CheckError, match="rail 'UIC60'.*changed since the build"):
        check_table(t, samples=10, end_to_end_samples=0)


def test_json_schema(at_nodes, tmp_path):
    path = tmp_path / "check.json"
    write_json(at_nodes, path)
    r = json.loads(path.read_text())
    assert {"creep", "creep_sweeps", "pose", "end_to_end", "near_jumps", "worst", "table",
            "seconds", "targets", "samples", "direct"} <= set(r)
    assert set(r["creep"]["force"]) == STATS_KEYS
    assert set(r["pose"]["fields"]) == set(POSE_ERROR_FIELDS)
    assert set(r["end_to_end"]["force"]) == STATS_KEYS
    assert set(r["end_to_end"]["force_loaded"]) == STATS_KEYS
    assert set(r["near_jumps"]) >= {"pose", "end_to_end", "jump_cells", "cells"}
    assert r["direct"]["fastsim"]["nx"] == open_table(r["table"]).attrs["fastsim"]["nx"]
    assert all({"section", "error", "inputs"} <= set(w) for w in r["worst"])
    creep_worst = [w["error"] for w in r["worst"] if w["section"] == "creep"]
    assert len(creep_worst) == 10 and creep_worst == sorted(creep_worst, reverse=True)
    assert len(r["samples"]["creep"]["error"]) == r["creep"]["force"]["n"]


@pytest.fixture(scope="module")
def tread_table(tmp_path_factory):
    """A tiny table of tread contacts only (ty -4..-2 mm, no roll or yaw): no contact jumps."""
    from tablegen.profiles import load
    from tablegen.table.build import BuildConfig, build
    from tablegen.table.grid import MM, QUICK_CREEP, Axis, PoseGrid

    out = tmp_path_factory.mktemp("tread") / "tread.zarr"
    pose = PoseGrid(ty=Axis("ty", -4 * MM, -2 * MM, 0.5 * MM), roll=Axis("roll", 0.0, 0.0, 1.0),
                    yaw=Axis("yaw", 0.0, 0.0, 1.0))
    build(BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=pose, creep=QUICK_CREEP),
          out, progress=False)
    return out


def test_end_to_end_on_tread_contacts(tread_table):
    r = check_table(tread_table, samples=100, end_to_end_samples=10, seed=3)
    e = r["end_to_end"]
    assert r["near_jumps"]["jump_cells"] == 0
    assert e["force"]["n"] == 10 and e["unmatched"] == 0
    # the quick creep grid (9 nodes per axis) is coarse: errors up to tens of % of mu N (its
    # creep-table max is about 40 %), but never the ~100 % of a contact taken for another one
    assert 0 < e["force"]["median"] <= e["force"]["max"] < 0.5
    assert e["normal"]["max"] < 0.05
    # one tread contact per wheel carries the whole wheel load: every contact counts as loaded
    assert e["force_loaded"] == e["force"]
    assert e["unmatched_loaded"] == 0


def test_a_loaded_contact_in_one_path_only_misses_the_near_jump_target():
    """Issue 17: no contact with >= 1 % of the wheel load in one path only; one is enough to
    miss it, whatever the p99 values."""
    from tablegen.check.report import targets

    small = {"p99": 0.001, "max": 0.001}
    creep = {"force": small, "mz": small}
    near = {"end_to_end": {"force": small, "force_wheel": small, "normal": small,
                           "unmatched_loaded": 0}}
    assert targets(creep, {"force": small}, near=near)["near_jumps_one_path"]["met"]
    near["end_to_end"]["unmatched_loaded"] = 1
    t = targets(creep, {"force": small}, near=near)
    assert not t["near_jumps_one_path"]["met"] and t["near_jumps_normal_p99"]["met"]


def test_cli_max_error_gate(tread_table, tmp_path):
    runner = CliRunner()
    base = ["check", str(tread_table), "--samples", "100", "--end-to-end-samples", "8",
            "--no-progress", "--json", str(tmp_path / "c.json")]
    res = runner.invoke(main, base + ["--max-error", "0.001"])
    assert res.exit_code == 3  # the gate failed: not 1 (an error) nor 2 (usage)
    assert "FAIL: creep table max" in res.output
    res = runner.invoke(main, ["check", str(tmp_path / "none.zarr"), "--max-error", "1"])
    assert res.exit_code == 2 and "does not exist" in res.output  # click's usage error
    (tmp_path / "junk.zarr").mkdir()
    res = runner.invoke(main, ["check", str(tmp_path / "junk.zarr"), "--max-error", "1"])
    assert res.exit_code == 1 and "cannot open table" in res.output  # an error
    res = runner.invoke(main, base + ["--max-error", "100"])
    r = json.loads((tmp_path / "c.json").read_text())
    assert r["end_to_end"]["force"]["n"] > 0
    assert res.exit_code == 0, res.output
    assert "PASS" in res.output


def test_a_table_of_the_elliptic_traction_bound_is_checked_with_that_bound(tmp_path):
    """A table built with bound="elliptic" is checked against a direct path of the same bound:
    at the grid nodes the creep table equals the direct FASTSIM, and the end-to-end direct
    forces (direct_forces) are those of the elliptic bound, not of contact_forces' parabolic."""
    from dataclasses import replace

    from tablegen.check.sections import direct_forces
    from tablegen.profiles import load
    from tablegen.table.build import BuildConfig, build
    from tablegen.table.grid import MM, QUICK_CREEP, Axis, PoseGrid

    out = tmp_path / "elliptic.zarr"
    pose = PoseGrid(ty=Axis("ty", -4 * MM, -2 * MM, 1 * MM), roll=Axis("roll", 0.0, 0.0, 1.0),
                    yaw=Axis("yaw", 0.0, 0.0, 1.0))
    build(BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=pose, creep=QUICK_CREEP,
                      bound="elliptic"), out, progress=False)
    t = open_table(out)
    model = direct_model(t)
    assert model.bound == "elliptic"
    r = check_table(t, samples=200, end_to_end_samples=8, seed=5, at_nodes=True)
    assert r["direct"]["fastsim"]["bound"] == "elliptic"
    assert r["creep"]["force"]["max"] <= _rounding(t)[0]
    assert r["end_to_end"]["force"]["n"] > 0 and r["end_to_end"]["no_direct_contact"] == 0
    args = (-3 * MM, 0.0, 0.0, 80e3, 2e-3, 1e-3, 0.5, 0.3)  # ty, roll, yaw, N, xi, eta, phi, mu
    elliptic = direct_forces(model, *args)
    parabolic = direct_forces(replace(model, creep=replace(model.creep, bound="parabolic")), *args)
    np.testing.assert_array_equal(elliptic.N, parabolic.N)
    assert not np.allclose(elliptic.Fx, parabolic.Fx, rtol=1e-3)
