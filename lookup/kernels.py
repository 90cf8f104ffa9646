"""Numba kernels of the runtime: plain functions on one packed array (``@njit(cache=True)``).

They take the table as one C-contiguous float64 array, ``pk = Table.kernel_args()`` (built by
`pack`): a header of `HEADER` words, then the pose axes, the pose records (in two blocks), the
per-cell slot masks, the creep axes and the creep forces. One array and not a
tuple of arrays: numba increments and decrements (atomically) the reference count of every
array an inlined kernel takes out of a tuple, which cost more than the interpolation itself (with
`lookup.intrinsics.borrow`, creep lookup 106 -> 65 ns per random query); and the same block
serves the C ABI (`lookup.cabi`). Layout (offsets in the header):

    pose axes ty, roll, yaw         (m, rad, rad), strictly increasing
    pose records A [ty, roll, yaw, slot, 8]     the first 8 `lookup.format.POSE_FIELD_NAMES`
                                    (those forces read: one 64-byte line), k_hertz = 0 where
                                    the slot holds no contact (its valid flag)
    pose records B [ty, roll, yaw, slot, 12]    the other 11 fields and a zero word
    cell masks  [cty, croll, cyaw]              bit s set: slot s valid at a corner of the cell
    creep axes  ln(a/b), s, t, sigma            (`lookup.similarity.creep_coordinates`)
    creep F     [ab, s, t - 1, sigma, 2, 3]     (fx, fy, mz) on the folded domain, t paired:
                                    at t cell j, nodes j and j + 1 side by side, so a query
                                    reads 4 groups of 12 floats (6.5 lines) instead of 8 of
                                    6 (10.9); float32, two per word, then at least one zero
                                    float32 (the interpolation reads 4 values per 3)
    kalker      [n, 4]              c11, c22, c23 and a zero word on the uniform ln(a/b) nodes
                                    of the table's kalker/ group (the forces' c_ij)

They assume clean input (the `lookup.table.Table` methods validate). They are callable from a
user's own ``@njit`` code (see examples/numba_loop.py). Field columns: `lookup.format`
``POSE_FIELD_INDEX``; force columns: `FORCE_FIELDS` below.

Interpolation rules (docs in `lookup.table`):

* pose fields: trilinear in (ty, roll, yaw), per slot, over the *valid* corners only. A slot is
  valid at a query when the trilinear weight of its valid corners is >= 1/2 (or, where no slot
  reaches 1/2, when it has the largest weight); its values are then the trilinear combination
  of the valid corners re-weighted to sum 1. Values of two slots are never mixed, so two
  physical contacts are never blended. At nodes: exact.
* creep table: quadrilinear in (ln(a/b), s, t, sigma) with outputs innermost, after folding the
  query into the stored domain ux, uy >= 0 with the odd symmetry u -> -u (F -> -F) and the mirror
  (ux, uy, uphi) -> (ux, -uy, -uphi) (fx, fy, mz) -> (fx, -fy, -mz).
* out of range: coordinates are clamped to the axis and the query flagged; with
  ``nan_outside`` the pose outputs of a flagged query are NaN (and its slots invalid).

Right wheel (``right=True``): the mirror y -> -y of docs/CONVENTIONS.md. The table is read at
(-ty, -roll, -yaw); creepages are given and forces returned in the right contact's own
right-handed frame (x forward, z the normal (+sin g, cos g) in track (y, z), lateral axis
(cos g, -sin g)), so eta, phi, Fy and Mz change sign with respect to the mirrored left pair,
and y_contact is returned in the track frame (negative).

Batch kernels (`creep_kernel`, `forces_kernel`, `geometry_kernel`) are software-pipelined:
they locate the cells of queries ahead and prefetch the table lines those will read while they
evaluate query k, so random queries over a table larger than the caches overlap their memory
reads (stages and distances in each kernel's docstring). The 8-corner blends run on explicit
vectors (`lookup.intrinsics.blend_rows`, `blend_pairs`).
"""

import math

import numba
import numpy as np

from lookup.format import FORCES_NFIELD, POSE_FIELD_INDEX
from lookup.inline_math import cbrt, sincos
from lookup.intrinsics import (
    blend_pairs,
    blend_rows,
    borrow,
    float32_words,
    load,
    lowest_bit,
    prefetch,
    prefetch_l1,
    prefetch_write,
)
from lookup.similarity import creep_coordinates, hertz_reduced_creepages, weighted_coordinates

NFIELD = len(POSE_FIELD_INDEX)
_GAP = POSE_FIELD_INDEX["gap"]
_GAMMA = POSE_FIELD_INDEX["gamma"]
_YC = POSE_FIELD_INDEX["y_contact"]
_ZC = POSE_FIELD_INDEX["z_contact"]
_XC = POSE_FIELD_INDEX["x_contact"]
_A1 = POSE_FIELD_INDEX["a1"]
_B1 = POSE_FIELD_INDEX["b1"]
_K = POSE_FIELD_INDEX["k_hertz"]
assert max(_GAP, _GAMMA, _YC, _ZC, _XC, _A1, _B1, _K) < FORCES_NFIELD
_NF_FORCES = -(-FORCES_NFIELD // 4) * 4  # fields forces interpolate: whole groups of 4 (8)

#: Per-contact output columns of `forces_point` (SI; forces of the rail on the wheel, in the
#: contact frame; ``penetration`` = common approach minus the slot's gap, m).
FORCE_FIELDS = (
    "Fx", "Fy", "Mz", "N", "a", "b", "p0", "gamma", "penetration",
    "x_contact", "y_contact", "z_contact",
)  # fmt: skip
NFORCE = len(FORCE_FIELDS)
#: Per-pose output columns of `forces_point`: resultant of all contacts in the track frame (N),
#: total normal load (N) and common approach (m).
RESULTANT_FIELDS = ("Fx_track", "Fy_track", "Fz_track", "N_total", "approach")
NRESULTANT = len(RESULTANT_FIELDS)

_NEWTON_MAXITER = 100

# -- the packed table ----------------------------------------------------------------------------
#: Version of the packed layout (header word 0); `lookup.cabi` checks it.
PACK_VERSION = 5
#: Header words (float64 each; counts and offsets are exact integers).
H_VERSION, H_NTY, H_NROLL, H_NYAW, H_NSLOT, H_NFIELD = 0, 1, 2, 3, 4, 5
H_NAB, H_NS, H_NT, H_NSIGMA, H_SCALE, H_G = 6, 7, 8, 9, 10, 11
H_INVH = 12  # 7 words: 1/step of ty, roll, yaw, ln(a/b), s, t, sigma (0: not uniform)
H_TY, H_ROLL, H_YAW, H_A, H_B, H_CELLS = 19, 20, 21, 22, 23, 24  # offsets
H_LOG_AB, H_S, H_T, H_SIGMA, H_F = 25, 26, 27, 28, 29  # offsets (H_F: of the float32 block)
H_LENGTH = 30  # total length of the packed array
H_NK, H_KC, H_KX0, H_KINVH = 31, 32, 33, 34  # kalker: nodes, offset, first ln(a/b), 1/step
HEADER = 40
#: Words per slot record in pose block A (the forces' fields) and block B (the others).
RECORD_A, RECORD_B = _NF_FORCES, -(-(NFIELD - _NF_FORCES) // 4) * 4
assert _K < RECORD_A and NFIELD - RECORD_A < RECORD_B
#: Most slots a cell mask holds (bits of a float64 mantissa).
MAX_SLOTS = 52


def inv_step(axis: np.ndarray) -> float:
    """1/step if the axis is uniform (to 1e-12 relative), else 0 (the kernels then bisect)."""
    if axis.size < 2:
        return 0.0
    d = np.diff(axis)
    if np.all(np.abs(d - d[0]) <= 1e-12 * abs(d[0])):
        return float((axis.size - 1) / (axis[-1] - axis[0]))
    return 0.0


def cell_masks(valid: np.ndarray) -> np.ndarray:
    """Per cell of the pose grid, the bit mask of the slots valid at one of its 8 corners.

    ``valid`` (nty, nroll, nyaw, nslot) bool. Returns float64 (max(nty-1, 1), ...) holding the
    integer mask (a length-one axis has one cell, its node).
    """
    v = np.asarray(valid, dtype=bool)
    if v.shape[3] > MAX_SLOTS:
        raise ValueError(f"{v.shape[3]} slots: the packed table holds at most {MAX_SLOTS}")
    for ax in range(3):
        if v.shape[ax] > 1:
            lo = np.take(v, range(v.shape[ax] - 1), axis=ax)
            hi = np.take(v, range(1, v.shape[ax]), axis=ax)
            v = lo | hi
    bits = (1 << np.arange(v.shape[3], dtype=np.int64))
    return (v.astype(np.int64) * bits).sum(axis=3).astype(np.float64)


def pack(ty: np.ndarray, roll: np.ndarray, yaw: np.ndarray, values: np.ndarray,
         valid: np.ndarray, log_ab: np.ndarray, s: np.ndarray, t: np.ndarray,
         sigma: np.ndarray, F: np.ndarray, creep_scale: float, G: float,
         kalker_log_ab: np.ndarray, kalker_c: np.ndarray) -> np.ndarray:
    """The packed table of the module docstring from its parts (SI; checked for shape only).

    ``values`` (nty, nroll, nyaw, nslot, NFIELD), ``valid`` (nty, nroll, nyaw, nslot) bool,
    ``F`` (nab, ns, nt, nsigma, 3), held as float32 (rounded to nearest: 6e-8 relative, four
    orders below the table's own interpolation and FASTSIM errors; half the bytes a random
    creep query reads); axes increasing; ``creep_scale`` c of s = m/(m + c); ``G`` shear
    modulus (Pa); ``kalker_log_ab`` (n,) uniform ln(a/b) nodes, ``kalker_c`` (n, 3) c11, c22,
    c23 there (the table's kalker/ group).
    """
    axes = [np.ascontiguousarray(a, dtype=np.float64).ravel() for a in
            (ty, roll, yaw, log_ab, s, t, sigma)]
    nty, nroll, nyaw = (a.size for a in axes[:3])
    nab, ns, nt, nsig = (a.size for a in axes[3:])
    values = np.asarray(values, dtype=np.float64)
    nslot = values.shape[3]
    if values.shape != (nty, nroll, nyaw, nslot, NFIELD):
        raise ValueError(f"pose values {values.shape}, axes give {(nty, nroll, nyaw)} + "
                         f"(nslot, {NFIELD})")
    if np.shape(valid) != values.shape[:4]:
        raise ValueError(f"pose valid {np.shape(valid)}, values {values.shape[:4]}")
    if np.shape(F) != (nab, ns, nt, nsig, 3):
        raise ValueError(f"creep F {np.shape(F)}, axes give {(nab, ns, nt, nsig, 3)}")
    if ns < 2 or nt < 2 or nsig < 2:
        raise ValueError("the creep axes s, t, sigma need two nodes at least")
    valid = np.asarray(valid, dtype=bool)
    if np.any(valid & (values[..., _K] == 0.0)):
        raise ValueError("pose k_hertz = 0 where valid: the packed block marks empty slots so")
    rec_a = values[..., :RECORD_A].copy()  # a slot's fields the forces read and its flag
    rec_a[..., _K] = np.where(valid, values[..., _K], 0.0)
    rec_b = np.zeros(values.shape[:4] + (RECORD_B,))
    rec_b[..., :NFIELD - RECORD_A] = values[..., RECORD_A:]
    F = np.asarray(F, dtype=np.float64)
    if np.any(np.abs(F) > np.finfo(np.float32).max):
        raise ValueError("creep F holds values that are not finite in float32 (|F| > 3.4e38)")
    paired = np.stack([F[:, :, :-1], F[:, :, 1:]], axis=4)  # (ab, s, t cell, sigma, 2, 3)
    f32 = np.zeros(2 * (paired.size // 2 + 1), dtype=np.float32)  # >= 1 closing zero
    f32[:paired.size] = paired.ravel()
    kx = np.asarray(kalker_log_ab, dtype=np.float64).ravel()
    kinv = inv_step(kx)
    if kx.size < 2 or kinv == 0.0 or np.shape(kalker_c) != (kx.size, 3):
        raise ValueError(f"kalker: need a uniform axis of >= 2 nodes and (n, 3) coefficients, "
                         f"got {kx.size} nodes (uniform: {kinv != 0.0}), {np.shape(kalker_c)}")
    kal = np.zeros((kx.size, 4))
    kal[:, :3] = kalker_c
    parts = [*axes[:3], rec_a, rec_b, cell_masks(valid), *axes[3:], f32.view(np.float64), kal]
    keys = [H_TY, H_ROLL, H_YAW, H_A, H_B, H_CELLS, H_LOG_AB, H_S, H_T, H_SIGMA, H_F, H_KC]
    head = np.zeros(HEADER)
    head[[H_VERSION, H_NTY, H_NROLL, H_NYAW, H_NSLOT, H_NFIELD]] = (PACK_VERSION, nty, nroll,
                                                                    nyaw, nslot, NFIELD)
    head[[H_NAB, H_NS, H_NT, H_NSIGMA, H_SCALE, H_G]] = (nab, ns, nt, nsig, creep_scale, G)
    head[H_INVH:H_INVH + 7] = [inv_step(a) for a in axes]
    head[[H_NK, H_KX0, H_KINVH]] = (kx.size, kx[0], kinv)
    off = HEADER
    for key, part in zip(keys, parts, strict=True):
        off = -(-off // 8) * 8  # each part starts on a 64-byte line
        head[key] = off
        off += part.size
    head[H_LENGTH] = off
    buf = np.empty(off + 8)
    first = (-buf.ctypes.data % 64) // 8  # numpy aligns to 16 bytes: align the block to 64
    out = buf[first:first + off]
    out[:] = 0.0
    out[:HEADER] = head
    for key, part in zip(keys, parts, strict=True):
        out[int(head[key]):int(head[key]) + part.size] = part.ravel()
    out.setflags(write=False)
    return out


def unpack(pk: np.ndarray) -> dict[str, np.ndarray]:
    """Read-only views of the parts of a packed table (names of `pack`, plus ``cells``,
    ``records_a``, ``records_b``, ``F_paired`` (float32) and ``kalker`` (n, 4)); ``values`` (the
    pose fields of both record blocks), ``valid`` (k_hertz != 0), ``F`` (float32, from
    ``F_paired``), ``kalker_log_ab`` and ``kalker_c`` (n, 3) are new arrays."""
    n = {k: int(pk[h]) for k, h in (("ty", H_NTY), ("roll", H_NROLL), ("yaw", H_NYAW),
                                   ("slot", H_NSLOT), ("ab", H_NAB), ("s", H_NS), ("t", H_NT),
                                   ("sigma", H_NSIGMA))}
    p3 = (n["ty"], n["roll"], n["yaw"])
    shapes = {
        "ty": (n["ty"],), "roll": (n["roll"],), "yaw": (n["yaw"],),
        "records_a": p3 + (n["slot"], RECORD_A), "records_b": p3 + (n["slot"], RECORD_B),
        "cells": tuple(max(m - 1, 1) for m in p3),
        "log_ab": (n["ab"],), "s": (n["s"],), "t": (n["t"],), "sigma": (n["sigma"],),
        "F_paired": (n["ab"], n["s"], n["t"] - 1, n["sigma"], 2, 3),
        "kalker": (int(pk[H_NK]), 4),
    }  # fmt: skip
    heads = dict(ty=H_TY, roll=H_ROLL, yaw=H_YAW, records_a=H_A, records_b=H_B, cells=H_CELLS,
                 log_ab=H_LOG_AB, s=H_S, t=H_T, sigma=H_SIGMA, F_paired=H_F, kalker=H_KC)
    out = {}
    for name, shape in shapes.items():
        off = int(pk[heads[name]])
        size = int(np.prod(shape))
        if name == "F_paired":
            out[name] = pk[off:].view(np.float32)[:size].reshape(shape)
        else:
            out[name] = pk[off:off + size].reshape(shape)
    fp = out["F_paired"]
    out["F"] = np.concatenate([fp[:, :, :, :, 0], fp[:, :, -1:, :, 1]], axis=2)
    a, b = out["records_a"], out["records_b"]
    out["valid"] = a[..., _K] != 0.0
    out["values"] = np.concatenate([a, b[..., :NFIELD - RECORD_A]], axis=-1)
    nk = out["kalker"].shape[0]
    out["kalker_log_ab"] = pk[H_KX0] + np.arange(nk) / pk[H_KINVH]
    out["kalker_c"] = out["kalker"][:, :3].copy()
    return out


@numba.njit(cache=True, inline="always")
def slot_count(pk):
    """Number of contact slots of a packed table (the length of the per-slot work arrays)."""
    return int(pk[H_NSLOT])


@numba.njit(cache=True, inline="always")
def shear_modulus(pk):
    """Shear modulus G (Pa) of the table's material (for `lookup.similarity.flexibilities`)."""
    return pk[H_G]


# -- interpolation -------------------------------------------------------------------------------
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
        i = min(int((x - x0) * inv_h), n - 2)  # to 1e-12, which keeps nodes exact
    else:
        i = _bisect(pk, off, n, x)
    a = load(pk, off + i)
    return i, (x - a) / (load(pk, off + i + 1) - a), outside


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
    creep lookup). Returns (i, t); NaN gives cell 0 and t = NaN."""
    if inv_h > 0.0:
        u = (x - load(pk, off)) * inv_h
        i = min(int(u), n - 2) if u >= 0.0 else 0  # not int(NaN)
    else:
        i = _bisect(pk, off, n, x)
    a = load(pk, off + i)
    return i, (x - a) / (load(pk, off + i + 1) - a)


@numba.njit(cache=True, inline="always")
def _creep_header(pk):
    """The creep table's header words a query needs, as plain scalars (read once per batch):
    node counts and offsets of ln(a/b), s, t, sigma, float32 index of F in
    `float32_words` (pk), scale c, 1/steps."""
    return (int(pk[H_NAB]), int(pk[H_NS]), int(pk[H_NT]), int(pk[H_NSIGMA]),
            int(pk[H_LOG_AB]), int(pk[H_S]), int(pk[H_T]), int(pk[H_SIGMA]), 2 * int(pk[H_F]),
            pk[H_SCALE], pk[H_INVH + 3], pk[H_INVH + 4], pk[H_INVH + 5], pk[H_INVH + 6])


@numba.njit(cache=True, inline="always")
def _creep_ratio(pk, hd, lab, a_over_b):
    """``lab`` = ln(a_over_b) of a creep query clamped to the table and the a/b it stands for:
    (lab, a_over_b, outside); ``outside`` also when a/b is NaN."""
    nab, oab = hd[0], hd[4]
    lo = load(pk, oab)
    hi = load(pk, oab + nab - 1)
    if lab < lo or lab > hi:
        lab = min(max(lab, lo), hi)
        return lab, math.exp(lab), True
    return lab, a_over_b, lab != lab


@numba.njit(cache=True, inline="always")
def _creep_locate(pk, hd, lab, s, t, sigma):
    """Creep cell of table coordinates: (p, t0, t1, t2, t3) with ``p`` the flat index of the
    cell's first corner in `float32_words` (pk)."""
    nab, ns, nt, nsig, oab, o_s, o_t, o_sig, o_f, c, h0, h1, h2, h3 = hd
    i0, t0, _ = locate(pk, oab, nab, h0, lab)
    i1, t1 = _locate_inner(pk, o_s, ns, h1, s)
    i2, t2 = _locate_inner(pk, o_t, nt, h2, t)
    i3, t3 = _locate_inner(pk, o_sig, nsig, h3, sigma)
    return o_f + (((i0 * ns + i1) * (nt - 1) + i2) * nsig + i3) * 6, t0, t1, t2, t3


@numba.njit(cache=True, inline="always")
def _creep_cell(pk, hd, a_over_b, ux, uy, uphi):
    """Cell of one creep query: (p, t0, t1, t2, t3, sign_x, sign_y, outside).

    ``hd`` is `_creep_header`. Folds the query into the stored box
    (`lookup.similarity.creep_coordinates`) and locates it on the four axes; ``p`` is the flat
    index of the cell's first corner in `float32_words` (pk). ``outside`` is True when ln(a/b)
    left the table (clamped: the whole query is then the edge's, spin weighting included) or
    a/b is NaN.
    """
    lab, ab, outside = _creep_ratio(pk, hd, math.log(a_over_b), a_over_b)
    s, t, sigma, sign_x, sign_y = creep_coordinates(ux, uy, uphi, ab, hd[9])
    p, t0, t1, t2, t3 = _creep_locate(pk, hd, lab, s, t, sigma)
    return p, t0, t1, t2, t3, sign_x, sign_y, outside


@numba.njit(cache=True, inline="always")
def _creep_cell_weighted(pk, hd, lab, a_over_b, ux, uy, w):
    """`_creep_cell` of reduced creepages with the spin weighted, w = uphi sqrt(a/b)
    (`lookup.similarity.hertz_reduced_creepages`), ``lab`` = ln(a_over_b); outside the a/b
    range the weight is the edge's, as in `_creep_cell`."""
    lab, ab, outside = _creep_ratio(pk, hd, lab, a_over_b)
    if outside:
        w *= math.sqrt(ab / a_over_b)
    s, t, sigma, sign_x, sign_y = weighted_coordinates(ux, uy, w, hd[9])
    p, t0, t1, t2, t3 = _creep_locate(pk, hd, lab, s, t, sigma)
    return p, t0, t1, t2, t3, sign_x, sign_y, outside


@numba.njit(cache=True, inline="always")
def _creep_strides(pk):
    """Flat strides of the t-paired creep array along ln(a/b) (0 for a one-node ln(a/b)) and
    s, and the offset of a corner's t + 1 values (3)."""
    d1 = 6 * int(pk[H_NSIGMA]) * (int(pk[H_NT]) - 1)
    d0 = d1 * int(pk[H_NS]) if pk[H_NAB] > 1.0 else 0
    return d0, d1, 3


@numba.njit(cache=True, inline="always")
def _creep_interp(pk, d0, d1, d2, p, t0, t1, t2, t3):
    """Quadrilinear interpolation in the creep cell at float32 index ``p``: (fx, fy, mz).

    Outputs innermost and t paired (module docstring), so the 8 corner groups of the first
    three axes are 4 reads of 12 floats, the two sigma and two t nodes of a (ln(a/b), s) corner
    (`lookup.intrinsics.blend_pairs` with sigma step 6: along sigma, then the trilinear
    weights, three outputs per vector instruction, in float64). Exact at the nodes (the stored
    float32 values): the weights are then 0 and 1.
    """
    u0 = 1.0 - t0
    u1 = 1.0 - t1
    u2 = 1.0 - t2
    w00 = u0 * u1
    w10 = t0 * u1
    w01 = u0 * t1
    w11 = t0 * t1
    q = p + d2
    return blend_pairs(float32_words(pk),
                       (p, p + d0, p + d1, p + d0 + d1, q, q + d0, q + d1, q + d0 + d1),
                       (w00 * u2, w10 * u2, w01 * u2, w11 * u2, w00 * t2, w10 * t2, w01 * t2,
                        w11 * t2), t3, 6)


@numba.njit(cache=True, inline="always")
def _creep_prefetch(pk, d0, d1, p, l1):
    """Prefetch the lines of the creep cell at float32 index ``p``: 4 (ln(a/b), s) corners of
    2 x 2 x 3 values (at most two lines each, starting at p and ending at p + 11), into L1 when
    ``l1``."""
    f = float32_words(pk)
    _pf(f, p, l1)
    _pf(f, p + 11, l1)
    _pf(f, p + d0, l1)
    _pf(f, p + d0 + 11, l1)
    _pf(f, p + d1, l1)
    _pf(f, p + d1 + 11, l1)
    _pf(f, p + d0 + d1, l1)
    _pf(f, p + d0 + d1 + 11, l1)


@numba.njit(cache=True, inline="always")
def _pf(a, i, l1):
    """Prefetch ``a[i]`` into L1 (``l1``) or L2."""
    if l1:
        prefetch_l1(a, i)
    else:
        prefetch(a, i)


@numba.njit(cache=True, inline="always")
def creep_point(pk, a_over_b, ux, uy, uphi):
    """Normalised FASTSIM forces (fx, fy, mz, outside) from the creep table, one query.

    ``a_over_b`` ellipse ratio (-), ``ux, uy, uphi`` reduced creepages (-, unbounded, see
    `lookup.similarity`). fx = Fx/(mu N), fy = Fy/(mu N), mz = Mz/(mu N sqrt(ab)); ``outside``
    is True when ln(a/b) left the table's range (clamped).
    """
    pk = borrow(pk)
    p, t0, t1, t2, t3, sign_x, sign_y, outside = _creep_cell(pk, _creep_header(pk), a_over_b,
                                                             ux, uy, uphi)
    d0, d1, d2 = _creep_strides(pk)
    fx, fy, mz = _creep_interp(pk, d0, d1, d2, p, t0, t1, t2, t3)
    return sign_x * fx, sign_y * fy, sign_y * mz, outside


#: Batch kernels locate this many queries ahead of the one they evaluate and prefetch their
#: table lines (measured on the default table: 2 already hides most of the latency).
_AHEAD = 8
_RING = 16  # > _AHEAD, a power of two
#: The pose pipelines locate pose k + 2 _POSE_AHEAD and prefetch its cell mask, prefetch the
#: records of the slots in the mask of pose k + _POSE_AHEAD, and evaluate pose k.
_POSE_AHEAD = 2
#: forces_kernel sets up the creep cells of a pose this many poses after its normal contacts,
#: so that the two dependency chains (records -> load sharing -> a, b; a/b -> c_ij -> reduced
#: creepages -> cell) of different poses overlap in the out-of-order window.
_SPLIT = 2


@numba.njit(cache=True)
def creep_kernel(pk, a_over_b, ux, uy, uphi, out, outside):
    """Batch `creep_point`: 1-D inputs of length n, ``out`` (n, 3), ``outside`` bool (n,).

    Same arithmetic as `creep_point` (bit for bit), software-pipelined (module docstring); the
    output and input lines are prefetched too (8 + 4 % off 200 000 random queries).
    """
    pk = borrow(pk)
    a_over_b, ux, uy, uphi = borrow(a_over_b), borrow(ux), borrow(uy), borrow(uphi)
    out, outside = borrow(out), borrow(outside)
    n = ux.shape[0]
    d0, d1, d2 = _creep_strides(pk)
    hd = _creep_header(pk)
    index = np.empty(_RING, dtype=np.int64)
    frac = np.empty((_RING, 6))
    flag = np.empty(_RING, dtype=np.bool_)
    for k in range(n + _AHEAD):
        if k < n:
            r = k & (_RING - 1)
            p, t0, t1, t2, t3, sx, sy, o = _creep_cell(pk, hd, a_over_b[k], ux[k], uy[k], uphi[k])
            _creep_prefetch(pk, d0, d1, p, True)
            prefetch_write(out, 3 * k)
            if (k & 7) == 0:  # the input streams, 64 queries ahead
                prefetch_l1(a_over_b, k + 64)
                prefetch_l1(ux, k + 64)
                prefetch_l1(uy, k + 64)
                prefetch_l1(uphi, k + 64)
            index[r] = p
            frac[r, 0] = t0
            frac[r, 1] = t1
            frac[r, 2] = t2
            frac[r, 3] = t3
            frac[r, 4] = sx
            frac[r, 5] = sy
            flag[r] = o
        j = k - _AHEAD
        if j >= 0:
            r = j & (_RING - 1)
            fx, fy, mz = _creep_interp(pk, d0, d1, d2, index[r], frac[r, 0], frac[r, 1],
                                       frac[r, 2], frac[r, 3])
            out[j, 0] = frac[r, 4] * fx
            out[j, 1] = frac[r, 5] * fy
            out[j, 2] = frac[r, 5] * mz
            outside[j] = flag[r]


@numba.njit(cache=True, inline="always")
def _pose_locate(pk, ty, roll, yaw, right):
    """Cell of a pose: (i0, i1, i2, t0, t1, t2, outside, c) with ``c`` the flat cell index."""
    if right:
        ty, roll, yaw = -ty, -roll, -yaw
    nty = int(pk[H_NTY])
    nroll = int(pk[H_NROLL])
    nyaw = int(pk[H_NYAW])
    i0, t0, o0 = locate(pk, int(pk[H_TY]), nty, pk[H_INVH], ty)
    i1, t1, o1 = locate(pk, int(pk[H_ROLL]), nroll, pk[H_INVH + 1], roll)
    i2, t2, o2 = locate(pk, int(pk[H_YAW]), nyaw, pk[H_INVH + 2], yaw)
    c = (i0 * max(nroll - 1, 1) + i1) * max(nyaw - 1, 1) + i2
    return i0, i1, i2, t0, t1, t2, o0 or o1 or o2, c


@numba.njit(cache=True, inline="always")
def _cell_mask(pk, c):
    """The bits of the slots valid at one of the corners of flat pose cell ``c``."""
    return int(load(pk, int(pk[H_CELLS]) + c))


@numba.njit(cache=True, inline="always")
def _pose_prefetch_mask(pk, c):
    """Prefetch the mask of flat pose cell ``c`` (the first thing `_geometry` reads)."""
    prefetch(pk, int(pk[H_CELLS]) + c)


@numba.njit(cache=True, inline="always")
def _pose_prefetch_records(pk, i0, i1, i2, c, nf):
    """Prefetch the records at the 8 corners of the slots in the mask of the pose cell
    (i0, i1, i2), flat index ``c`` (the mask is read from the cache after
    `_pose_prefetch_mask`): block A, and block B too when ``nf`` > RECORD_A."""
    mask = _cell_mask(pk, c)
    node, s0, s1, s2 = _pose_steps(pk, i0, i1, i2)
    nslot = int(pk[H_NSLOT])
    while mask:
        s = lowest_bit(mask)
        mask &= mask - 1
        _prefetch_corners(pk, int(pk[H_A]) + s * RECORD_A, nslot * RECORD_A, node, s0, s1, s2,
                          RECORD_A)
        if nf > RECORD_A:
            _prefetch_corners(pk, int(pk[H_B]) + s * RECORD_B, nslot * RECORD_B, node, s0, s1,
                              s2, RECORD_B)


@numba.njit(cache=True, inline="always")
def _prefetch_corners(pk, o, step, node, s0, s1, s2, m):
    """Prefetch the m-word records at pk[o + corner node * step] of the 8 corners."""
    p = o + node * step
    for _ in range(2):  # the two yaw layers
        _prefetch_span(pk, p, m)
        _prefetch_span(pk, p + s0 * step, m)
        _prefetch_span(pk, p + s1 * step, m)
        _prefetch_span(pk, p + (s0 + s1) * step, m)
        p += s2 * step


@numba.njit(cache=True, inline="always")
def _prefetch_span(pk, p, m):
    """Prefetch the lines of pk[p:p + m] (a line is 8 words)."""
    for e in range(0, m, 8):
        prefetch(pk, p + e)
    prefetch(pk, p + m - 1)


@numba.njit(cache=True, inline="always")
def _pose_steps(pk, i0, i1, i2):
    """Flat node index of corner (i0, i1, i2) and the steps to its +ty, +roll, +yaw neighbours
    (0 along a length-one axis), in units of nodes (a node holds nslot slots)."""
    nroll = int(pk[H_NROLL])
    nyaw = int(pk[H_NYAW])
    s2 = 1 if nyaw > 1 else 0
    s1 = nyaw if nroll > 1 else 0
    s0 = nroll * nyaw if int(pk[H_NTY]) > 1 else 0
    return (i0 * nroll + i1) * nyaw + i2, s0, s1, s2


@numba.njit(cache=True, inline="always")
def _corner_weights(pk, node, s0, s1, s2, t0, t1, t2, s):
    """Trilinear weights of slot ``s`` at the 8 corners, zero where the slot holds no contact:
    (weights, node indices, first valid node or -1, total weight of the valid corners)."""
    rec = int(pk[H_NSLOT]) * RECORD_A  # node stride
    oV = int(pk[H_A]) + s * RECORD_A + _K  # k_hertz: 0 where the slot holds no contact
    u0 = 1.0 - t0
    u1 = 1.0 - t1
    u2 = 1.0 - t2
    j = (node, node + s0, node + s1, node + s0 + s1,
         node + s2, node + s0 + s2, node + s1 + s2, node + s0 + s1 + s2)
    v = (load(pk, oV + j[0] * rec) != 0.0, load(pk, oV + j[1] * rec) != 0.0,
         load(pk, oV + j[2] * rec) != 0.0, load(pk, oV + j[3] * rec) != 0.0,
         load(pk, oV + j[4] * rec) != 0.0, load(pk, oV + j[5] * rec) != 0.0,
         load(pk, oV + j[6] * rec) != 0.0, load(pk, oV + j[7] * rec) != 0.0)
    w = (u0 * u1 * u2 if v[0] else 0.0, t0 * u1 * u2 if v[1] else 0.0,
         u0 * t1 * u2 if v[2] else 0.0, t0 * t1 * u2 if v[3] else 0.0,
         u0 * u1 * t2 if v[4] else 0.0, t0 * u1 * t2 if v[5] else 0.0,
         u0 * t1 * t2 if v[6] else 0.0, t0 * t1 * t2 if v[7] else 0.0)
    ref = -1  # a node that holds the slot, read in place of the others (with weight 0)
    if v[0] or v[1] or v[2] or v[3]:
        ref = j[0] if v[0] else (j[1] if v[1] else (j[2] if v[2] else j[3]))
    elif v[4] or v[5] or v[6] or v[7]:
        ref = j[4] if v[4] else (j[5] if v[5] else (j[6] if v[6] else j[7]))
    wv = ((w[0] + w[1]) + (w[2] + w[3])) + ((w[4] + w[5]) + (w[6] + w[7]))
    return w, j, v, ref, wv


@numba.njit(cache=True, inline="always")
def _slot_values(pk, s, w, j, v, ref, wv, nf, right, out):
    """The first ``nf`` fields of slot ``s``: sum of w P over the corners / wv into out[s]
    (corners without the slot read node ``ref`` with weight 0: no NaN enters), from record
    block A and, when ``nf`` > RECORD_A, block B."""
    n = (j[0] if v[0] else ref, j[1] if v[1] else ref, j[2] if v[2] else ref,
         j[3] if v[3] else ref, j[4] if v[4] else ref, j[5] if v[5] else ref,
         j[6] if v[6] else ref, j[7] if v[7] else ref)
    nslot = int(pk[H_NSLOT])
    scale = 1.0 / wv
    _blend_block(pk, int(pk[H_A]) + s * RECORD_A, nslot * RECORD_A, n, w, scale, out, s, 0,
                 min(nf, RECORD_A))
    if nf > RECORD_A:
        _blend_block(pk, int(pk[H_B]) + s * RECORD_B, nslot * RECORD_B, n, w, scale, out, s,
                     RECORD_A, nf - RECORD_A)
    if right:
        out[s, _YC] = -out[s, _YC]


@numba.njit(cache=True, inline="always")
def _blend_block(pk, o, step, n, w, scale, out, s, col, nf):
    """`lookup.intrinsics.blend_rows` of the records pk[o + n[c] step] of the 8 corner nodes
    ``n`` into out[s, col:col + nf]."""
    blend_rows(pk, (o + n[0] * step, o + n[1] * step, o + n[2] * step, o + n[3] * step,
                    o + n[4] * step, o + n[5] * step, o + n[6] * step, o + n[7] * step),
               w, scale, out, s, col, nf)


@numba.njit(cache=True, inline="always")
def _geometry(pk, located, right, nan_outside, nf, fill, out, valid):
    """`geometry_point` for the first ``nf`` fields of the pose ``located`` by `_pose_locate`;
    the rows of invalid slots are set to NaN when ``fill``, else left as they are (the forces
    path reads valid rows only). Returns (outside, the bit mask of the valid slots).

    The slot loops walk the set bits of a mask (`lookup.intrinsics.lowest_bit`): a test per
    slot is a branch that mispredicts on random poses."""
    i0, i1, i2, t0, t1, t2, outside, c = located
    node, s0, s1, s2 = _pose_steps(pk, i0, i1, i2)
    todo = 0 if outside and nan_outside else _cell_mask(pk, c)  # slots with a contact here
    bits = 0
    best = -1
    best_w = 0.0
    while todo:
        s = lowest_bit(todo)
        todo &= todo - 1
        w, j, v, ref, wv = _corner_weights(pk, node, s0, s1, s2, t0, t1, t2, s)
        if wv >= 0.5:
            bits |= 1 << s
            _slot_values(pk, s, w, j, v, ref, wv, nf, right, out)
        elif wv > best_w:
            best_w = wv
            best = s
    if bits == 0 and best >= 0:
        w, j, v, ref, wv = _corner_weights(pk, node, s0, s1, s2, t0, t1, t2, best)
        bits = 1 << best
        _slot_values(pk, best, w, j, v, ref, wv, nf, right, out)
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


@numba.njit(cache=True)
def geometry_point(pk, ty, roll, yaw, right, nan_outside, out, valid):
    """Per-slot pose fields at one pose into ``out`` (nslot, NFIELD), ``valid`` (nslot).

    Pose in SI (m, rad, rad) of the left wheel, or of the right wheel when ``right`` (read at
    the mirrored pose, y_contact returned negated). Returns ``outside`` (clamped, flagged).
    A slot is valid where the weight of its valid corners is >= 1/2. Where no slot reaches 1/2
    although some corner holds a contact (a contact that changes slot inside the cell, at a
    jump), the slot with the largest weight is used: a pose never loses all its contacts.
    """
    pk = borrow(pk)
    return _geometry(pk, _pose_locate(pk, ty, roll, yaw, right), right, nan_outside, NFIELD,
                     True, out, valid)[0]


@numba.njit(cache=True)
def geometry_kernel(pk, ty, roll, yaw, right, nan_outside, out, valid, outside):
    """Batch `geometry_point`: poses (n,), ``out`` (n, nslot, NFIELD), ``valid`` (n, nslot)."""
    _geometry_pipeline(pk, ty, roll, yaw, right, nan_outside, out, valid, outside,
                       np.empty((_RING, 4), dtype=np.int64), np.empty((_RING, 3)),
                       np.empty(_RING, dtype=np.bool_))


@numba.njit(cache=True)
def _geometry_pipeline(pk, ty, roll, yaw, right, nan_outside, out, valid, outside, cells,
                       fracs, flags):
    """`geometry_kernel` with its ring of located poses (`_locate_ahead`), prefetched as in
    `forces_kernel`."""
    pk = borrow(pk)
    out, valid, outside = borrow(out), borrow(valid), borrow(outside)
    cells, fracs, flags = borrow(cells), borrow(fracs), borrow(flags)
    n = ty.shape[0]
    for i in range(n + 2 * _POSE_AHEAD):
        if i < n:
            _locate_ahead(pk, ty[i], roll[i], yaw[i], right, cells, fracs, flags, i)
        i1 = i - _POSE_AHEAD
        if 0 <= i1 < n:
            r = i1 & (_RING - 1)
            _pose_prefetch_records(pk, cells[r, 0], cells[r, 1], cells[r, 2], cells[r, 3],
                                   NFIELD)
        k = i - 2 * _POSE_AHEAD
        if k >= 0:
            outside[k] = _geometry(pk, _located(cells, fracs, flags, k), right, nan_outside,
                                   NFIELD, True, out[k], valid[k])[0]


@numba.njit(cache=True, inline="always")
def _locate_ahead(pk, ty, roll, yaw, right, cells, fracs, flags, i):
    """Locate pose ``i`` into ring slot i mod _RING (cells: i0, i1, i2, flat cell; fracs;
    outside flags) and prefetch its cell mask: the later stages of a pipeline read the ring
    instead of locating the pose again."""
    r = i & (_RING - 1)
    i0, i1, i2, t0, t1, t2, o, c = _pose_locate(pk, ty, roll, yaw, right)
    cells[r, 0] = i0
    cells[r, 1] = i1
    cells[r, 2] = i2
    cells[r, 3] = c
    fracs[r, 0] = t0
    fracs[r, 1] = t1
    fracs[r, 2] = t2
    flags[r] = o
    _pose_prefetch_mask(pk, c)


@numba.njit(cache=True, inline="always")
def _located(cells, fracs, flags, k):
    """Pose k's `_pose_locate` tuple from the ring of `_locate_ahead`."""
    r = k & (_RING - 1)
    return (cells[r, 0], cells[r, 1], cells[r, 2], fracs[r, 0], fracs[r, 1], fracs[r, 2],
            flags[r], cells[r, 3])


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
def _approach(geo, valid, load, load_is_approach):
    """Common approach delta (m): ``load`` itself when ``load_is_approach``, else shared from
    the total normal load ``load`` (N) by `share_load`, or the lowest gap when ``load`` is 0."""
    if load_is_approach:
        return load
    if load > 0.0:
        return share_load(geo[:, _GAP], geo[:, _K], valid, load)
    delta = math.inf
    for s in range(geo.shape[0]):
        if valid[s] and geo[s, _GAP] < delta:
            delta = geo[s, _GAP]
    return math.nan if delta == math.inf else delta


@numba.njit(cache=True, inline="always")
def _normal_contact(geo, s, delta):
    """Normal contact of valid slot ``s`` at the common approach ``delta`` (m): N (N), a, b
    (m), p0 (Pa), penetration (m); N = a = b = p0 = 0 where the slot is not in contact."""
    pen = delta - geo[s, _GAP]
    N = geo[s, _K] * pen * math.sqrt(pen) if pen > 0.0 else 0.0
    a = 0.0
    b = 0.0
    p0 = 0.0
    if N > 0.0:
        c = cbrt(N)
        a = geo[s, _A1] * c
        b = geo[s, _B1] * c
        p0 = 1.5 * N / (math.pi * a * b)
    return N, a, b, p0, pen


@numba.njit(cache=True, inline="always")
def _sole_contact(geo, s, delta, N, cbrt_N):
    """`_normal_contact` of the one valid slot ``s`` of a pose that carries the whole load
    ``N`` > 0 (N), whose cube root ``cbrt_N`` the caller computed off the critical path: N_k = N
    exactly (what k (delta - gap)^1.5 gives to rounding), a = a1 N^(1/3), b = b1 N^(1/3)."""
    a = geo[s, _A1] * cbrt_N
    b = geo[s, _B1] * cbrt_N
    return N, a, b, 1.5 * N / (math.pi * a * b), delta - geo[s, _GAP]


@numba.njit(cache=True, inline="always")
def _contacts(geo, s, delta, sole, N, cbrt_N):
    """`_sole_contact` when ``sole`` (one valid slot, a total load N > 0), else
    `_normal_contact`."""
    if sole:
        return _sole_contact(geo, s, delta, N, cbrt_N)
    return _normal_contact(geo, s, delta)


@numba.njit(cache=True, inline="always")
def _sole(bits, load, load_is_approach):
    """True when the pose's total load ``load`` > 0 goes to its one valid slot (``bits`` has
    one bit set)."""
    return not load_is_approach and load > 0.0 and bits != 0 and (bits & (bits - 1)) == 0


@numba.njit(cache=True, inline="always")
def _creep_record(pk, N, a, b, xi, eta, phi, mu, side):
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
    ux, uy, w = hertz_reduced_creepages(a, b, N, mu, pk[H_G], c11, c22, c23, xi, side * eta,
                                        side * phi)
    p, t0, t1, t2, t3, sx, sy, co = _creep_cell_weighted(pk, _creep_header(pk), lab, ab, ux,
                                                         uy, w)
    muN = mu * N
    fys = side * sy * muN
    return p, t0, t1, t2, t3, sx * muN, fys, fys * math.sqrt(a * b), co


@numba.njit(cache=True, inline="always")
def kalker_coefficients(pk, lab):
    """Kalker's (c11, c22, c23) (-) at ``lab`` = ln(a/b): linear in the table's kalker/ nodes,
    clamped to its end nodes (which the forces never reach: the group spans every contact of
    the pose table, and an interpolated a1/b1 lies between its corners' values)."""
    u = (lab - pk[H_KX0]) * pk[H_KINVH]
    n = int(pk[H_NK])
    if not u > 0.0:  # and NaN
        u = 0.0
    i = min(int(u), n - 2)
    t = min(u - i, 1.0)
    o = int(pk[H_KC]) + 4 * i
    c11 = load(pk, o)
    c22 = load(pk, o + 1)
    c23 = load(pk, o + 2)
    return (c11 + t * (load(pk, o + 4) - c11), c22 + t * (load(pk, o + 5) - c22),
            c23 + t * (load(pk, o + 6) - c23))


@numba.njit(cache=True)
def kalker_kernel(pk, log_ab, out):
    """Batch `kalker_coefficients`: ``log_ab`` (n,) ln(a/b), ``out`` (n, 3) c11, c22, c23."""
    for k in range(log_ab.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = kalker_coefficients(pk, log_ab[k])


@numba.njit(cache=True, inline="always")
def _write_contact(out, s, geo, N, a, b, p0, pen):
    """The normal-contact columns of slot ``s`` (all but Fx, Fy, Mz) into ``out[s]``."""
    out[s, 3] = N
    out[s, 4] = a
    out[s, 5] = b
    out[s, 6] = p0
    out[s, 7] = geo[s, _GAMMA]
    out[s, 8] = pen
    out[s, 9] = geo[s, _XC]
    out[s, 10] = geo[s, _YC]
    out[s, 11] = geo[s, _ZC]


@numba.njit(cache=True, inline="always")
def _creep_forces(pk, d0, d1, d2, p, t0, t1, t2, t3, fxs, fys, mzs):
    """(Fx, Fy (N), Mz (N m)) of a contact, in its contact frame, from its creep record
    (`_contact`)."""
    if fxs == 0.0:
        return 0.0, 0.0, 0.0
    fx, fy, mz = _creep_interp(pk, d0, d1, d2, p, t0, t1, t2, t3)
    return fxs * fx, fys * fy, mzs * mz


@numba.njit(cache=True, inline="always")
def _invalid_rows(out, bits, creep_outside):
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
def _resultant(out, bits, right, delta, res):
    """Sum of the valid contacts (mask ``bits``) of ``out`` into ``res``: Fx, Fy, Fz of the rail
    on the wheel in the track frame (N; left (Fy, Fz) = Fy (cos g, sin g) + N (-sin g, cos g),
    right Fy (cos g, -sin g) + N (sin g, cos g)), total N (N), and the approach ``delta`` (m);
    NaN but the approach when no slot is valid."""
    side = -1.0 if right else 1.0
    FX = 0.0
    FY = 0.0
    FZ = 0.0
    NT = 0.0
    b = bits
    while b:
        s = lowest_bit(b)
        b &= b - 1
        Fy = out[s, 1]
        N = out[s, 3]
        sg, cg = sincos(out[s, 7])
        FX += out[s, 0]
        FY += Fy * cg - side * N * sg
        FZ += side * Fy * sg + N * cg
        NT += N
    if bits == 0:
        FX = FY = FZ = NT = math.nan
    res[0] = FX
    res[1] = FY
    res[2] = FZ
    res[3] = NT
    res[4] = delta


@numba.njit(cache=True)
def forces_point(pk, ty, roll, yaw, xi, eta, phi, mu, load, load_is_approach, right,
                 nan_outside, geo, valid, out, res, creep_outside):
    """Contact forces of one wheel at one pose (see module docstring for frames).

    ``xi, eta`` (-) and ``phi`` (1/m): creepages per slot (nslot,), in each contact's frame;
    ``mu`` (nslot,) friction coefficients; ``load``: total normal load N (N) shared by the
    multi-Hertzian rule, or the common approach delta (m) when ``load_is_approach``.
    Work arrays: ``geo`` (nslot, NFIELD) (on return, the first `lookup.format.FORCES_NFIELD`
    columns of the valid slots' rows hold the pose's fields, and only those are written; the
    forces take c11, c22, c23 from `kalker_coefficients` at the interpolated a/b), ``valid``
    (nslot) bool.
    Outputs: ``out`` (nslot, NFORCE) columns `FORCE_FIELDS` (NaN for invalid slots, zeros for
    valid slots not in contact), ``res`` (NRESULTANT,) `RESULTANT_FIELDS`, ``creep_outside``
    (nslot) bool: True where a loaded contact's a/b left the creep table (clamped).
    Returns ``outside`` (pose).
    """
    pk, geo, valid, out, res = borrow(pk), borrow(geo), borrow(valid), borrow(out), borrow(res)
    cbrt_load = cbrt(load)  # independent of the geometry: its latency overlaps it
    outside, bits = _geometry(pk, _pose_locate(pk, ty, roll, yaw, right), right, nan_outside,
                              _NF_FORCES, False, geo, valid)
    delta = _approach(geo, valid, load, load_is_approach)
    sole = _sole(bits, load, load_is_approach)
    side = -1.0 if right else 1.0
    d0, d1, d2 = _creep_strides(pk)
    _invalid_rows(out, bits, creep_outside)
    todo = bits
    while todo:
        s = lowest_bit(todo)
        todo &= todo - 1
        N, a, b, p0, pen = _contacts(geo, s, delta, sole, load, cbrt_load)
        _write_contact(out, s, geo, N, a, b, p0, pen)
        creep_outside[s] = False
        out[s, 0] = out[s, 1] = out[s, 2] = 0.0
        if N > 0.0:
            p, t0, t1, t2, t3, fxs, fys, mzs, co = _creep_record(pk, N, a, b, xi[s], eta[s],
                                                                 phi[s], mu[s], side)
            creep_outside[s] = co
            out[s, 0], out[s, 1], out[s, 2] = _creep_forces(pk, d0, d1, d2, p, t0, t1, t2,
                                                             t3, fxs, fys, mzs)
    _resultant(out, bits, right, delta, res)
    return outside


@numba.njit(cache=True)
def forces_kernel(pk, ty, roll, yaw, xi, eta, phi, mu, load, load_is_approach, right,
                  nan_outside, out, res, valid, outside, creep_outside):
    """Batch `forces_point` over n poses: creepages and mu (n, nslot), load (n,);
    ``out`` (n, nslot, NFORCE), ``res`` (n, NRESULTANT), ``valid`` (n, nslot),
    ``outside`` (n,) and ``creep_outside`` (n, nslot) bool.

    Same arithmetic as `forces_point` (bit for bit), software-pipelined, with D = _AHEAD,
    S = _SPLIT, P = _POSE_AHEAD: the input lines of pose k + 76 are prefetched (11-13 % off
    200 000 poses), pose k + 2P + S + D is located (once: the later stages read the ring of
    `_locate_ahead`) and its cell mask and output lines are prefetched, then the records of the
    slots in the mask of pose k + P + S + D; pose k + S + D goes through geometry, load sharing
    and Hertz; pose k + D gets its creep cells (a/b, c_ij, reduced creepages) and their lines
    are prefetched; pose k gets its creep forces and resultant. (With the slot's flag and
    fields in one record and the prefetch guided by the mask, the pose prefetch takes 30 % off
    random poses; the earlier blind prefetch of the separate flag and field arrays cost more
    than it saved. The forces read record block A only: 8 words, one line, per corner and
    slot.)
    """
    nslot = int(pk[H_NSLOT])
    _forces_pipeline(pk, ty, roll, yaw, xi, eta, phi, mu, load, load_is_approach, right,
                     nan_outside, out, res, valid, outside, creep_outside,
                     np.empty((nslot, NFIELD)), np.zeros((_RING, nslot), dtype=np.int64),
                     np.zeros((_RING, nslot, 7)), np.empty(_RING),
                     np.zeros(_RING, dtype=np.int64), np.empty((_RING, 4), dtype=np.int64),
                     np.empty((_RING, 3)), np.empty(_RING, dtype=np.bool_))


@numba.njit(cache=True)
def _forces_pipeline(pk, ty, roll, yaw, xi, eta, phi, mu, load, load_is_approach, right,
                     nan_outside, out, res, valid, outside, creep_outside, geo, cell, rec, delta,
                     masks, cells, fracs, flags):
    """`forces_kernel` with its work arrays (held by the caller, so borrowed here: the slices
    the contact stage takes of them count no references) and its ring of located poses
    (`_locate_ahead`: each pose located once, not once per stage)."""
    pk = borrow(pk)
    ty, roll, yaw, load, res, outside = borrow(ty), borrow(roll), borrow(yaw), borrow(load), \
        borrow(res), borrow(outside)
    xi, eta, phi, mu = borrow(xi), borrow(eta), borrow(phi), borrow(mu)
    out, valid, creep_outside = borrow(out), borrow(valid), borrow(creep_outside)
    geo, cell, rec, delta = borrow(geo), borrow(cell), borrow(rec), borrow(delta)
    masks, cells, fracs, flags = borrow(masks), borrow(cells), borrow(fracs), borrow(flags)
    nslot = int(pk[H_NSLOT])
    d0, d1, d2 = _creep_strides(pk)
    side = -1.0 if right else 1.0
    n = ty.shape[0]
    for i in range(n + 2 * _POSE_AHEAD + _SPLIT + _AHEAD):
        if i < n:
            _locate_ahead(pk, ty[i], roll[i], yaw[i], right, cells, fracs, flags, i)
            row = i * nslot * NFORCE
            for e in range(0, nslot * NFORCE, 8):
                prefetch_write(out, row + e)
            if (i & 7) == 0:  # the input streams, 64 poses ahead
                ahead = i + 64
                prefetch_l1(ty, ahead)
                prefetch_l1(roll, ahead)
                prefetch_l1(yaw, ahead)
                prefetch_l1(load, ahead)
            ahead = (i + 64) * nslot
            prefetch_l1(xi, ahead)
            prefetch_l1(eta, ahead)
            prefetch_l1(phi, ahead)
            prefetch_l1(mu, ahead)
        i1 = i - _POSE_AHEAD
        if 0 <= i1 < n:
            r = i1 & (_RING - 1)
            _pose_prefetch_records(pk, cells[r, 0], cells[r, 1], cells[r, 2], cells[r, 3],
                                   _NF_FORCES)
        k = i - 2 * _POSE_AHEAD
        if 0 <= k < n:
            r = k & (_RING - 1)
            v = valid[k]
            cbrt_load = cbrt(load[k])  # independent of the geometry: its latency overlaps it
            outside[k], bits = _geometry(pk, _located(cells, fracs, flags, k), right,
                                         nan_outside, _NF_FORCES, False, geo, v)
            masks[r] = bits
            delta[r] = _approach(geo, v, load[k], load_is_approach)
            sole = _sole(bits, load[k], load_is_approach)
            _invalid_rows(out[k], bits, creep_outside[k])
            while bits:
                s = lowest_bit(bits)
                bits &= bits - 1
                N, a, b, p0, pen = _contacts(geo, s, delta[r], sole, load[k], cbrt_load)
                _write_contact(out[k], s, geo, N, a, b, p0, pen)
                creep_outside[k, s] = False
        m = k - _SPLIT
        if 0 <= m < n:
            r = m & (_RING - 1)
            bits = masks[r]
            while bits:
                s = lowest_bit(bits)
                bits &= bits - 1
                rec[r, s, 4] = 0.0
                N = out[m, s, 3]
                if not N > 0.0:
                    continue
                p, t0, t1, t2, t3, fxs, fys, mzs, co = _creep_record(
                    pk, N, out[m, s, 4], out[m, s, 5], xi[m, s], eta[m, s], phi[m, s],
                    mu[m, s], side)
                creep_outside[m, s] = co
                cell[r, s] = p
                rec[r, s, 0] = t0
                rec[r, s, 1] = t1
                rec[r, s, 2] = t2
                rec[r, s, 3] = t3
                rec[r, s, 4] = fxs
                rec[r, s, 5] = fys
                rec[r, s, 6] = mzs
                if fxs != 0.0:
                    _creep_prefetch(pk, d0, d1, p, False)
        j = m - _AHEAD
        if j >= 0:
            r = j & (_RING - 1)
            bits = masks[r]
            while bits:
                s = lowest_bit(bits)
                bits &= bits - 1
                out[j, s, 0], out[j, s, 1], out[j, s, 2] = _creep_forces(
                    pk, d0, d1, d2, cell[r, s], rec[r, s, 0], rec[r, s, 1], rec[r, s, 2],
                    rec[r, s, 3], rec[r, s, 4], rec[r, s, 5], rec[r, s, 6])
            _resultant(out[j], masks[r], right, delta[r], res[j])
