"""Placement of the left wheel and rail in the track frame (docs/CONVENTIONS.md).

Uses profiles/MBench_UIC60_v3.prr (Manchester benchmark via github.com/eve70a/CONTACT,
Apache-2.0) and profiles/RUIC519A.dat, SUIC519A.dat (EN 15302 reference wheel / rail A via
github.com/criogenox/B_ECC-Equivalent-Conicity-Calculation, MIT).
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tablegen import profiles as P
from tablegen.contact.placement import (
    Placement,
    PlacementError,
    place,
    rail_to_track,
    track_to_rail,
    wheel_to_track,
)

MM = 1e-3


@pytest.fixture(scope="module")
def s1002():
    return P.load("S1002")


@pytest.fixture(scope="module")
def uic60():
    return P.load("UIC60")


def _inclined_rail(pp, rail, dy=2e-6):
    y, z = rail.sample(dy)
    return rail_to_track(pp, y, z)


CASES = [(r, i) for r in ("UIC60", "MBench_UIC60") for i in (0.0, 1 / 40, 1 / 30, 1 / 20)]
# the EN 15302 rail A file is cut at the gauge point of its own 1:20 inclination
CASES.append(("EN15302_RAIL_A", 1 / 20))


@pytest.mark.parametrize("rail_name, inclination", CASES)
def test_rail_top_at_zero_and_gauge_point_at_half_gauge(rail_name, inclination, s1002):
    rail = P.load(rail_name)
    pl = Placement(inclination=inclination, gauge=1.435, gauge_depth=0.014)
    pp = place(s1002, rail, pl)
    assert pp.rail_angle == pytest.approx(math.atan(inclination))
    Y, Z = _inclined_rail(pp, rail)
    assert Z.max() == pytest.approx(0.0, abs=1e-10)          # highest point of the rail
    # the gauge point: the gauge-side crossing of Z = -14 mm nearest the top, at Y = G/2
    side = Y < Y[np.argmax(Z)]
    Ys, Zs = Y[side][::-1], Z[side][::-1]                      # from the top towards the gauge
    k = int(np.flatnonzero(Zs < -0.014)[0])
    Yg = np.interp(-0.014, [Zs[k], Zs[k - 1]], [Ys[k], Ys[k - 1]])
    assert Yg == pytest.approx(0.7175, abs=1e-8)


def test_gauge_is_the_narrowest_point_at_1_40(uic60, s1002):
    """At 1:40 the 60E1 gauge face still widens downwards, so the gauge point is the point
    of the head nearest the track centre in the 0 .. 14 mm band (EN 13848-1 definition)."""
    pp = place(s1002, uic60)
    Y, Z = _inclined_rail(pp, uic60)
    assert Y[Z >= -0.014].min() == pytest.approx(0.7175, abs=2e-6)   # 2 um: sampling


def test_inclination_tilts_the_head_towards_the_track_centre(uic60, s1002):
    """Highest point of the inclined rail where the slope is -tan(theta): on the R300 crown
    at 1:40 (y = R sin theta), on the R80 arc (centre y = 7.5005 mm) at 1:20."""
    for inclination, yc, r in ((1 / 40, 0.0, 0.300), (1 / 20, 7.5005333e-3, 0.080)):
        pp = place(s1002, uic60, Placement(inclination=inclination))
        (Y_crown, Y_below), _ = rail_to_track(pp, [0.0, 0.0], [0.0, -0.1])
        assert Y_crown < Y_below                              # head leans to smaller Y
        Y, Z = _inclined_rail(pp, uic60)
        y_top, _ = track_to_rail(pp, Y[np.argmax(Z)], Z.max())
        assert y_top == pytest.approx(yc + r * math.sin(pp.rail_angle), abs=2e-6)


def test_round_trip_rail_frames(uic60, s1002):
    pp = place(s1002, uic60, Placement(inclination=1 / 30))
    rng = np.random.default_rng(3)
    y, z = rng.uniform(-0.04, 0.04, 50), rng.uniform(-0.03, 0.0, 50)
    yb, zb = track_to_rail(pp, *rail_to_track(pp, y, z))
    np.testing.assert_allclose(yb, y, atol=1e-15)
    np.testing.assert_allclose(zb, z, atol=1e-15)


def test_wheel_flange_back_and_nominal_flange_clearance(s1002, uic60):
    pl = Placement(gauge=1.435, flange_back=1.360)
    pp = place(s1002, uic60, pl)
    Y_fb, _ = wheel_to_track(pp, s1002.y_flange_back, 0.0)
    assert Y_fb == pytest.approx(0.680)
    assert pp.wheel_y0 == pytest.approx(0.750)                # taping line 70 mm from the back
    # flange face 10 mm above the tread at 680 + 32.5 mm: 5 mm from the gauge point
    y10 = brentq(lambda y: float(s1002.z(y)) - 0.010, -0.045, -0.036, xtol=1e-13)
    Y10, Z10 = wheel_to_track(pp, y10, float(s1002.z(y10)))
    assert Z10 == pytest.approx(-0.010, abs=1e-6)             # z = radius increase -> Z down
    assert pl.gauge / 2 - Y10 == pytest.approx(0.005, abs=2e-6)


@pytest.mark.parametrize("wheel_name, rail_name, inclination",
                         [("S1002", "UIC60", 1 / 40), ("EN15302_A", "EN15302_RAIL_A", 1 / 20),
                          ("MBench_S1002", "MBench_UIC60", 1 / 40)])
def test_centred_pair_touches_on_the_tread(wheel_name, rail_name, inclination):
    """At ty = 0 the vertical gap between wheel and rail is smallest on the tread, a fraction
    of a mm from the taping line's height: a sensible pair for the contact search. (At 1:20
    the rail top is on the R80 arc, 11.5 mm field side of the head centre: contact 11 mm
    from the taping line.)"""
    wheel, rail = P.load(wheel_name), P.load(rail_name)
    pp = place(wheel, rail, Placement(inclination=inclination))
    Yr, Zr = _inclined_rail(pp, rail, 1e-5)
    Yw, Zw = wheel_to_track(pp, *wheel.sample(1e-5))
    Y = np.linspace(max(Yr.min(), Yw.min()), min(Yr.max(), Yw.max()), 20001)
    gap = np.interp(Y, Yw, Zw) - np.interp(Y, Yr, Zr)
    i = int(np.argmin(gap))
    assert abs(Y[i] - pp.wheel_y0) < 0.015                    # on the tread
    assert 0.0 < gap[i] < 0.5 * MM


def test_bad_placements_and_profiles(s1002, uic60, tmp_path):
    for kw in ({"gauge": -1.435}, {"gauge": 1435.0}, {"inclination": float("nan")},
               {"flange_back": 1.5}, {"r0": 0.0}, {"gauge_depth": 0.0}):
        with pytest.raises(PlacementError, match=next(iter(kw))):
            Placement(**kw)
    with pytest.raises(PlacementError, match="a wheel was expected"):
        place(uic60, uic60)
    with pytest.raises(PlacementError, match="a rail was expected"):
        place(s1002, s1002)
    shallow = P.load("MBench_UIC60", depth=13.0)              # head cut 13 mm below the crown
    with pytest.raises(PlacementError, match="must reach the gauge point"):
        place(s1002, shallow)
