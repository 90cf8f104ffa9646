"""Interpolation in the packed table (`lookup.layout`): the inlined njit pieces every kernel uses.

* `locate`: the cell of a coordinate on an increasing axis (direct index on a uniform axis,
  else bisection), clamped and flagged outside.
* pose fields (`pose_locate`, `pose_blend`): trilinear in (ty_eff, roll, yaw), per slot, with
  the sheared ty_eff = ty + k roll (`lookup.format.POSE_SHEAR_ATTR`); the clearance (stored
  gap) quadratic along yaw (`_yaw_bend`), then less its minimum over the served slots. Where a
  slot's contact exists at some corners of a cell only (it folds away or appears inside the
  cell), its fields are continued onto the other corners (`tablegen.table.slots.
  continue_slots`) and the slot is valid where its interpolated fold margin is >= 0 (or, where
  no slot is valid, the slot of largest margin). Within `lookup.layout.FOLD_NEAR` grid steps
  of a fold, where a contact's position, angle and Hertz fields move like the square root of
  the distance to it, they are blended with the fold weights (`_fold_weights`: exact for
  linear + beta sqrt(margin)). Values of two slots are never mixed, so two
  physical contacts are never blended. At nodes: exact. The 8-corner blends run on explicit
  vectors (`lookup._intrinsics.blend_rows`).
* creep table (`creep_cell`, `creep_interp`): Catmull-Rom (cubic) along s and sigma, linear
  along ln(a/b) and t, after folding the query into the stored domain ux, uy >= 0 with the odd
  symmetry u -> -u (F -> -F) and the mirror (ux, uy, uphi) -> (ux, -uy, -uphi)
  (fx, fy, mz) -> (fx, -fy, -mz) (`lookup.similarity.creep_coordinates`). Exact at the nodes
  (to the int16 rounding of the block, `lookup.layout.creep_quantised`); reproduces functions
  quadratic in s (on each side of the s split, where a table has one: FASTSIM's spin kink),
  quadratic in sigma on each side of sigma = 0 (the stencil never crosses it: the forces have
  a kink there) and bilinear in (ln(a/b), t); continuous everywhere (C1 along s and sigma
  inside each part). Measured on FASTSIM's forces: |dF|/(mu N) p99 0.82 -> 0.42 %
  against quadrilinear on the same nodes (docs/FORMAT.md). `creep_record` and `creep_forces`:
  the same for a Hertzian contact (Kalker's c_ij at its a/b, reduced creepages, mu N scaling).
* Kalker's coefficients (`kalker_coefficients`): linear in ln(a/b) on the kalker/ nodes.
* out of range: coordinates are clamped to the axis and the query flagged; with
  ``nan_outside`` the pose outputs of a flagged query are NaN (and its slots invalid).

Right wheel (``right``): the table is read at (-ty, -roll, -yaw) and y_contact returned
negated (docs/CONVENTIONS.md). The functions assume clean input and are inlined into the
kernels of `lookup.points` and `lookup.pipelines`.
"""

import math

import numba

from lookup._intrinsics import blend_creep, blend_rows, int16_words, load, lowest_bit
from lookup.layout import (
    CELL_WORDS,
    CREEP_NOUT,
    CREEP_SIGMA_GHOSTS,
    FOLD_RESIDUAL,
    H_A,
    H_B,
    H_BEND,
    H_CELLS,
    H_F,
    H_FMAX,
    H_FQ,
    H_G,
    H_INVH_AB,
    H_INVH_ROLL,
    H_INVH_S,
    H_INVH_SIGMA,
    H_INVH_T,
    H_INVH_TY,
    H_INVH_YAW,
    H_KC,
    H_KINVH,
    H_KX0,
    H_LOG_AB,
    H_MBEND,
    H_NAB,
    H_NK,
    H_NROLL,
    H_NS,
    H_NSIGMA,
    H_NSLOT,
    H_NT,
    H_NTY,
    H_NYAW,
    H_QM,
    H_ROLL,
    H_S,
    H_SCALE,
    H_SHEAR,
    H_SIGMA,
    H_SPIN,
    H_SPOW,
    H_SSPLIT,
    H_SWARP,
    H_T,
    H_TY,
    H_TYHI,
    H_TYLO,
    H_YAW,
    K_C11,
    K_C22,
    K_C23,
    KALKER_RECORD,
    P_GAP,
    P_MARGIN,
    P_YC,
    RECORD_A,
    RECORD_B,
    s_ghosts,
)
from lookup.similarity import (
    creep_coordinates,
    hertz_weighted_creepages,
    map_factors,
    weighted_coordinates,
)

#: The creep table's header words a query needs (`creep_header`), a plain tuple: node counts
#: and offsets of ln(a/b), s, t, sigma, int16 index of F in `int16_words` (pk), scale c,
#: 1/steps (0: bisect), the creep map's spin exponent q, magnitude exponent qm and power p
#: (`lookup.similarity`), the s node at which the s axis splits (0: none), its s value and
#: the strength of the s warp about it. Its items by name (a namedtuple made creep_kernel
#: twice as slow):
CREEP_HEADER = ("nab", "ns", "nt", "nsig", "o_ab", "o_s", "o_t", "o_sig", "o_f", "scale",
                "h_ab", "h_s", "h_t", "h_sig", "spin", "qm", "pow", "split", "sk", "warp")
_HD_NAB, _HD_OAB, _HD_SCALE, _HD_SPIN, _HD_QM, _HD_POW, _HD_SK, _HD_WARP = (
    CREEP_HEADER.index(n) for n in ("nab", "o_ab", "scale", "spin", "qm", "pow", "sk", "warp"))


@numba.njit(cache=True, inline="always")
def locate(pk, off, n, inv_h, x):
    """Cell of ``x`` on the increasing axis ``pk[off:off + n]``: (i, t, outside) with
    x ~ axis[i] + t (axis[i+1] - axis[i]).

    ``x`` outside the axis is clamped (t in [0, 1]) and flagged; NaN gives t = NaN, flagged.
    ``inv_h`` > 0 declares the axis uniform with step 1/inv_h (direct index), else bisection.
    A length-one axis gives (0, 0, x != axis[0]).
    """
    if x != x:
        return 0, math.nan, True
    if n == 1:
        return 0, 0.0, x != pk[off]
    outside = False
    x0 = load(pk, off)
    xn = load(pk, off + n - 1)
    if x < x0:
        x = x0
        outside = True
    elif x > xn:
        x = xn
        outside = True
    if inv_h > 0.0:  # the cell may be off by one next to a node (rounding): t is then 1 or 0
        i = _cell_index((x - x0) * inv_h, n)  # to 1e-12, which keeps nodes exact
    else:
        i = _bisect(pk, off, n, x)
    a = load(pk, off + i)
    return i, (x - a) / (load(pk, off + i + 1) - a), outside


@numba.njit(cache=True, inline="always")
def _cell_index(u, n):
    """min(int(u), n - 2) for u >= 0, clamped in floating point first, so that no value of a
    table's axes (NaN, inf, a huge 1/step) makes an index outside [0, n - 2]: int() of a NaN
    or of an out-of-range float is undefined."""
    u = u if u >= 0.0 else 0.0  # and NaN
    u = u if u <= n - 2.0 else n - 2.0
    return int(u)


@numba.njit(cache=True, inline="always")
def _bisect(pk, off, n, x):
    """The cell of ``x`` on the increasing axis ``pk[off:off + n]`` by bisection: the largest
    i <= n - 2 with axis[i] <= x (0 if there is none, or for NaN)."""
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if load(pk, off + mid) <= x:
            lo = mid
        else:
            hi = mid
    return lo


@numba.njit(cache=True, inline="always")
def _locate_inner(pk, off, n, inv_h, x):
    """`locate` on a creep axis s, t or sigma (n >= 2 nodes) of a coordinate that cannot leave
    it: the format makes these axes span the coordinates' whole ranges [0, 1], [0, 1], [-1, 1]
    (to 1e-12, so t may leave [0, 1] by as much), hence no clamp and no flag (3 % off the
    creep lookup). Returns (i, t); NaN gives cell 0 and t = NaN. On a uniform axis t is the
    scaled coordinate's fraction, u - i (no division: it is within 1e-15 of 0 or 1 at a node,
    which the int16 nodes cannot tell)."""
    if inv_h > 0.0:
        u = (x - load(pk, off)) * inv_h
        i = _cell_index(u, n)
        return i, u - i
    i = _bisect(pk, off, n, x)
    a = load(pk, off + i)
    return i, (x - a) / (load(pk, off + i + 1) - a)


@numba.njit(cache=True, inline="always")
def creep_header(pk):
    """The creep table's header words a query needs, `CREEP_HEADER`, as plain scalars (read
    once per batch)."""
    return (int(pk[H_NAB]), int(pk[H_NS]), int(pk[H_NT]), int(pk[H_NSIGMA]),
            int(pk[H_LOG_AB]), int(pk[H_S]), int(pk[H_T]), int(pk[H_SIGMA]), 4 * int(pk[H_F]),
            pk[H_SCALE], pk[H_INVH_AB], pk[H_INVH_S], pk[H_INVH_T], pk[H_INVH_SIGMA],
            pk[H_SPIN], pk[H_QM], pk[H_SPOW], int(pk[H_SSPLIT]),
            pk[H_SSPLIT] / max(pk[H_NS] - 1.0, 1.0), pk[H_SWARP])


@numba.njit(cache=True, inline="always")
def _creep_ratio(pk, hd, lab, a_over_b):
    """``lab`` = ln(a_over_b) of a creep query clamped to the table and the a/b it stands for:
    (lab, a_over_b, outside); ``outside`` also when a/b is NaN."""
    nab, oab = hd[_HD_NAB], hd[_HD_OAB]
    lo = load(pk, oab)
    hi = load(pk, oab + nab - 1)
    if lab < lo or lab > hi:
        lab = min(max(lab, lo), hi)
        return lab, math.exp(lab), True
    return lab, a_over_b, lab != lab


@numba.njit(cache=True, inline="always")
def _creep_locate(pk, hd, lab, s, t, sigma):
    """Creep cell of table coordinates: (p, t0, t1, t2, t3) with ``p`` the index in
    `int16_words` (pk) of the first of the 16 rows the query reads: node i0 of ln(a/b), i2 of
    t, the stencil's first node i1 - 1 of s and i3 - 1 of the sigma half holding the cell (the
    extended block, `lookup.layout.creep_extended`: in it sigma node i of the lower half is
    i + 1, of the upper half i + 4; s node i is i + 1, or with a split at node j, i + 1 in
    the part below j and i + 4 above it)."""
    nab, ns, nt, nsig, oab, o_s, o_t, o_sig, o_f, c, h0, h1, h2, h3, _, _, _, split, _, _ = hd
    i0, t0, _ = locate(pk, oab, nab, h0, lab)
    i1, t1 = _locate_inner(pk, o_s, ns, h1, s)
    i2, t2 = _locate_inner(pk, o_t, nt, h2, t)
    i3, t3 = _locate_inner(pk, o_sig, nsig, h3, sigma)
    i3 += 3 if 2 * i3 >= nsig - 1 else 0  # the upper half, 3 ghosts further on
    i1 += 3 if split > 0 and i1 >= split else 0  # above the s split, 3 ghosts further on
    row = ((i0 * nt + i2) * (ns + s_ghosts(split)) + i1) * (nsig + CREEP_SIGMA_GHOSTS) + i3
    return o_f + row * CREEP_NOUT, t0, t1, t2, t3


@numba.njit(cache=True, inline="always")
def creep_cell(pk, hd, a_over_b, ux, uy, uphi):
    """Cell of one creep query: (p, t0, t1, t2, t3, sign_x, sign_y, outside).

    ``hd`` is `creep_header`. Folds the query into the stored box
    (`lookup.similarity.creep_coordinates`) and locates it on the four axes; ``p`` is the flat
    index of the cell's first row in `int16_words` (pk). ``outside`` is True when ln(a/b)
    left the table (clamped: the whole query is then the edge's, spin weighting included) or
    a/b is NaN.
    """
    lab, ab, outside = _creep_ratio(pk, hd, math.log(a_over_b), a_over_b)
    s, t, sigma, sign_x, sign_y = creep_coordinates(
        ux, uy, uphi, ab, (hd[_HD_SCALE], hd[_HD_SPIN], hd[_HD_QM], hd[_HD_POW], hd[_HD_SK],
                           hd[_HD_WARP]))
    p, t0, t1, t2, t3 = _creep_locate(pk, hd, lab, s, t, sigma)
    return p, t0, t1, t2, t3, sign_x, sign_y, outside


@numba.njit(cache=True, inline="always")
def creep_cell_weighted(pk, hd, lab, a_over_b, ux, uy, w):
    """`creep_cell` of reduced creepages with the spin weighted by sqrt(a/b), w = uphi
    sqrt(a/b) (`lookup.similarity.hertz_weighted_creepages`), ``lab`` = ln(a_over_b); outside
    the a/b range the weight is the edge's, as in `creep_cell`."""
    lab, ab, outside = _creep_ratio(pk, hd, lab, a_over_b)
    if outside:
        w *= math.sqrt(ab / a_over_b)
    e, r, g = map_factors(ab, hd[_HD_SPIN], hd[_HD_QM])
    s, t, sigma, sign_x, sign_y = weighted_coordinates(ux, uy, w * e, r, hd[_HD_SCALE],
                                                       hd[_HD_POW], hd[_HD_SK], hd[_HD_WARP], g)
    p, t0, t1, t2, t3 = _creep_locate(pk, hd, lab, s, t, sigma)
    return p, t0, t1, t2, t3, sign_x, sign_y, outside


@numba.njit(cache=True, inline="always")
def creep_strides(pk):
    """Strides (int16 values) of the extended creep block along ln(a/b) (0 for a one-node
    ln(a/b)), t and s."""
    d2 = CREEP_NOUT * (int(pk[H_NSIGMA]) + CREEP_SIGMA_GHOSTS)
    d1 = d2 * (int(pk[H_NS]) + s_ghosts(int(pk[H_SSPLIT])))
    d0 = d1 * int(pk[H_NT]) if pk[H_NAB] > 1.0 else 0
    return d0, d1, d2


@numba.njit(cache=True, inline="always")
def catmull_rom(t):
    """Weights of the 4 nodes i - 1 .. i + 2 of Catmull-Rom at fraction ``t`` of cell i: the
    cubic Hermite interpolant with central-difference slopes (exact for quadratics on a uniform
    axis; (0, 1, 0, 0) at t = 0, (0, 0, 1, 0) at t = 1)."""
    t2 = t * t
    t3 = t2 * t
    return (0.5 * (2.0 * t2 - t - t3), 0.5 * (3.0 * t3 - 5.0 * t2) + 1.0,
            0.5 * (t + 4.0 * t2 - 3.0 * t3), 0.5 * (t3 - t2))


@numba.njit(cache=True, inline="always")
def creep_interp(pk, d0, d1, d2, p, t0, t1, t2, t3):
    """The creep interpolant in the cell at int16 index ``p`` (`_creep_locate`): (fx, fy, mz).

    Linear in ln(a/b) (fraction t0) and t (t2), Catmull-Rom (`catmull_rom`) in s (t1) and
    sigma (t3): 16 rows of 4 sigma nodes, the row (ln(a/b), t, s) weights times the sigma
    combination (`lookup._intrinsics.blend_creep`), times the outputs' int16 scales. Exact at
    the nodes: the weights are then 0 and 1. Where the cubic overshoots the nodes' largest
    |(fx, fy)| (header word H_FMAX: 1 for a Coulomb creep law, |F| <= mu N) it is scaled back
    to it: full sliding is the bound of the force, not a node value a stencil may pass.
    """
    u0 = 1.0 - t0
    u2 = 1.0 - t2
    fx, fy, mz = blend_creep(int16_words(pk), p, d0, d1, d2,
                             (u0 * u2, t0 * u2, u0 * t2, t0 * t2), catmull_rom(t1), catmull_rom(t3))
    fx *= pk[H_FQ]
    fy *= pk[H_FQ + 1]
    top = pk[H_FMAX]
    f2 = fx * fx + fy * fy
    if f2 > top * top:
        k = top / math.sqrt(f2)
        fx *= k
        fy *= k
    return fx, fy, mz * pk[H_FQ + 2]


@numba.njit(cache=True, inline="always")
def kalker_coefficients(pk, lab):
    """Kalker's (c11, c22, c23) (-) at ``lab`` = ln(a/b): linear in the table's kalker/ nodes,
    clamped to its end nodes (which the forces never reach: the group spans every contact of
    the pose table, and an interpolated a1/b1 lies between its corners' values)."""
    u = (lab - pk[H_KX0]) * pk[H_KINVH]
    n = int(pk[H_NK])
    if not u > 0.0:  # and NaN
        u = 0.0
    i = _cell_index(u, n)
    t = min(u - i, 1.0)
    o = int(pk[H_KC]) + KALKER_RECORD * i
    c11 = load(pk, o + K_C11)
    c22 = load(pk, o + K_C22)
    c23 = load(pk, o + K_C23)
    o += KALKER_RECORD  # the next node
    return (c11 + t * (load(pk, o + K_C11) - c11), c22 + t * (load(pk, o + K_C22) - c22),
            c23 + t * (load(pk, o + K_C23) - c23))


@numba.njit(cache=True, inline="always")
def creep_record(pk, N, a, b, xi, eta, phi, mu, side):
    """Creep record of a contact with load N > 0 (N) and semi-axes a, b (m):
    (p, t0, t1, t2, t3, fx_scale, fy_scale, mz_scale, outside), the flat creep cell and
    fractions of the reduced creepages, and the factors taking the table's (fx, fy, mz) to
    Fx, Fy, Mz (signs of the fold and the side, mu N, sqrt(ab)); fx_scale = 0 without
    friction. Kalker's c_ij: `kalker_coefficients` at a/b."""
    if not mu > 0.0:
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
    ab = a / b
    lab = math.log(ab)
    c11, c22, c23 = kalker_coefficients(pk, lab)
    ux, uy, w = hertz_weighted_creepages(a, b, N, mu, pk[H_G], c11, c22, c23, xi, side * eta,
                                        side * phi)
    p, t0, t1, t2, t3, sx, sy, co = creep_cell_weighted(pk, creep_header(pk), lab, ab, ux,
                                                        uy, w)
    muN = mu * N
    fys = side * sy * muN
    return p, t0, t1, t2, t3, sx * muN, fys, fys * math.sqrt(a * b), co


@numba.njit(cache=True, inline="always")
def creep_forces(pk, d0, d1, d2, p, t0, t1, t2, t3, fxs, fys, mzs):
    """(Fx, Fy (N), Mz (N m)) of a contact, in its contact frame, from its creep record
    (`creep_record`)."""
    if fxs == 0.0:
        return 0.0, 0.0, 0.0
    fx, fy, mz = creep_interp(pk, d0, d1, d2, p, t0, t1, t2, t3)
    return fxs * fx, fys * fy, mzs * mz


@numba.njit(cache=True, inline="always")
def pose_locate(pk, ty, roll, yaw, right):
    """Cell of a pose: (i0, i1, i2, t0, t1, t2, outside, c) with ``c`` the flat cell index.

    The first axis is ty_eff = ty + k roll (`lookup.layout.H_SHEAR`): ty is clamped to the
    range the table serves (`H_TYLO`, `H_TYHI`) and roll to its axis first, so that a clamped
    pose is the nearest one of the box, whose ty_eff the axis holds."""
    if right:
        ty, roll, yaw = -ty, -roll, -yaw
    nty = int(pk[H_NTY])
    nroll = int(pk[H_NROLL])
    nyaw = int(pk[H_NYAW])
    lo = pk[H_TYLO]
    hi = pk[H_TYHI]
    oy = not (ty >= lo and ty <= hi)  # and NaN, which stays NaN below
    ty = lo if ty < lo else (hi if ty > hi else ty)
    ro = int(pk[H_ROLL])
    first = load(pk, ro)
    last = load(pk, ro + nroll - 1)
    r = first if roll < first else (last if roll > last else roll)  # (NaN stays NaN)
    i1, t1, o1 = locate(pk, ro, nroll, pk[H_INVH_ROLL], r)
    o1 = o1 or r != roll
    i0, t0, o0 = locate(pk, int(pk[H_TY]), nty, pk[H_INVH_TY], ty + pk[H_SHEAR] * r)
    i2, t2, o2 = locate(pk, int(pk[H_YAW]), nyaw, pk[H_INVH_YAW], yaw)
    c = (i0 * max(nroll - 1, 1) + i1) * max(nyaw - 1, 1) + i2
    return i0, i1, i2, t0, t1, t2, oy or o0 or o1 or o2, c


@numba.njit(cache=True, inline="always")
def cell_mask(pk, c, word):
    """Word ``word`` of the masks of flat pose cell ``c`` (0: the slots with a contact at one of
    its corners, 1: those without one at all 8), restricted to the table's nslot slots (a
    crafted mask cannot send a kernel to a slot that is not there)."""
    v = load(pk, int(pk[H_CELLS]) + CELL_WORDS * c + word)
    v = v if v >= 0.0 and v < 4.5e15 else 0.0  # a mask, whatever the block holds (and NaN)
    return int(v) & ((1 << int(pk[H_NSLOT])) - 1)


@numba.njit(cache=True, inline="always")
def pose_steps(pk, i0, i1, i2):
    """Flat node index of corner (i0, i1, i2) and the steps to its +ty, +roll, +yaw neighbours
    (0 along a length-one axis), in units of nodes (a node holds nslot slots)."""
    nroll = int(pk[H_NROLL])
    nyaw = int(pk[H_NYAW])
    s2 = 1 if nyaw > 1 else 0
    s1 = nyaw if nroll > 1 else 0
    s0 = nroll * nyaw if int(pk[H_NTY]) > 1 else 0
    return (i0 * nroll + i1) * nyaw + i2, s0, s1, s2


@numba.njit(cache=True, inline="always")
def _corner_weights(node, s0, s1, s2, t0, t1, t2):
    """Trilinear weights of the 8 corners and their node indices."""
    u0 = 1.0 - t0
    u1 = 1.0 - t1
    u2 = 1.0 - t2
    j = (node, node + s0, node + s1, node + s0 + s1,
         node + s2, node + s0 + s2, node + s1 + s2, node + s0 + s1 + s2)
    w = (u0 * u1 * u2, t0 * u1 * u2, u0 * t1 * u2, t0 * t1 * u2,
         u0 * u1 * t2, t0 * u1 * t2, u0 * t1 * t2, t0 * t1 * t2)
    return w, j


@numba.njit(cache=True, inline="always")
def _fold_weights(pk, s, w, j, t2):
    """Slot ``s``'s fold margin mu (grid steps) interpolated at the corners ``j`` with the
    trilinear weights ``w`` plus its parabola along yaw (`_yaw_bend` of the margin bends;
    ``t2`` the yaw fraction) (the contact exists where it is >= 0), and the fold weights of its
    fields: ``w`` plus (rho_q - sum w rho) r / |r|^2, where rho = sqrt(max(mu, 0)) at the
    corners and rho_q at the query, and r is the residual of the corners' rho from its
    least-squares linear fit over the cell. They reproduce, like ``w``, every function linear
    in the pose, and also sqrt(max(mu, 0)) where mu is linear: the shape of a contact's
    position, angle and Hertz fields next to its fold, which folds at mu = 0 like
    (distance)^(1/2) (`tablegen.table.slots.fold_seeds` continues them onto the corners beyond
    the fold accordingly). ``w`` itself where rho is linear over the cell (|r|^2 < 1e-6)."""
    step = int(pk[H_NSLOT]) * RECORD_B
    o = int(pk[H_B]) + s * RECORD_B + (P_MARGIN - RECORD_A)
    m0 = load(pk, o + j[0] * step)
    m1 = load(pk, o + j[1] * step)
    m2 = load(pk, o + j[2] * step)
    m3 = load(pk, o + j[3] * step)
    m4 = load(pk, o + j[4] * step)
    m5 = load(pk, o + j[5] * step)
    m6 = load(pk, o + j[6] * step)
    m7 = load(pk, o + j[7] * step)
    mu = ((((w[0] * m0 + w[1] * m1) + (w[2] * m2 + w[3] * m3))
           + ((w[4] * m4 + w[5] * m5) + (w[6] * m6 + w[7] * m7)))
          + _yaw_bend(pk, int(pk[H_MBEND]), s, w, j, t2))
    r0 = math.sqrt(max(m0, 0.0))
    r1 = math.sqrt(max(m1, 0.0))
    r2 = math.sqrt(max(m2, 0.0))
    r3 = math.sqrt(max(m3, 0.0))
    r4 = math.sqrt(max(m4, 0.0))
    r5 = math.sqrt(max(m5, 0.0))
    r6 = math.sqrt(max(m6, 0.0))
    r7 = math.sqrt(max(m7, 0.0))
    # the linear fit over the cube's corners (corner c at bits (c & 1, c & 2, c & 4) along
    # ty_eff, roll, yaw): the mean and the mean differences of opposite faces
    mean = 0.125 * (((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7)))
    g0 = 0.125 * (((r1 - r0) + (r3 - r2)) + ((r5 - r4) + (r7 - r6)))
    g1 = 0.125 * (((r2 - r0) + (r3 - r1)) + ((r6 - r4) + (r7 - r5)))
    g2 = 0.125 * (((r4 - r0) + (r5 - r1)) + ((r6 - r2) + (r7 - r3)))
    e0 = r0 - (mean - g0 - g1 - g2)
    e1 = r1 - (mean + g0 - g1 - g2)
    e2 = r2 - (mean - g0 + g1 - g2)
    e3 = r3 - (mean + g0 + g1 - g2)
    e4 = r4 - (mean - g0 - g1 + g2)
    e5 = r5 - (mean + g0 - g1 + g2)
    e6 = r6 - (mean - g0 + g1 + g2)
    e7 = r7 - (mean + g0 + g1 + g2)
    ee = (((e0 * e0 + e1 * e1) + (e2 * e2 + e3 * e3))
          + ((e4 * e4 + e5 * e5) + (e6 * e6 + e7 * e7)))
    if not ee >= FOLD_RESIDUAL:  # and NaN
        return w, mu
    blend = (((w[0] * r0 + w[1] * r1) + (w[2] * r2 + w[3] * r3))
             + ((w[4] * r4 + w[5] * r5) + (w[6] * r6 + w[7] * r7)))
    k = (math.sqrt(max(mu, 0.0)) - blend) / ee
    return (w[0] + k * e0, w[1] + k * e1, w[2] + k * e2, w[3] + k * e3,
            w[4] + k * e4, w[5] + k * e5, w[6] + k * e6, w[7] + k * e7), mu


@numba.njit(cache=True, inline="always")
def _corner_sum(pk, o, step, w, j):
    """sum over the 8 corners of w pk[o + j step] (one field of one slot)."""
    return (((w[0] * load(pk, o + j[0] * step) + w[1] * load(pk, o + j[1] * step))
             + (w[2] * load(pk, o + j[2] * step) + w[3] * load(pk, o + j[3] * step)))
            + ((w[4] * load(pk, o + j[4] * step) + w[5] * load(pk, o + j[5] * step))
               + (w[6] * load(pk, o + j[6] * step) + w[7] * load(pk, o + j[7] * step))))


@numba.njit(cache=True, inline="always")
def _slot_values(pk, s, w, j, nf, right, out):
    """The first ``nf`` fields of slot ``s``: sum of w P over the corners into out[s], from
    record block A and, when ``nf`` > RECORD_A, block B."""
    nslot = int(pk[H_NSLOT])
    _blend_block(pk, int(pk[H_A]) + s * RECORD_A, nslot * RECORD_A, j, w, 1.0, out, s, 0,
                 min(nf, RECORD_A))
    if nf > RECORD_A:
        _blend_block(pk, int(pk[H_B]) + s * RECORD_B, nslot * RECORD_B, j, w, 1.0, out, s,
                     RECORD_A, nf - RECORD_A)
    if right:
        out[s, P_YC] = -out[s, P_YC]


@numba.njit(cache=True, inline="always")
def _fold_values(pk, s, w, ws, m, j, nf, right, out):
    """`_slot_values` of a slot next to its fold: the fields with the fold weights ``ws``
    (`_fold_weights`), but the clearance, smooth through the fold, with the trilinear ``w``,
    and the margin ``m`` itself."""
    _slot_values(pk, s, ws, j, nf, right, out)
    nslot = int(pk[H_NSLOT])
    out[s, P_GAP] = _corner_sum(pk, int(pk[H_A]) + s * RECORD_A + P_GAP, nslot * RECORD_A, w, j)
    if nf > P_MARGIN:
        out[s, P_MARGIN] = m


@numba.njit(cache=True, inline="always")
def _blend_block(pk, o, step, n, w, scale, out, s, col, nf):
    """`lookup._intrinsics.blend_rows` of the records pk[o + n[c] step] of the 8 corner nodes
    ``n`` into out[s, col:col + nf]."""
    blend_rows(pk, (o + n[0] * step, o + n[1] * step, o + n[2] * step, o + n[3] * step,
                    o + n[4] * step, o + n[5] * step, o + n[6] * step, o + n[7] * step),
               w, scale, out, s, col, nf)


@numba.njit(cache=True, inline="always")
def _yaw_bend(pk, block, s, w, j, t2):
    """The parabola along yaw of a field of slot ``s`` (the clearance: ``block`` = pk[H_BEND];
    the fold margin: pk[H_MBEND]), to add to its trilinear value: -t2 (1 - t2)/2 times the
    yaw second difference of the cell (`lookup.layout.yaw_bends`, held at its 4 lower-yaw
    corners), blended over the (ty_eff, roll) corners; 0 at the nodes (continuous)."""
    nslot = int(pk[H_NSLOT])
    o = block + s
    bend = (((w[0] + w[4]) * load(pk, o + j[0] * nslot)
             + (w[1] + w[5]) * load(pk, o + j[1] * nslot))
            + ((w[2] + w[6]) * load(pk, o + j[2] * nslot)
               + (w[3] + w[7]) * load(pk, o + j[3] * nslot)))
    return -0.5 * t2 * (1.0 - t2) * bend


@numba.njit(cache=True, inline="always")
def _gaps_above_first_touch(bits, out):
    """The valid slots' (``bits``) stored clearances -> gaps above the pose's first touch:
    minus their minimum. The nodes hold gap - dz, smooth through a contact jump, where the gap
    itself has a kink (its reference, the lowest contact, changes): interpolated, the kink cost
    tens of um of gap, and the loads shared by a tread and a flange contact erred by 5 %."""
    lowest = math.inf
    rest = bits
    while rest:
        s = lowest_bit(rest)
        rest &= rest - 1
        lowest = min(lowest, out[s, P_GAP])
    rest = bits
    while rest:
        s = lowest_bit(rest)
        rest &= rest - 1
        out[s, P_GAP] -= lowest


@numba.njit(cache=True, inline="always")
def pose_blend(pk, located, right, nan_outside, nf, fill, out, valid):
    """`geometry_point` for the first ``nf`` fields of the pose ``located`` by `pose_locate`;
    the rows of invalid slots are set to NaN when ``fill``, else left as they are (the forces
    path reads valid rows only). Returns (outside, the bit mask of the valid slots).

    The slot loops walk the set bits of a mask (`lookup._intrinsics.lowest_bit`): a test per
    slot is a branch that mispredicts on random poses."""
    i0, i1, i2, t0, t1, t2, outside, c = located
    node, s0, s1, s2 = pose_steps(pk, i0, i1, i2)
    todo = 0 if outside and nan_outside else cell_mask(pk, c, 0)  # slots with a contact here
    partial = cell_mask(pk, c, 1) & todo if todo else 0  # ... not at every corner
    w, j = _corner_weights(node, s0, s1, s2, t0, t1, t2)
    bits = 0
    best = -1
    best_m = -math.inf
    while todo:
        s = lowest_bit(todo)
        todo &= todo - 1
        if (partial >> s) & 1:
            ws, m = _fold_weights(pk, s, w, j, t2)
            if not m >= 0.0:  # the contact folds away (or appears) inside the cell, not here
                if m > best_m:
                    best_m = m
                    best = s
                continue
            bits |= 1 << s
            _fold_values(pk, s, w, ws, m, j, nf, right, out)
            continue
        bits |= 1 << s
        _slot_values(pk, s, w, j, nf, right, out)
    if bits == 0 and best >= 0:  # no contact holds here: the one closest to holding
        bits = 1 << best
        ws, m = _fold_weights(pk, best, w, j, t2)
        _fold_values(pk, best, w, ws, m, j, nf, right, out)
    rest = bits
    while rest:
        s = lowest_bit(rest)
        rest &= rest - 1
        out[s, P_GAP] += _yaw_bend(pk, int(pk[H_BEND]), s, w, j, t2)
    _gaps_above_first_touch(bits, out)
    nslot = out.shape[0]
    if fill:
        rest = ((1 << nslot) - 1) & ~bits
        while rest:
            s = lowest_bit(rest)
            rest &= rest - 1
            for f in range(nf):
                out[s, f] = math.nan
    for s in range(nslot):
        valid[s] = (bits >> s) & 1 != 0
    return outside, bits
