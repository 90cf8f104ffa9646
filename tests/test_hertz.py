"""Hertz theory (tablegen.mechanics.hertz): classical tables, closed forms, symmetries, scaling."""

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from tablegen.mechanics.hertz import (
    SIGMA_MAX,
    HertzInputError,
    hertz,
    hertz_constants,
    semi_axis_ratio,
)

E, NU = 2.1e11, 0.28
E_STAR = E / (2.0 * (1.0 - NU**2))

# Chapter Table 4.1 (Ayasse & Chollet, Handbook of Railway Vehicle Dynamics, ch. 4), A/B < 1:
# angle theta (deg) with cos(theta) = (B - A)/(B + A); a = m c, b = n c,
# c = (3 N (1 - nu^2) / (2 E (A + B)))^(1/3);
# delta = r (3 N (1 - nu^2) / (2 E))^(2/3) (A + B)^(1/3).
TABLE_4_1 = [
    # theta, m, n, r
    (80, 1.128, 0.8927, 0.9932),
    (70, 1.285, 0.8000, 0.9726),
    (60, 1.486, 0.7171, 0.9376),
    (50, 1.754, 0.6407, 0.8867),
    (40, 2.136, 0.5673, 0.8177),
    (30, 2.731, 0.4931, 0.7263),
    (20, 3.816, 0.4122, 0.6038),
    (10, 6.612, 0.3110, 0.4280),
]


@pytest.mark.parametrize("theta, m, n, r", TABLE_4_1)
def test_classical_m_n_r_table(theta: float, m: float, n: float, r: float) -> None:
    ct = np.cos(np.radians(theta))
    B = 2.0
    A = B * (1.0 - ct) / (1.0 + ct)
    N = 7.3e4
    h = hertz(A, B, N, E, NU)
    c = (3.0 * N * (1.0 - NU**2) / (2.0 * E * (A + B))) ** (1.0 / 3.0)
    d = (3.0 * N * (1.0 - NU**2) / (2.0 * E)) ** (2.0 / 3.0) * (A + B) ** (1.0 / 3.0)
    assert h.a / c == pytest.approx(m, rel=1e-3)
    assert h.b / c == pytest.approx(n, rel=1e-3)
    assert h.delta / d == pytest.approx(r, rel=1e-3)


def test_circle_closed_form() -> None:
    R = 0.37
    N = np.array([1.0, 1e3, 1.2e5])
    h = hertz(1.0 / (2 * R), 1.0 / (2 * R), N, E, NU)
    a = (3.0 * N * R / (4.0 * E_STAR)) ** (1.0 / 3.0)
    np.testing.assert_allclose(h.a, a, rtol=1e-10)
    np.testing.assert_allclose(h.b, a, rtol=1e-10)
    np.testing.assert_allclose(h.delta, a**2 / R, rtol=1e-10)
    np.testing.assert_allclose(h.p0, 2.0 * a * E_STAR / (np.pi * R), rtol=1e-10)


def test_johnson_relations_with_legendre_integrals() -> None:
    # Independent check with scipy's K(m), E(m) (Johnson, Contact Mechanics, eqs 4.39):
    # A_long = p0 s / (E* l^2 e^2) (K - E), A_short = p0 s / (E* l^2 e^2) ((l/s)^2 E - K),
    # delta = p0 s K / E*, with e^2 = 1 - (s/l)^2, l long and s short semi-axis.
    A, B, N = 3.1, 0.45, 2.0e4
    h = hertz(A, B, N, E, NU)
    l, s = h.b, h.a  # A > B: the long axis is lateral
    m = 1.0 - (s / l) ** 2
    K, Ee = ellipk(m), ellipe(m)
    f = h.p0 * s / (E_STAR * l**2 * m)
    assert f * (K - Ee) == pytest.approx(B, rel=1e-12)
    assert f * ((l / s) ** 2 * Ee - K) == pytest.approx(A, rel=1e-12)
    assert h.p0 * s * K / E_STAR == pytest.approx(h.delta, rel=1e-12)


def test_swap_of_A_and_B_swaps_the_semi_axes() -> None:
    A = np.geomspace(1e-3, 1e3, 25)
    h1 = hertz(A, 1.0, 5e4)
    h2 = hertz(1.0, A, 5e4)
    np.testing.assert_allclose(h1.a, h2.b, rtol=1e-13)
    np.testing.assert_allclose(h1.b, h2.a, rtol=1e-13)
    np.testing.assert_allclose(h1.delta, h2.delta, rtol=1e-13)
    np.testing.assert_allclose(h1.p0, h2.p0, rtol=1e-13)


def test_load_scaling_and_per_unit_load_constants() -> None:
    A, B = np.array([0.8, 2.0, 50.0]), np.array([3.0, 2.0, 0.1])
    h1 = hertz(A, B, 1e4)
    h8 = hertz(A, B, 8e4)
    np.testing.assert_allclose(h8.a / h1.a, 2.0, rtol=1e-13)
    np.testing.assert_allclose(h8.b / h1.b, 2.0, rtol=1e-13)
    np.testing.assert_allclose(h8.delta / h1.delta, 4.0, rtol=1e-13)
    c = hertz_constants(A, B)
    np.testing.assert_allclose(c.a1 * 1e4 ** (1 / 3), h1.a, rtol=1e-13)
    np.testing.assert_allclose(c.k * h1.delta**1.5, 1e4, rtol=1e-12)
    np.testing.assert_allclose(c.a_over_b, h1.a / h1.b, rtol=1e-13)
    np.testing.assert_allclose(h1.p0, 1.5e4 / (np.pi * h1.a * h1.b), rtol=1e-13)


def _exact_ratio(A_over_B: float) -> float:
    """b/a by brentq on the Legendre form B/A = ((a/b)^2 E - K)/(K - E), e^2 = 1 - (b/a)^2."""

    def f(t: float) -> float:
        m = 1.0 - np.exp(2 * t)
        K, Ee = ellipk(m), ellipe(m)
        return np.log((np.exp(-2 * t) * Ee - K) / (K - Ee)) + np.log(A_over_B)

    if A_over_B > 1.0:
        return 1.0 / _exact_ratio(1.0 / A_over_B)
    return float(np.exp(brentq(f, np.log(1e-7), -1e-9, xtol=1e-15, rtol=1e-15)))


@pytest.mark.parametrize("A_over_B", [1e-3, 0.0123, 0.2, 0.7, 0.99, 1.7, 40.0, 1e3])
def test_semi_axis_ratio_matches_independent_root_solve(A_over_B: float) -> None:
    assert semi_axis_ratio(A_over_B) == pytest.approx(_exact_ratio(A_over_B), rel=1e-10)


def test_semi_axis_ratio_near_circle_is_two_thirds_power() -> None:
    # Hertz: d ln(b/a) / d ln(A/B) = 2/3 at the circle, and the solve is smooth through it.
    eps = np.array([-1e-7, -1e-9, 0.0, 1e-9, 1e-7])
    t = np.log(semi_axis_ratio(np.exp(eps)))
    np.testing.assert_allclose(t, 2.0 / 3.0 * eps, atol=1e-14)


def test_slender_range_is_continuous_and_monotone() -> None:
    r = np.geomspace(np.exp(-SIGMA_MAX), np.exp(SIGMA_MAX), 4001)
    g = semi_axis_ratio(r)
    assert np.all(np.diff(g) > 0)
    np.testing.assert_allclose(g * semi_axis_ratio(1.0 / r), 1.0, rtol=1e-12)


@pytest.mark.parametrize(
    "args, match",
    [
        ((-1.0, 1.0, 1e4), "A must be finite and > 0"),
        ((1.0, np.nan, 1e4), "B must be finite"),
        ((1.0, 1.0, 0.0), "N must be finite and > 0"),
        ((1.0, 1.0, 1e4, 2e11, 0.5), "Poisson"),
        ((1e-15, 1.0, 1e4), "outside the supported range"),
    ],
)
def test_bad_input_raises(args: tuple, match: str) -> None:
    with pytest.raises(HertzInputError, match=match):
        hertz(*args)
