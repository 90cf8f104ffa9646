"""Each plot command writes a valid PNG; tablegen info prints the metadata."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from lookup import open_table
from tablegen.check import check_table, direct_model, write_json
from tablegen.cli import main
from tablegen.plots import (
    creep_curves,
    plot_check_errors,
    plot_creep_curves,
    plot_creep_saturation,
)

PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path: str | Path) -> bool:
    data = Path(path).read_bytes()
    return len(data) > 1000 and data[:8] == PNG


@pytest.fixture(scope="module")
def check_json(quick_table, tmp_path_factory):
    path = tmp_path_factory.mktemp("check") / "check.json"
    write_json(check_table(quick_table, samples=100, end_to_end_samples=8, seed=4), path)
    return path


def test_plot_command_writes_every_figure(quick_table, check_json, tmp_path):
    res = CliRunner().invoke(main, ["plot", str(quick_table), "--out", str(tmp_path),
                                    "--check", str(check_json)])
    assert res.exit_code == 0, res.output
    names = {"contact_angle.png", "delta_r_conicity.png", "contact_points.png",
             "creep_saturation.png", "creep_curves.png", "contact_jumps.png",
             "check_creep_errors.png", "check_pose_errors.png", "check_end_to_end_errors.png"}
    assert {p.name for p in tmp_path.iterdir()} == names
    assert all(_is_png(tmp_path / n) for n in names)


def test_check_plot_option_and_functions(quick_table, tmp_path):
    res = CliRunner().invoke(main, ["check", str(quick_table), "--samples", "50",
                                    "--end-to-end-samples", "4", "--no-progress",
                                    "--plot", str(tmp_path / "maps")])
    assert res.exit_code == 0, res.output
    assert all(_is_png(p) for p in (tmp_path / "maps").iterdir())
    p = tmp_path / "sat.png"
    plot_creep_saturation(open_table(quick_table), p)
    assert _is_png(p)
    result = check_table(quick_table, samples=20, end_to_end_samples=0, seed=5)
    assert all(_is_png(q) for q in plot_check_errors(result, tmp_path / "again"))


def test_info_prints_the_metadata(quick_table):
    res = CliRunner().invoke(main, ["info", str(quick_table)])
    assert res.exit_code == 0, res.output
    t = open_table(quick_table)
    assert t.info() in res.output
    assert "S1002" in res.output and "fastsim" in res.output
    # the CLI's units: the quick grid (ty -9..9 mm by 1 mm, roll -4..4 mrad by 4), 1:40, GPa;
    # its sheared axis ty_eff = ty + 0.46 roll widened by whole steps to hold the box
    assert "ty_eff    23 nodes  [-11, +11], step 1 mm" in res.output
    assert "served [-9.16, +9.16] mm (ty_eff = ty + 0.46 m/rad x roll)" in res.output
    assert "[-4, +4], step 4 mrad" in res.output
    assert "gauge 1435 mm" in res.output and "inclination 1:40" in res.output
    assert "E 210 GPa" in res.output


def test_info_refuses_a_non_table(tmp_path):
    (tmp_path / "x.zarr").mkdir()
    res = CliRunner().invoke(main, ["info", str(tmp_path / "x.zarr")])
    assert res.exit_code != 0
    assert "cannot open table" in res.output


def test_creep_curves_follow_the_direct_path_from_linear_theory_to_saturation(quick_table,
                                                                               tmp_path):
    table = open_table(quick_table)
    curves = creep_curves(table, direct_model(table))
    c = curves["contact"]
    muN = c["mu"] * c["N"]
    G = table.G
    for name, col in (("Fx(xi)", 0), ("Fy(eta)", 1)):
        x, tab, direct = curves["sweeps"][name]
        # the quick table's coarse creep grid errs by up to 2.5 % of mu N here
        assert abs(tab[:, col] - direct[:, col]).max() < 0.04 * muN
        # the first step (0.25 per mil, 17 % of the saturation creepage): just below Kalker's
        # linear theory F = -G a b c_ii creepage (saturation only lowers it)
        lin = -G * c["a"] * c["b"] * c["c"][col] * x[1]
        assert 0.9 * abs(lin) < abs(direct[1, col]) < abs(lin)
        assert abs(direct[-1, col]) == pytest.approx(muN, rel=0.01)  # 10 per mil: sliding
    fig = plot_creep_curves(curves, tmp_path / "c.png")
    assert _is_png(tmp_path / "c.png")
    assert {ln.get_gid() for ln in fig.axes[0].get_lines()} >= {"table", "direct"}


def test_dash_h_is_help_for_the_group_and_every_command():
    for args in ([], ["build"], ["check"], ["geometry"], ["plot"]):
        res = CliRunner().invoke(main, [*args, "-h"])
        assert res.exit_code == 0 and res.output.startswith("Usage:"), (args, res.output)


def test_jump_sweep_equals_the_direct_path_at_nodes_and_a_contact_appears_from_zero(
        quick_table, tmp_path):
    """Quasi-static sweep through the two-point contact of the quick table (1 mm ty step): at
    the grid nodes the table's contact loads are the direct path's; the second contact
    (flange root, y_w < -25 mm), appearing inside the cell [4, 5] mm, is served from (near)
    zero load rising, as the direct path has it; the figure is written."""
    from tablegen.check import direct_model
    from tablegen.plots import jump_sweep, plot_jump_sweep

    table = open_table(quick_table)
    sweep = jump_sweep(table, direct_model(table), windows=((4.0e-3, 6.0e-3),), step=0.05e-3)
    tab, direct = (np.array(sweep[0][k]["points"]) for k in ("table", "direct"))
    for node in (4e-3, 5e-3, 6e-3):
        got = np.sort(tab[np.isclose(tab[:, 0], node, rtol=0, atol=1e-9), 1])
        want = np.sort(direct[np.isclose(direct[:, 0], node, rtol=0, atol=1e-9), 1])
        np.testing.assert_allclose(got, want, rtol=1e-9)
    new = tab[tab[:, 2] < -25e-3]
    first = new[np.argsort(new[:, 0])][:4, 1]
    assert first[0] < 0.02 * 60e3 and np.all(np.diff(first) > 0)
    assert direct[direct[:, 2] < -25e-3][:, 0].min() == pytest.approx(new[:, 0].min())
    p = tmp_path / "jumps.png"
    plot_jump_sweep(sweep, p)
    assert _is_png(p)


def test_plot_refuses_the_check_of_another_table(quick_table, check_json, tmp_path):
    """plot --check compares the check's build identity with the table's: a check of another
    build (here: its identity altered) is refused, naming the table, and no figure is written."""
    import json

    doc = json.loads(check_json.read_text())
    assert doc["build_identity"] == open_table(quick_table).attrs["build_identity"]
    doc["build_identity"] = "0" * 64
    other = tmp_path / "other.json"
    other.write_text(json.dumps(doc))
    res = CliRunner().invoke(main, ["plot", str(quick_table), "--out", str(tmp_path / "figs"),
                                    "--check", str(other)])
    assert res.exit_code == 1 and "is not a check of" in res.output
    assert not (tmp_path / "figs").exists() or not any((tmp_path / "figs").iterdir())
