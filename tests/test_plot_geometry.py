"""What the geometry figures show: degrees, the jumps of both wheels, the region beyond the half
play, the equivalent cone on Δr, the conicity cut at the flange contact."""

import numpy as np
import pytest

from tablegen.contact.wheelset import wheelset_functions
from tablegen.plots import plot_contact_angle_function, plot_wheelset_table
from tablegen.profiles import load


@pytest.fixture(scope="module")
def wf():
    return wheelset_functions(load("S1002", kind="wheel"), load("UIC60", kind="rail"),
                              1e-3 * np.arange(-8.0, 8.01, 0.5), include_jumps=True)


def test_contact_angle_in_degrees_marks_every_jump_and_shades_beyond_the_half_play(wf, tmp_path):
    fig = plot_contact_angle_function(wf, tmp_path / "g.png", degrees=True)
    ax = fig.axes[0]
    left = ax.get_lines()[0]
    np.testing.assert_allclose(left.get_ydata(), np.degrees(wf.gamma_left))
    assert "°" in ax.get_ylabel()
    jumps = [ln for ln in ax.get_lines() if ln.get_gid() == "jump"]
    assert len(jumps) == len(wf.jumps) and {j.side for j in wf.jumps} == {"left", "right"}
    np.testing.assert_allclose(sorted(ln.get_xdata()[0] for ln in jumps),
                               sorted(1e3 * j.y for j in wf.jumps))
    shaded = [p for p in ax.patches if p.get_gid() == "beyond_half_play"]
    assert len(shaded) == 2  # both flange contacts lie inside +-8 mm
    spans = sorted((p.get_x(), p.get_x() + p.get_width()) for p in shaded)
    assert spans[0] == pytest.approx((-8.0, 1e3 * wf.flange_right))
    assert spans[1] == pytest.approx((1e3 * wf.flange_left, 8.0))
    rad = plot_contact_angle_function(wf, tmp_path / "r.png").axes[0]
    np.testing.assert_allclose(rad.get_lines()[0].get_ydata(), wf.gamma_left)


def test_delta_r_has_the_equivalent_cone_and_conicity_stops_at_the_flange(wf, tmp_path):
    amp = 1e-3 * np.arange(0.5, 8.01, 0.5)
    ws = {"y": wf.y, "delta_r": wf.delta_r, "amplitude": amp,
          "conicity": wf.equivalent_conicity(amp)}
    fig = plot_wheelset_table(ws, tmp_path / "w.png", half_play=wf.half_play)
    ax, bx = fig.axes
    cone = next(ln for ln in ax.get_lines() if ln.get_gid() == "equivalent_cone")
    x, y = cone.get_xdata(), cone.get_ydata()
    lam = float(np.interp(3e-3, amp, ws["conicity"]))
    assert (y[1] - y[0]) / (x[1] - x[0]) == pytest.approx(2.0 * lam)  # Δr = 2 λ y, mm/mm
    con = next(ln for ln in bx.get_lines() if ln.get_gid() == "conicity")
    assert con.get_xdata().max() <= 1e3 * wf.half_play < 8.0
