"""Contact physics of the runtime, shared with the direct path (`tablegen.mechanics.direct`):
load sharing between simultaneous contacts, Hertz scaling, the track-frame resultant. SI units
throughout.

* `share_load`: the multi-Hertzian rule. Contacts k (slots) with gaps gap_k (m) and Hertz
  stiffnesses k_k (N/m^1.5) share a total normal load N (N) through one common approach delta
  (m): N_k = k_k max(delta - gap_k, 0)^1.5, sum_k N_k = N.
* `hertz_contact`: a contact of the table's per-unit-load Hertz constants at penetration
  pen = delta - gap (m): N = k pen^1.5 (N), a = a1 N^(1/3), b = b1 N^(1/3) (m),
  p0 = 3 N / (2 pi a b) (Pa); `sole_hertz` the same for a contact carrying a known N alone.
* `track_forces`: a contact's lateral force Fy and normal load N (N, contact frame, rail on
  wheel) in the track frame: left (Fy_track, Fz_track) = Fy (cos g, sin g) + N (-sin g, cos g),
  right Fy (cos g, -sin g) + N (sin g, cos g) (docs/CONVENTIONS.md), g the contact angle (rad).
* `resultant`: the sum of a pose's contacts (the per-pose outputs `RESULTANT_FIELDS`).

All are numba ``njit`` (inlined: callable from a user's own ``@njit`` code, and from Python);
they do not validate input. The rest (`common_approach`, `slot_contact`, `is_sole`,
`write_contact`, `invalid_rows`) are the helpers of the forces kernels (`lookup.points`,
`lookup.pipelines`) on their per-slot rows: ``geo`` (nslot, NFIELD) pose fields (columns
`lookup.layout.P_*`), ``out`` (nslot, NFORCE) outputs (columns `lookup.layout.O_*`).
"""

import math

import numba

from lookup._intrinsics import lowest_bit
from lookup.inline_math import cbrt, sincos
from lookup.layout import (
    NFORCE,
    O_A,
    O_B,
    O_FX,
    O_FY,
    O_GAMMA,
    O_N,
    O_P0,
    O_PEN,
    O_XC,
    O_YC,
    O_ZC,
    P_A1,
    P_B1,
    P_GAMMA,
    P_GAP,
    P_K,
    P_XC,
    P_YC,
    P_ZC,
    R_APPROACH,
    R_FX,
    R_FY,
    R_FZ,
    R_NTOTAL,
)

__all__ = ["hertz_contact", "resultant", "share_load", "sole_hertz", "track_forces"]

_NEWTON_MAXITER = 100


@numba.njit(cache=True, inline="always")
def share_load(gap, k, loaded, N):
    """Common approach delta (m) with sum_k k_k max(delta - gap_k, 0)^1.5 = N (multi-Hertz).

    ``gap`` (m) and ``k`` (N/m^1.5) per slot, ``loaded`` selects the candidate slots, ``N`` > 0
    total normal load (N). One candidate: the closed form. Several: Newton on
    phi(delta) = F(delta)^(2/3) - N^(2/3), F the sum. phi is the 1.5-norm of the vector
    (k_k^(2/3) max(delta - gap_k, 0)), so it is convex, increasing and exactly linear while
    the set of loaded contacts does not change: Newton started above the root (the lowest
    contact carrying N alone) decreases monotonically onto it in 2-4 steps, where Newton on F
    itself took 5-9; a bracket [lo, hi] guards every step. NaN when no slot is a candidate.
    """
    lo = math.inf
    kmin = 0.0
    ncand = 0
    for s in range(gap.shape[0]):  # selects, not branches (they would mispredict)
        on = loaded[s]
        ncand += on
        g = gap[s] if on else math.inf
        kmin = k[s] if g < lo else kmin
        lo = min(g, lo)
    if lo == math.inf:
        return math.nan
    hi = lo + cbrt(N / kmin) ** 2
    if ncand == 1:  # one contact: the closed form
        return hi
    g0 = lo
    m = cbrt(N)
    d = hi
    for _ in range(_NEWTON_MAXITER):
        F = 0.0
        dF = 0.0
        for s in range(gap.shape[0]):
            if loaded[s] and d > gap[s]:
                pen = d - gap[s]
                sq = math.sqrt(pen)
                F += k[s] * pen * sq
                dF += 1.5 * k[s] * sq
        if F > N:
            hi = d
        elif F < N:
            lo = d
        else:
            return d
        c = cbrt(F)  # phi = c^2 - m^2 = (c + m) (F - N) / (c^2 + c m + m^2): no cancellation
        phi = (c + m) * (F - N) / (c * c + c * m + m * m)
        dn = d - 1.5 * phi * c / dF  # phi / phi', phi' = (2/3) dF / c
        # quadratic convergence: the error after a step below 1e-8 (hi - lo) is far below
        # rounding; steps of a few ulp of the penetration are rounding noise at the root
        if abs(dn - d) <= 1e-8 * (hi - lo) + 4e-15 * (d - g0) + 4e-16 * abs(d):
            return dn
        if not (lo < dn < hi):
            dn = 0.5 * (lo + hi)
        d = dn
    return d


@numba.njit(cache=True, inline="always")
def common_approach(geo, valid, load, load_is_approach):
    """Common approach delta (m): ``load`` itself when ``load_is_approach``, else shared from
    the total normal load ``load`` (N) by `share_load`, or the lowest gap when ``load`` is 0."""
    if load_is_approach:
        return load
    if load > 0.0:
        return share_load(geo[:, P_GAP], geo[:, P_K], valid, load)
    delta = math.inf
    for s in range(geo.shape[0]):
        if valid[s] and geo[s, P_GAP] < delta:
            delta = geo[s, P_GAP]
    return math.nan if delta == math.inf else delta


@numba.njit(cache=True, inline="always")
def hertz_contact(k, a1, b1, pen):
    """Hertz contact (N (N), a, b (m), p0 (Pa)) of stiffness ``k`` (N/m^1.5) and semi-axes per
    unit load^(1/3) ``a1``, ``b1`` (m/N^(1/3)) at penetration ``pen`` (m): N = k pen^1.5,
    a = a1 N^(1/3), b = b1 N^(1/3), p0 = 3 N / (2 pi a b); all zero when ``pen`` <= 0."""
    N = k * pen * math.sqrt(pen) if pen > 0.0 else 0.0
    a = 0.0
    b = 0.0
    p0 = 0.0
    if N > 0.0:
        c = cbrt(N)
        a = a1 * c
        b = b1 * c
        p0 = 1.5 * N / (math.pi * a * b)
    return N, a, b, p0


@numba.njit(cache=True, inline="always")
def sole_hertz(N, cbrt_N, a1, b1):
    """(a, b (m), p0 (Pa)) of `hertz_contact` for a contact that carries a known load ``N`` > 0
    (N) alone, ``cbrt_N`` = N^(1/3) (computed by the caller off the critical path)."""
    a = a1 * cbrt_N
    b = b1 * cbrt_N
    return a, b, 1.5 * N / (math.pi * a * b)


@numba.njit(cache=True, inline="always")
def slot_contact(geo, s, delta, sole, N, cbrt_N):
    """Normal contact of valid slot ``s`` at the common approach ``delta`` (m): (N (N), a, b
    (m), p0 (Pa), penetration (m)); N = a = b = p0 = 0 where the slot is not in contact. When
    ``sole`` (`is_sole`: the slot is the pose's one valid slot and carries the total load
    ``N`` > 0), `sole_hertz` with N_k = N exactly (what k (delta - gap)^1.5 gives to
    rounding) and the caller's ``cbrt_N``, else `hertz_contact`."""
    if sole:  # (the penetration read after the branch: computed before it, forces +4 %)
        a, b, p0 = sole_hertz(N, cbrt_N, geo[s, P_A1], geo[s, P_B1])
        return N, a, b, p0, delta - geo[s, P_GAP]
    pen = delta - geo[s, P_GAP]
    Nk, a, b, p0 = hertz_contact(geo[s, P_K], geo[s, P_A1], geo[s, P_B1], pen)
    return Nk, a, b, p0, pen


@numba.njit(cache=True, inline="always")
def is_sole(bits, load, load_is_approach):
    """True when the pose's total load ``load`` > 0 goes to its one valid slot (``bits`` has
    one bit set)."""
    return not load_is_approach and load > 0.0 and bits != 0 and (bits & (bits - 1)) == 0


@numba.njit(cache=True, inline="always")
def write_contact(out, s, geo, N, a, b, p0, pen):
    """The normal-contact columns of slot ``s`` (all but Fx, Fy, Mz) into ``out[s]``."""
    out[s, O_N] = N
    out[s, O_A] = a
    out[s, O_B] = b
    out[s, O_P0] = p0
    out[s, O_GAMMA] = geo[s, P_GAMMA]
    out[s, O_PEN] = pen
    out[s, O_XC] = geo[s, P_XC]
    out[s, O_YC] = geo[s, P_YC]
    out[s, O_ZC] = geo[s, P_ZC]


@numba.njit(cache=True, inline="always")
def invalid_rows(out, bits, creep_outside):
    """The per-contact output rows of the slots not in ``bits`` set to NaN (no contact there),
    their ``creep_outside`` False (slot by slot: a clearing loop over all slots became a
    memset call)."""
    rest = ((1 << out.shape[0]) - 1) & ~bits
    while rest:
        s = lowest_bit(rest)
        rest &= rest - 1
        creep_outside[s] = False
        for j in range(NFORCE):
            out[s, j] = math.nan


@numba.njit(cache=True, inline="always")
def track_forces(Fy, N, gamma, right):
    """(Fy_track, Fz_track) (N) of a contact with lateral force ``Fy`` and normal load ``N``
    (N, rail on wheel, contact frame) at contact angle ``gamma`` (rad): left
    Fy (cos g, sin g) + N (-sin g, cos g), right (``right``) Fy (cos g, -sin g) + N (sin g,
    cos g). Fx_track is the contact's Fx."""
    side = -1.0 if right else 1.0
    sg, cg = sincos(gamma)
    return Fy * cg - side * N * sg, side * Fy * sg + N * cg


@numba.njit(cache=True, inline="always")
def resultant(out, bits, right, delta, res):
    """Sum of the valid contacts (mask ``bits``: bit s for row s) of ``out`` (nslot, NFORCE)
    into ``res`` (NRESULTANT,): Fx, Fy, Fz of the rail on the wheel in the track frame (N,
    `track_forces`), total N (N), and the approach ``delta`` (m); NaN but the approach when no
    slot is valid."""
    FX = 0.0
    FY = 0.0
    FZ = 0.0
    NT = 0.0
    b = bits
    while b:
        s = lowest_bit(b)
        b &= b - 1
        N = out[s, O_N]
        fy, fz = track_forces(out[s, O_FY], N, out[s, O_GAMMA], right)
        FX += out[s, O_FX]
        FY += fy
        FZ += fz
        NT += N
    if bits == 0:
        FX = FY = FZ = NT = math.nan
    res[R_FX] = FX
    res[R_FY] = FY
    res[R_FZ] = FZ
    res[R_NTOTAL] = NT
    res[R_APPROACH] = delta
