"""`tablegen build` options of issue 21: the container from --out's suffix (a mismatch refused),
material, FASTSIM discretisation and max_contacts from the command line."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from lookup import format as fmt
from lookup import open_table
from tablegen.cli import main
from tablegen.cli.build import build_command
from tablegen.table.output import BuildError, output_format


@pytest.mark.parametrize("out,given,want", [
    ("t.zarr", None, "zarr"), ("t.h5", None, "hdf5"), ("t.HDF5", None, "hdf5"),
    ("tables/t", None, "zarr"), ("t.v1.5", "hdf5", "hdf5"), ("t.h5", "hdf5", "hdf5"),
    ("t.zarr", "zarr", "zarr"),
])
def test_the_suffix_chooses_the_container(out, given, want):
    assert output_format(Path(out), given) == want


@pytest.mark.parametrize("out,given", [("x.h5", "zarr"), ("x.zarr", "hdf5"), ("x.hdf5", "zarr")])
def test_a_suffix_of_the_other_container_is_refused(tmp_path, out, given):
    with pytest.raises(BuildError, match="names a .* table, --format says"):
        output_format(Path(out), given)
    res = CliRunner().invoke(main, ["build", "S1002", "UIC60", "--quick", "--out",
                                    str(tmp_path / out), "--format", given])
    assert res.exit_code == 1 and "leave --format out" in res.output, res.output
    assert not (tmp_path / out).exists()


def test_the_command_lines_defaults_are_the_build_configurations():
    from tablegen.mechanics.direct import Material
    from tablegen.table.build import BuildConfig

    d = {p.name: p.default for p in build_command.params}
    fields = BuildConfig.__dataclass_fields__
    assert d["young"] * 1e9 == Material().E and d["poisson"] == Material().nu
    assert (d["fastsim_nx"], d["fastsim_ny"]) == (fields["nx"].default, fields["ny"].default)
    assert d["max_contacts"] == fields["max_contacts"].default


def test_an_h5_out_builds_hdf5_with_the_options_given(tmp_path):
    out = tmp_path / "t.h5"
    res = CliRunner().invoke(main, [
        "build", "S1002", "UIC60", "--quick", "--ty", "-2:2:1", "--roll", "0", "--yaw", "0",
        "--young", "200", "--poisson", "0.3", "--fastsim-nx", "8", "--fastsim-ny", "4",
        "--max-contacts", "3", "--workers", "1", "--no-progress", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert out.is_file() and fmt.storage_format(out) == "hdf5"
    a = open_table(out).attrs
    assert a["material"]["E"] == 200e9 and a["material"]["nu"] == 0.3
    assert a["material"]["G"] == pytest.approx(200e9 / 2.6)
    assert (a["fastsim"]["nx"], a["fastsim"]["ny"], a["max_contacts"]) == (8, 4, 3)


def test_quick_says_its_grids():
    """--quick's help states the quick grids, in the CLI's units, from the grids themselves."""
    from tablegen.table.grid import QUICK_CREEP, QUICK_POSE

    out = " ".join(CliRunner().invoke(main, ["build", "--help"]).output.split())
    ty = QUICK_POSE.ty
    assert f"ty {ty.start * 1e3:g}:{ty.stop * 1e3:g}:{ty.step * 1e3:g} mm" in out
    assert f"creep {QUICK_CREEP.n_ab} a/b x {QUICK_CREEP.n_s} x" in out


@pytest.mark.parametrize("suffix", ["zarr", "h5"])
def test_a_ty_range_narrower_than_the_smallest_amplitude_builds_and_plots(tmp_path, suffix):
    """ty ±0.4 mm: no conicity amplitude fits (the smallest is 0.5 mm), so the wheelset group
    holds empty amplitude/conicity arrays (it used to stop the build with a traceback), in
    both containers; the table opens and its figures are drawn."""
    out = tmp_path / f"narrow.{suffix}"
    res = CliRunner().invoke(main, ["build", "S1002", "UIC60", "--quick", "--ty", "-0.4:0.4:0.2",
                                    "--roll", "0", "--yaw", "0", "--out", str(out),
                                    "--workers", "1", "--no-progress"])
    assert res.exit_code == 0, res.output
    ws = open_table(out).wheelset()
    assert ws["amplitude"].size == 0 and ws["conicity"].size == 0 and ws["y"].size > 0
    res = CliRunner().invoke(main, ["plot", str(out), "--out", str(tmp_path / "figs")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "figs" / "delta_r_conicity.png").stat().st_size > 0


def test_an_unreachable_scheduler_is_one_line_and_leaves_nothing(tmp_path, monkeypatch):
    """--scheduler at an address where no dask scheduler answers: one error line naming the
    address, exit 1, and neither the table nor its work folder exists."""
    pytest.importorskip("dask.distributed")
    from tablegen.table import build as build_module

    monkeypatch.setattr(build_module, "SCHEDULER_TIMEOUT", 1.0)
    out = tmp_path / "t.zarr"
    res = CliRunner().invoke(main, ["build", "S1002", "UIC60", "--quick", "--out", str(out),
                                    "--scheduler", "tcp://127.0.0.1:9", "--no-progress"])
    assert res.exit_code == 1
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and "cannot reach the dask scheduler at tcp://127.0.0.1:9" in lines[0]
    assert not out.exists() and not (tmp_path / "t.zarr.work").exists()
