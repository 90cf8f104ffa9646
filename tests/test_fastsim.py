"""FASTSIM (tablegen.mechanics.fastsim) and the similarity groups (lookup.similarity)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from lookup.similarity import (
    S_WARP_MAX,
    S_WARP_WIDTH,
    SLIDING_MAGNITUDE,
    creep_coordinates,
    creep_from_coordinates,
    flexibilities,
    magnitude_axis,
    map_factors,
    reduced_creepages,
    spin_extra,
    spin_weight,
    split_unwarp,
    split_warp,
    warp_ok,
    weight_ratio,
)
from tablegen.mechanics.fastsim import (
    FastsimInputError,
    element_grid,
    fastsim,
    fastsim_normalised,
    fastsim_normalised_batch,
)
from tablegen.table.grid import FASTSIM_SPIN_KINK, CreepGrid, fastsim_scale

TINY = 1e-9  # reduced creepage far inside the no-slip range


def _strips(ny: int) -> np.ndarray:
    return -1.0 + (np.arange(ny) + 0.5) * (2.0 / ny)


def _spin_sum(nx: int, ny: int, scheme: str) -> float:
    """Exact discrete no-slip sum of tau_y / (r uphi) over the disc for pure spin.

    Continuous: tau_y = (r uphi / 2)(X^2 - X_j^2). Midpoint scheme: exact values at the element
    centres. Kalker: tau_k = -dX sum_{m<=k} X_c,m (full steps, increment at the centres).
    """
    total = 0.0
    for y in _strips(ny):
        xl = math.sqrt(1.0 - y * y)
        dx = 2.0 * xl / nx
        xc = xl - (np.arange(nx) + 0.5) * dx
        tau = 0.5 * (xc**2 - xl**2) if scheme == "midpoint" else -dx * np.cumsum(xc)
        total += tau.sum() * dx * (2.0 / ny)
    return 3.0 / (2.0 * math.pi) * total


@pytest.mark.parametrize("scheme", ["midpoint", "kalker"])
@pytest.mark.parametrize("nx, ny", [(8, 5), (20, 20), (33, 12)])
def test_linear_limit_with_the_exact_discrete_error(scheme: str, nx: int, ny: int) -> None:
    # continuous no-slip: fx = -(4/pi) ux, fy = -(4/pi) uy, spin fy = -(4/pi)(a/b)(3 pi/32)... ;
    # the discrete schemes differ from it by exactly known factors.
    ystrip = (1.0 + 1.0 / (2 * ny * ny)) * (1.0 + (1.0 / nx if scheme == "kalker" else 0.0))
    r = 0.6
    fx, fy, _ = fastsim_normalised(TINY, 0.0, 0.0, r, nx, ny, scheme)
    assert fx == pytest.approx(-4.0 / math.pi * TINY * ystrip, rel=1e-12)
    assert abs(fy) < 1e-12 * TINY
    fx, fy, _ = fastsim_normalised(0.0, TINY, 0.0, r, nx, ny, scheme)
    assert fy == pytest.approx(-4.0 / math.pi * TINY * ystrip, rel=1e-12)
    assert abs(fx) < 1e-12 * TINY
    fx, fy, _ = fastsim_normalised(0.0, 0.0, TINY, r, nx, ny, scheme)
    assert fy == pytest.approx(r * TINY * _spin_sum(nx, ny, scheme), rel=1e-10)
    assert abs(fx) < 1e-12 * TINY


def test_linear_limit_continuous_values_and_second_order() -> None:
    # spin: the continuous fy = -(3/(2 pi)) (r uphi/2)(4/3)(3 pi/8) = -(3/8) r uphi
    r = 1.7
    err = []
    for n in (10, 20, 40, 80):
        fy = fastsim_normalised(0.0, 0.0, TINY, r, n, n)[1]
        err.append(abs(fy / (-3.0 / 8.0 * r * TINY) - 1.0))
    order = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all(order > 1.9)
    err_k = [
        abs(fastsim_normalised(TINY, 0, 0, r, n, n, "kalker")[0] / (-4 / math.pi * TINY) - 1)
        for n in (20, 40)
    ]
    assert err_k[0] / err_k[1] == pytest.approx(2.0, rel=0.05)  # Kalker's scheme: first order


def test_dimensional_linear_limit_is_kalker_theory() -> None:
    a, b, N, mu, G = 7.1e-3, 4.3e-3, 8.5e4, 0.31, 8.1e10
    c11, c22, c23 = 4.4, 3.9, 1.6
    nx, ny = 40, 40
    fac = 1.0 + 1.0 / (2 * ny * ny)
    xi, eta, phi = 1e-9, 1e-9, 1e-7
    Fx, _, _ = fastsim(a, b, xi, 0.0, 0.0, N, mu, G, c11, c22, c23, nx=nx, ny=ny)
    assert Fx == pytest.approx(-G * a * b * c11 * xi * fac, rel=1e-9)
    _, Fy, Mz = fastsim(a, b, 0.0, eta, 0.0, N, mu, G, c11, c22, c23, nx=nx, ny=ny)
    assert Fy == pytest.approx(-G * a * b * c22 * eta * fac, rel=1e-9)
    # FASTSIM's own Mz for eta: (3 pi / 32) G a^2 b c22 eta; discrete: midpoint rule of
    # X (X - X_j) along each strip (factor 1 - 1/nx^2) and of (1 - Y^2)^1.5 across strips
    ysum = np.sum((1 - _strips(ny) ** 2) ** 1.5) * 2 / ny / (3 * math.pi / 8) * (1 - 1 / nx**2)
    assert Mz == pytest.approx(3 * math.pi / 32 * G * a * a * b * c22 * eta * ysum, rel=1e-6)
    _, Fy, _ = fastsim(a, b, 0.0, 0.0, phi, N, mu, G, c11, c22, c23, nx=nx, ny=ny)
    spin = _spin_sum(nx, ny, "midpoint") / (-3.0 / 8.0)
    assert Fy == pytest.approx(-G * (a * b) ** 1.5 * c23 * phi * spin, rel=1e-8)


def _pure_creep_continuous(u: float) -> float:
    """|fx| of the simplified theory, parabolic bound, pure longitudinal reduced creepage u.

    Strip Y (half length X_j): adhesion tau = u (X_j - X) until it meets the bound
    (4/3)(X_j^2 - X^2); with k = 3u/4 the strip integral is (4/3)(2 X_j^2 k - X_j k^2 + k^3/6)
    for k < 2 X_j and (16/9) X_j^3 (full slip) beyond.
    """

    def strip(y: float) -> float:
        xl = math.sqrt(1 - y * y)
        k = 0.75 * u
        if k >= 2 * xl:
            return 16.0 / 9.0 * xl**3
        return 4.0 / 3.0 * (2 * xl * xl * k - xl * k * k + k**3 / 6)

    return 3.0 / (2.0 * math.pi) * quad(strip, -1, 1, epsabs=1e-13, epsrel=1e-13, limit=200)[0]


@pytest.mark.parametrize("u", [0.2, 0.9, 1.6, 2.5, 4.0])
def test_pure_creepage_matches_simplified_theory_and_converges_second_order(u: float) -> None:
    exact = _pure_creep_continuous(u)
    err = [abs(-fastsim_normalised(u, 0.0, 0.0, 1.3, n, n)[0] - exact) for n in (24, 48, 96)]
    assert err[-1] < 2e-4
    order = np.log2(err[1] / err[2])
    assert order > 1.7
    # the lateral direction is the same problem
    fy = fastsim_normalised(0.0, u, 0.0, 1.3, 96, 96)[1]
    assert -fy == pytest.approx(exact, abs=2e-4)


def test_full_sliding_limit() -> None:
    inf = math.inf
    n = 64
    for r in (0.2, 1.0, 4.0):
        fx, fy, mz = fastsim_normalised(inf, 0.0, 0.0, r, n, n)
        # |f| = 1 up to the quadrature of the bound (midpoint rules, 1 + O(1/n^2))
        assert fx == pytest.approx(-1.0, abs=1e-3) and fy == 0.0 and abs(mz) < 1e-14
        fx2, fy2, _ = fastsim_normalised(-inf, inf, 0.0, r, n, n)
        assert (fx2, fy2) == pytest.approx((-fx / math.sqrt(2), fx / math.sqrt(2)), rel=1e-12)
        # infinities are the limit of large creepages, also with several growing at equal rates
        for u in [
            (inf, 0, 0),
            (0, -inf, 0),
            (0, 0, inf),
            (inf, inf, 0),
            (-inf, 0, inf),
            (inf, inf, -inf),
            (0.4, inf, -0.3),
        ]:
            big = [1e12 * math.copysign(1, v) if math.isinf(v) else v for v in u]
            np.testing.assert_allclose(
                fastsim_normalised(*u, r, n, n), fastsim_normalised(*big, r, n, n), atol=1e-9
            )
    # and |F| never exceeds the full-sliding value
    assert math.hypot(*fastsim_normalised(3.0, -2.0, 5.0, 1.0, n, n)[:2]) <= -fx + 1e-12


@pytest.mark.parametrize("scheme", ["midpoint", "kalker"])
def test_odd_symmetry_and_mirror(scheme: str) -> None:
    rng = np.random.default_rng(4)
    for _ in range(10):
        ux, uy, up = rng.normal(scale=1.5, size=3)
        r = float(np.exp(rng.uniform(-1.5, 1.5)))
        f = np.array(fastsim_normalised(ux, uy, up, r, 30, 17, scheme))
        g = np.array(fastsim_normalised(-ux, -uy, -up, r, 30, 17, scheme))
        m = np.array(fastsim_normalised(ux, -uy, -up, r, 30, 17, scheme))
        np.testing.assert_allclose(g, -f, atol=1e-14)
        np.testing.assert_allclose(m, f * [1, -1, -1], atol=1e-14)


def test_monotone_saturation_of_pure_creepages() -> None:
    u = np.concatenate([np.geomspace(1e-4, 50.0, 60), [np.inf]])
    z = np.zeros_like(u)
    fx = fastsim_normalised_batch(u, z, z, 0.7, 32, 32)[0]
    fy = fastsim_normalised_batch(z, u, z, 0.7, 32, 32)[1]
    mz = fastsim_normalised_batch(z, z, u, 0.7, 32, 32)[2]
    for f in (fx, fy, mz):
        d = np.diff(-f)
        assert np.all(d >= 0.0)  # constant once every element slides
        assert np.all(d[u[1:] < 2.0] > 0.0)
    assert -fx[-2] == pytest.approx(-fx[-1], rel=2e-3)  # u = 50 is close to full sliding


def test_normalised_and_dimensional_forms_agree() -> None:
    rng = np.random.default_rng(11)
    n = 12
    a = rng.uniform(2e-3, 1e-2, n)
    b = a / np.exp(rng.uniform(-2, 2, n))
    N = rng.uniform(1e3, 2e5, n)
    mu = rng.uniform(0.05, 0.6, n)
    G = rng.uniform(2e10, 9e10, n)
    c11, c22, c23 = (rng.uniform(2.5, 6, n) for _ in range(3))
    xi, eta = rng.normal(scale=2e-3, size=(2, n))
    phi = rng.normal(scale=0.5, size=n)
    Fx, Fy, Mz = fastsim(a, b, xi, eta, phi, N, mu, G, c11, c22, c23, nx=24, ny=16)
    for i in range(n):
        L = flexibilities(a[i], b[i], G[i], c11[i], c22[i], c23[i])
        p0 = 1.5 * N[i] / (math.pi * a[i] * b[i])
        u = reduced_creepages(a[i], b[i], p0, mu[i], *L, xi[i], eta[i], phi[i])
        f = fastsim_normalised(*u, a[i] / b[i], 24, 16)
        ref = _dimensional_reference(a[i], b[i], xi[i], eta[i], phi[i], N[i], mu[i], L, 24, 16)
        mun = mu[i] * N[i]
        c = math.sqrt(a[i] * b[i])
        np.testing.assert_allclose([Fx[i], Fy[i], Mz[i]], ref, atol=1e-10 * mun)
        np.testing.assert_allclose([Fx[i] / mun, Fy[i] / mun, Mz[i] / (mun * c)], f, atol=1e-12)


def _dimensional_reference(a, b, xi, eta, phi, N, mu, L, nx, ny):
    """Plain-numpy midpoint FASTSIM in physical coordinates (m, Pa): tractions p, flexibilities
    L (m/Pa), increment -(xi/L1 - phi y/L3, eta/L2 + phi x/L3) dx, bound mu p_parabolic."""
    L1, L2, L3 = L
    pmax = 2.0 * N / (math.pi * a * b)
    dy = 2.0 * b / ny
    y = -b + (np.arange(ny) + 0.5) * dy
    xl = a * np.sqrt(1 - (y / b) ** 2)
    dx = 2.0 * xl / nx
    px = np.zeros(ny)
    py = np.zeros(ny)
    F = np.zeros(3)
    for k in range(nx):
        xc = xl - (k + 0.5) * dx
        h = 0.5 * dx if k == 0 else dx
        xe = xl - 0.25 * dx if k == 0 else xc + 0.5 * dx
        gx = xi / L1 - phi * y / L3
        tx = px - h * gx
        ty = py - h * (eta / L2 + phi * xe / L3)
        bound = mu * pmax * (1 - (xc / a) ** 2 - (y / b) ** 2)
        t = np.hypot(tx, ty)
        slip = t > bound
        ty_s = py - h * (eta / L2 + phi * xc / L3)
        ts = np.hypot(tx, ty_s)
        px = np.where(slip, tx * bound / np.where(slip, ts, 1.0), tx)
        py = np.where(slip, ty_s * bound / np.where(slip, ts, 1.0), ty)
        w = dx * dy
        F += [np.sum(px * w), np.sum(py * w), np.sum((xc * py - y * px) * w)]
    return F


def test_batch_equals_single_calls_and_broadcasts() -> None:
    u = np.array([[0.1, -2.0, np.inf], [0.0, 0.5, 3.0]])
    fx, fy, mz = fastsim_normalised_batch(u, u[::-1], 0.7 * u, np.array([0.5, 1.0, 3.0]), 20, 10)
    assert fx.shape == (2, 3)
    for i in range(2):
        for j in range(3):
            ab = [0.5, 1.0, 3.0][j]
            single = fastsim_normalised(u[i, j], u[1 - i, j], 0.7 * u[i, j], ab, 20, 10)
            assert (fx[i, j], fy[i, j], mz[i, j]) == single


def test_creep_coordinates_round_trip_and_folding() -> None:
    """creep_from_coordinates inverts creep_coordinates on the stored domain, for the exact
    tables' map, FASTSIM's (magnitude weighted by a/b, s power 4/3) and a generic power;
    folded queries land in the box with the signs of the odd symmetry and the mirror."""
    rng = np.random.default_rng(5)
    for c in (0.3, 3.0):
        for cm in ((c, 0.5, 0.5, 1.0, 0.0, 0.0), (c, 0.75, 1.0, 4.0 / 3.0, 0.4, 2.0),
                   (c, 0.5, 1.0, 4.0 / 3.0, 0.0, 0.0), (c, 1.0, 0.6, 1.7, 0.3, 1.0)):
            for _ in range(200):
                u = rng.standard_normal(3) * 10.0 ** rng.uniform(-3, 3, 3)
                ab = 10.0 ** rng.uniform(-1.5, 1.5)
                s, t, sigma, sx, sy = creep_coordinates(*u, ab, cm)
                assert 0.0 <= s < 1.0 and 0.0 <= t <= 1.0 and -1.0 <= sigma <= 1.0
                back = creep_from_coordinates(s, t, sigma, ab, cm)
                want = (u[0] * sx, u[1] * sy, u[2] * sy)  # folded: ux, uy >= 0
                np.testing.assert_allclose(back, want, rtol=1e-11,
                                           atol=1e-14 * np.abs(u).sum() * 6)
                assert sx == math.copysign(1.0, u[0]) and sy == sx * math.copysign(1.0,
                                                                                u[1] * sx)
        ex = (c, 0.5, 0.5, 1.0, 0.0, 0.0)
        assert creep_coordinates(c, 0.0, 0.0, 4.0, ex)[0] == 0.5  # M = c is mid-axis (p = 1)
        # spin is weighted by (a/b)^(1 - q) up to a/b = 1 and by (a/b)^q above: uphi = 1 at
        # a/b = 4 counts as 2 with q = 0.5 and as 4^0.75 = 2.83 with q = 0.75; uphi = 2 at
        # a/b = 1/4 as 1 with q = 0.5 and as 2 (1/4)^0.25 = sqrt(2) with q = 0.75
        assert creep_coordinates(1.0, 1.0, 1.0, 4.0, ex)[2] == 0.5
        fs = (c, 0.75, 1.0, 4 / 3, 0.4, 2.0)
        assert creep_coordinates(1.0, 1.0, 1.0, 4.0, fs)[2] == pytest.approx(
            4**0.75 / (2 + 4**0.75), rel=1e-15)
        assert creep_coordinates(1.0, 1.0, 2.0, 0.25, ex)[2] == pytest.approx(1 / 3, rel=1e-15)
        assert creep_coordinates(1.0, 1.0, 2.0, 0.25, fs)[2] == pytest.approx(
            math.sqrt(2) / (2 + math.sqrt(2)), rel=1e-15)
        # below a/b = 1 the magnitude weighs the spin by sqrt(a/b) whatever q: ux = 1 and
        # uphi = 2 at a/b = 1/4 make M = 2 (p = 1: s = 2/(2 + c))
        for q in (0.5, 0.75, 1.0):
            assert creep_coordinates(1.0, 0.0, 2.0, 0.25, (c, q, 1.0, 1.0, 0.0, 0.0))[0] == \
                pytest.approx(2 / (2 + c), rel=1e-15)
        # the magnitude of the s axis weighs the spin by (a/b)^qm: at a/b = 16, qm = 1,
        # ux = 1 and uphi = 1/16 make M = 2 (p = 1: s = 2/(2 + c))
        assert creep_coordinates(1.0, 0.0, 1 / 16, 16.0, (c, 0.75, 1.0, 1.0, 0.0, 0.0))[0] == \
            pytest.approx(2 / (2 + c), rel=1e-15)
        # Infinite creepages are full sliding with equal rates of divergence.
        assert creep_coordinates(math.inf, -math.inf, 0.0, 2.0, fs) == (1.0, 0.5, 0.0, 1.0, -1.0)
        assert creep_from_coordinates(1.0, 0.25, 0.5, 4.0, ex) == pytest.approx(
            (0.375 * SLIDING_MAGNITUDE, 0.125 * SLIDING_MAGNITUDE, 0.25 * SLIDING_MAGNITUDE))


def test_element_grid_follows_the_ellipse_at_the_same_count() -> None:
    """The adaptive grid: nx/f x ny f, f the power of 2 nearest sqrt(b/a) in [1/2, 4]."""
    for ab, want in ((1.0, (512, 64)), (1.9, (512, 64)), (0.6, (512, 64)), (0.3, (256, 128)),
                     (0.2, (256, 128)), (0.1, (128, 256)), (0.05, (128, 256)), (1 / 30, (128, 256)),
                     (1e-4, (128, 256)), (3.0, (1024, 32)), (30.0, (1024, 32))):
        assert element_grid(ab, 512, 64) == want, ab
    assert element_grid(0.01, 2, 3) == (1, 12)  # at least one element


def test_adaptive_grid_converges_where_the_fixed_one_does_not() -> None:
    """A slender ellipse across the rolling direction (a/b 0.0334) near full sliding, along the
    spin share: 64 strips across b leave FASTSIM 0.3-0.75 % of mu N off its converged value
    (1024 x 512) and jittering; the adaptive grid of the same count (128 x 256 there) is within
    0.1 % (0.045 % measured). At a/b = 1 both grids are the same grid, to the bit."""
    cmap = (fastsim_scale(0.4, 4 / 3), 0.75, 1.0, 4 / 3, 0.4, 2.0)
    ab = 0.0334
    u = np.array([creep_from_coordinates(0.957, 0.039, g, ab, cmap)
                  for g in np.linspace(0.0, 1.0, 21)]).T
    ref = np.array(fastsim_normalised_batch(*u, ab, 1024, 512)[:2])
    fixed = np.array(fastsim_normalised_batch(*u, ab, 512, 64)[:2])
    adaptive = np.array(fastsim_normalised_batch(*u, ab, 512, 64, grid="adaptive")[:2])
    assert np.hypot(*(fixed - ref)).max() > 3e-3
    assert np.hypot(*(adaptive - ref)).max() < 1e-3
    u1 = np.array([creep_from_coordinates(0.7, 0.3, g, 1.0, cmap) for g in (-0.5, 0.2)]).T
    np.testing.assert_array_equal(fastsim_normalised_batch(*u1, 1.0, grid="adaptive"),
                                  fastsim_normalised_batch(*u1, 1.0))
    with pytest.raises(FastsimInputError, match="grid"):
        fastsim_normalised(0.1, 0.0, 0.0, 1.0, grid="coarse")


def test_split_warp_fixes_the_ends_and_the_split_and_refines_there() -> None:
    """The s warp keeps 0, the split and 1 (exactly: the split stays a node), is increasing,
    its inverse is exact to rounding, its slope at the split is 1 + beta (nodes uniform in the
    warped coordinate are 1 + beta times denser there, minus the lines' small slope), and
    `warp_ok` refuses what would not be monotone."""
    for sk, beta in ((0.4, 2.0), (0.375, 2.0), (0.25, 1.0), (0.6, 3.0)):
        assert warp_ok(sk, beta)
        for x in (0.0, sk, 1.0):
            assert split_warp(x, sk, beta) == x and split_unwarp(x, sk, beta) == x
        v = np.linspace(0.0, 1.0, 20001)
        s = np.array([split_unwarp(x, sk, beta) for x in v])
        assert np.all(np.diff(s) > 0)
        np.testing.assert_allclose([split_warp(x, sk, beta) for x in s], v, rtol=0, atol=1e-15)
        h = 1e-7
        for side in (-1.0, 1.0):  # one-sided slopes at the split
            lines = 1 / (1 + ((sk if side < 0 else 1 - sk) / S_WARP_WIDTH) ** 2)
            slope = side * (split_warp(sk + side * h, sk, beta) - sk) / h
            assert slope == pytest.approx(1 + beta * (1 - lines), rel=1e-6)
    assert split_warp(0.3, 0.4, 0.0) == 0.3 and split_warp(0.3, 0.0, 2.0) == 0.3
    assert not warp_ok(0.4, S_WARP_MAX + 0.5) and not warp_ok(0.4, -1.0)
    assert not warp_ok(0.05, 2.0)  # a split near 0: the line's slope, the bump, not monotone
    assert not warp_ok(0.0, 1.0) and warp_ok(0.0, 0.0)


def test_magnitude_axis_powers() -> None:
    """s = 1 - (c/(M + c))^(1/p): the p = 4/3 branch (two square roots, 1 - z^3) equals the
    closed form to 4.5e-16 absolute (to 1e-13 relative above M = 1e-3 c; at small M s -> M/(p c));
    p = 1 is M/(M + c) and the generic branch the closed form, both relative to 1e-13; s is
    monotone and s -> 1 as M -> infinity."""
    for c in (0.5, 2.73):
        for p in (1.0, 4.0 / 3.0, 1.7):
            for M in (1e-300, 1e-12, 1e-6, 1e-3, 0.7, 8 / 3, 40.0, 1e9):
                s = magnitude_axis(M, c, p)
                x = math.log1p(-M / (M + c)) if M < c else math.log(c / (M + c))
                want = -math.expm1(x / p)
                if p == 4.0 / 3.0:
                    assert abs(s - want) <= 4.5e-16, (c, M)
                else:
                    assert s == pytest.approx(want, rel=1e-13), (c, p, M)
                if M >= 1e-3 * c:
                    assert s == pytest.approx(want, rel=1e-13)
            if p != 4.0 / 3.0:
                assert magnitude_axis(1e-12, c, p) == pytest.approx(1e-12 / (p * c), rel=1e-11)
            M = np.geomspace(1e-6, 1e6, 2001)
            assert np.all(np.diff([magnitude_axis(m, c, p) for m in M]) > 0)
        assert magnitude_axis(0.0, c, 4.0 / 3.0) == 0.0
        assert magnitude_axis(1e300, c, 4.0 / 3.0) == pytest.approx(1.0, abs=1e-15)


def test_fastsim_spin_kink_is_where_the_default_grid_splits() -> None:
    """Under pure spin FASTSIM's strips saturate at once (its lateral traction has the
    parabolic bound's shape): the slope of Fy against M = (a/b) uphi jumps up across
    `FASTSIM_SPIN_KINK` = 8/3, by more for more slender ellipses, and is smooth elsewhere —
    the point the default creep grid puts at its split node."""
    k, h = FASTSIM_SPIN_KINK, 0.01

    def slopes(ab, M):
        fy = fastsim_normalised_batch(np.zeros(4), np.zeros(4), (M + h * np.arange(-2, 2)) / ab,
                                      np.full(4, ab), 512, 64, "midpoint", "parabolic")[1]
        return (fy[1] - fy[0]) / h, (fy[3] - fy[2]) / h

    jumps = []
    for ab in (3.0, 10.0, 30.0):
        below, above = slopes(ab, k)
        jumps.append(above - below)
        smooth = np.subtract(*slopes(ab, 2.0)[::-1])  # the same stencil away from it
        assert jumps[-1] > 20 * abs(smooth)
    assert 0.05 < jumps[0] < jumps[1] < jumps[2]
    grid = CreepGrid()
    assert grid.split_node == 16 and grid.scale == pytest.approx(fastsim_scale(0.4, 4 / 3))
    assert magnitude_axis(k, grid.scale, grid.s_power) == pytest.approx(0.4, rel=1e-12)


def test_spin_weight_is_continuous_at_a_over_b_one() -> None:
    """The spin weight is (a/b)^(1 - q) up to a/b = 1 and (a/b)^q above: equal to 1 at a/b = 1
    from both sides (to rounding), its log-slope 1 - q below and q above."""
    for q in (0.5, 0.75, 1.0):
        assert spin_weight(1.0, q) == 1.0
        lo, hi = spin_weight(1.0 - 1e-12, q), spin_weight(1.0 + 1e-12, q)
        assert abs(lo - 1.0) < 1e-12 and abs(hi - 1.0) < 2e-12
        for x, slope in ((0.1, 1.0 - q), (0.5, 1.0 - q), (2.0, q), (20.0, q)):
            h = 1e-6
            d = (math.log(spin_weight(x * math.exp(h), q)) -
                 math.log(spin_weight(x * math.exp(-h), q))) / (2 * h)
            assert d == pytest.approx(slope, abs=1e-8)


def test_weight_ratio_fast_paths_are_the_power() -> None:
    """weight_ratio = (a/b)^(qm - q) above a/b = 1, (a/b)^(q - 1/2) below (the magnitude
    weighs the spin by sqrt(a/b) there): its square-root paths (qm - q = 0.25, 0.5; q = 0.75
    below) and map_factors' factors give the same weights; 1 for qm = q above and q = 0.5
    below."""
    for ab in (0.03, 0.5, 1.0, 2.0, 7.3, 30.0):
        for q, qm in ((0.75, 1.0), (0.5, 1.0), (0.5, 0.5), (0.6, 1.3), (0.75, 0.75)):
            want = ab ** (qm - q) if ab >= 1.0 else ab ** (q - 0.5)
            assert weight_ratio(ab, q, qm) == pytest.approx(want, rel=1e-14)
            e, r, g = map_factors(ab, q, qm)  # the shares' weight e/g, the magnitude's e r
            assert e / g == pytest.approx(spin_extra(ab, q), rel=1e-15)
            assert e * r == pytest.approx(spin_extra(ab, q) * weight_ratio(ab, q, qm), rel=1e-15)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(ux=math.nan), "ux is NaN"),
        (dict(a_over_b=0.0), "a_over_b must be finite and > 0"),
        (dict(scheme="rk4"), "scheme must be"),
        (dict(bound="flat"), "bound must be"),
        (dict(nx=0), "nx must be a positive integer"),
        (dict(ny=2.5), "ny must be a positive integer"),
    ],
)
def test_bad_input(kwargs: dict, match: str) -> None:
    args = dict(ux=0.1, uy=0.1, uphi=0.1, a_over_b=1.0) | kwargs
    with pytest.raises(FastsimInputError, match=match):
        fastsim_normalised(**args)


def test_bad_dimensional_input() -> None:
    with pytest.raises(FastsimInputError, match="mu must be finite and > 0"):
        fastsim(5e-3, 5e-3, 1e-3, 0, 0, 1e4, 0.0, 8e10, 4, 4, 1.5)
    with pytest.raises(FastsimInputError, match="xi must be finite"):
        fastsim(5e-3, 5e-3, math.inf, 0, 0, 1e4, 0.3, 8e10, 4, 4, 1.5)
