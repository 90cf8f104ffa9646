"""The per-point njit API of the runtime: one query per call, on the packed table.

Each function takes the table as ``pk = Table.kernel_args()`` (`lookup.layout`), first checks
that it is one (`lookup.layout.check_layout`, O(1): a ValueError for any other array, never a
read outside it) and assumes clean other input (the `lookup.table.Table` methods validate).
They are callable from a user's own ``@njit`` code (examples/numba_loop.py) and are what the C
ABI wraps (`lookup.cabi`); the batch kernels of `lookup.pipelines` compute the same bits,
pipelined.

* `geometry_point`: the per-slot pose fields (columns `lookup.format.POSE_FIELD_INDEX`) at one
  pose, valid flags;
* `forces_point`: the contact forces of one wheel at one pose: geometry, load sharing
  (`lookup.physics.share_load`), Hertz scaling, creep forces from the creep table, the
  track-frame resultant (columns `FORCE_FIELDS`, `RESULTANT_FIELDS` of `lookup.layout`);
* `creep_point`: the normalised creep forces of one query (a/b, ux, uy, uphi), the spin
  unweighted (`lookup.similarity`);
* `kalker_coefficients` (one ln(a/b)) and `kalker_kernel` (a batch): Kalker's c_ij the forces
  use;
* `slot_count`, `shear_modulus`: header words a caller needs.

Interpolation rules: `lookup.interp`. Right wheel (``right=True``): the mirror y -> -y of
docs/CONVENTIONS.md. The table is read at (-ty, -roll, -yaw); creepages are given and forces
returned in the right contact's own right-handed frame (x forward, z the normal
(+sin g, cos g) in track (y, z), lateral axis (cos g, -sin g)), so eta, phi, Fy and Mz change
sign with respect to the mirrored left pair, and y_contact is returned in the track frame
(negative).
"""

import numba

from lookup._intrinsics import borrow, lowest_bit
from lookup.inline_math import cbrt
from lookup.interp import (
    creep_cell,
    creep_forces,
    creep_header,
    creep_interp,
    creep_record,
    creep_strides,
    pose_blend,
    pose_locate,
)
from lookup.interp import kalker_coefficients as _kalker_coefficients
from lookup.layout import (
    FORCE_FIELDS,
    K_C11,
    K_C22,
    K_C23,
    NF_FORCES,
    NFIELD,
    NFORCE,
    NRESULTANT,
    O_FX,
    O_FY,
    O_MZ,
    RESULTANT_FIELDS,
    check_creep_layout,
    check_layout,
    check_pose_layout,
    shear_modulus,
    slot_count,
)
from lookup.physics import (
    common_approach,
    invalid_rows,
    is_sole,
    resultant,
    slot_contact,
    write_contact,
)

__all__ = ["FORCE_FIELDS", "NFIELD", "NFORCE", "NRESULTANT", "RESULTANT_FIELDS", "creep_point",
           "forces_point", "geometry_point", "kalker_coefficients", "kalker_kernel",
           "shear_modulus", "slot_count"]


@numba.njit(cache=True, inline="always")
def creep_point(pk, a_over_b, ux, uy, uphi):
    """Normalised FASTSIM forces (fx, fy, mz, outside) from the creep table, one query.

    ``a_over_b`` ellipse ratio (-), ``ux, uy, uphi`` reduced creepages (-, unbounded, see
    `lookup.similarity`). fx = Fx/(mu N), fy = Fy/(mu N), mz = Mz/(mu N sqrt(ab)); ``outside``
    is True when ln(a/b) left the table's range (clamped).
    """
    check_creep_layout(pk)
    pk = borrow(pk)
    p, t0, t1, t2, t3, sign_x, sign_y, outside = creep_cell(pk, creep_header(pk), a_over_b,
                                                            ux, uy, uphi)
    d0, d1, d2 = creep_strides(pk)
    fx, fy, mz = creep_interp(pk, d0, d1, d2, p, t0, t1, t2, t3)
    return sign_x * fx, sign_y * fy, sign_y * mz, outside


@numba.njit(cache=True)
def geometry_point(pk, ty, roll, yaw, right, nan_outside, out, valid):
    """Per-slot pose fields at one pose into ``out`` (nslot, NFIELD), ``valid`` (nslot).

    Pose in SI (m, rad, rad) of the left wheel, or of the right wheel when ``right`` (read at
    the mirrored pose, y_contact returned negated). Returns ``outside`` (clamped, flagged).
    A slot is trilinear over the 8 corners (its fields continued where its contact does not
    exist); where its contact exists at some corners only, it is valid where its interpolated
    fold margin is >= 0. Where no slot is valid although some corner holds a contact, the slot
    of largest margin is used: a pose never loses all its contacts.
    """
    check_pose_layout(pk)
    pk = borrow(pk)
    return pose_blend(pk, pose_locate(pk, ty, roll, yaw, right), right, nan_outside, NFIELD,
                      True, out, valid)[0]


@numba.njit(cache=True)
def kalker_kernel(pk, log_ab, out):
    """Batch `kalker_coefficients`: ``log_ab`` (n,) ln(a/b), ``out`` (n, 3) c11, c22, c23."""
    check_layout(pk)
    for k in range(log_ab.shape[0]):
        out[k, K_C11], out[k, K_C22], out[k, K_C23] = _kalker_coefficients(pk, log_ab[k])


@numba.njit(cache=True, inline="always")
def kalker_coefficients(pk, log_ab):
    """Kalker's (c11, c22, c23) (-) the forces use at ``log_ab`` = ln(a/b)
    (`lookup.interp.kalker_coefficients`)."""
    check_layout(pk)
    return _kalker_coefficients(pk, log_ab)


@numba.njit(cache=True)
def forces_point(pk, ty, roll, yaw, xi, eta, phi, mu, load, load_is_approach, right,
                 nan_outside, geo, valid, out, res, creep_outside):
    """Contact forces of one wheel at one pose (frames in the module docstring).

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
    check_layout(pk)
    pk, geo, valid, out, res = borrow(pk), borrow(geo), borrow(valid), borrow(out), borrow(res)
    cbrt_load = cbrt(load)  # independent of the geometry: its latency overlaps it
    outside, bits = pose_blend(pk, pose_locate(pk, ty, roll, yaw, right), right, nan_outside,
                               NF_FORCES, False, geo, valid)
    delta = common_approach(geo, valid, load, load_is_approach)
    sole = is_sole(bits, load, load_is_approach)
    side = -1.0 if right else 1.0
    d0, d1, d2 = creep_strides(pk)
    invalid_rows(out, bits, creep_outside)
    todo = bits
    while todo:
        s = lowest_bit(todo)
        todo &= todo - 1
        N, a, b, p0, pen = slot_contact(geo, s, delta, sole, load, cbrt_load)
        write_contact(out, s, geo, N, a, b, p0, pen)
        creep_outside[s] = False
        out[s, O_FX] = out[s, O_FY] = out[s, O_MZ] = 0.0
        if N > 0.0:
            p, t0, t1, t2, t3, fxs, fys, mzs, co = creep_record(pk, N, a, b, xi[s], eta[s],
                                                                phi[s], mu[s], side)
            creep_outside[s] = co
            out[s, O_FX], out[s, O_FY], out[s, O_MZ] = creep_forces(
                pk, d0, d1, d2, p, t0, t1, t2, t3, fxs, fys, mzs)
    resultant(out, bits, right, delta, res)
    return outside
