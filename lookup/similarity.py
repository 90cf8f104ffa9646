"""Similarity variables of FASTSIM, shared by the runtime (``lookup``) and ``tablegen``.

FASTSIM (Kalker's simplified theory, chapter eqs. 4.27-4.33) on an ellipse with semi-axes
``a`` (rolling direction x) and ``b`` (lateral y), flexibilities ``L1, L2, L3`` (m/Pa),
friction ``mu`` and Hertz peak pressure ``p0 = 3 N / (2 pi a b)`` reads, in the unit-circle
coordinates ``X = x/a``, ``Y = y/b`` and with the traction scaled as ``tau = p / (mu p0)``,

    d tau_x / dX = ux - uphi Y,          d tau_y / dX = uy + (a/b) uphi X,

marched from the leading edge ``X = +sqrt(1 - Y^2)`` (where ``tau = 0``) towards ``-X``,
with ``|tau|`` bounded by a fixed function of ``(X, Y)`` (the parabolic or elliptic
pressure shape divided by ``p0``). Derivation: the unsaturated tractions (4.27-4.28),
``px = (xi/L1 - phi y/L3)(x - a_i)``, ``py = (eta/L2)(x - a_i) + (phi/(2 L3))(x^2 - a_i^2)``,
written in ``X, Y``. The reduced creepages are therefore

    ux = xi a / (L1 mu p0),   uy = eta a / (L2 mu p0),   uphi = phi a b / (L3 mu p0),

and, since ``N = (2 pi / 3) a b p0``, the normalised results

    Fx/(mu N), Fy/(mu N) = (3 / (2 pi)) * integral of tau over the unit disc,
    Mz/(mu N sqrt(ab))   = (3 / (2 pi)) * integral of (sqrt(a/b) X tau_y - sqrt(b/a) Y tau_x)

depend only on ``(a/b, ux, uy, uphi)`` (DESIGN.md Physics 6). The discrete scheme maps the
same way (elements are defined in ``X, Y``), so the identity holds for every ``nx, ny``.
Linear (no-slip) limit: ``Fx/(mu N) = -(4/pi) ux``.

Creep-table coordinates. The reduced creepages are unbounded and, in full sliding, the result
depends only on their ratios. After folding a query into ``ux >= 0, uy >= 0`` with the odd
symmetry ``u -> -u`` (``f -> -f``) and the mirror ``(ux, uy, uphi) -> (ux, -uy, -uphi)``
(``(fx, fy, mz) -> (fx, -fy, -mz)``), the table coordinates are

    w = uphi k(a/b)               (the spin weighted, :func:`spin_weight`)
    m = ux + uy + |w|             (L1 magnitude)
    t = uy / (ux + uy)            in [0, 1]   (share of lateral creep; 0 when ux = uy = 0)
    sigma = w / m                 in [-1, 1]  (share of spin; 0 when m = 0)
    M = ux + uy + |w| r(a/b)      (the magnitude of the s axis, r = :func:`weight_ratio`)
    s = 1 - (c / (M + c))^(1/p)   in [0, 1]   (:func:`magnitude_axis`; p = 1: M / (M + c)),
                                              warped about the split: :func:`split_warp`

The creep map ``cmap = (c, q, qm, p, sk, beta)`` of a table (root attributes
``creep_scale``, ``creep_spin_exponent``, ``creep_magnitude_exponent``, ``creep_s_power``,
``creep_s_split``, ``creep_s_warp``) holds the scale ``c > 0``, the spin exponent ``q`` of
the weight ``k(a/b) = (a/b)^q`` for ``a/b >= 1``, ``(a/b)^(1 - q)`` below (so that ``k(r) =
r k(1/r)``; format version 9, sqrt(a/b) below before), the magnitude's exponent ``qm`` (its
spin weight is ``(a/b)^qm`` above a/b = 1 and sqrt(a/b) below, so ``r = (a/b)^(qm - q)``
above and ``(a/b)^(q - 1/2)`` below), the power ``p >= 1`` of the s axis, the s value ``sk``
of its split node (0: none) and the strength ``beta`` of its warp there (0: none).

- FASTSIM tables: q = 0.75, qm = 1, p = 4/3, c = 2.732 (`tablegen.table.grid.CreepGrid`).
  FASTSIM's lateral spin traction has the parabolic bound's shape, so under pure spin its
  strips saturate at once where ``(a/b) uphi = 8/3``: a kink of the force curves, sharpest
  for slender ellipses (the slope of Fy jumps by 0.19 at a/b = 10, 0.35 at 30;
  `tablegen.table.grid.FASTSIM_SPIN_KINK`). With qm = 1 that kink lies at M = 8/3 at every
  a/b >= 1; c = 2.732 puts it at s = 0.4, a node at which the table splits the s axis (root
  attribute ``creep_s_split``, `lookup.layout.creep_extended`), so that no cubic spans it.
  The power p = 4/3 packs the nodes towards full sliding, where under spin the forces
  approach their limit like (1 - s) ln(1/(1 - s)) at p = 1 (infinite slope). The warp beta =
  2 makes the nodes three times denser at the split: at a/b = 3 the pure-spin curve bends
  sharply over (a/b) uphi = 2.4 .. 8/3, within one cell of the plain axis (measured on the
  table's nodes, 41 s nodes: the pure-spin sweep's largest error 0.46 -> 0.15 % of mu N at
  a/b = 3.1, 0.35 -> 0.15 % at 9.7; 3000 random (s, t, sigma) at 10 a/b nodes: max 1.06 ->
  0.68 %, p99 0.233 -> 0.232 %).
- Exact tables: q = 0.5, qm = 1, p = 4/3, the split at s = 0.4 with c = 2.787, no warp
  (`tablegen.table.grid.EXACT_CREEP`): the exact theory's pure-spin curve turns as sharply as
  FASTSIM's, its peak of |Fy| at (a/b) uphi = 2.6-2.73 for a/b 3-30, so c puts M = 2.72 on the
  split node (the shipped exact creep table of 2026-12-25; the one before had q = qm = 0.5,
  p = 1, c = 3, no split).

Weighting the spin by sqrt(a/b) balances its two traction terms (``-uphi Y`` along x, ``(a/b)
uphi X`` along y) for slender ellipses (measured: the interpolation error at a/b = 10-30 drops
about fourfold), and q = 0.75 moves the spin features of a/b > 1 closer to the same place on
the sigma axis (4000 random samples of the default FASTSIM grid: p99 0.41 -> 0.31 %, max 2.1
-> 1.8 % of mu N; no change below a/b = 1, where the weight was the same). Below a/b = 1 the
spin share of a FASTSIM table (format 9) is weighted by (a/b)^(1 - q) = (a/b)^0.25 and its
magnitude still by sqrt(a/b): at a/b < 0.2 the forces bend sharply in sigma where the spin
takes over from a longitudinal creep (fx from -0.99 to -0.78 mu N between sigma = 0.15 and
0.25 at a/b = 0.041, s = 0.84, t = 0.1), and the larger weight spreads that over more sigma
nodes (the default table, `tablegen check`: creep max 0.572 -> 0.475 % of mu N, Mz p99 0.303
-> 0.262 %, max 2.29 -> 0.72 %, p99 0.219 -> 0.215 %, the sweeps unchanged, end to end p99 on
3912 contacts 0.273 -> 0.275 %; weighting the magnitude so too doubled the pure-spin sweep's
error at a/b = 0.3). The weights are continuous at a/b = 1, a node of the default ln(a/b)
axis. Every limit is a point of this
compact box: ``s = 1`` is full sliding in the direction given by ``(t, sigma)``, so the
normalised forces are continuous on the whole box (an axis per creepage, ``u / (|u| + c)``
each, is not: at two infinite creepages the limit depends on their ratio, which such axes
cannot resolve). In the linear regime the forces are ``m`` times a function that is linear in
``t`` and in ``|sigma|`` on each side of ``sigma = 0``, which the creep interpolant reproduces
along t and sigma (`lookup.interp`: linear in t, cubic in each sigma half); along s it
interpolates the magnitude as a function of s, which is no polynomial. The ``s = 1`` nodes
are evaluated at ``M = SLIDING_MAGNITUDE``, where FASTSIM saturates every element.

Spin convention: at every public boundary (:func:`reduced_creepages`,
:func:`hertz_reduced_creepages`, :func:`creep_coordinates`, :func:`creep_from_coordinates`,
``Table.creep``, `lookup.points.creep_point`, the C ABI's ``lookup_creep``, the direct FASTSIM)
the spin is the unweighted ``uphi`` of FASTSIM; the weighted ``w = uphi k(a/b)`` is a table
coordinate only, taken by :func:`weighted_coordinates`. :func:`hertz_weighted_creepages` (the
forces kernels' shortcut) returns ``uphi sqrt(a/b)``, which :func:`spin_extra` turns into it.

All functions are numba ``njit`` on floats (callable from user numba code); they do not
validate input.
"""

import math

import numba

from lookup.format import S_WARP_MAX, S_WARP_WIDTH
from lookup.format import warp_ok as _format_warp_ok

__all__ = ["flexibilities", "reduced_creepages", "hertz_reduced_creepages",
           "hertz_weighted_creepages", "creep_coordinates", "weighted_coordinates",
           "creep_from_coordinates", "spin_weight", "spin_extra", "weight_ratio",
           "map_factors", "magnitude_axis", "split_warp", "split_unwarp", "warp_ok",
           "SLIDING_MAGNITUDE", "S_WARP_WIDTH", "S_WARP_MAX"]


@numba.njit(cache=True)
def flexibilities(
    a: float, b: float, G: float, c11: float, c22: float, c23: float
) -> tuple[float, float, float]:
    """FASTSIM flexibilities (4.29), m/Pa, chosen so that FASTSIM's no-slip forces equal
    Kalker's linear theory.

    ``a`` (m, rolling direction) and ``b`` (m, lateral) semi-axes, ``G`` shear modulus (Pa),
    ``c11, c22, c23`` Kalker's coefficients (-). Returns ``L1 = 8a/(3 c11 G)``,
    ``L2 = 8a/(3 c22 G)``, ``L3 = pi a sqrt(a/b) / (4 c23 G)``.
    """
    L1 = 8.0 * a / (3.0 * c11 * G)
    L2 = 8.0 * a / (3.0 * c22 * G)
    L3 = math.pi * a * math.sqrt(a / b) / (4.0 * c23 * G)
    return L1, L2, L3


@numba.njit(cache=True)
def reduced_creepages(
    a: float,
    b: float,
    p0: float,
    mu: float,
    L1: float,
    L2: float,
    L3: float,
    xi: float,
    eta: float,
    phi: float,
) -> tuple[float, float, float]:
    """Reduced (dimensionless) creepages of FASTSIM.

    ``a, b`` semi-axes (m), ``p0`` Hertz peak pressure ``3N/(2 pi a b)`` (Pa), ``mu`` friction
    coefficient (-), ``L1, L2, L3`` flexibilities (m/Pa, :func:`flexibilities`), ``xi, eta``
    longitudinal and lateral creepages (-), ``phi`` spin creepage (1/m).
    Returns ``ux = xi a/(L1 mu p0)``, ``uy = eta a/(L2 mu p0)``, ``uphi = phi a b/(L3 mu p0)``.
    """
    s = 1.0 / (mu * p0)
    return xi * a / L1 * s, eta * a / L2 * s, phi * a * b / L3 * s


SLIDING_MAGNITUDE = 1e12
"""Magnitude M at which the s = 1 (full sliding) nodes of a creep table are evaluated."""


@numba.njit(cache=True)
def spin_extra(a_over_b: float, q: float) -> float:
    """The spin weight's factor beyond sqrt(a/b): (a/b)^(q - 0.5) for a/b >= 1, (a/b)^(0.5 -
    q) below (exp((q - 0.5) |ln(a/b)|)): continuous at a/b = 1. The default exponents take
    square roots (q = 0.75: two, and a division below a/b = 1; q = 0.5: none): +9 ns per creep
    lookup where an exp and a log cost +19 ns (`tablegen bench`); any other q takes those (the
    branch goes the same way for every query of a table)."""
    if q == 0.75:
        e = math.sqrt(math.sqrt(a_over_b))
        return e if a_over_b >= 1.0 else 1.0 / e
    if q == 0.5:
        return 1.0
    return math.exp((q - 0.5) * abs(math.log(a_over_b)))


@numba.njit(cache=True)
def spin_weight(a_over_b: float, q: float) -> float:
    """The table's spin weight k(a/b) (module docstring): (a/b)^q for a/b >= 1, (a/b)^(1 -
    q) below, ``q`` the table's spin exponent."""
    return math.sqrt(a_over_b) * spin_extra(a_over_b, q)


@numba.njit(cache=True)
def weight_ratio(a_over_b: float, q: float, qm: float) -> float:
    """r: the magnitude's spin weight over the table's (module docstring), (a/b)^(qm - q)
    above a/b = 1 (1 when qm = q; two square roots for qm - q = 0.25, the FASTSIM default, one
    for 0.5: q = 0.5, qm = 1, the exact theory's spin turn; else an exp and a log), (a/b)^(q -
    0.5) below (the magnitude weighs the spin by sqrt(a/b) there: 1 for q = 0.5, two square
    roots for q = 0.75)."""
    if a_over_b < 1.0:
        if q == 0.5:
            return 1.0
        if q == 0.75:
            return math.sqrt(math.sqrt(a_over_b))
        return math.exp((q - 0.5) * math.log(a_over_b))
    if qm == q:
        return 1.0
    if qm - q == 0.25:
        return math.sqrt(math.sqrt(a_over_b))
    if qm - q == 0.5:
        return math.sqrt(a_over_b)
    return math.exp((qm - q) * math.log(a_over_b))


@numba.njit(cache=True)
def map_factors(a_over_b: float, q: float, qm: float) -> tuple[float, float, float]:
    """``(e, r, g)`` for :func:`weighted_coordinates`: the spin share weighs the spin by
    ``e / g`` (:func:`spin_extra`) and the magnitude by ``e r`` (:func:`spin_extra` times
    :func:`weight_ratio`). In general ``(spin_extra, weight_ratio, 1)``; for the FASTSIM
    default (q = 0.75, qm = 1) ``(z, z, 1)`` above a/b = 1 and ``(1, 1, z)`` below, z =
    (a/b)^0.25: two square roots and no division on the way to the cell."""
    if q == 0.75 and qm == 1.0:
        z = math.sqrt(math.sqrt(a_over_b))
        above = a_over_b >= 1.0
        return (z if above else 1.0), (z if above else 1.0), (1.0 if above else z)
    return spin_extra(a_over_b, q), weight_ratio(a_over_b, q, qm), 1.0


@numba.njit(cache=True)
def magnitude_axis(M: float, c: float, p: float) -> float:
    """s = 1 - (c / (M + c))^(1/p) of a magnitude M >= 0 (scale ``c``, power ``p``): M / (M +
    c) for p = 1; for p = 4/3 1 - z^3, z = (c / (M + c))^(1/4) by two square roots (s to
    4.5e-16 absolute, so relative to 4.5e-16 / s at small M: the forces, about s times the
    slope of the first cell, to 1e-15 of mu N; the division-free form is about 5 ns per lookup
    faster than one exact in relative terms); else an exp and a log (relative to rounding)."""
    if p == 1.0:
        return M / (M + c)
    if p == 4.0 / 3.0:
        z = math.sqrt(math.sqrt(c / (M + c)))  # exactly 1 at M = 0: s = 0, no force
        return 1.0 - z * z * z
    return -math.expm1(math.log1p(-M / (M + c)) / p)


@numba.njit(cache=True)
def _bump(x: float) -> float:
    return x / (1.0 + (x / S_WARP_WIDTH) ** 2)


@numba.njit(cache=True)
def split_warp(s: float, sk: float, beta: float) -> float:
    """The table's s coordinate of the magnitude axis value ``s`` (:func:`magnitude_axis`):
    ``s + beta (g(s - sk) - l(s))`` with the bump ``g(x) = x / (1 + (x/w)^2)`` (w =
    `S_WARP_WIDTH`) and ``l`` the line through its values at s = 0 and sk, and at sk and 1,
    so that 0, the split ``sk`` and 1 stay fixed and the nodes, uniform in the warped
    coordinate, are (1 + beta) times denser at the split (where FASTSIM's spin kink lies,
    sharply turning just below it at a/b = 3 and 10) than without it. No warp for
    ``beta = 0`` or no split (``sk = 0``). Smooth on each side of sk, which is a node where
    the table splits its s axis anyway; monotone for `warp_ok` (sk, beta). One division
    (the bump less its chord as one fraction): +20 ns per creep lookup with three divisions and
    a branch, measured."""
    if beta == 0.0 or sk <= 0.0:
        return s
    x = s - sk
    d = sk if x < 0.0 else 1.0 - sk  # the chord's end: g(x) - x g(d)/d, as one fraction
    w2 = S_WARP_WIDTH * S_WARP_WIDTH
    return s + beta * x * w2 * (d * d - x * x) / ((w2 + x * x) * (w2 + d * d))


@numba.njit(cache=True)
def split_unwarp(v: float, sk: float, beta: float) -> float:
    """The inverse of :func:`split_warp`: the magnitude axis value s whose warped coordinate is
    ``v`` in [0, 1] (Newton's method kept inside a shrinking bracket; exact at 0, sk and 1)."""
    if beta == 0.0 or sk <= 0.0 or v <= 0.0 or v >= 1.0 or v == sk:
        return v
    lo, hi = (0.0, sk) if v < sk else (sk, 1.0)
    s = v
    for _ in range(100):
        f = split_warp(s, sk, beta) - v
        if f > 0.0:
            hi = s
        else:
            lo = s
        x = s - sk
        q = (x / S_WARP_WIDTH) ** 2
        slope = _bump(sk) / sk if x < 0.0 else _bump(1.0 - sk) / (1.0 - sk)
        d = 1.0 + beta * ((1.0 - q) / (1.0 + q) ** 2 - slope)
        step = s - f / d
        if not lo < step < hi:
            step = 0.5 * (lo + hi)
        if abs(step - s) <= 1e-16 or hi - lo <= 1e-16:
            return step
        s = step
    return s


warp_ok = numba.njit(cache=True)(_format_warp_ok)


@numba.njit(cache=True)
def hertz_reduced_creepages(
    a: float,
    b: float,
    N: float,
    mu: float,
    G: float,
    c11: float,
    c22: float,
    c23: float,
    xi: float,
    eta: float,
    phi: float,
) -> tuple[float, float, float]:
    """Reduced creepages ``(ux, uy, uphi)`` of a Hertzian contact, the spin unweighted: what
    ``Table.creep``, `lookup.points.creep_point` and `tablegen.mechanics.fastsim` take.

    :func:`reduced_creepages` with the :func:`flexibilities` and ``p0 = 3 N / (2 pi a b)``:

        ux = pi G a b c11 xi / (4 mu N),   uy = pi G a b c22 eta / (4 mu N),
        uphi = 8 G a b^2 c23 phi / (3 mu N sqrt(a/b)),

    computed as :func:`hertz_weighted_creepages` divided by sqrt(a/b) (the direct path's map
    and the forces kernels' agree to the rounding of that division).
    ``a, b`` (m), ``N`` normal load (N, > 0), ``mu`` (-, > 0), ``G`` (Pa), ``c_ij`` (-),
    ``xi, eta`` (-), ``phi`` (1/m).
    """
    ux, uy, w = hertz_weighted_creepages(a, b, N, mu, G, c11, c22, c23, xi, eta, phi)
    return ux, uy, w / math.sqrt(a / b)


@numba.njit(cache=True)
def hertz_weighted_creepages(a: float, b: float, N: float, mu: float, G: float, c11: float,
                             c22: float, c23: float, xi: float, eta: float,
                             phi: float) -> tuple[float, float, float]:
    """:func:`hertz_reduced_creepages` (same arguments) with the spin weighted by sqrt(a/b),
    ``(ux, uy, w)``, ``w = uphi sqrt(a/b) = 8 G a b^2 c23 phi / (3 mu N)``: times
    :func:`spin_extra`, the input of :func:`weighted_coordinates` (the forces kernels' path:
    the sqrt(a/b) of L3 and of the weight cancel, which leaves one division). Not the input of
    ``Table.creep`` or `lookup.points.creep_point`, which take the unweighted spin.
    """
    k = G * a * b / (mu * N)
    return (0.25 * math.pi * c11 * k) * xi, (0.25 * math.pi * c22 * k) * eta, \
        (8.0 / 3.0 * c23 * b * k) * phi


@numba.njit(cache=True)
def creep_coordinates(ux: float, uy: float, uphi: float, a_over_b: float, cmap):
    """Creep-table coordinates of reduced creepages at ellipse ratio a/b and creep map ``cmap
    = (c, q, qm, p, sk, beta)`` (module docstring).

    Returns ``(s, t, sigma, sign_x, sign_y)``: ``fx`` of the query is ``sign_x`` times the
    table's, ``fy`` and ``mz`` are ``sign_y`` times. Infinite components give ``s = 1`` and
    enter the ratios with weight 1 each (finite ones with 0): equal rates of divergence (a
    finite spin beyond 1.8e308 / k(a/b) becomes infinite when weighted, its own limit).
    Finite components whose sum overflows give ``s = 1`` with their own ratios.
    """
    c, q, qm, p, sk, beta = cmap
    e, r, g = map_factors(a_over_b, q, qm)
    return weighted_coordinates(ux, uy, uphi * (math.sqrt(a_over_b) * e), r, c, p, sk, beta,
                                g)


@numba.njit(cache=True)
def weighted_coordinates(ux: float, uy: float, w: float, r: float, c: float, p: float,
                         sk: float, beta: float, g: float):
    """:func:`creep_coordinates` of reduced creepages whose spin is already weighted,
    ``w = uphi k(a/b) g`` (the weight is positive, so it commutes with the folding), with the
    magnitude's weight ratio ``r`` (M = ux + uy + |w| r), scale ``c``, power ``p``, the s
    warp about the split ``sk`` of strength ``beta`` (:func:`split_warp`) and ``g`` > 0 on
    the linear part of the spin share's denominator: sigma = w / (g (ux + uy) + |w|), which
    is w/g over (ux + uy + |w|/g) without dividing by g (:func:`map_factors`). Infinite
    components enter the ratios with weight 1 each, whatever g."""
    if math.isinf(ux) or math.isinf(uy) or math.isinf(w):
        ux = math.copysign(1.0, ux) if math.isinf(ux) else 0.0
        uy = math.copysign(1.0, uy) if math.isinf(uy) else 0.0
        w = math.copysign(1.0, w) if math.isinf(w) else 0.0
        infinite = True
    else:
        infinite = False
    # products by +-1 rather than branches: random signs mispredict half the time
    sign_x = -1.0 if ux < 0.0 else 1.0
    ux, uy, w = ux * sign_x, uy * sign_x, w * sign_x
    flip_y = -1.0 if uy < 0.0 else 1.0
    uy, w = uy * flip_y, w * flip_y
    sign_y = sign_x * flip_y
    lin = ux + uy
    m = lin + abs(w)
    if m == math.inf and not infinite:  # finite components whose sum overflows (~1.8e308):
        k = max(ux, uy, abs(w))  # the full-sliding limit of their ratios, as for infinities
        ux, uy, w = ux / k, uy / k, w / k
        lin = ux + uy
        m = lin + abs(w)
        infinite = True
    t = uy / lin if lin > 0.0 else 0.0
    den = m if infinite else lin * g + abs(w)
    sigma = w / den if m > 0.0 else 0.0
    s = 1.0 if infinite else split_warp(magnitude_axis(lin + abs(w) * r, c, p), sk, beta)
    return s, t, sigma, sign_x, sign_y


@numba.njit(cache=True)
def creep_from_coordinates(s: float, t: float, sigma: float, a_over_b: float, cmap):
    """Reduced creepages ``(ux, uy, uphi)`` (ux, uy >= 0) at creep-table coordinates (creep map
    ``cmap = (c, q, qm, p, sk, beta)``).

    Inverse of :func:`creep_coordinates` on the stored domain; ``s = 1`` gives the finite
    ``M = SLIDING_MAGNITUDE`` (full sliding, the ratios exact).
    """
    c, q, qm, p, sk, beta = cmap
    s = split_unwarp(s, sk, beta)
    if s >= 1.0:
        M = SLIDING_MAGNITUDE
    elif p == 1.0:
        M = c * s / (1.0 - s)
    else:
        M = c * math.expm1(-p * math.log1p(-s))
    a = abs(sigma)
    m = M / ((1.0 - a) + a * weight_ratio(a_over_b, q, qm))
    lin = m * (1.0 - a)
    return lin * (1.0 - t), lin * t, m * sigma / spin_weight(a_over_b, q)
