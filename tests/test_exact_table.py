"""Exact-theory creep tables (issue 19 parts 3 and 5): `build --creep-model exact`, its creep
cache key, the table's `creep_model`, and `check` against the table's own creep model and, for a
FASTSIM table, against the exact theory."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import lookup
from lookup import format as fmt
from lookup.similarity import creep_from_coordinates
from tablegen.check import EXACT_TARGETS, check_table, direct_model, report, write_json
from tablegen.check.sections import check_creep
from tablegen.cli import main
from tablegen.cli.build import build_command
from tablegen.mechanics.creep_model import CreepModel
from tablegen.mechanics.direct import Material
from tablegen.mechanics.exact import exact_normalised_batch
from tablegen.mechanics.fastsim import fastsim_normalised_batch
from tablegen.profiles import load
from tablegen.table.build import BuildConfig, _task_costs, build, creep_cache_path, creep_plan
from tablegen.table.grid import DEFAULT_POSE, Axis, CreepGrid, PoseGrid

NU = 0.3  # not the default: the exact table must be computed at the material's nu
GRID = CreepGrid(n_ab=2, n_s=3, n_t=2, n_sigma=3)


@pytest.fixture(scope="module")
def exact_build(tmp_path_factory) -> tuple[Path, str]:
    """`tablegen build ... --creep-model exact` on a tiny creep grid and a 5-pose line: the
    table and the command's output."""
    out = tmp_path_factory.mktemp("exact") / "exact.zarr"
    res = CliRunner().invoke(main, [
        "build", "S1002", "UIC60", "--ty", "-2:2:1", "--roll", "0", "--yaw", "0",
        "--creep-model", "exact", "--creep-grid", "2x3x2x3", "--poisson", str(NU),
        "--workers", "1", "--no-progress", "--out", str(out)])
    assert res.exit_code == 0, res.output
    return out, res.output


def _node_creepages(path: Path) -> tuple[np.ndarray, ...]:
    """Every creep node of the table as (ux, uy, uphi, a/b), in creep/F's order."""
    t = lookup.open_table(path)
    u = [(*creep_from_coordinates(s, tt, g, float(np.exp(lab)), t.creep_map),
          float(np.exp(lab)))
         for lab in t.log_ab for s in t.s for tt in t.t for g in t.sigma]
    return tuple(np.array(v) for v in zip(*u, strict=True))


def _stored_F(path: Path) -> np.ndarray:
    import zarr

    return zarr.open_group(path, mode="r")["creep/F"][...]


def test_exact_table_nodes_are_the_exact_solver(exact_build):
    """Every creep node holds `exact_normalised_batch` at its creepages and the table's nu
    (bit for bit: the stored array is float64), not FASTSIM (percents away) and not the exact
    theory at another nu."""
    path, _ = exact_build
    F = _stored_F(path)
    assert F.shape == (GRID.n_ab, GRID.n_s, GRID.n_t, GRID.n_sigma, 3)
    ux, uy, uphi, ab = _node_creepages(path)
    want = np.stack(exact_normalised_batch(ux, uy, uphi, ab, NU, threads=1), axis=-1)
    np.testing.assert_array_equal(F.reshape(-1, 3), want)
    fast = np.stack(fastsim_normalised_batch(ux, uy, uphi, ab), axis=-1)
    assert np.abs(F.reshape(-1, 3) - fast).max() > 0.01
    other_nu = np.stack(exact_normalised_batch(ux, uy, uphi, ab, 0.0, threads=1), axis=-1)
    assert np.abs(F.reshape(-1, 3) - other_nu).max() > 1e-3


def test_exact_table_records_its_model(exact_build):
    path, output = exact_build
    t = lookup.open_table(path)
    assert t.creep_model == "exact"
    assert t.attrs["creep_model"] == "exact" and t.attrs["exact"] == {"nx": 40, "ny": 40}
    assert "creep model exact, nx=40, ny=40" in t.info()
    res = CliRunner().invoke(main, ["info", str(path)])
    assert res.exit_code == 0 and "creep model exact" in res.output, res.output
    # the build said its creep phase's cost before it started
    assert f"creep phase: {GRID.size} points of the exact model" in output


def test_hdf5_table_records_the_model_too(tmp_path):
    """The HDF5 container holds creep_model as a text attribute and exact as a group."""
    pose = PoseGrid(ty=Axis("ty", -1e-3, 1e-3, 1e-3), roll=Axis("roll", 0.0, 0.0, 1.0),
                    yaw=Axis("yaw", 0.0, 0.0, 1.0))
    config = BuildConfig(wheel=load("S1002"), rail=load("UIC60"), creep=GRID, pose=pose,
                         creep_model="exact", exact_nx=8, exact_ny=8)
    build(config, tmp_path / "t.h5", progress=False)
    t = lookup.open_table(tmp_path / "t.h5")
    assert (t.creep_model, t.attrs["exact"]) == ("exact", {"nx": 8, "ny": 8})
    import h5py

    with h5py.File(tmp_path / "t.h5", "r") as f:
        assert f.attrs["creep_model"] == b"exact" and f["exact"].attrs["nx"] == 8


def test_fastsim_identity_and_cache_key_are_those_of_before():
    """A FASTSIM configuration hashes as before the creep model existed (so older tables
    open, resume and reuse their creep caches); an exact one differs from it. The FASTSIM
    cache key holds the element grid's rule since 2026-12-25 ("elements")."""
    w, r = load("S1002"), load("UIC60")
    fast = BuildConfig(wheel=w, rail=r, pose=DEFAULT_POSE)
    d = fast.describe()
    assert d["creep_model"] == "fastsim" and "exact" not in d
    old = {k: v for k, v in d.items() if k != "creep_model"}
    assert fast.identity() == hashlib.sha256(json.dumps(old, sort_keys=True).encode()).hexdigest()
    attrs = {**old, "grids": {**old["grids"], "nslots": 4}}
    assert fmt.identity_of_attrs(attrs) == fast.identity()
    exact = dataclasses.replace(fast, creep_model="exact")
    assert exact.identity() != fast.identity()
    # the FASTSIM cache key as it was computed before the exact model
    from lookup import similarity
    from tablegen.mechanics import fastsim

    h = hashlib.sha256(json.dumps({"grid": dataclasses.asdict(fast.creep), "scheme": "midpoint",
                                   "bound": "parabolic", "nx": fast.nx, "ny": fast.ny,
                                   "elements": "adaptive"}, sort_keys=True).encode())
    for module in (fastsim, similarity):
        h.update(Path(module.__file__).read_bytes())
    assert creep_cache_path(fast, Path("x")).stem == h.hexdigest()[:16]


def test_creep_cache_key_separates_models_and_exact_nu():
    w, r = load("S1002"), load("UIC60")

    def key(**kw) -> str:
        return creep_cache_path(BuildConfig(wheel=w, rail=r, pose=DEFAULT_POSE, creep=GRID,
                                            **kw), Path("x")).stem

    assert key() != key(creep_model="exact")
    assert key(material=Material(nu=0.28)) == key(material=Material(nu=0.3))
    assert (key(creep_model="exact", material=Material(nu=0.28))
            != key(creep_model="exact", material=Material(nu=0.3)))
    assert key(creep_model="exact") != key(creep_model="exact", exact_nx=32, exact_ny=32)
    # not the profiles nor E: the creep table depends on neither
    other = BuildConfig(wheel=load("MBench_S1002"), rail=r, pose=DEFAULT_POSE, creep=GRID,
                        creep_model="exact", material=Material(E=200e9))
    assert creep_cache_path(other, Path("x")).stem == key(creep_model="exact")


def test_the_build_announces_a_long_exact_creep_phase():
    """The default creep grid with the exact model: hours, said with the ways to shorten it;
    the FASTSIM default is minutes and says no more. The progress bar's task costs know an
    exact point costs over a hundred FASTSIM points of the table's discretisation."""
    w, r = load("S1002"), load("UIC60")
    fast = BuildConfig(wheel=w, rail=r, pose=DEFAULT_POSE)
    exact = dataclasses.replace(fast, creep_model="exact")
    n = fast.creep.n_ab
    text = creep_plan(exact, n, 2, False)
    assert " h on one core" in text and "--creep-grid" in text and "--scheduler" in text
    assert "--creep-grid" not in creep_plan(fast, n, 2, False)
    assert _task_costs(exact)["creep_0000"] > 100 * _task_costs(fast)["creep_0000"]


def test_cli_creep_options(tmp_path):
    d = {p.name: p.default for p in build_command.params}
    fields = BuildConfig.__dataclass_fields__
    for name in ("creep_model", "exact_nx", "exact_ny"):
        assert d[name] == fields[name].default, name
    for grid, why in (("2x3x2", "N_ABxN_SxN_TxN_SIGMA"), ("2x3x2x4", "n_sigma must be odd")):
        res = CliRunner().invoke(main, ["build", "S1002", "UIC60", "--creep-grid", grid,
                                        "--out", str(tmp_path / "t.zarr")])
        assert res.exit_code == 1 and why in res.output, res.output
    res = CliRunner().invoke(main, ["build", "S1002", "UIC60", "--creep-model", "exact",
                                    "--exact-nx", "41", "--out", str(tmp_path / "t.zarr")])
    assert res.exit_code == 2 and "even" in res.output, res.output
    assert not (tmp_path / "t.zarr").exists()


def test_check_of_an_exact_table_compares_with_the_exact_theory(exact_build):
    """The exact table's lookup at its nodes equals the exact direct path to the int16 rounding
    of the packed block (`Table.creep_resolution`) in the stored quarter (ux, uy >= 0); the
    check's node samples (every octant: the table's symmetries reconstruct the rest) add the
    exact solver's own asymmetry under uy -> -uy, within its tolerance (1e-4: e.g.
    fx = -3.3e-5 at pure uy, a/b = 1/30). The same samples
    against FASTSIM are percents off. The check says its direct path is exact and reports no
    FASTSIM-vs-exact block."""
    path, _ = exact_build
    t = lookup.open_table(path)
    ux, uy, uphi, ab = _node_creepages(path)
    got = t.creep(ab, ux, uy, uphi)
    want = exact_normalised_batch(ux, uy, uphi, ab, NU, threads=1)
    err = np.abs(np.stack([got.fx, got.fy, got.mz]) - np.stack(want))
    res = t.creep_resolution[:, None]  # not the float64 values themselves
    assert np.all(err <= res * (1 + 1e-9) + 1e-12) and err.max() > 0
    r = check_table(t, samples=60, end_to_end_samples=2, seed=3, at_nodes=True, sweep_points=2)
    assert r["direct"]["creep_model"] == "exact" and r["direct"]["exact"] == {"nx": 40, "ny": 40}
    assert r["creep"]["model"] == "exact" and r["creep"]["vs_exact"] is None
    assert r["creep"]["force"]["n"] == 60
    assert r["creep"]["force"]["max"] < 1e-4 + float(np.hypot(*t.creep_resolution[:2]))
    assert r["end_to_end"]["n_poses"] == 2
    assert "exact theory 40x40" in report(r)
    # judged against issue 19's targets for an exact table, and says so
    assert {k: v["target"] for k, v in r["targets"].items()} == EXACT_TARGETS
    assert EXACT_TARGETS["creep_p99"] == 0.003 and EXACT_TARGETS["creep_max"] == 0.01
    assert "targets (exact-theory table):" in report(r)
    model = direct_model(t)
    as_fastsim = dataclasses.replace(model, creep=CreepModel(nu=NU))
    summary, _, _ = check_creep(t, as_fastsim, np.random.default_rng(3), 60, at_nodes=True)
    assert summary["force"]["max"] > 0.01


def test_check_of_a_fastsim_table_reports_its_deviation_from_exact(quick_table, tmp_path):
    """The FASTSIM table against the exact theory on a subset of the creep samples, printed
    and in the JSON. At the nodes the table is FASTSIM to its int16 rounding, so the block is
    FASTSIM's own model error: percents of mu N (measured 3-8 % at a/b 0.5-2, more under
    spin on slender ellipses), hundreds of times the table's error there."""
    r = check_table(quick_table, samples=150, end_to_end_samples=0, seed=7, at_nodes=True,
                    exact_samples=80)
    assert r["creep"]["model"] == "fastsim" and r["direct"]["creep_model"] == "fastsim"
    v = r["creep"]["vs_exact"]
    assert v["n_samples"] == 80 and v["force"]["n"] == 80 and v["nu"] == 0.28
    assert v["exact"] == {"nx": 40, "ny": 40}
    assert 0.01 < v["force"]["max"] < 0.5
    assert 0 < v["force"]["median"] <= v["force"]["p99"] <= v["force"]["max"]
    assert v["force"]["median"] > 100 * r["creep"]["force"]["max"]
    assert v["mz"]["max"] > 0.01
    text = report(r)
    assert "Kalker's exact theory" in text and "on 80 of these samples" in text
    write_json(r, tmp_path / "c.json")
    assert json.loads((tmp_path / "c.json").read_text())["creep"]["vs_exact"] == v
    assert check_table(quick_table, samples=20, end_to_end_samples=0,
                       exact_samples=0)["creep"]["vs_exact"] is None


def test_an_unknown_or_incomplete_creep_model_is_refused(exact_build):
    """creep_model must name a model, and an exact table must say its solver grid (checked at
    open, before the checksums: one TableError naming the attribute)."""
    path, _ = exact_build
    attrs = fmt.read_root_attrs(path)
    fmt.check_root_attrs(attrs, "t", verify=False)
    for edit, what in (({"creep_model": "contact"}, "'creep_model'"),
                       ({"exact": {"nx": 40}}, "'exact'")):
        with pytest.raises(fmt.TableError, match=what):
            fmt.check_root_attrs({**attrs, **edit}, "t", verify=False)
