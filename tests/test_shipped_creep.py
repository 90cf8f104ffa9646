"""The exact creep table shipped with the package (`tablegen.table.shipped_creep`): it is what
the current exact solver computes at its nodes, its checksum guards it, and an exact build of
its grid takes its creep table from it instead of computing it."""

from __future__ import annotations

import numpy as np
import pytest

from lookup.similarity import creep_from_coordinates
from tablegen.errors import TablegenError
from tablegen.mechanics.direct import Material
from tablegen.mechanics.exact import DEFAULT_N, exact_normalised_batch
from tablegen.profiles import load
from tablegen.table import shipped_creep as sc
from tablegen.table.build import BuildConfig, build
from tablegen.table.grid import Axis, CreepGrid, PoseGrid

GRID = sc.SHIPPED_GRID
NU = 0.28


def test_shipped_table_is_the_current_exact_solver():
    """24 random nodes recomputed with `exact_normalised_batch` at nu = 0.28 and the default
    solver grid give the shipped values (to the solver's own repeatability): a changed solver
    or coordinate map cannot leave a stale shipped table."""
    F = sc.shipped_creep(GRID, NU, DEFAULT_N, DEFAULT_N)
    assert F is not None and F.shape == (GRID.n_ab, GRID.n_s, GRID.n_t, GRID.n_sigma, 3)
    ax = GRID.axes()
    rng = np.random.default_rng(1)
    idx = [tuple(rng.integers(0, n) for n in F.shape[:4]) for _ in range(24)]
    u = np.array([creep_from_coordinates(ax["s"][j], ax["t"][k], ax["sigma"][m],
                                         float(np.exp(ax["log_ab"][i])), GRID.creep_map)
                  for i, j, k, m in idx])
    ab = np.array([np.exp(ax["log_ab"][i]) for i, *_ in idx])
    got = np.stack(exact_normalised_batch(u[:, 0], u[:, 1], u[:, 2], ab, NU, threads=1), axis=-1)
    want = np.array([F[i] for i in idx])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_shipped_forces_obey_coulombs_bound():
    F = sc.shipped_creep(GRID, NU, DEFAULT_N, DEFAULT_N)
    assert np.hypot(F[..., 0], F[..., 1]).max() <= 1.0 + 1e-12


def test_no_shipped_table_for_another_nu_or_grid():
    assert sc.shipped_creep(GRID, 0.3, DEFAULT_N, DEFAULT_N) is None
    assert sc.shipped_creep(GRID, NU, DEFAULT_N // 2, DEFAULT_N) is None


def test_a_damaged_shipped_file_is_refused(tmp_path, monkeypatch):
    """One value changed in a copy of the shipped file: its checksum no longer matches, and the
    table is refused with a message, not served."""
    name = next(iter(sc.SHIPPED))
    with np.load(sc.DATA / name) as z:
        F, key = z["F"].copy(), z["key"]
    F[3, 4, 5, 6, 1] += 1e-9
    np.savez_compressed(tmp_path / name, F=F, key=key)
    monkeypatch.setattr(sc, "DATA", tmp_path)
    with pytest.raises(ValueError, match="do not match the sha256") as info:
        sc.shipped_creep(GRID, NU, DEFAULT_N, DEFAULT_N)
    assert isinstance(info.value, TablegenError)  # the CLI's one-line errors


def test_exact_build_of_the_shipped_grid_uses_it(tmp_path):
    """`build` of an exact table on the shipped grid and nu computes no creep task (one pose
    line: two tasks in all, both pose and wheelset) and stores the shipped values."""
    import zarr

    pose = PoseGrid(ty=Axis("ty", -1e-3, 1e-3, 1e-3), roll=Axis("roll", 0.0, 0.0, 1.0),
                    yaw=Axis("yaw", 0.0, 0.0, 1.0))
    config = BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=pose, creep=GRID,
                         creep_model="exact")
    out = tmp_path / "t.zarr"
    summary = build(config, out, workers=1, progress=False)
    assert summary.tasks_run == 2
    F = zarr.open_group(str(out), mode="r")["creep/F"][...]
    np.testing.assert_array_equal(F, sc.shipped_creep(GRID, NU, DEFAULT_N, DEFAULT_N))


def test_write_shipped_round_trip(tmp_path, monkeypatch):
    """`write_shipped` of a finished exact table (tiny creep grid, nu = 0.3) writes a file whose
    values `shipped_creep` serves once its sha256 is registered, and a later build of that grid
    and nu takes them (no creep task): the command that makes a shipped file."""
    import zarr

    pose = PoseGrid(ty=Axis("ty", 0.0, 0.0, 1.0), roll=Axis("roll", 0.0, 0.0, 1.0),
                    yaw=Axis("yaw", 0.0, 0.0, 1.0))
    grid = CreepGrid(n_ab=2, n_s=3, n_t=2, n_sigma=3)
    config = BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=pose, creep=grid,
                         material=Material(nu=0.3), creep_model="exact", exact_nx=8,
                         exact_ny=8)
    first = tmp_path / "a" / "t.zarr"
    build(config, first, workers=1, progress=False)
    digest = sc.write_shipped(first, tmp_path / "mine.npz")
    F = zarr.open_group(str(first), mode="r")["creep/F"][...]
    assert sc.shipped_creep(grid, 0.3, 8, 8) is None  # not registered yet
    monkeypatch.setattr(sc, "DATA", tmp_path)
    monkeypatch.setattr(sc, "SHIPPED", {"mine.npz": digest})
    np.testing.assert_array_equal(sc.shipped_creep(grid, 0.3, 8, 8), F)
    summary = build(config, tmp_path / "b" / "t.zarr", workers=1, progress=False)
    assert summary.tasks_run == 2  # the pose line and the wheelset


def test_exact_builds_default_to_the_shipped_grid():
    """`build --creep-model exact` without --creep-grid takes the shipped table's grid (so that
    it is served, not computed); FASTSIM keeps its own default."""
    from click.testing import CliRunner

    from tablegen.cli import main

    def grid(*extra: str) -> str:
        res = CliRunner().invoke(main, ["build", "S1002", "UIC60", *extra, "--print-config"])
        assert res.exit_code == 0, res.output
        return next(ln for ln in res.output.splitlines() if ln.startswith("creep-grid"))

    assert '"31x21x11x21"' in grid("--creep-model", "exact")
    assert '"31x41x21x41"' in grid()
    # the counts given (the shipped file's command) keep the exact map: c puts the exact
    # theory's spin turn at the split node, not FASTSIM's kink (a FASTSIM c was computed here)
    res = CliRunner().invoke(main, ["build", "S1002", "UIC60", "--creep-model", "exact",
                                    "--creep-grid", "31x21x11x21", "--print-config"])
    assert res.exit_code == 0 and "creep-scale" not in res.output, res.output
    res = CliRunner().invoke(main, ["build", "S1002", "UIC60", "--creep-grid", "31x41x21x41",
                                    "--print-config"])
    assert res.exit_code == 0 and "creep-scale" not in res.output, res.output
