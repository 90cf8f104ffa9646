"""The README's FASTSIM-against-exact-theory figure (`tablegen.plots.theory_sweeps`): its exact
curves pass through CONTACT's points, FASTSIM's do not, and the figure is written."""

from pathlib import Path

import numpy as np

from tablegen.mechanics.exact import CONTACT_CASE
from tablegen.plots import plot_theory_comparison, theory_sweeps

CONTACT_CSV = Path("/work/shared/reference-data/contact_creep/circular_contact_creep_curves.csv")
MU_N = CONTACT_CASE["mu"] * CONTACT_CASE["N"]


def test_exact_curves_meet_contact_and_fastsim_curves_do_not(tmp_path):
    sweeps = theory_sweeps(CONTACT_CSV, n=11)  # nodes at CONTACT's creepages
    assert len(sweeps) == 4
    worst_fastsim = 0.0
    for name, sw in sweeps.items():
        col = 0 if name.startswith("Fx") else 1
        at = np.interp(sw["contact_x"], sw["x"], sw["exact"][:, col])
        assert sw["contact_x"].size >= 10, name
        assert np.abs(at - sw["contact"][:, col]).max() < 0.01 * MU_N, name
        fs = np.interp(sw["contact_x"], sw["x"], sw["parabolic"][:, col])
        worst_fastsim = max(worst_fastsim, np.abs(fs - sw["contact"][:, col]).max())
    assert worst_fastsim > 0.03 * MU_N  # the model gap the figure shows (measured 6.8 %)
    fig = plot_theory_comparison(sweeps, tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 10_000
    gids = {ln.get_gid() for ln in fig.axes[0].get_lines()}
    assert gids == {"exact", "parabolic", "elliptic", "contact"}
