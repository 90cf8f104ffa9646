"""Rigid wheelset functions, contact jumps and conicity (tablegen.contact.wheelset)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from tablegen import profiles
from tablegen.contact.placement import Placement, place
from tablegen.contact.wheelset import (
    FLANGE_ANGLE,
    WheelsetError,
    equivalent_conicity,
    wheelset_functions,
)

Y = np.arange(-30, 31) * 0.25e-3  # ±7.5 mm


@pytest.fixture(scope="module")
def s1002_uic60():
    wheel, rail = profiles.load("S1002"), profiles.load("UIC60")
    return wheel, rail, wheelset_functions(wheel, rail, Y, include_jumps=True)


def test_centred_wheelset_is_symmetric(s1002_uic60) -> None:
    _, _, wf = s1002_uic60
    i0 = int(np.flatnonzero(wf.y == 0.0)[0])
    assert abs(wf.delta_r[i0]) < 1e-12 and abs(wf.roll[i0]) < 1e-10
    grid = np.isin(wf.y, Y)
    y, gl, gr = wf.y[grid], wf.gamma_left[grid], wf.gamma_right[grid]
    np.testing.assert_allclose(np.abs(gl), np.abs(gr[::-1]), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(wf.delta_r[grid], -wf.delta_r[grid][::-1], atol=1e-11)
    np.testing.assert_allclose(wf.z[grid], wf.z[grid][::-1], atol=1e-11)
    assert np.all(gl > 0) and np.all(gr > 0)  # both positive on the tread (CONVENTIONS.md)
    # Δr grows with y and the roll follows it (the left wheel rides up on a larger radius)
    assert np.all(np.diff(wf.delta_r[grid]) > 0) and wf.roll[grid][-1] > 0 > wf.roll[grid][0]
    assert y[-1] > 0 and wf.flange_right == pytest.approx(-wf.flange_left, abs=2e-6)


def test_chapter_case_flange_contact_and_jumps(s1002_uic60) -> None:
    # Fig. 4.17 (S1002 / UIC60 1:40, 1360 / 1435): half play 6.0 .. 6.8 mm (Manchester rigid
    # calculations 6.2 - 6.5 mm), reached by a jump from the flange root onto the flange
    _, _, wf = s1002_uic60
    assert 6.0e-3 < wf.flange_left < 6.8e-3
    assert wf.half_play == pytest.approx(wf.flange_left, abs=2e-6)
    left = [j for j in wf.jumps if j.side == "left"]
    flange = [j for j in left if j.to_flange]
    assert len(flange) == 1 and flange[0].y_before < wf.flange_left <= flange[0].y_after + 1e-12
    assert flange[0].gamma_after > 1.1 and flange[0].gamma_before < FLANGE_ANGLE
    assert flange[0].distance < 0  # towards the flange (y_wheel < 0)
    # further jumps on the tread before the flange, as in the figure ("jump 1", "jump 2")
    assert sum(1 for j in left if 0 < j.y < flange[0].y) >= 2
    # mirror: the right wheel jumps at -y
    right = sorted(-j.y for j in wf.jumps if j.side == "right")
    np.testing.assert_allclose(right, sorted(j.y for j in left), atol=2e-6)


def test_two_point_contact_at_the_jumps(s1002_uic60) -> None:
    # At a jump two local minima of the gap touch at once: within the 1 µm bracket the other
    # candidate is less than 1 µm away. On the flange jump only the tread-side end has it: the
    # S1002 throat (concave R13 from S = -38.4 to -35 mm) is conformal with the R13 gauge
    # corner of UIC60, the whole arc touches at the jump and the contact leaves it at once.
    _, _, wf = s1002_uic60
    left = [j for j in wf.jumps if j.side == "left"]
    for jump in left:
        ends = (jump.y_before,) if jump.to_flange else (jump.y_before, jump.y_after)
        for y_end in ends:
            k = int(np.flatnonzero(wf.y == y_end)[0])
            assert wf.second_gap_left[k] < 1e-6
    k = int(np.flatnonzero(wf.y == 0.0)[0])
    assert wf.second_gap_left[k] > 1e-6


def test_flange_contact_moves_by_half_the_gauge_change(s1002_uic60) -> None:
    wheel, rail, wf = s1002_uic60
    wide = wheelset_functions(
        wheel, rail, np.arange(22, 32) * 0.25e-3, placement=Placement(gauge=1.437)
    )
    assert wide.flange_right is None  # the right flange is outside the sampled y
    assert wide.flange_left - wf.flange_left == pytest.approx(1.0e-3, abs=0.03e-3)


def _write(path: Path, definition: dict) -> Path:
    path.write_text(json.dumps(definition), encoding="utf-8")
    return path


def test_cone_on_circular_rails_matches_the_exact_solution(tmp_path) -> None:
    # A wheel that is a pure cone of slope t (z_w = -t s) on upright rails whose head is one
    # circle of radius R. Left wheel, rolled by φ: its generator is inclined by atan(t) + φ in
    # the track y-z plane and touches the circle where the circle has that slope,
    # y_r = -R sin α, z_r = R cos α - R. The wheel point over it has axial coordinate b:
    # P_y - y = b cos φ + ρ sin φ with ρ = r0 - t (b - w0), and the centre height is
    # dz = P_z - r0 - b sin φ + ρ cos φ. The right wheel is the left one at (-y, -φ).
    t, R = 1 / 40, 0.100
    wheel = profiles.load(
        _write(
            tmp_path / "cone.json",
            {
                "name": "cone",
                "kind": "wheel",
                "units": "mm",
                "y_flange_back": -70.0,
                "sections": [{"type": "poly", "y_from": -70.0, "y_to": 60.0, "coef": [0.0, -t]}],
            },
        )
    )
    rail = profiles.load(
        _write(
            tmp_path / "circle.json",
            {
                "name": "circle",
                "kind": "rail",
                "units": "mm",
                "sections": [
                    {
                        "type": "arc",
                        "y_from": -55.0,
                        "y_to": 55.0,
                        "centre": [0.0, -1e3 * R],
                        "radius": 1e3 * R,
                    }
                ],
            },
        )
    )
    pl = Placement(inclination=0.0)
    pp = place(wheel, rail, pl)

    def side(y: float, phi: float) -> tuple[float, float]:
        a = math.atan(t) + phi
        py, pz = pp.rail_y0 - R * math.sin(a), pp.rail_z0 + R * math.cos(a) - R
        b = (py - y - (pl.r0 + t * pp.wheel_y0) * math.sin(phi)) / (
            math.cos(phi) - t * math.sin(phi)
        )
        rho = pl.r0 - t * (b - pp.wheel_y0)
        return rho, pz - pl.r0 - b * math.sin(phi) + rho * math.cos(phi)

    y = np.array([-6e-3, -2e-3, 0.0, 1e-3, 4e-3, 8e-3])
    wf = wheelset_functions(wheel, rail, y, placement=pl)
    assert not wf.jumps and wf.flange_left is None
    for k, yk in enumerate(y):
        phi = brentq(lambda p, yk=yk: side(yk, p)[1] - side(-yk, -p)[1], -0.02, 0.02, xtol=1e-15)
        r_l, z_l = side(yk, phi)
        r_r, _ = side(-yk, -phi)
        assert wf.roll[k] == pytest.approx(phi, abs=1e-10)
        assert wf.z[k] == pytest.approx(z_l, abs=1e-10)
        assert wf.delta_r[k] == pytest.approx(r_l - r_r, abs=1e-10)
        assert wf.gamma_left[k] == pytest.approx(math.atan(t) + phi, abs=1e-9)
    # to first order the cone gives Δr = 2 t y
    np.testing.assert_allclose(wf.delta_r, 2 * t * y, rtol=2e-2, atol=1e-12)


def test_en15302_wheel_a_rail_a_close_to_reference_delta_r() -> None:
    # EN 15302 case E1 (wheel A / wheel A / rail A at 1:20, 1435 / 1360), reference Δr from
    # github.com/criogenox/B_ECC-Equivalent-Conicity-Calculation (MIT). The library's wheel A
    # is a smoothing spline through the standard's point file, so the comparison is close,
    # not exact: measured deviation ≤ 0.12 mm for |y| ≤ 3 mm.
    ref = np.loadtxt("/work/shared/reference-data/en15302_via_criogenox/dr_ce_E1.dat") * 1e-3
    y_ref = np.round(np.arange(-68, 69) * 0.1, 1) * 1e-3
    y = np.arange(0, 7) * 0.5e-3
    wf = wheelset_functions(
        profiles.load("EN15302_A"),
        profiles.load("EN15302_RAIL_A"),
        y,
        placement=Placement(inclination=1 / 20),
    )
    np.testing.assert_allclose(wf.delta_r, np.interp(y, y_ref, ref), atol=0.15e-3)


def test_equivalent_conicity_of_the_chapter_case() -> None:
    wheel, rail = profiles.load("S1002"), profiles.load("UIC60")
    got = equivalent_conicity(wheel, rail, [3e-3], y_step=0.25e-3)
    # S1002 / UIC60 1:40 at 1435 mm: tan γe(3 mm) ≈ 0.18 (published range 0.15 .. 0.25);
    # the secant Δr / 2ŷ underestimates it (the contact jump at 0.23 mm steepens Δr near 0)
    wf = wheelset_functions(wheel, rail, np.array([-3e-3, 3e-3]))
    assert 0.15 < got[0] < 0.25 and got[0] > wf.delta_r[1] / (2 * 3e-3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"y": np.array([0.0, 0.0])}, "increase strictly"),
        ({"y": np.array([0.0, np.nan])}, "not finite"),
        ({"y": np.array([0.0])}, "at least 2"),
        ({"y": np.array([0.0, 1e-3]), "yaw": 0.5}, "yaw"),
        ({"y": np.array([0.0, 0.2])}, "status"),
    ],
)
def test_bad_input_is_named(s1002_uic60, kwargs, message) -> None:
    wheel, rail, _ = s1002_uic60
    with pytest.raises(WheelsetError, match=message):
        wheelset_functions(wheel, rail, **kwargs)


def test_geometry_cli_prints_half_play_jumps_and_conicity(tmp_path) -> None:
    from click.testing import CliRunner

    from tablegen.cli import main

    png, table = tmp_path / "caf.png", tmp_path / "geometry.csv"
    args = [
        "geometry",
        "S1002",
        "UIC60",
        "--inclination",
        "1:40",
        "--gauge",
        "1435",
        "--flange-back",
        "1360",
        "--y-max",
        "7",
        "--step",
        "0.5",
        "--plot",
        str(png),
        "--csv",
        str(table),
    ]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    half = float(res.output.split("half play ")[1].split(" mm")[0])
    assert 6.0 < half < 6.8
    assert "flange" in res.output and "EN 15302 tan γe" in res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = np.genfromtxt(table, delimiter=",", names=True)
    assert rows["y_mm"][0] == -7.0 and rows["y_mm"][-1] == 7.0
    # the CSV is in mm: Δr at +7 mm (on the flange) is several mm
    assert rows["delta_r_mm"][-1] > 2.0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["geometry", "NO_SUCH_WHEEL", "UIC60"], "NO_SUCH_WHEEL"),
        (["geometry", "S1002", "UIC60", "--amplitude", "9.8"], "--y-max"),
        (["geometry", "S1002", "UIC60", "--inclination", "1:x"], "ratio"),
    ],
)
def test_geometry_cli_refuses_bad_input(args, message) -> None:
    from click.testing import CliRunner

    from tablegen.cli import main

    res = CliRunner().invoke(main, args)
    assert res.exit_code != 0 and message in res.output
