"""The batch kernels of the runtime: `creep_kernel`, `geometry_kernel`, `forces_kernel`.

Each computes, bit for bit, what a loop over the per-point kernel of `lookup.points` computes
(tests/test_equivalence.py), software-pipelined: the kernel locates the cells of the queries
ahead and prefetches the table lines those will read while it evaluates query k, so that
random queries over a table larger than the caches overlap their memory reads instead of
stalling one after the other (`lookup._intrinsics.prefetch`). The stages are distances in
queries, named below; the leads a docstring quotes are computed from them:

* `creep_kernel`: query k + CREEP_AHEAD is located and its creep lines prefetched while query k
  is interpolated; the inputs are prefetched CREEP_INPUT_LEAD = CREEP_AHEAD + INPUT_AHEAD
  queries ahead.
* `geometry_kernel`: pose k + GEOMETRY_LEAD (= 2 POSE_AHEAD) is located and its cell mask
  prefetched, the records of the slots in the mask of pose k + POSE_AHEAD are prefetched, pose
  k is blended.
* `forces_kernel`: pose k + FORCES_LEAD (= 2 POSE_AHEAD + SPLIT + CREEP_AHEAD) is located and
  its cell mask and output lines prefetched, then the records of pose k + FORCES_LEAD -
  POSE_AHEAD; pose k + SPLIT + CREEP_AHEAD goes through geometry, load sharing and Hertz, pose
  k + CREEP_AHEAD gets its creep cells (their lines prefetched), pose k its creep forces and
  resultant; the inputs are prefetched FORCES_INPUT_LEAD = FORCES_LEAD + INPUT_AHEAD poses
  ahead.

The located poses wait in a ring of RING entries (`PoseRing`: each pose is located once, not
once per stage). The pipelines take their work arrays from their caller (`forces_kernel`,
`geometry_kernel`) so that, borrowed (`lookup._intrinsics.borrow`), the slices a stage takes
of them count no references.
"""

from collections import namedtuple

import numba
import numpy as np

from lookup._intrinsics import (
    borrow,
    int16_words,
    lowest_bit,
    prefetch,
    prefetch_l1,
    prefetch_write,
)
from lookup.inline_math import cbrt
from lookup.interp import (
    cell_mask,
    creep_cell,
    creep_forces,
    creep_header,
    creep_interp,
    creep_record,
    creep_strides,
    pose_blend,
    pose_locate,
    pose_steps,
)
from lookup.layout import (
    C_FX,
    C_FY,
    C_MZ,
    CELL_WORDS,
    CREEP_NOUT,
    H_A,
    H_B,
    H_BEND,
    H_CELLS,
    H_MBEND,
    H_NSLOT,
    NF_FORCES,
    NFIELD,
    NFORCE,
    O_A,
    O_B,
    O_FX,
    O_FY,
    O_MZ,
    O_N,
    P_MARGIN,
    RECORD_A,
    RECORD_B,
    check_creep_layout,
    check_layout,
    check_pose_layout,
)
from lookup.physics import (
    common_approach,
    invalid_rows,
    is_sole,
    resultant,
    slot_contact,
    write_contact,
)

__all__ = ["creep_kernel", "forces_kernel", "geometry_kernel"]

#: Creep queries (and, in `forces_kernel`, poses) located ahead of the one evaluated, their
#: creep lines prefetched (measured on the default table: 2 already hides most of the latency).
CREEP_AHEAD = 8
#: The pose pipelines locate a pose and prefetch its cell mask POSE_AHEAD poses before they
#: prefetch the records of the slots in the mask, and that POSE_AHEAD poses before they read them.
POSE_AHEAD = 2
#: `forces_kernel` sets up the creep cells of a pose SPLIT poses after its normal contacts, so
#: that the two dependency chains (records -> load sharing -> a, b; a/b -> c_ij -> reduced
#: creepages -> cell) of different poses overlap in the out-of-order window.
SPLIT = 2
#: The input streams are prefetched this many queries ahead of the query being located (one
#: line of 8 float64 per INPUT_LINE queries of a 1-D input).
INPUT_AHEAD = 64
INPUT_LINE = 8
#: Entries of the rings of located queries (> every lead below that reads one, a power of two).
RING = 16
#: Lead of the located query over the finished one, and of the prefetched inputs.
CREEP_INPUT_LEAD = CREEP_AHEAD + INPUT_AHEAD
GEOMETRY_LEAD = 2 * POSE_AHEAD
FORCES_LEAD = 2 * POSE_AHEAD + SPLIT + CREEP_AHEAD
FORCES_INPUT_LEAD = FORCES_LEAD + INPUT_AHEAD
assert RING & (RING - 1) == 0 and RING > CREEP_AHEAD and RING > FORCES_LEAD - GEOMETRY_LEAD
assert RING > GEOMETRY_LEAD
_LINE = 8  # float64 words per 64-byte line

#: The ring of located poses: ``cells`` (RING, 4) int64 (i0, i1, i2 and the flat cell, columns
#: `_CELL_*`), ``fracs`` (RING, 3) (t0, t1, t2, columns `_FRAC_*`), ``flags`` (RING,) bool
#: (outside).
PoseRing = namedtuple("PoseRing", ("cells", "fracs", "flags"))
_CELL_I0, _CELL_I1, _CELL_I2, _CELL_FLAT = 0, 1, 2, 3
_FRAC_TY, _FRAC_ROLL, _FRAC_YAW = 0, 1, 2
#: Columns of a creep query's entry in `creep_kernel`'s ring: the 4 cell fractions, the signs.
_Q_T0, _Q_T1, _Q_T2, _Q_T3, _Q_SX, _Q_SY = 0, 1, 2, 3, 4, 5
_NQ = 6
#: Columns of a contact's creep record in `forces_kernel`'s ring (`lookup.interp.creep_record`):
#: the 4 cell fractions and the scales of fx, fy, mz.
_R_T0, _R_T1, _R_T2, _R_T3, _R_FX, _R_FY, _R_MZ = 0, 1, 2, 3, 4, 5, 6
_NR = 7
#: The outputs of `forces_kernel` (its argument names) and the work arrays of its pipeline:
#: ``geo`` (nslot, NFIELD) the fields of the pose in the contact stage; per ring entry and
#: slot, the creep cell ``cell`` (RING, nslot) and record ``rec`` (RING, nslot, _NR); per ring
#: entry, the approach ``delta`` (RING,) and the valid slots ``masks`` (RING,).
ForcesOutputs = namedtuple("ForcesOutputs", ("out", "res", "valid", "outside", "creep_outside"))
ForcesWork = namedtuple("ForcesWork", ("geo", "cell", "rec", "delta", "masks"))


@numba.njit(cache=True)
def creep_kernel(pk, a_over_b, ux, uy, uphi, out, outside):
    """Batch `lookup.points.creep_point`: 1-D inputs of length n, ``out`` (n, 3) columns
    `lookup.layout.CREEP_FIELDS`, ``outside`` bool (n,).

    Same arithmetic as `creep_point` (bit for bit), software-pipelined: query k + CREEP_AHEAD is
    located and its lines prefetched while query k is interpolated; the output line of the
    located query and the input lines CREEP_INPUT_LEAD queries ahead of query k are prefetched
    too (8 + 4 % off 200 000 random queries).
    """
    check_creep_layout(pk)
    pk = borrow(pk)
    a_over_b, ux, uy, uphi = borrow(a_over_b), borrow(ux), borrow(uy), borrow(uphi)
    out, outside = borrow(out), borrow(outside)
    n = ux.shape[0]
    d0, d1, d2 = creep_strides(pk)
    hd = creep_header(pk)
    index = np.empty(RING, dtype=np.int64)
    frac = np.empty((RING, _NQ))
    flag = np.empty(RING, dtype=np.bool_)
    for k in range(n + CREEP_AHEAD):
        if k < n:
            r = k & (RING - 1)
            p, t0, t1, t2, t3, sx, sy, o = creep_cell(pk, hd, a_over_b[k], ux[k], uy[k], uphi[k])
            _creep_prefetch(pk, d0, d1, d2, p)
            prefetch_write(out, CREEP_NOUT * k)
            if (k & (INPUT_LINE - 1)) == 0:  # the input streams
                prefetch_l1(a_over_b, k + INPUT_AHEAD)
                prefetch_l1(ux, k + INPUT_AHEAD)
                prefetch_l1(uy, k + INPUT_AHEAD)
                prefetch_l1(uphi, k + INPUT_AHEAD)
            index[r] = p
            frac[r, _Q_T0] = t0
            frac[r, _Q_T1] = t1
            frac[r, _Q_T2] = t2
            frac[r, _Q_T3] = t3
            frac[r, _Q_SX] = sx
            frac[r, _Q_SY] = sy
            flag[r] = o
        j = k - CREEP_AHEAD
        if j >= 0:
            r = j & (RING - 1)
            fx, fy, mz = creep_interp(pk, d0, d1, d2, index[r], frac[r, _Q_T0], frac[r, _Q_T1],
                                      frac[r, _Q_T2], frac[r, _Q_T3])
            out[j, C_FX] = frac[r, _Q_SX] * fx
            out[j, C_FY] = frac[r, _Q_SY] * fy
            out[j, C_MZ] = frac[r, _Q_SY] * mz
            outside[j] = flag[r]


@numba.njit(cache=True, inline="always")
def _creep_prefetch(pk, d0, d1, d2, p):
    """Prefetch into L1 the lines of the creep cell at int16 index ``p``
    (`lookup.interp.creep_interp`): the first line of each of its 16 rows of 12 int16."""
    q = int16_words(pk)
    for corner in range(4):
        o = p + (d0 if corner & 1 else 0) + (d1 if corner & 2 else 0)
        for r in range(4):
            prefetch_l1(q, o + r * d2)


@numba.njit(cache=True, inline="always")
def _creep_prefetch_corners(pk, d0, d1, p):
    """Prefetch into L2 the first of the 4 rows of each (ln(a/b), t) corner of the creep cell at
    int16 index ``p``: in `forces_kernel`, whose pose records keep more lines in flight, all
    16 rows cost more than they save (measured per loaded contact: 4 rows +25 %, 16 rows +33 %,
    none +40 % over the quadrilinear table's 8 lines)."""
    q = int16_words(pk)
    prefetch(q, p)
    prefetch(q, p + d0)
    prefetch(q, p + d1)
    prefetch(q, p + d0 + d1)


@numba.njit(cache=True, inline="always")
def _pose_prefetch_records(pk, cells, r, nf):
    """Prefetch the records at the 8 corners of the slots in the mask of the pose cell in entry
    ``r`` of the ring's ``cells`` (the mask is read from the cache after `_locate_ahead`): block
    A, and block B too when ``nf`` > RECORD_A; and the cell's yaw bends."""
    mask = cell_mask(pk, cells[r, _CELL_FLAT], 0)
    partial = cell_mask(pk, cells[r, _CELL_FLAT], 1) if mask else 0
    node, s0, s1, s2 = pose_steps(pk, cells[r, _CELL_I0], cells[r, _CELL_I1],
                                  cells[r, _CELL_I2])
    nslot = int(pk[H_NSLOT])
    if mask:  # the yaw bends of the clearance at the 4 lower-yaw corners (all slots: one line)
        b = int(pk[H_BEND]) + node * nslot
        prefetch(pk, b)
        prefetch(pk, b + s0 * nslot)
        prefetch(pk, b + s1 * nslot)
        prefetch(pk, b + (s0 + s1) * nslot)
    if partial:  # and of the fold margin, where a slot reads its margin
        b = int(pk[H_MBEND]) + node * nslot
        prefetch(pk, b)
        prefetch(pk, b + s0 * nslot)
        prefetch(pk, b + s1 * nslot)
        prefetch(pk, b + (s0 + s1) * nslot)
    while mask:
        s = lowest_bit(mask)
        mask &= mask - 1
        _prefetch_corners(pk, int(pk[H_A]) + s * RECORD_A, nslot * RECORD_A, node, s0, s1, s2,
                          RECORD_A)
        if nf > RECORD_A:
            _prefetch_corners(pk, int(pk[H_B]) + s * RECORD_B, nslot * RECORD_B, node, s0, s1,
                              s2, RECORD_B)
        elif (partial >> s) & 1:  # the fold margin, in block B
            _prefetch_corners(pk, int(pk[H_B]) + s * RECORD_B + (P_MARGIN - RECORD_A),
                              nslot * RECORD_B, node, s0, s1, s2, 1)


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
    """Prefetch the lines of pk[p:p + m]."""
    for e in range(0, m, _LINE):
        prefetch(pk, p + e)
    prefetch(pk, p + m - 1)


@numba.njit(cache=True, inline="always")
def _pose_ring():
    """A new `PoseRing`."""
    return PoseRing(np.empty((RING, 4), dtype=np.int64), np.empty((RING, 3)),
                    np.empty(RING, dtype=np.bool_))


@numba.njit(cache=True, inline="always")
def _locate_ahead(pk, ty, roll, yaw, right, cells, fracs, flags, i):
    """Locate pose ``i`` into entry i mod RING of the ring's arrays (`PoseRing`) and prefetch
    its cell mask: the later stages of a pipeline read the ring instead of locating the pose
    again."""
    r = i & (RING - 1)
    i0, i1, i2, t0, t1, t2, o, c = pose_locate(pk, ty, roll, yaw, right)
    cells[r, _CELL_I0] = i0
    cells[r, _CELL_I1] = i1
    cells[r, _CELL_I2] = i2
    cells[r, _CELL_FLAT] = c
    fracs[r, _FRAC_TY] = t0
    fracs[r, _FRAC_ROLL] = t1
    fracs[r, _FRAC_YAW] = t2
    flags[r] = o
    prefetch(pk, int(pk[H_CELLS]) + CELL_WORDS * c)  # the masks, what `pose_blend` reads first


@numba.njit(cache=True, inline="always")
def _located(cells, fracs, flags, k):
    """Pose k's `lookup.interp.pose_locate` tuple from the ring of `_locate_ahead`."""
    r = k & (RING - 1)
    return (cells[r, _CELL_I0], cells[r, _CELL_I1], cells[r, _CELL_I2], fracs[r, _FRAC_TY],
            fracs[r, _FRAC_ROLL], fracs[r, _FRAC_YAW], flags[r], cells[r, _CELL_FLAT])


@numba.njit(cache=True)
def geometry_kernel(pk, ty, roll, yaw, right, nan_outside, out, valid, outside):
    """Batch `lookup.points.geometry_point`: poses (n,), ``out`` (n, nslot, NFIELD), ``valid``
    (n, nslot), ``outside`` (n,) bool. Same bits, pipelined (GEOMETRY_LEAD, module docstring).
    """
    check_pose_layout(pk)
    _geometry_pipeline(pk, (ty, roll, yaw), right, nan_outside, (out, valid, outside),
                       _pose_ring())


@numba.njit(cache=True)
def _geometry_pipeline(pk, poses, right, nan_outside, outputs, ring):
    """`geometry_kernel` on ``poses`` (ty, roll, yaw) into ``outputs`` (out, valid, outside),
    with its `PoseRing`. (The arrays are taken out of the tuples and borrowed one by one:
    numba lost the writes through borrowed arrays held in a tuple.)"""
    pk = borrow(pk)
    ty, roll, yaw = poses
    out, valid, outside = outputs
    out, valid, outside = borrow(out), borrow(valid), borrow(outside)
    cells, fracs, flags = ring
    cells, fracs, flags = borrow(cells), borrow(fracs), borrow(flags)
    n = ty.shape[0]
    for i in range(n + GEOMETRY_LEAD):
        if i < n:
            _locate_ahead(pk, ty[i], roll[i], yaw[i], right, cells, fracs, flags, i)
        i1 = i - POSE_AHEAD
        if 0 <= i1 < n:
            _pose_prefetch_records(pk, cells, i1 & (RING - 1), NFIELD)
        k = i - GEOMETRY_LEAD
        if k >= 0:
            outside[k] = pose_blend(pk, _located(cells, fracs, flags, k), right, nan_outside,
                                    NFIELD, True, out[k], valid[k])[0]


@numba.njit(cache=True)
def forces_kernel(pk, ty, roll, yaw, xi, eta, phi, mu, load, load_is_approach, right,
                  nan_outside, out, res, valid, outside, creep_outside):
    """Batch `lookup.points.forces_point` over n poses: creepages and mu (n, nslot), load (n,);
    ``out`` (n, nslot, NFORCE), ``res`` (n, NRESULTANT), ``valid`` (n, nslot),
    ``outside`` (n,) and ``creep_outside`` (n, nslot) bool.

    Same arithmetic as `forces_point` (bit for bit), software-pipelined (module docstring): pose
    k + FORCES_LEAD is located, its mask and output lines prefetched, and the input lines of
    pose k + FORCES_INPUT_LEAD (11-13 % off 200 000 poses). (With the slot's flag and fields in
    one record and the prefetch guided by the mask, the pose prefetch takes 30 % off random
    poses; the earlier blind prefetch of the separate flag and field arrays cost more than it
    saved. The forces read record block A only: 8 words, one line, per corner and slot.)
    """
    check_layout(pk)
    nslot = int(pk[H_NSLOT])
    work = ForcesWork(np.empty((nslot, NFIELD)), np.zeros((RING, nslot), dtype=np.int64),
                      np.zeros((RING, nslot, _NR)), np.empty(RING),
                      np.zeros(RING, dtype=np.int64))
    _forces_pipeline(pk, (ty, roll, yaw, load), (xi, eta, phi, mu),
                     (load_is_approach, right, nan_outside),
                     ForcesOutputs(out, res, valid, outside, creep_outside), work, _pose_ring())


@numba.njit(cache=True)
def _forces_pipeline(pk, poses, creepages, mode, outputs, work, ring):
    """`forces_kernel` on ``poses`` (ty, roll, yaw, load), ``creepages`` (xi, eta, phi, mu) and
    ``mode`` (load_is_approach, right, nan_outside) into `ForcesOutputs`, with its `ForcesWork`
    and `PoseRing` (held by the caller, so borrowed here, one by one as in
    `_geometry_pipeline`)."""
    pk = borrow(pk)
    ty, roll, yaw, load = poses
    ty, roll, yaw, load = borrow(ty), borrow(roll), borrow(yaw), borrow(load)
    xi, eta, phi, mu = creepages
    xi, eta, phi, mu = borrow(xi), borrow(eta), borrow(phi), borrow(mu)
    load_is_approach, right, nan_outside = mode
    out, res, valid, outside, creep_outside = outputs
    out, res, valid, outside = borrow(out), borrow(res), borrow(valid), borrow(outside)
    creep_outside = borrow(creep_outside)
    geo, cell, rec, delta, masks = work
    geo, cell, rec, delta, masks = borrow(geo), borrow(cell), borrow(rec), borrow(delta), \
        borrow(masks)
    cells, fracs, flags = ring
    cells, fracs, flags = borrow(cells), borrow(fracs), borrow(flags)
    nslot = int(pk[H_NSLOT])
    d0, d1, d2 = creep_strides(pk)
    side = -1.0 if right else 1.0
    n = ty.shape[0]
    for i in range(n + FORCES_LEAD):
        if i < n:
            _locate_ahead(pk, ty[i], roll[i], yaw[i], right, cells, fracs, flags, i)
            row = i * nslot * NFORCE
            for e in range(0, nslot * NFORCE, _LINE):
                prefetch_write(out, row + e)
            if (i & (INPUT_LINE - 1)) == 0:  # the input streams
                ahead = i + INPUT_AHEAD
                prefetch_l1(ty, ahead)
                prefetch_l1(roll, ahead)
                prefetch_l1(yaw, ahead)
                prefetch_l1(load, ahead)
            ahead = (i + INPUT_AHEAD) * nslot
            prefetch_l1(xi, ahead)
            prefetch_l1(eta, ahead)
            prefetch_l1(phi, ahead)
            prefetch_l1(mu, ahead)
        i1 = i - POSE_AHEAD
        if 0 <= i1 < n:
            _pose_prefetch_records(pk, cells, i1 & (RING - 1), NF_FORCES)
        k = i - 2 * POSE_AHEAD  # geometry, load sharing, Hertz
        if 0 <= k < n:
            r = k & (RING - 1)
            v = valid[k]
            cbrt_load = cbrt(load[k])  # independent of the geometry: its latency overlaps it
            outside[k], bits = pose_blend(pk, _located(cells, fracs, flags, k), right,
                                          nan_outside, NF_FORCES, False, geo, v)
            masks[r] = bits
            delta[r] = common_approach(geo, v, load[k], load_is_approach)
            sole = is_sole(bits, load[k], load_is_approach)
            invalid_rows(out[k], bits, creep_outside[k])
            while bits:
                s = lowest_bit(bits)
                bits &= bits - 1
                N, a, b, p0, pen = slot_contact(geo, s, delta[r], sole, load[k], cbrt_load)
                write_contact(out[k], s, geo, N, a, b, p0, pen)
                creep_outside[k, s] = False
        m = k - SPLIT  # creep cells
        if 0 <= m < n:
            r = m & (RING - 1)
            bits = masks[r]
            while bits:
                s = lowest_bit(bits)
                bits &= bits - 1
                rec[r, s, _R_FX] = 0.0
                N = out[m, s, O_N]
                if not N > 0.0:
                    continue
                p, t0, t1, t2, t3, fxs, fys, mzs, co = creep_record(
                    pk, N, out[m, s, O_A], out[m, s, O_B], xi[m, s], eta[m, s], phi[m, s],
                    mu[m, s], side)
                creep_outside[m, s] = co
                cell[r, s] = p
                rec[r, s, _R_T0] = t0
                rec[r, s, _R_T1] = t1
                rec[r, s, _R_T2] = t2
                rec[r, s, _R_T3] = t3
                rec[r, s, _R_FX] = fxs
                rec[r, s, _R_FY] = fys
                rec[r, s, _R_MZ] = mzs
                if fxs != 0.0:
                    _creep_prefetch_corners(pk, d0, d1, p)
        j = m - CREEP_AHEAD  # creep forces, resultant
        if j >= 0:
            r = j & (RING - 1)
            bits = masks[r]
            while bits:
                s = lowest_bit(bits)
                bits &= bits - 1
                out[j, s, O_FX], out[j, s, O_FY], out[j, s, O_MZ] = creep_forces(
                    pk, d0, d1, d2, cell[r, s], rec[r, s, _R_T0], rec[r, s, _R_T1],
                    rec[r, s, _R_T2], rec[r, s, _R_T3], rec[r, s, _R_FX], rec[r, s, _R_FY],
                    rec[r, s, _R_MZ])
            resultant(out[j], masks[r], right, delta[r], res[j])
