"""examples/wheelset_hunting.py on the quick S1002/UIC60 table: Klingel's wavelength, decay."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import lookup

_PATH = Path(__file__).resolve().parents[1] / "examples" / "wheelset_hunting.py"
_spec = importlib.util.spec_from_file_location("wheelset_hunting", _PATH)
wh = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = wh
_spec.loader.exec_module(wh)


@pytest.fixture(scope="module")
def fine_ty_table(tmp_path_factory):
    """The quick table's creep and roll/yaw grids with ty every 0.25 mm (about 2 s to build):
    the centring of the tread needs the Δr function resolved below the quick grid's 1 mm."""
    from tablegen.profiles import load
    from tablegen.table.build import BuildConfig, build
    from tablegen.table.grid import MM, QUICK_CREEP, QUICK_POSE, Axis, PoseGrid

    pose = PoseGrid(ty=Axis("ty", -9 * MM, 9 * MM, 0.25 * MM), roll=QUICK_POSE.roll,
                    yaw=QUICK_POSE.yaw)
    out = tmp_path_factory.mktemp("fine") / "fine.zarr"
    build(BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=pose, creep=QUICK_CREEP),
          out, progress=False)
    return out


def _delta_r_mismatch(table: lookup.Table, amplitude: float) -> float:
    """Relative difference of the pose table's rolling-radius difference (lowest contact of
    each wheel at the rigid roll, yaw 0) from the wheelset group's, integrated over
    [0, amplitude]: the grid's share of the error of the conicity the motion sees."""
    ws = table.wheelset()
    y = np.linspace(0.0, amplitude, 41)
    roll = np.interp(y, ws["y"], ws["roll"])
    r = []
    for side in ("left", "right"):
        g = table.geometry(y, roll, 0.0, side=side)
        gap = np.where(g["valid"], g["gap"], np.inf)
        r.append(np.take_along_axis(g["r"], np.argmin(gap, axis=-1)[:, None], -1)[:, 0])
    dr_table = np.trapezoid(r[0] - r[1], y)
    dr_ws = np.trapezoid(np.interp(y, ws["y"], ws["delta_r"]), y)
    return abs(dr_table / dr_ws - 1.0)


def test_free_wheelset_runs_at_klingels_wavelength(quick_table):
    """At low speed and without suspension the motion is the kinematic one: each cycle's
    wavelength matches Klingel's 2 pi sqrt(r e / gamma_e) at that cycle's amplitude.

    Tolerance: 3 % for the dynamics (creep, gravitational and spin stiffness, the decay of the
    amplitude within a cycle: +2.1..2.7 % measured on a 0.25 mm x 2 mrad grid), plus half the
    relative error of the grid's rolling-radius difference (lambda ~ gamma_e^-1/2)."""
    table = lookup.open_table(quick_table)
    soft = wh.WheelsetModel(k_y=0.0, k_x=0.0)
    r = wh.simulate(table, 10.0, 4e-3, 30.0, soft, record_every=1)
    xs, lam, amp = wh.cycles(r.x, r.y)
    assert lam.size >= 2
    tol = 0.03 + 0.5 * _delta_r_mismatch(table, float(amp.max()))
    for a, lam_sim in zip(amp, lam, strict=True):
        lam_k = wh.klingel(table, float(a))[0]
        assert abs(lam_sim / lam_k - 1.0) <= tol, (a, lam_sim, lam_k, tol)
    # kinematic: the yaw follows the lateral slope, psi = dy/dx, up to the small lateral creep
    assert np.max(np.abs(r.ydot / r.V - r.psi)) < 0.1 * np.max(np.abs(r.psi))


def test_suspended_wheelset_decays_below_critical_speed(fine_ty_table):
    """At 20 m/s the suspended wheelset (critical speed ~ 44 m/s on the default table) returns
    to the centre: the cycle amplitudes fall, the last below 1 % of the 2 mm start."""
    table = lookup.open_table(fine_ty_table)
    r = wh.simulate(table, 20.0, 2e-3, 80.0)
    _, _, amp = wh.cycles(r.x, r.y)
    assert amp.size >= 3
    assert amp[-1] < 0.01 * 2e-3
    assert np.all(np.diff(amp) < 0)


def test_cycles_recovers_a_sine():
    """The cycle analysis the assertions rely on: wavelength and amplitude of a known sine."""
    x = np.linspace(0.0, 50.0, 20001)
    y = 3e-3 * np.sin(2 * np.pi * (x - 0.3) / 9.7)
    _, lam, amp = wh.cycles(x, y)
    np.testing.assert_allclose(lam, 9.7, rtol=1e-6)
    np.testing.assert_allclose(amp, 3e-3, rtol=1e-4)
