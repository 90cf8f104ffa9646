"""The packed table: one C-contiguous float64 block that every kernel (and the C ABI) reads.

`pack` builds it from a table's parts (``Table.kernel_args()`` returns it), `unpack` gives views
back. One array and not a tuple of arrays: numba increments and decrements (atomically) the
reference count of every array an inlined kernel takes out of a tuple, which cost more than the
interpolation itself (with `lookup._intrinsics.borrow`, creep lookup 106 -> 65 ns per random
query); and the same block serves the C ABI (`lookup.cabi`). Layout (offsets in the header,
each part on a 64-byte line):

    header      HEADER words        `H_*` below: `PACK_VERSION`, node counts, creep scale, G,
                                    1/step of each uniform axis (`H_INVH_*`, 0: bisect), offsets
    pose axes ty_eff, roll, yaw     (m, rad, rad), strictly increasing; ty_eff = ty + k roll
                                    with the shear k (header `H_SHEAR`) and the ty range the
                                    table serves (`H_TYLO`, `H_TYHI`, `lookup.format.pose_box`)
    pose records A [ty_eff, roll, yaw, slot, RECORD_A]    the first FORCES_NFIELD pose fields
                                    (`lookup.format.POSE_FIELD_NAMES`; those the forces read:
                                    one 64-byte line), k_hertz = 0 where the slot holds
                                    neither a contact nor values continued from one
    pose records B [ty_eff, roll, yaw, slot, RECORD_B]    the other fields, zero-padded
    yaw bends   [ty_eff, roll, yaw, slot]  the clearance's second difference along yaw for the
                                    yaw cell above the node (`yaw_bends`): 2 MiB, read at a
                                    cell's 4 lower-yaw corners (the stencil's third yaw row of
                                    the records cost 30-50 ns more per contact)
    margin bends [ty_eff, roll, yaw, slot]  the same of the fold margin (`margin_bends`), read
                                    where a slot reads its margin
    cell masks  [cty, croll, cyaw, 2]  bit s of word 0 set: slot s holds a contact at a corner
                                    of the cell (and values at all 8); of word 1: not at all 8
                                    corners, or within `FOLD_NEAR` of its fold at one (the
                                    query reads the slot's fold margin: its validity, and the
                                    fold weights of `lookup.interp`)
    creep axes  ln(a/b), s, t, sigma  (`lookup.similarity.creep_coordinates`; s is warped
                                    about its split, header `H_SWARP`: `split_warp`)
    creep F     [ab, t, s + g, sigma + 5, 3]   (fx, fy, mz) on the folded domain, int16 fixed
                                    point (value = q * scale of its output, header words
                                    `H_FQ`..+2: 1.5e-5 of the output's largest |value|), four per
                                    word. Catmull-Rom along s and sigma reads 4 consecutive nodes
                                    per axis, so each axis carries a ghost node at either end
                                    (the quadratic through the 3 nodes next to it, the line
                                    through 2 on a 2-node axis) and sigma is stored as its two
                                    halves [-1, 0] and [0, 1], each with its ghosts (sigma = 0 is a
                                    kink of the forces, which no stencil crosses); with an s
                                    split at node j (header `H_SSPLIT`: FASTSIM's spin kink) s
                                    too is two parts, [0, j] and [j, ns - 1], each with its
                                    ghosts (g = 5; else g = 2, `s_ghosts`): a query reads
                                    2 x 2 x 4 rows of 4 sigma nodes x 3 outputs (12 int16, 24
                                    bytes) (`creep_extended`). Then 16 zero int16.
    kalker      [n, KALKER_RECORD]  c11, c22, c23 and a zero word on the uniform ln(a/b) nodes
                                    of the table's kalker/ group (the forces' c_ij)

Columns, so that no kernel addresses a field by a bare number: `P_*` pose fields (from
`lookup.format.POSE_FIELD_INDEX`), `O_*` per-contact outputs of the forces (`FORCE_FIELDS`),
`R_*` per-pose outputs (`RESULTANT_FIELDS`), `C_*` creep outputs (`CREEP_FIELDS`), `K_*`
Kalker coefficients (`KALKER_FIELDS`). Numpy only, but for the njit accessors and `layout_error`
(the O(1) check of a block every kernel entry point makes) at the end.
"""

import math

import numba
import numpy as np

from lookup.format import (
    FORCES_NFIELD,
    KALKER_ARRAYS,
    POSE_FIELD_INDEX,
    S_WARP_MAX,
    pose_box,
    warp_ok,
)

NFIELD = len(POSE_FIELD_INDEX)
P_GAP = POSE_FIELD_INDEX["gap"]
P_GAMMA = POSE_FIELD_INDEX["gamma"]
P_YC = POSE_FIELD_INDEX["y_contact"]
P_ZC = POSE_FIELD_INDEX["z_contact"]
P_XC = POSE_FIELD_INDEX["x_contact"]
P_A1 = POSE_FIELD_INDEX["a1"]
P_B1 = POSE_FIELD_INDEX["b1"]
P_K = POSE_FIELD_INDEX["k_hertz"]
P_MARGIN = POSE_FIELD_INDEX["margin"]
assert max(P_GAP, P_GAMMA, P_YC, P_ZC, P_XC, P_A1, P_B1, P_K) < FORCES_NFIELD
#: Pose fields the forces interpolate: whole groups of 4 (`lookup._intrinsics.blend_rows`).
NF_FORCES = -(-FORCES_NFIELD // 4) * 4

#: Per-contact output columns of the forces (SI; forces of the rail on the wheel, in the
#: contact frame; ``penetration`` = common approach minus the slot's gap, m).
FORCE_FIELDS = (
    "Fx", "Fy", "Mz", "N", "a", "b", "p0", "gamma", "penetration",
    "x_contact", "y_contact", "z_contact",
)  # fmt: skip
NFORCE = len(FORCE_FIELDS)
O_FX, O_FY, O_MZ, O_N, O_A, O_B, O_P0, O_GAMMA, O_PEN, O_XC, O_YC, O_ZC = (
    FORCE_FIELDS.index(n) for n in ("Fx", "Fy", "Mz", "N", "a", "b", "p0", "gamma",
                                    "penetration", "x_contact", "y_contact", "z_contact"))
#: Per-pose output columns of the forces: resultant of all contacts in the track frame (N),
#: total normal load (N) and common approach (m).
RESULTANT_FIELDS = ("Fx_track", "Fy_track", "Fz_track", "N_total", "approach")
NRESULTANT = len(RESULTANT_FIELDS)
R_FX, R_FY, R_FZ, R_NTOTAL, R_APPROACH = (
    RESULTANT_FIELDS.index(n) for n in ("Fx_track", "Fy_track", "Fz_track", "N_total", "approach"))
#: Output columns of the creep lookup: fx = Fx/(mu N), fy = Fy/(mu N), mz = Mz/(mu N sqrt(ab)).
CREEP_FIELDS = ("fx", "fy", "mz")
C_FX, C_FY, C_MZ = (CREEP_FIELDS.index(n) for n in ("fx", "fy", "mz"))
#: Kalker's coefficients, columns of `lookup.points.kalker_kernel` and of a kalker record.
KALKER_FIELDS = tuple(KALKER_ARRAYS)
K_C11, K_C22, K_C23 = (KALKER_FIELDS.index(n) for n in ("c11", "c22", "c23"))
KALKER_RECORD = 4  # words per kalker node: c11, c22, c23, 0

#: Version of the packed layout (header word `H_VERSION`); `lookup.cabi` checks it.
PACK_VERSION = 14
#: Header words (float64 each; counts and offsets are exact integers). The first pose axis
#: ("ty": `H_NTY`, `H_TY`, `H_INVH_TY`) is the sheared ty_eff = ty + k roll.
H_VERSION, H_NTY, H_NROLL, H_NYAW, H_NSLOT, H_NFIELD = 0, 1, 2, 3, 4, 5
H_NAB, H_NS, H_NT, H_NSIGMA, H_SCALE, H_G = 6, 7, 8, 9, 10, 11
#: 1/step of the axes ty_eff, roll, yaw, ln(a/b), s, t, sigma, in that order (0: not uniform).
PACK_AXES = ("ty_eff", "roll", "yaw", "log_ab", "s", "t", "sigma")
H_INVH = 12
H_INVH_TY, H_INVH_ROLL, H_INVH_YAW, H_INVH_AB, H_INVH_S, H_INVH_T, H_INVH_SIGMA = (
    H_INVH + i for i in range(len(PACK_AXES)))
H_TY, H_ROLL, H_YAW, H_A, H_B, H_CELLS = 19, 20, 21, 22, 23, 24  # offsets
H_LOG_AB, H_S, H_T, H_SIGMA, H_F = 25, 26, 27, 28, 29  # offsets (H_F: of the int16 block)
H_LENGTH = 30  # total length of the packed array
H_NK, H_KC, H_KX0, H_KINVH = 31, 32, 33, 34  # kalker: nodes, offset, first ln(a/b), 1/step
H_FQ = 35  # scale of the int16 creep values of fx, fy, mz (words 35, 36, 37)
H_FMAX = 38  # the largest hypot(fx, fy) of the creep nodes held: the interpolant's bound
#: the pose grid's shear k (m/rad) and the ty range it serves (m): a query's ty is clamped to
#: [H_TYLO, H_TYHI] (and flagged outside it), then located at ty + k roll on the ty_eff axis
H_SHEAR, H_TYLO, H_TYHI = 39, 40, 41
H_BEND = 42  # offset of the yaw bends of the clearance (`yaw_bends`)
#: the creep table's spin exponent q: its spin weight is (a/b)^q above a/b = 1, (a/b)^(1 - q)
#: below (`lookup.similarity.spin_weight`)
H_SPIN = 43
H_MBEND = 44  # offset of the yaw bends of the fold margin (`margin_bends`)
#: the creep map's magnitude exponent qm and s power p (`lookup.similarity`), and the s node j
#: at which the creep block splits its s axis (0: none; `creep_extended`)
H_QM, H_SPOW, H_SSPLIT = 45, 46, 47
#: the strength beta of the s axis's warp about its split (0: none;
#: `lookup.similarity.split_warp`)
H_SWARP = 48
HEADER = 56  # words 49 .. 55 are free (zero)
assert H_INVH_SIGMA < H_TY
#: Words per slot record in pose block A (the forces' fields) and block B (the others).
RECORD_A, RECORD_B = NF_FORCES, -(-(NFIELD - NF_FORCES) // 4) * 4
assert P_K < RECORD_A and NFIELD - RECORD_A <= RECORD_B and P_MARGIN >= RECORD_A
#: Words per cell of the cell masks: the slots with a contact, those that read their fold margin.
CELL_WORDS = 2
#: Fold margin (grid steps) below which a slot's cell reads its margin and interpolates its
#: fields with the fold weights (`lookup.interp`): there they move like sqrt(margin).
FOLD_NEAR = 1.5
#: Squared residual of sqrt(margin) from its linear fit over a cell below which the fold
#: weights are the trilinear ones (sqrt(margin) is then linear there).
FOLD_RESIDUAL = 1e-6
#: Most slots a cell mask holds (bits of a float64 mantissa).
MAX_SLOTS = 52
#: Outputs per creep node (fx, fy, mz).
CREEP_NOUT = 3
#: Ghost nodes the extended creep block adds to the s axis (one per end) and to sigma (two
#: halves with one per end, less the shared node 0: `creep_extended`).
CREEP_SIGMA_GHOSTS = 5
#: Largest |int16| of the creep block, the quanta kept free below it for the ghosts of the
#: rounded nodes (`creep_quantised`), and the block's closing zeros.
CREEP_QMAX, CREEP_QMARGIN, CREEP_PAD = 32767, 32, 16


def inv_step(axis: np.ndarray) -> float:
    """1/step if the axis is uniform (to 1e-12 relative), else 0 (the kernels then bisect)."""
    if axis.size < 2:
        return 0.0
    d = np.diff(axis)
    if np.all(np.abs(d - d[0]) <= 1e-12 * abs(d[0])):
        return float((axis.size - 1) / (axis[-1] - axis[0]))
    return 0.0


def yaw_bends(gap: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Per node and slot, the second difference along yaw of the clearance (the stored gap,
    (nty, nroll, nyaw, nslot), m) for the yaw cell above the node: over the yaw nodes (k - 1,
    k, k + 1), or (0, 1, 2) for the first cell; 0 where a node of it holds nothing (NaN), on
    the last yaw node, and on a yaw axis that is not uniform or has fewer than 3 nodes. The
    runtime adds -t (1 - t)/2 times its bilinear blend over the cell's 4 (ty_eff, roll)
    corners to the clearance (`lookup.interp`): a parabola along yaw is then exact.

    A yawed wheel's clearance is nearly a parabola in yaw (a flange flank's: -1.6 m/rad^2 on
    S1002/UIC60, constant over +-20 mrad), which linear interpolation over 5 mrad missed by
    up to 5 um: in two-point flange contact that shared the load wrongly by 2-5 % of N."""
    g = np.asarray(gap, dtype=np.float64)
    out = np.zeros(g.shape)
    n = g.shape[2]
    if n < 3 or inv_step(np.asarray(yaw, dtype=np.float64)) == 0.0:
        return out
    d2 = g[:, :, :-2] - 2.0 * g[:, :, 1:-1] + g[:, :, 2:]  # centred at the nodes 1 .. n-2
    out[:, :, 0] = d2[:, :, 0]  # the first cell: centred at node 1
    out[:, :, 1:-1] = d2  # the cell above node k: centred at k
    return np.where(np.isfinite(out), out, 0.0)


#: The fold margin's cap (grid steps, `tablegen.table.slots.fold_distance`): a margin this far
#: from zero says "far from the fold", not where it is, and bends nothing (`margin_bends`).
MARGIN_CAP = 2.0


def margin_bends(margin: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """`yaw_bends` of the slots' fold margins (grid steps, (nty, nroll, nyaw, nslot)): 0 where
    one of the three margins is NaN or at its cap (`MARGIN_CAP`). The runtime adds the
    parabola to the margin it interpolates next to a fold (`lookup.interp._fold_weights`): a
    fold surface that bends along yaw like the clearance (a flange flank's, and tread folds
    too, by up to 0.08 grid steps of ty at mid-yaw) is then placed between the yaw nodes as
    well as on them."""
    m = np.asarray(margin, dtype=np.float64)
    return yaw_bends(np.where(np.abs(m) < MARGIN_CAP, m, np.nan), yaw)


def cell_masks(valid: np.ndarray, margin: np.ndarray | None = None) -> np.ndarray:
    """Per cell of the pose grid, the two bit masks of the packed table's cell block.

    ``valid`` (nty, nroll, nyaw, nslot) uint8 codes (`lookup.format.VALID_CONTACT` = 1: a
    contact, `VALID_CONTINUED` = 2: values continued from one, 0: nothing); ``margin`` the
    slots' fold margins (grid steps, same shape; None: no fold is near). Returns float64
    (max(nty-1, 1), ..., 2) holding the integer masks (a length-one axis has one cell, its
    node): word 0 the slots with a contact at one of the 8 corners, word 1 those of them that
    read their fold margin in the cell: without a contact at all 8 corners, or within
    `FOLD_NEAR` steps of their fold at a corner (the fold weights of `lookup.interp`). Raises
    ValueError where a slot of word 0 has no values at a corner (a table whose slots were not
    continued).
    """
    v = np.asarray(valid)
    if v.shape[3] > MAX_SLOTS:
        raise ValueError(f"{v.shape[3]} slots: the packed table holds at most {MAX_SLOTS}")
    near = np.zeros(v.shape, dtype=bool) if margin is None else (
        np.abs(np.where(v != 0, margin, np.inf)) < FOLD_NEAR)
    some, every, held = v == 1, v == 1, v != 0
    for ax in range(3):
        if v.shape[ax] > 1:
            def pair(a, ax=ax):
                return (np.take(a, range(a.shape[ax] - 1), axis=ax),
                        np.take(a, range(1, a.shape[ax]), axis=ax))
            lo, hi = pair(some)
            some = lo | hi
            lo, hi = pair(every)
            every = lo & hi
            lo, hi = pair(held)
            held = lo & hi
            lo, hi = pair(near)
            near = lo | hi
    if np.any(some & ~held):
        raise ValueError("pose table: a slot holds a contact at a corner of a cell but no "
                         "values at another (its fields were not continued: rebuild the table)")
    bits = (1 << np.arange(v.shape[3], dtype=np.int64))
    return np.stack([(some.astype(np.int64) * bits).sum(axis=3),
                     ((some & (~every | near)).astype(np.int64) * bits).sum(axis=3)],
                    axis=-1).astype(np.float64)


def _ghosts(v: np.ndarray, axis: int) -> np.ndarray:
    """``v`` with a ghost node before and after along ``axis``: the quadratic through the 3
    nodes next to each end (the line through 2 on a 2-node axis), so that Catmull-Rom with
    them reproduces quadratics (lines) up to the ends."""
    v = np.moveaxis(v, axis, 0)
    if v.shape[0] >= 3:
        lo = 3.0 * v[0] - 3.0 * v[1] + v[2]
        hi = 3.0 * v[-1] - 3.0 * v[-2] + v[-3]
    else:
        lo, hi = 2.0 * v[0] - v[1], 2.0 * v[1] - v[0]
    return np.moveaxis(np.concatenate([lo[None], v, hi[None]]), 0, axis)


@numba.njit(cache=True, inline="always")
def s_ghosts(split: int) -> int:
    """Ghost rows of the extended creep block along s: 2, or 5 with a split (`creep_extended`)."""
    return 5 if split > 0 else 2


def creep_extended(F: np.ndarray, split: int = 0) -> np.ndarray:
    """The creep block's node values before quantisation: ``F`` (nab, ns, nt, nsigma, 3) on the
    table's nodes (nsigma odd, node (nsigma - 1)/2 at sigma = 0) to (nab, nt, ns + 2,
    nsigma + 5, 3): t before s, s with its ghosts, sigma as the halves [-1, 0] and [0, 1], each
    with its ghosts (`_ghosts`), side by side (`creep_nodes` is the inverse). With ``split`` =
    j > 0, s too is two parts, nodes [0, j] and [j, ns - 1], each with its ghosts (ns + 5 rows):
    no cubic spans node j, where FASTSIM's spin kink lies (`lookup.similarity`)."""
    c = (F.shape[3] - 1) // 2
    E = np.transpose(np.asarray(F, dtype=np.float64), (0, 2, 1, 3, 4))
    E = _split_ghosts(E, 2, split) if split > 0 else _ghosts(E, 2)
    return _split_ghosts(E, 3, c)


def _split_ghosts(v: np.ndarray, axis: int, j: int) -> np.ndarray:
    """``v`` as its parts [0, j] and [j, n - 1] along ``axis``, each with its ghosts."""
    lo = np.take(v, np.arange(j + 1), axis=axis)
    hi = np.take(v, np.arange(j, v.shape[axis]), axis=axis)
    return np.concatenate([_ghosts(lo, axis), _ghosts(hi, axis)], axis=axis)


def _split_nodes(E: np.ndarray, axis: int, j: int) -> np.ndarray:
    """The nodes of a `_split_ghosts` block along ``axis`` (split at node j)."""
    n = E.shape[axis] - 5
    keep = np.r_[1:j + 2, j + 5:n + 4]
    return np.take(E, keep, axis=axis)


def creep_nodes(E: np.ndarray, split: int = 0) -> np.ndarray:
    """The node values (nab, ns, nt, nsigma, 3) of an extended creep block (`creep_extended`,
    s split at node ``split``, 0: none)."""
    F = _split_nodes(E, 3, (E.shape[3] - 5) // 2)
    F = _split_nodes(F, 2, split) if split > 0 else F[:, :, 1:-1]
    return np.transpose(F, (0, 2, 1, 3, 4))


def creep_quantised(F: np.ndarray, split: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``creep_extended(F)`` as int16 and the scale of each output (value = q * scale): the
    nodes rounded to nearest, the ghosts the exact integer quadratics of the rounded nodes
    (3 q1 - 3 q2 + q3: a ghost adds no rounding of its own, so the block is exact for what its
    nodes sample), the scale such that the largest |value| of an output, ghosts included, is
    CREEP_QMAX - CREEP_QMARGIN quanta (rounding the nodes moves a ghost by 3.5 quanta at most,
    a corner ghost of both axes by 24.5)."""
    top = np.max(np.abs(creep_extended(F, split)), axis=(0, 1, 2, 3))
    scale = np.where(top > 0.0, top / (CREEP_QMAX - CREEP_QMARGIN), 1.0)
    return creep_extended(np.rint(F / scale), split).astype(np.int16), scale


def pack(ty: np.ndarray, roll: np.ndarray, yaw: np.ndarray, values: np.ndarray,
         valid: np.ndarray, log_ab: np.ndarray, s: np.ndarray, t: np.ndarray,
         sigma: np.ndarray, F: np.ndarray, creep_scale: float, G: float,
         kalker_log_ab: np.ndarray, kalker_c: np.ndarray, shear: float = 0.0,
         spin_exponent: float = 0.5, magnitude_exponent: float | None = None,
         s_power: float = 1.0, s_split: int = 0, s_warp: float = 0.0) -> np.ndarray:
    """The packed table of the module docstring from its parts (SI; checked for shape only).

    ``ty`` is the first pose axis, ty_eff = ty + ``shear`` roll (m/rad; 0: a plain ty axis);
    ``values`` (nty, nroll, nyaw, nslot, NFIELD), ``valid`` (nty, nroll, nyaw, nslot) codes
    (`cell_masks`; a bool array: every True a contact),
    ``F`` (nab, ns, nt, nsigma, 3), finite, nsigma odd, held as int16 (`creep_quantised`:
    rounded to 1.5e-5 of each output's largest |value|, two orders below the table's own
    interpolation and FASTSIM errors; a quarter of the bytes of float64); axes increasing;
    ``creep_scale`` c, ``spin_exponent`` q, ``magnitude_exponent`` qm (None: q) and
    ``s_power`` p: the creep map (`lookup.similarity`; the defaults are sqrt(a/b) on both
    sides of a/b = 1 and s = M/(M + c)); ``s_split`` the s node at which the creep block
    splits its s axis (0: none, else 2 <= j <= ns - 3; `creep_extended`), ``s_warp`` the
    strength of the s axis's warp about it (0: none; `lookup.similarity.split_warp`, `warp_ok`);
    ``G`` shear modulus (Pa); ``kalker_log_ab`` (n,)
    uniform ln(a/b) nodes, ``kalker_c`` (n, 3) c11, c22, c23 there (the table's kalker/ group).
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
    if np.shape(F) != (nab, ns, nt, nsig, CREEP_NOUT):
        raise ValueError(f"creep F {np.shape(F)}, axes give {(nab, ns, nt, nsig, CREEP_NOUT)}")
    if ns < 2 or nt < 2 or nsig < 3 or nsig % 2 == 0:
        raise ValueError("the creep axes s, t need two nodes at least, sigma an odd count >= 3 "
                         "(a node at sigma = 0)")
    valid = np.asarray(valid).astype(np.uint8)
    held = valid != 0
    if np.any(held & ~(values[..., P_K] > 0.0)):
        raise ValueError("pose k_hertz <= 0 or NaN where valid: the packed block marks empty "
                         "slots with 0")
    rec_a = values[..., :RECORD_A].copy()  # a slot's fields the forces read and its flag
    rec_a[..., P_K] = np.where(held, values[..., P_K], 0.0)
    rec_b = np.zeros(values.shape[:4] + (RECORD_B,))
    rec_b[..., :NFIELD - RECORD_A] = values[..., RECORD_A:]
    F = np.asarray(F, dtype=np.float64)
    if not np.all(np.isfinite(F)):
        raise ValueError("creep F holds values that are not finite")
    qm = spin_exponent if magnitude_exponent is None else magnitude_exponent
    if not all(math.isfinite(v) for v in (spin_exponent, qm, s_power)) or s_power < 1.0:
        raise ValueError(f"creep map: exponents {spin_exponent!r}, {qm!r} and power "
                         f"{s_power!r} must be finite, the power >= 1")
    if s_split != int(s_split) or not (s_split == 0 or 2 <= s_split <= ns - 3):
        raise ValueError(f"creep s split {s_split!r}: 0 or a node 2 .. {ns - 3}")
    if not warp_ok(s_split / (ns - 1) if s_split else 0.0, float(s_warp)):
        raise ValueError(f"creep s warp {s_warp!r} about the split at node {s_split}: not a "
                         "monotone coordinate (`lookup.similarity.warp_ok`)")
    q, fscale = creep_quantised(F, int(s_split))
    i16 = np.zeros(-(-(q.size + CREEP_PAD) // 4) * 4, dtype=np.int16)
    i16[:q.size] = q.ravel()
    kx = np.asarray(kalker_log_ab, dtype=np.float64).ravel()
    kinv = inv_step(kx)
    if kx.size < 2 or kinv == 0.0 or np.shape(kalker_c) != (kx.size, len(KALKER_FIELDS)):
        raise ValueError(f"kalker: need a uniform axis of >= 2 nodes and (n, 3) coefficients, "
                         f"got {kx.size} nodes (uniform: {kinv != 0.0}), {np.shape(kalker_c)}")
    kal = np.zeros((kx.size, KALKER_RECORD))
    kal[:, :len(KALKER_FIELDS)] = kalker_c
    parts = [*axes[:3], rec_a, rec_b, cell_masks(valid, values[..., P_MARGIN]),
             yaw_bends(values[..., P_GAP], axes[2]), margin_bends(values[..., P_MARGIN], axes[2]),
             *axes[3:], i16.view(np.float64), kal]
    keys = [H_TY, H_ROLL, H_YAW, H_A, H_B, H_CELLS, H_BEND, H_MBEND, H_LOG_AB, H_S, H_T,
            H_SIGMA, H_F, H_KC]
    head = np.zeros(HEADER)
    head[[H_VERSION, H_NTY, H_NROLL, H_NYAW, H_NSLOT, H_NFIELD]] = (PACK_VERSION, nty, nroll,
                                                                    nyaw, nslot, NFIELD)
    head[[H_NAB, H_NS, H_NT, H_NSIGMA, H_SCALE, H_G]] = (nab, ns, nt, nsig, creep_scale, G)
    head[H_INVH:H_INVH + len(PACK_AXES)] = [inv_step(a) for a in axes]
    head[[H_NK, H_KX0, H_KINVH]] = (kx.size, kx[0], kinv)
    head[H_FQ:H_FQ + CREEP_NOUT] = fscale
    head[[H_SPIN, H_QM, H_SPOW, H_SSPLIT, H_SWARP]] = (spin_exponent, qm, s_power, s_split,
                                                       s_warp)
    if not math.isfinite(shear):
        raise ValueError(f"pose shear {shear!r} m/rad is not finite")
    box = pose_box((axes[0][0], axes[0][-1]), (axes[1][0], axes[1][-1]), shear)
    if not box[0] <= box[1]:
        raise ValueError(f"the pose grid serves no ty: ty_eff [{axes[0][0]:.6g}, "
                         f"{axes[0][-1]:.6g}] m is narrower than shear {shear:g} m/rad times "
                         "the roll range")
    head[[H_SHEAR, H_TYLO, H_TYHI]] = (shear, *box)
    held = np.rint(F / fscale) * fscale  # the node values the block holds
    head[H_FMAX] = float(np.hypot(held[..., 0], held[..., 1]).max())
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
    ``records_a``, ``records_b``, ``F_int16`` (the extended creep block, `creep_extended`) and
    ``kalker`` (n, 4)); ``values`` (the pose fields of both record blocks), ``held`` (k_hertz
    != 0: a contact or values continued from one), ``F_scale`` (3,), ``F`` (the node values
    the block holds, `creep_nodes`), ``kalker_log_ab`` and ``kalker_c`` (n, 3) are new
    arrays."""
    n = {k: int(pk[h]) for k, h in (("ty", H_NTY), ("roll", H_NROLL), ("yaw", H_NYAW),
                                   ("slot", H_NSLOT), ("ab", H_NAB), ("s", H_NS), ("t", H_NT),
                                   ("sigma", H_NSIGMA))}
    p3 = (n["ty"], n["roll"], n["yaw"])
    shapes = {
        "ty": (n["ty"],), "roll": (n["roll"],), "yaw": (n["yaw"],),
        "records_a": p3 + (n["slot"], RECORD_A), "records_b": p3 + (n["slot"], RECORD_B),
        "cells": tuple(max(m - 1, 1) for m in p3) + (CELL_WORDS,),
        "bends": p3 + (n["slot"],), "margin_bends": p3 + (n["slot"],),
        "log_ab": (n["ab"],), "s": (n["s"],), "t": (n["t"],), "sigma": (n["sigma"],),
        "F_int16": (n["ab"], n["t"], n["s"] + s_ghosts(int(pk[H_SSPLIT])),
                    n["sigma"] + CREEP_SIGMA_GHOSTS, CREEP_NOUT),
        "kalker": (int(pk[H_NK]), KALKER_RECORD),
    }  # fmt: skip
    heads = dict(ty=H_TY, roll=H_ROLL, yaw=H_YAW, records_a=H_A, records_b=H_B, cells=H_CELLS,
                 bends=H_BEND, margin_bends=H_MBEND,
                 log_ab=H_LOG_AB, s=H_S, t=H_T, sigma=H_SIGMA, F_int16=H_F, kalker=H_KC)
    out = {}
    for name, shape in shapes.items():
        off = int(pk[heads[name]])
        size = int(np.prod(shape))
        if name == "F_int16":
            out[name] = pk[off:].view(np.int16)[:size].reshape(shape)
        else:
            out[name] = pk[off:off + size].reshape(shape)
    out["F_scale"] = pk[H_FQ:H_FQ + CREEP_NOUT].copy()
    out["F"] = creep_nodes(out["F_int16"] * out["F_scale"], int(pk[H_SSPLIT]))
    a, b = out["records_a"], out["records_b"]
    out["held"] = a[..., P_K] != 0.0
    out["values"] = np.concatenate([a, b[..., :NFIELD - RECORD_A]], axis=-1)
    nk = out["kalker"].shape[0]
    out["kalker_log_ab"] = pk[H_KX0] + np.arange(nk) / pk[H_KINVH]
    out["kalker_c"] = out["kalker"][:, :len(KALKER_FIELDS)].copy()
    return out


@numba.njit(cache=True, inline="always")
def slot_count(pk):
    """Number of contact slots of a packed table (the length of the per-slot work arrays).
    Raises ValueError if ``pk`` is not a packed table (`layout_error`)."""
    check_layout(pk)
    return int(pk[H_NSLOT])


@numba.njit(cache=True, inline="always")
def shear_modulus(pk):
    """Shear modulus G (Pa) of the table's material (for `lookup.similarity.flexibilities`).
    Raises ValueError if ``pk`` is not a packed table (`layout_error`)."""
    check_layout(pk)
    return pk[H_G]


#: Codes of `layout_error` (0: a sound packed table of this layout).
LAYOUT_OK, LAYOUT_SHORT, LAYOUT_VERSION, LAYOUT_POSE, LAYOUT_CREEP, LAYOUT_KALKER = range(6)
LAYOUT_MESSAGES = ("ok", "buffer shorter than its header or its declared length",
                   "not this packed layout (version word or field count)",
                   "pose part: a count, offset, extent or axis out of range",
                   "creep part: a count, offset, extent or axis out of range",
                   "kalker part: a count, offset, extent or step out of range")


@numba.njit(cache=True, inline="always")
def _whole(v):
    """``v`` is an integer (False for NaN)."""
    return v == math.floor(v)


@numba.njit(cache=True, inline="always")
def _span(pk, h, size, length):
    """The part at header offset word ``h`` spans ``size`` words inside [HEADER, length) (a
    fractional offset or count is truncated by the kernels, which only shortens the part)."""
    off = pk[h]
    return (off >= HEADER) & (off + size <= length)


@numba.njit(cache=True, inline="always")
def _head_ok(pk, n):
    """The block is at least its header, of this layout, and its declared length <= n."""
    if n < HEADER or pk.shape[0] < n:
        return False
    length = pk[H_LENGTH]
    return ((pk[H_VERSION] == PACK_VERSION) & (pk[H_NFIELD] == NFIELD) & (length >= HEADER)
            & (length <= n))


@numba.njit(cache=True, inline="always")
def pose_spans_ok(pk):
    """The pose part's counts are in range and its parts (axes, records, cell masks) inside
    the declared length, from header words alone (after `_head_ok`)."""
    nty, nroll, nyaw, nslot = pk[H_NTY], pk[H_NROLL], pk[H_NYAW], pk[H_NSLOT]
    length = pk[H_LENGTH]
    lim = 1e15  # counts (and their products below) stay exact integers in float64
    nodes = nty * nroll * nyaw * nslot
    cells = max(nty - 1.0, 1.0) * max(nroll - 1.0, 1.0) * max(nyaw - 1.0, 1.0)
    return ((nty >= 1.0) & (nroll >= 1.0) & (nyaw >= 1.0) & (nslot >= 1.0) & (nty < lim)
            & (nroll < lim) & (nyaw < lim) & (nslot <= MAX_SLOTS)
            & _span(pk, H_TY, nty, length) & _span(pk, H_ROLL, nroll, length)
            & _span(pk, H_YAW, nyaw, length) & _span(pk, H_A, nodes * RECORD_A, length)
            & _span(pk, H_B, nodes * RECORD_B, length)
            & _span(pk, H_CELLS, CELL_WORDS * cells, length)
            & _span(pk, H_BEND, nodes, length) & _span(pk, H_MBEND, nodes, length))


@numba.njit(cache=True, inline="always")
def creep_spans_ok(pk):
    """`pose_spans_ok` for the creep part (axes, extended int16 block and its closing zeros)."""
    nab, ns, nt, nsig = pk[H_NAB], pk[H_NS], pk[H_NT], pk[H_NSIGMA]
    length = pk[H_LENGTH]
    lim = 1e15
    split = pk[H_SSPLIT]
    ghosts = 5.0 if split > 0.0 else 2.0
    words = 0.25 * (nab * nt * (ns + ghosts) * (nsig + CREEP_SIGMA_GHOSTS) * CREEP_NOUT
                    + CREEP_PAD)
    return ((nab >= 1.0) & (ns >= 2.0) & (nt >= 2.0) & (nsig >= 3.0) & (nab < lim)
            & ((split == 0.0) | ((split >= 2.0) & (split <= ns - 3.0)
                                 & (split == math.floor(split))))
            & (pk[H_SPOW] >= 1.0) & (pk[H_SPOW] < lim) & (abs(pk[H_QM]) < lim)
            & (pk[H_SWARP] >= 0.0) & (pk[H_SWARP] <= S_WARP_MAX)  # monotone: `pack` checks
            & (ns < lim) & (nt < lim) & (nsig < lim)
            & _span(pk, H_LOG_AB, nab, length) & _span(pk, H_S, ns, length)
            & _span(pk, H_T, nt, length) & _span(pk, H_SIGMA, nsig, length)
            & _span(pk, H_F, words, length))


@numba.njit(cache=True, inline="always")
def kalker_spans_ok(pk):
    """`pose_spans_ok` for the kalker part."""
    nk = pk[H_NK]
    return (nk >= 2.0) & (nk < 1e15) & _span(pk, H_KC, nk * KALKER_RECORD, pk[H_LENGTH])


@numba.njit(cache=True, inline="always")
def _whole(v):
    """``v`` is an integer (False for NaN)."""
    return v == math.floor(v)


@numba.njit(cache=True)
def _values_ok(pk, h_counts, axes):
    """Counts and offsets are integers; each axis (offset word, count word, 1/step word) has
    finite ordered ends and a finite 1/step >= 0 (after the spans are known to be inside)."""
    for h in h_counts:
        if not _whole(pk[h]):
            return False
    for h_off, h_n, h_invh in axes:
        o = int(pk[h_off])
        x0 = pk[o]
        xn = pk[o + int(pk[h_n]) - 1]
        g = pk[h_invh]
        if not (x0 <= xn and abs(x0) < math.inf and abs(xn) < math.inf and g >= 0.0
                and g < math.inf):
            return False
    return True


@numba.njit(cache=True, inline="always")
def _box_ok(pk):
    """The shear and the ty range served are finite and ordered."""
    lo, hi = pk[H_TYLO], pk[H_TYHI]
    return abs(pk[H_SHEAR]) < math.inf and abs(lo) < math.inf and abs(hi) < math.inf and lo <= hi


@numba.njit(cache=True)
def layout_error(pk, n):
    """Check a packed table of ``n`` float64 words before any kernel reads it: 0
    (`LAYOUT_OK`) or the `LAYOUT_*` code of the first defect (`LAYOUT_MESSAGES`).

    Checks, against ``n`` (O(1), about 60 words): the version word and field count; every
    node and slot count in range (1 <= nslot <= MAX_SLOTS); every part's offset and extent
    inside the declared length, and the declared length <= n (what `table_ok` checks on every
    call: with the kernels' own clamping of indices and slot masks, `lookup.interp`, it keeps
    every read inside the block); and the values: counts and offsets integers, the ends and
    steps of every axis finite and ordered, the pose shear and ty range finite (without them a
    kernel reads inside the block but serves garbage). A table's integrity is
    `lookup.format`'s check at open.
    """
    if not _head_ok(pk, n):
        return LAYOUT_VERSION if n >= HEADER and pk.shape[0] >= n and (
            pk[H_VERSION] != PACK_VERSION or pk[H_NFIELD] != NFIELD) else LAYOUT_SHORT
    if not (pose_spans_ok(pk) and _values_ok(
            pk, (H_NTY, H_NROLL, H_NYAW, H_NSLOT, H_TY, H_ROLL, H_YAW, H_A, H_B, H_CELLS,
                 H_BEND, H_MBEND),
            ((H_TY, H_NTY, H_INVH_TY), (H_ROLL, H_NROLL, H_INVH_ROLL),
             (H_YAW, H_NYAW, H_INVH_YAW))) and _box_ok(pk)):
        return LAYOUT_POSE
    if not (creep_spans_ok(pk) and _values_ok(
            pk, (H_NAB, H_NS, H_NT, H_NSIGMA, H_LOG_AB, H_S, H_T, H_SIGMA, H_F),
            ((H_LOG_AB, H_NAB, H_INVH_AB), (H_S, H_NS, H_INVH_S), (H_T, H_NT, H_INVH_T),
             (H_SIGMA, H_NSIGMA, H_INVH_SIGMA)))):
        return LAYOUT_CREEP
    if not (kalker_spans_ok(pk) and _whole(pk[H_NK]) and _whole(pk[H_KC])
            and abs(pk[H_KX0]) < math.inf and pk[H_KINVH] >= 0.0 and pk[H_KINVH] < math.inf):
        return LAYOUT_KALKER
    return LAYOUT_OK


@numba.njit(cache=True, inline="always")
def table_ok(pk, n):
    """Every read of a kernel stays inside the ``n`` words of ``pk``: the header is this
    layout's and every count and part is in range (header words only, a few ns; the kernels
    clamp every index computed from the axes' values, `lookup.interp`, so that garbage axis
    values give garbage numbers, never a read outside). `layout_error` checks the values too.
    What the entry points reading every part check."""
    return _head_ok(pk, n) and pose_spans_ok(pk) and creep_spans_ok(pk) and kalker_spans_ok(pk)


@numba.njit(cache=True, inline="always")
def creep_ok(pk, n):
    """`table_ok` for the entry points that read the creep part only."""
    return _head_ok(pk, n) and creep_spans_ok(pk)


@numba.njit(cache=True, inline="always")
def pose_ok(pk, n):
    """`table_ok` for the entry points that read the pose part only."""
    return _head_ok(pk, n) and pose_spans_ok(pk)


@numba.njit(cache=True, inline="always")
def check_layout(pk):
    """Raise ValueError unless the array ``pk`` is a sound packed table over its whole length
    (`table_ok`): the first step of the njit entry points that read all of it."""
    if not table_ok(pk, pk.shape[0]):
        raise ValueError("not a packed table of this layout (lookup.layout.layout_error)")


@numba.njit(cache=True, inline="always")
def check_creep_layout(pk):
    """`check_layout` for the entry points that read the creep part only (`creep_point`)."""
    if not creep_ok(pk, pk.shape[0]):
        raise ValueError("not a packed table of this layout (lookup.layout.layout_error)")


@numba.njit(cache=True, inline="always")
def check_pose_layout(pk):
    """`check_layout` for the entry points that read the pose part only (`geometry_point`)."""
    if not pose_ok(pk, pk.shape[0]):
        raise ValueError("not a packed table of this layout (lookup.layout.layout_error)")
