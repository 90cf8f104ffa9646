"""Pair contact search: exact limits, symmetries, refinement, robustness, brute-force agreement.

Analytic test profiles are real :class:`tablegen.profiles.Profile` objects built from closed-form
curves; S1002 / UIC60 are the library's analytic EN 13715 / EN 13674-1 profiles.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tablegen.contact.placement import PlacedPair, Placement, place
from tablegen.contact.search import (
    MIN_DEPTH,
    ContactSearchError,
    PairGeometry,
    search,
    search_batch,
)
from tablegen.profiles import Profile, load

R0 = 0.46
BETA = math.atan(1 / 40)
K = 1 / 40  # cone slope of the test wheel


def _profile(name, kind, y_min, y_max, curve, breakpoints=()):
    return Profile(name=name, kind=kind, source="test", sha256="", y_min=y_min, y_max=y_max,
                   y_flange_back=-0.07 if kind == "wheel" else None,
                   breakpoints=np.asarray(breakpoints, float), _curve=curve)


def cone(k=K, y_min=-0.03, y_max=0.06):
    """Purely conical tread z_w = -k s (radius grows towards the flange)."""
    def curve(y, nu):
        return [-k * y, np.full_like(y, -k), np.zeros_like(y)][nu]
    return _profile("cone", "wheel", y_min, y_max, curve)


def crown(R=0.3, half=0.03):
    """Single-radius rail crown z = sqrt(R^2 - y^2) - R: one point of contact."""
    def curve(y, nu):
        w = np.sqrt(R * R - y * y)
        return [w - R, -y / w, -R * R / w**3][nu]
    return _profile("crown", "rail", -half, half, curve)


def ball(R=0.2, half=0.05):
    """Convex wheel z_w = sqrt(R^2 - s^2) - R, symmetric about s = 0."""
    def curve(y, nu):
        w = np.sqrt(R * R - y * y)
        return [w - R, -y / w, -R * R / w**3][nu]
    return _profile("ball", "wheel", -half, half, curve)


PP = PlacedPair(wheel_y0=0.75, rail_y0=0.75, rail_z0=0.0, rail_angle=BETA, r0=R0)


@pytest.fixture(scope="module")
def s1002_uic60():
    w, r = load("S1002"), load("UIC60")
    return w, r, PairGeometry(w, r, Placement())


# ------------------------------------------------------------------ exact conical-wheel limit

def cone_on_crown_exact(ty, yaw, R=0.3):
    """Closed form for the cone (slope k) on the crown (radius R, canted by BETA), zero roll.

    Locus: sin θ = k tan ψ; normal inclination tan γ = k / (cos ψ cos θ), constant along the
    cone; the rail point with that track slope is y_r = -R sin(γ - β); the locus station s over
    it solves Y(s) = ty + (w0 + s) cos ψ + (r0 - k s) sin θ sin ψ = Y_rail.
    """
    st = K * math.tan(yaw)
    ct = math.sqrt(1 - st * st)
    gamma = math.atan(K / (math.cos(yaw) * ct))
    yr = -R * math.sin(gamma - BETA)
    zr = math.sqrt(R * R - yr * yr) - R
    Yr = PP.rail_y0 + yr * math.cos(BETA) - zr * math.sin(BETA)
    Zr = PP.rail_z0 + yr * math.sin(BETA) + zr * math.cos(BETA)
    cy, sy = math.cos(yaw), math.sin(yaw)
    s = (Yr - ty - PP.wheel_y0 * cy - R0 * st * sy) / (cy - K * st * sy)
    rho = R0 - K * s
    return dict(y_wheel=s, y_rail=yr, y=Yr, z=Zr, gamma=gamma, r=rho, x=rho * st * cy,
                dz=-(R0 - rho * ct - Zr))


@pytest.mark.parametrize("yaw", [0.0, 0.012, -0.03])
def test_cone_on_single_point_rail_matches_closed_form(yaw):
    pg = PairGeometry(cone(), crown(), PP)
    for ty in (-0.008, 0.0, 0.0035, 0.011):
        c = pg.search(ty, 0.0, yaw)
        ex = cone_on_crown_exact(ty, yaw)
        assert c.status == "ok" and c.count == 1
        for f in ("y_wheel", "y_rail", "y", "z", "gamma", "r", "x"):
            assert getattr(c, f)[0] == pytest.approx(ex[f], rel=1e-12, abs=1e-14), f
        assert c.dz == pytest.approx(ex["dz"], abs=1e-14)
        assert c.R_wheel[0] == math.inf and c.R_rail[0] == pytest.approx(0.3, rel=1e-12)
        assert c.B[0] == pytest.approx(0.5 / 0.3, rel=1e-12)
        # Meusnier: normal curvature of the rolling circle, cone half-angle atan(k)
        assert c.A[0] == pytest.approx(0.5 * math.cos(math.atan(K)) / ex["r"], rel=1e-12)


def test_cone_rolling_radius_and_height_are_linear_in_ty():
    """At zero yaw the contact stays at the rail crown: r(ty) = r(0) + ty/40, dz likewise."""
    ty = np.linspace(-0.01, 0.012, 9)
    res = search_batch(cone(), crown(), ty, 0.0, 0.0, PP)
    assert (res["count"] == 1).all()
    np.testing.assert_allclose(res["r"][:, 0] - res["r"][0, 0], (ty - ty[0]) * K, atol=1e-15)
    np.testing.assert_allclose(res["dz"] - res["dz"][0], (ty - ty[0]) * K, atol=1e-15)
    np.testing.assert_allclose(res["y_rail"][:, 0], 0.0, atol=1e-15)


# ------------------------------------------------------------------ yaw: locus and symmetry

def test_yaw_reversal_mirrors_x_only(s1002_uic60):
    """x -> -x is a symmetry (rail prismatic, wheel of revolution): ψ -> -ψ flips x_c only."""
    _, _, pg = s1002_uic60
    ty = np.array([-0.004, 0.002, 0.0063, 0.0075])
    a = pg.search_batch(ty, 0.002, 0.015)
    b = pg.search_batch(ty, 0.002, -0.015)
    np.testing.assert_array_equal(a["count"], b["count"])
    for f in ("gap", "y_wheel", "y_rail", "y", "z", "gamma", "r", "A", "B"):
        np.testing.assert_allclose(a[f], b[f], rtol=1e-12, atol=1e-15, err_msg=f)
    np.testing.assert_allclose(a["x"], -b["x"], rtol=1e-12, atol=1e-15)


def _planar_gap(s, w, r, pp, ty, roll):
    """Vertical gap of the rolled wheel's axle-plane profile line over the canted rail."""
    b, zc = pp.wheel_y0 + s, -(R0 + float(w.z(s)))  # body frame, from the wheelset centre
    Y = ty + b * math.cos(roll) - zc * math.sin(roll)
    Z = R0 + b * math.sin(roll) + zc * math.cos(roll)
    lo, hi = r.y_min, r.y_max  # rail point under Y: bisection on the canted rail
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        below = pp.rail_y0 + mid * math.cos(BETA) - float(r.z(mid)) * math.sin(BETA) < Y
        lo, hi = (mid, hi) if below else (lo, mid)
    y = 0.5 * (lo + hi)
    return Z - (pp.rail_z0 + y * math.sin(BETA) + float(r.z(y)) * math.cos(BETA))


def test_yaw_zero_is_the_planar_search(s1002_uic60):
    """At ψ = 0 the contact is in the axle plane; an independent planar minimisation of the
    vertical gap of the rolled wheel profile over the rail profile agrees."""
    from scipy.optimize import minimize_scalar
    w, r, pg = s1002_uic60
    pp = pg.placed
    for ty, roll in ((-0.003, 0.004), (0.0045, -0.003), (0.0068, 0.001)):
        c = pg.search(ty, roll, 0.0)
        assert np.all(c.x == 0.0)
        i = int(np.argmin(c.gap))

        s0 = c.y_wheel[i]
        res = minimize_scalar(_planar_gap, args=(w, r, pp, ty, roll),
                              bounds=(s0 - 1e-3, s0 + 1e-3), method="bounded",
                              options={"xatol": 1e-10})
        assert res.fun == pytest.approx(-c.dz, abs=1e-13)
        assert res.x == pytest.approx(s0, abs=2e-6)  # bounded Brent: ~sqrt(eps) in position


def test_contact_locus_offset_grows_with_yaw_and_contact_angle(s1002_uic60):
    """x_c = -r z_w'(s) sin ψ exactly (locus derivation), i.e. ≈ r tan γ ψ: odd and linear in
    small ψ, positive (leading) for ψ > 0 on tread and flange, larger on the flange."""
    w, _, pg = s1002_uic60
    tread = pg.search(0.0, 0.0, 0.01)
    flange = pg.search(0.0075, 0.0, 0.01)
    for c in (tread, flange):
        i = int(np.argmin(c.gap))
        assert c.x[i] == pytest.approx(-c.r[i] * float(w.slope(c.y_wheel[i])) * math.sin(0.01),
                                       rel=1e-12)
        assert c.x[i] == pytest.approx(c.r[i] * math.tan(c.gamma[i]) * 0.01, rel=5e-3)
        assert c.x[i] > 0
    assert flange.x.max() > 20 * tread.x.max()
    small = [pg.search(0.0075, 0.0, p) for p in (0.002, 0.004)]
    assert small[1].x[0] / small[0].x[0] == pytest.approx(2.0, rel=2e-3)


# ------------------------------------------------------------------ multi-point contact

def test_multiple_candidates_at_the_s1002_uic60_contact_jumps(s1002_uic60):
    """S1002 on UIC60 1:40, 1360/1435, zero roll, ty scanned in 10 µm steps. The lowest contact
    jumps from the tread (γ ≈ 0.13) to the flange root (γ ≈ 0.3) near 5.2 mm (jump 1 of
    Fig. 4.17): on both sides both contacts are candidates and the new lowest one was there
    before, lifted by a gap that closes at the jump. The flange contact (γ > 1) is reached in
    6.0 .. 6.8 mm; at 1:20 the tread candidates persist through that jump."""
    _, _, pg = s1002_uic60
    ty = np.arange(0.0045, 0.0070, 1e-5)
    res = pg.search_batch(ty, 0.0, 0.0)
    rows = np.arange(ty.size)
    low = np.argmax(res["gap"] == 0, axis=1)
    s_low, g_low = res["y_wheel"][rows, low], res["gamma"][rows, low]
    jump = int(np.flatnonzero(np.abs(np.diff(s_low)) > 1e-3)[0])
    assert 0.005 < ty[jump] < 0.0055
    assert g_low[jump] < 0.2 and g_low[jump + 1] > 0.25
    for k, other in ((jump, s_low[jump + 1]), (jump + 1, s_low[jump])):
        assert res["count"][k] >= 2
        i = np.nanargmin(np.abs(res["y_wheel"][k] - other))
        assert abs(res["y_wheel"][k, i] - other) < 1e-4  # the other contact, 10 µm away in ty
        assert 0 < res["gap"][k, i] < 1e-5
    flange = int(np.flatnonzero(g_low > 1.0)[0])
    assert 0.0060 < ty[flange] < 0.0068
    # at 1:20 the tread contacts stay candidates through the flange jump
    w, r, _ = s1002_uic60
    ty = np.arange(0.0062, 0.0067, 1e-5)
    res = PairGeometry(w, r, Placement(inclination=1 / 20)).search_batch(ty, 0.0, 0.0)
    low = np.argmax(res["gap"] == 0, axis=1)
    flange = int(np.flatnonzero(res["gamma"][np.arange(ty.size), low] > 1.0)[0])
    for k in (flange - 1, flange):
        assert res["count"][k] >= 3
        assert (res["gamma"][k] < 0.2).sum() >= 2


def test_two_nearby_minima_are_both_found():
    """A wavy tread (0.5 mm wavelength, 10 samples per wave) has one minimum per wave near the
    contact: the search finds the same lowest minima as a 0.1 µm scan of the exact gap."""
    L, a = 5e-4, 1e-6

    def curve(y, nu):
        q = 2 * math.pi / L
        return [-K * y + a * np.cos(q * y), -K - a * q * np.sin(q * y),
                -a * q * q * np.cos(q * y)][nu]
    wheel = _profile("wavy", "wheel", -0.02, 0.02, curve)
    pg = PairGeometry(wheel, crown(), PP)
    c = pg.search(0.0013, 0.0, 0.0, max_contacts=4)
    assert c.count == 4
    # reference: the exact gap along the profile (zero roll/yaw: station s sits at Y = w0+ty+s)
    s = np.arange(-0.004, 0.004, 1e-7) - 0.0013
    g = pg._gap(s, np.full_like(s, 0.0013), 1.0, 0.0, 1.0, 0.0)
    imin = np.flatnonzero((g[1:-1] < g[:-2]) & (g[1:-1] < g[2:])) + 1
    best = np.sort(s[imin[np.argsort(g[imin])[:4]]])
    np.testing.assert_allclose(c.y_wheel, best, atol=2e-7)
    assert np.diff(c.y_wheel).min() > 0.8 * L


def test_minimum_on_a_flat_segment_is_its_middle():
    """Cone 1:40 on a rail whose flat top is canted 1:40 as well: a line contact over the flat
    part; reported once, at the middle of the flat, with the exact gap."""
    def curve(y, nu):
        d = np.maximum(np.abs(y) - 0.01, 0.0)
        return [-d * d / 0.1, -np.sign(y) * d / 0.05, np.where(d > 0, -1 / 0.05, 0.0)][nu]
    rail = _profile("flat-top", "rail", -0.03, 0.03, curve, breakpoints=(-0.01, 0.01))
    c = search(cone(), rail, 0.002, placement=PP)
    assert c.count == 1
    assert abs(c.y_rail[0]) < 1e-5
    assert c.gamma[0] == pytest.approx(BETA, abs=1e-12)
    # the whole flat is at the same height: the wheel station over the rail centre line
    assert c.dz == pytest.approx(-((PP.rail_y0 - PP.wheel_y0 - 0.002) * K - PP.rail_z0),
                                 abs=1e-15)


def test_minimum_on_a_profile_kink_is_located_exactly():
    """A wheel with a convex kink at s = 0 (slope 1:40 towards the flange, 1:10 on the field
    side): for the range of ty that puts a rail slope between the two under the kink, the
    contact sits on the kink; it is found there to machine precision."""
    def curve(y, nu):
        k = np.where(y >= 0, 0.1, K)
        return [-k * y, -k, np.zeros_like(y)][nu]
    wheel = _profile("kinked", "wheel", -0.03, 0.03, curve, breakpoints=(0.0,))
    pg = PairGeometry(wheel, crown(), PP)
    # track slopes between 1/40 and 1/10 on the canted crown: y_r in (-R sin(atan(.1) - β), 0)
    for ty in (-0.003, -0.01, -0.018):
        c = pg.search(ty)
        assert c.count == 1
        assert abs(c.y_wheel[0]) < 1e-13


def test_refined_contacts_have_equal_wheel_and_rail_slopes(s1002_uic60):
    """Every candidate is a stationary point of the gap: the rail's track-frame slope at
    y_rail equals tan γ, and the rail point lies under the wheel point (same track y)."""
    _, r, pg = s1002_uic60
    rng = np.random.default_rng(7)
    n = 40
    res = pg.search_batch(rng.uniform(-0.008, 0.009, n), rng.uniform(-0.005, 0.005, n),
                          rng.uniform(-0.02, 0.02, n))
    ok = ~np.isnan(res["gap"])
    yr = res["y_rail"][ok]
    zp = r.slope(yr)
    rail_angle = np.arctan2(math.sin(BETA) + math.cos(BETA) * zp,
                            math.cos(BETA) - math.sin(BETA) * zp)
    np.testing.assert_allclose(res["gamma"][ok], rail_angle, atol=1e-11)
    Y = pg.placed.rail_y0 + yr * math.cos(BETA) - r.z(yr) * math.sin(BETA)
    np.testing.assert_allclose(res["y"][ok], Y, atol=1e-15)


def test_dz_derivatives_are_the_contact_geometry(s1002_uic60):
    """Envelope theorem: d(dz)/d(ty) = tan γ and d(dz)/d(roll) = -(y - ty) - tan γ (z - zc)
    of the lowest contact (zc = r0 + dz the centre height): dz is smooth in ty and roll."""
    _, _, pg = s1002_uic60
    h = 1e-7
    for ty, roll, yaw in ((0.002, 0.003, 0.01), (-0.004, 0.0, 0.0), (0.0075, -0.002, -0.01)):
        c = pg.search(ty, roll, yaw)
        i = int(np.argmin(c.gap))
        t = math.tan(c.gamma[i])
        d_ty = (pg.search(ty + h, roll, yaw).dz - pg.search(ty - h, roll, yaw).dz) / (2 * h)
        d_roll = (pg.search(ty, roll + h, yaw).dz - pg.search(ty, roll - h, yaw).dz) / (2 * h)
        assert d_ty == pytest.approx(t, rel=1e-6, abs=1e-8)
        assert d_roll == pytest.approx(-(c.y[i] - ty) - t * (c.z[i] - (R0 + c.dz)), rel=1e-6)


def test_lateral_mirror_of_symmetric_profiles():
    """A wheel and a rail both symmetric about their centre lines, upright: ty -> -ty mirrors
    the contact (positions and γ change sign, everything else is equal)."""
    pp = PlacedPair(wheel_y0=0.75, rail_y0=0.75, rail_z0=0.0, rail_angle=0.0, r0=R0)
    pg = PairGeometry(ball(), crown(), pp)
    a, b = pg.search(0.004), pg.search(-0.004)
    assert a.count == b.count == 1
    for f in ("y_wheel", "y_rail", "gamma"):
        assert getattr(a, f)[0] == pytest.approx(-getattr(b, f)[0], rel=1e-12)
    assert a.y[0] - 0.75 == pytest.approx(0.75 - b.y[0], rel=1e-10)
    for f in ("z", "r", "A", "B", "R_wheel", "R_rail"):
        assert getattr(a, f)[0] == pytest.approx(getattr(b, f)[0], rel=1e-12)
    assert a.dz == pytest.approx(b.dz, rel=1e-12)
    # two convex circles: the contact is on the line of centres, at γ = atan(ty/(Rw+Rr))-ish
    assert math.sin(a.gamma[0]) == pytest.approx(-0.004 / (0.2 + 0.3), rel=1e-9)


# ------------------------------------------------------------------ robustness

def test_no_overlap_and_edge_are_reported(s1002_uic60):
    w, r, pg = s1002_uic60
    far = pg.search(0.3)
    assert far.status == "no_overlap" and far.count == 0 and math.isnan(far.dz)
    assert "does not lie above" in far.message
    edge = pg.search(-0.08)  # the rail is beyond the field-side end of the wheel tread
    assert edge.status == "edge" and edge.count == 0 and "outside" in edge.message
    res = pg.search_batch([0.0, 0.3, -0.08, 0.003], 0.0, 0.0)
    np.testing.assert_array_equal(res["status"], [0, 1, 2, 0])
    np.testing.assert_array_equal(res["count"] > 0, [True, False, False, True])
    assert np.isnan(res["dz"][[1, 2]]).all() and np.isfinite(res["dz"][[0, 3]]).all()
    assert np.isnan(res["gamma"][1:3]).all() and not res["hertz_ok"][1:3].any()


@pytest.mark.parametrize("kw, match", [
    (dict(ty=math.nan), "ty has a non-finite"),
    (dict(ty=0.0, roll=0.2), r"\|roll\| = 0.2"),
    (dict(ty=0.0, yaw=-0.5), r"\|yaw\| = 0.5"),
    (dict(ty=0.0, max_contacts=0), "max_contacts"),
])
def test_bad_input_raises_clear_errors(s1002_uic60, kw, match):
    _, _, pg = s1002_uic60
    with pytest.raises(ContactSearchError, match=match):
        pg.search(**kw)


def test_wrong_profile_kinds_are_refused(s1002_uic60):
    w, r, _ = s1002_uic60
    with pytest.raises(ContactSearchError, match="expected 'wheel'"):
        PairGeometry(r, r, PP)
    with pytest.raises(ValueError):
        search_batch(w, r, [[0.0]], 0.0, 0.0)


def test_batch_equals_single_search(s1002_uic60):
    _, _, pg = s1002_uic60
    poses = [(0.0, 0.0, 0.0), (0.0062, 0.001, 0.005), (-0.006, -0.002, 0.02)]
    res = pg.search_batch(*map(np.array, zip(*poses, strict=True)), max_contacts=3)
    assert res["gap"].shape == (3, 3)
    for k, pose in enumerate(poses):
        c = pg.search(*pose, max_contacts=3)
        n = res["count"][k]
        assert n == c.count and np.isnan(res["gap"][k, n:]).all()
        np.testing.assert_array_equal(res["y_wheel"][k, :n], c.y_wheel)
        assert res["dz"][k] == c.dz


def test_default_placement_is_the_standard_one(s1002_uic60):
    w, r, pg = s1002_uic60
    assert pg.placed == place(w, r, Placement())
    assert search(w, r, 0.001).dz == pg.search(0.001).dz


# ------------------------------------------------------------------ brute force

def _brute_force_gap(w, r, pp, ty, roll, yaw):
    """Global minimum of the vertical gap over a dense (s, θ) grid of the wheel surface."""
    s = np.arange(w.y_min, w.y_max, 2e-5)
    th = np.linspace(-0.08, 0.08, 401)
    rho = R0 + w.z(s)
    # body frame: x forward, y along the axle, z up; point at angle θ from the bottom
    S, T = np.meshgrid(s, th, indexing="ij")
    Rh = np.broadcast_to(rho[:, None], S.shape)
    body = np.stack([Rh * np.sin(T), pp.wheel_y0 + S, -Rh * np.cos(T)])
    cz, sz, cx, sx = math.cos(yaw), math.sin(yaw), math.cos(roll), math.sin(roll)
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    P = np.tensordot(Rx @ Rz, body, axes=1)
    Y, Z = P[1] + ty, P[2] + R0
    yr = np.arange(r.y_min, r.y_max, 2e-6)
    zr = r.z(yr)
    Yr = pp.rail_y0 + yr * math.cos(BETA) - zr * math.sin(BETA)
    Zr = pp.rail_z0 + yr * math.sin(BETA) + zr * math.cos(BETA)
    top = slice(np.argmax(np.gradient(Yr) > 1e-3 * np.abs(np.gradient(Zr))), None)
    inside = (Y > Yr[top][0]) & (Y < Yr[-1])
    g = np.where(inside, Z - np.interp(Y, Yr[top], Zr[top]), np.inf)
    k = np.unravel_index(np.argmin(g), g.shape)
    return g[k], s[k[0]], rho[k[0]] * math.sin(th[k[1]])


def test_agrees_with_brute_force_minimisation_over_the_wheel_surface(s1002_uic60):
    """Random poses: the dense 2-D minimum of the gap over the whole wheel surface is never
    below the search's lowest contact, and exceeds it only by the grid's discretisation
    error; it lies at one of the candidates (position and longitudinal offset)."""
    w, r, pg = s1002_uic60
    rng = np.random.default_rng(3)
    for _ in range(4):
        ty, roll, yaw = rng.uniform(-0.008, 0.009), rng.uniform(-4e-3, 4e-3), rng.uniform(-0.02,
                                                                                           0.02)
        c = pg.search(ty, roll, yaw)
        g_bf, s_bf, x_bf = _brute_force_gap(w, r, pg.placed, ty, roll, yaw)
        assert -c.dz <= g_bf + 1e-10
        assert g_bf - (-c.dz) < 3e-8
        near = np.abs(c.y_wheel - s_bf) < 5e-4
        assert near.any(), (ty, roll, yaw, c.y_wheel, s_bf)
        assert np.abs(c.x[near] - x_bf).min() < 5e-4


def test_results_do_not_depend_on_the_sampling_step(s1002_uic60):
    """The coarse sampling only brackets the minima: a 2.5x coarser and a 2x finer sampling
    give the same refined contacts at random poses (to rounding)."""
    w, r, pg = s1002_uic60
    rng = np.random.default_rng(11)
    n = 200
    poses = (rng.uniform(-0.008, 0.009, n), rng.uniform(-5e-3, 5e-3, n),
             rng.uniform(-0.02, 0.02, n))
    ref = pg.search_batch(*poses)
    for step in (1.25e-4, 2.5e-5):
        other = PairGeometry(w, r, pg.placed, sample_step=step).search_batch(*poses)
        same = other["count"] == ref["count"]
        assert same.mean() > 0.97  # a far-off minimum in a tiny basin may come and go
        np.testing.assert_allclose(other["dz"], ref["dz"], atol=1e-14)
        for f in ("y_wheel", "gamma", "x", "r"):
            np.testing.assert_allclose(other[f][same], ref[f][same], atol=1e-11, err_msg=f)


def test_joint_steps_of_the_published_s1002_are_not_contacts(s1002_uic60):
    """The rounded S1002 coefficients leave a 0.04 µm step (and a 3e-6 slope kink) at the joint
    S = -26 mm; finely sampled, it shows as a dip. Dips shallower than MIN_DEPTH are merged:
    with min_depth = 0 the joint appears as a candidate at some poses, by default at none."""
    w, r, pg = s1002_uic60
    rng = np.random.default_rng(5)
    n = 300
    poses = (rng.uniform(0.002, 0.006, n), rng.uniform(-5e-3, 5e-3, n), np.zeros(n))
    at_joint = []
    for depth in (0.0, MIN_DEPTH):
        res = PairGeometry(w, r, pg.placed, sample_step=1e-5, min_depth=depth).search_batch(
            *poses)
        at_joint.append(int((np.abs(res["y_wheel"] + 0.026) < 1e-9).sum()))
    assert at_joint[0] > 0 and at_joint[1] == 0


def test_depth_falls_to_zero_where_a_contact_folds_away(s1002_uic60):
    """S1002/UIC60 centred (roll = yaw = 0): the second tread contact folds away at ty ~0.48 mm.
    Its depth below the barrier goes like (distance to the fold)^1.5, so the table's fold
    margin depth^(2/3) - MIN_DEPTH^(2/3) is linear in ty (second differences < 1 % of the
    change), continuous where it becomes the higher contact (ty ~0.23 mm, the running contact
    jumps), and its zero, extrapolated from the last poses, is where the search stops finding
    it (within 2 um)."""
    from tablegen.mechanics.direct import fold_margin

    geom = s1002_uic60[2]
    ty = np.arange(0.10, 0.4801, 0.02) * 1e-3
    res = geom.search_batch(ty, 0.0 * ty, 0.0 * ty)
    k = np.nanargmax(np.where(np.isfinite(res["y_wheel"]), res["y_wheel"], -np.inf), axis=1)
    there = res["count"] == 2
    m = fold_margin(res["depth"][np.arange(ty.size), k])[there]
    assert there[:-1].all() and not there[-1]  # the fold lies in the last step
    d2 = np.abs(np.diff(m, 2))
    assert d2.max() < 0.01 * (m[0] - m[-1])
    slope = (m[-1] - m[-3]) / (ty[there][-1] - ty[there][-3])
    fold = ty[there][-1] - m[-1] / slope
    fine = np.linspace(ty[there][-1], ty[-1], 41)
    found = geom.search_batch(fine, 0.0 * fine, 0.0 * fine)["count"] == 2
    last = fine[found][-1]
    assert abs(fold - last) < 2e-6
