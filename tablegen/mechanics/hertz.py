"""Hertz theory of an elliptic contact between two bodies of the same elastic material.

Undeformed gap near the contact centre ``d = A x^2 + B y^2`` (chapter 4.3): ``A`` (1/m) in the
rolling direction x, ``B`` (1/m) lateral, both > 0 (docs/CONVENTIONS.md: ``A = cos(gamma)/(2 r)``,
``B = (1/R_w + 1/R_r)/2``). Results: semi-axes ``a`` (x) and ``b`` (y), approach ``delta``,
peak pressure ``p0 = 3 N / (2 pi a b)``. ``A/B`` and ``b/a`` vary in the same sense.

Exact theory (Johnson, Contact Mechanics, sec. 4.2), written with Carlson's symmetric elliptic
integrals so that nothing cancels at the circle or overflows for slender ellipses. With the long
semi-axis ``l``, the short one ``s = k l``, ``q = k^2``, ``RF = R_F(0, q, 1) = K(1 - q)`` and
``RD = R_D(0, q, 1) = 3 (K - E) / (1 - q)`` (scipy.special.elliprf / elliprd), the curvatures
``A_l <= A_s`` along the long and the short axis and ``E* = E / (2 (1 - nu^2))``:

    A_s / A_l = (3 RF - RD) / (q RD)              (ellipse-ratio equation)
    l^3       = N RD / (2 pi A_l E*)
    delta     = p0 s RF / E*

At the circle (``q = 1``: ``RF = pi/2``, ``RD = 3 pi / 4``) these are Hertz's
``a^3 = 3 N R / (4 E*)``, ``delta = a^2 / R``. The ellipse-ratio equation is solved in
``tau = ln(b/a)`` as a function of
``sigma = ln(A/B)`` (an odd, smooth, increasing function): a cubic spline of the exact
function on a fine grid gives the start, two Newton steps on the exact function polish it to
rounding level. Supported ``|ln(A/B)| <= SIGMA_MAX`` (``A/B`` from about 1e-12 to 1e12); beyond
that the contact is practically conformal (``B -> 0``) and a :class:`HertzInputError` is raised.

All arrays broadcast; SI units (m, N, Pa).
"""

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline
from scipy.special import elliprd, elliprf

from tablegen.errors import TablegenError

__all__ = [
    "HertzInputError",
    "HertzContact",
    "HertzConstants",
    "E_STEEL",
    "NU_STEEL",
    "SIGMA_MAX",
    "semi_axis_ratio",
    "hertz",
    "hertz_constants",
]

E_STEEL = 2.1e11
"""Young's modulus of steel, Pa."""
NU_STEEL = 0.28
"""Poisson's ratio of steel, -."""

_TAU_MIN = np.log(1e-7)  # ln(b/a) of the most slender ellipse handled


class HertzInputError(TablegenError, ValueError):
    """Invalid input to the Hertz functions (non-positive or non-finite curvature, load, ...)."""


class HertzContact(NamedTuple):
    """Hertz solution, arrays of the broadcast input shape."""

    a: NDArray[np.float64]
    """semi-axis in the rolling direction x, m"""
    b: NDArray[np.float64]
    """lateral semi-axis y, m"""
    delta: NDArray[np.float64]
    """approach of the two bodies, m"""
    p0: NDArray[np.float64]
    """peak pressure 3N/(2 pi a b), Pa"""


class HertzConstants(NamedTuple):
    """Per-unit-load constants: ``a = a1 N^(1/3)``, ``b = b1 N^(1/3)``, ``N = k delta^1.5``."""

    a1: NDArray[np.float64]
    """m / N^(1/3)"""
    b1: NDArray[np.float64]
    """m / N^(1/3)"""
    k: NDArray[np.float64]
    """Hertz stiffness, N / m^1.5"""
    a_over_b: NDArray[np.float64]
    """semi-axis ratio a/b, -"""


def _sigma_of_tau(tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Exact ln(A/B) for tau = ln(b/a) <= 0 (long axis along x, A <= B)."""
    q = np.exp(2.0 * tau)
    rf = elliprf(0.0, q, 1.0)
    rd = elliprd(0.0, q, 1.0)
    return -np.log((3.0 * rf - rd) / (q * rd))


def _build_inverse() -> tuple[CubicSpline, float]:
    tau = np.linspace(_TAU_MIN, 0.0, 2001)
    sig = _sigma_of_tau(tau)
    sig[-1] = 0.0
    # odd extension: swapping A and B swaps a and b
    tau_all = np.concatenate([tau, -tau[-2::-1]])
    sig_all = np.concatenate([sig, -sig[-2::-1]])
    return CubicSpline(sig_all, tau_all), float(-sig[0])


_TAU_OF_SIGMA, SIGMA_MAX = _build_inverse()
_DTAU_DSIGMA = _TAU_OF_SIGMA.derivative()


def _tau(sigma: NDArray[np.float64]) -> NDArray[np.float64]:
    """ln(b/a) for sigma = ln(A/B), exact to rounding (spline start + 2 Newton steps)."""
    s = -np.abs(sigma)  # solve on the branch A <= B, then use the odd symmetry
    t = _TAU_OF_SIGMA(s)
    slope = _DTAU_DSIGMA(s)
    for _ in range(2):
        t = np.minimum(t - (_sigma_of_tau(t) - s) * slope, 0.0)
    return np.where(sigma > 0.0, -t, t)


def _check_positive(name: str, x: NDArray[np.float64]) -> None:
    bad = ~(np.isfinite(x) & (x > 0.0))
    if np.any(bad):
        i = np.flatnonzero(bad.ravel())[0]
        raise HertzInputError(
            f"{name} must be finite and > 0; got {name} = {float(x.ravel()[i])!r} "
            f"(first of {int(bad.sum())} bad value(s), flat index {i})"
        )


def _check_material(E: NDArray[np.float64], nu: NDArray[np.float64]) -> None:
    _check_positive("E", E)
    bad = ~(np.isfinite(nu) & (nu > -1.0) & (nu < 0.5))
    if np.any(bad):
        raise HertzInputError(
            f"Poisson's ratio must be in (-1, 0.5); got nu = {float(nu[bad].ravel()[0])!r}"
        )


def semi_axis_ratio(A_over_B: ArrayLike) -> NDArray[np.float64]:
    """Exact Hertz semi-axis ratio ``b/a`` (-) as a function of the curvature ratio ``A/B`` (-).

    Continuous and increasing over ``0 < A/B < inf``; ``b/a = 1`` at ``A = B``;
    ``(b/a)(B/A) = 1 / (b/a)(A/B)``. Raises :class:`HertzInputError` for ``A/B`` outside
    ``exp(+-SIGMA_MAX)``.
    """
    r = np.asarray(A_over_B, dtype=np.float64)
    _check_positive("A/B", r)
    sigma = np.log(r)
    _check_slender(sigma, r)
    return np.exp(_tau(sigma))


def _check_slender(sigma: NDArray[np.float64], ratio: NDArray[np.float64]) -> None:
    bad = np.abs(sigma) > SIGMA_MAX
    if np.any(bad):
        raise HertzInputError(
            f"A/B = {float(ratio[bad].ravel()[0])!r} is outside the supported range "
            f"[{np.exp(-SIGMA_MAX):.3g}, {np.exp(SIGMA_MAX):.3g}] (nearly conformal contact)"
        )


def hertz_constants(
    A: ArrayLike, B: ArrayLike, E: ArrayLike = E_STEEL, nu: ArrayLike = NU_STEEL
) -> HertzConstants:
    """Per-unit-load Hertz constants for curvatures ``A, B`` (1/m, > 0), Young's modulus ``E``
    (Pa) and Poisson's ratio ``nu`` (-) of both bodies.

    Returns ``a1, b1`` (m/N^(1/3)) with ``a = a1 N^(1/3)``, ``b = b1 N^(1/3)``, the stiffness
    ``k`` (N/m^1.5) with ``N = k delta^1.5``, and ``a/b``. Arrays broadcast.
    """
    A, B, E, nu = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (A, B, E, nu)))
    _check_positive("A", A)
    _check_positive("B", B)
    _check_material(E, nu)
    sigma = np.log(A) - np.log(B)
    _check_slender(sigma, A / B)
    tau = _tau(sigma)  # ln(b/a)
    long_along_x = tau <= 0.0
    q = np.exp(-2.0 * np.abs(tau))  # (short/long)^2
    rf = elliprf(0.0, q, 1.0)
    rd = elliprd(0.0, q, 1.0)
    e_star = E / (2.0 * (1.0 - nu * nu))
    a_long = np.minimum(A, B)
    l1 = np.cbrt(rd / (2.0 * np.pi * a_long * e_star))  # long semi-axis at N = 1
    s1 = np.sqrt(q) * l1
    p01 = 1.5 / (np.pi * l1 * s1)
    delta1 = p01 * s1 * rf / e_star  # approach at N = 1 (delta ~ N^(2/3))
    a1 = np.where(long_along_x, l1, s1)
    b1 = np.where(long_along_x, s1, l1)
    return HertzConstants(a1=a1, b1=b1, k=delta1**-1.5, a_over_b=np.exp(-tau))


def hertz(
    A: ArrayLike,
    B: ArrayLike,
    N: ArrayLike,
    E: ArrayLike = E_STEEL,
    nu: ArrayLike = NU_STEEL,
) -> HertzContact:
    """Hertz contact for curvatures ``A`` (rolling direction), ``B`` (lateral) in 1/m, normal
    load ``N`` (N, > 0), Young's modulus ``E`` (Pa) and Poisson's ratio ``nu`` of both bodies.

    Returns semi-axes ``a`` (x), ``b`` (y), approach ``delta`` (m) and peak pressure ``p0``
    (Pa), from the exact elliptic integrals. Arrays broadcast.
    """
    N = np.asarray(N, dtype=np.float64)
    _check_positive("N", N)
    c = hertz_constants(A, B, E, nu)
    n13 = np.cbrt(N)
    a = c.a1 * n13
    b = c.b1 * n13
    delta = (N / c.k) ** (2.0 / 3.0)
    return HertzContact(a=a, b=b, delta=delta, p0=1.5 * N / (np.pi * a * b))
