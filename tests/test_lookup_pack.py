"""The packed table of the runtime: round trip, per-cell slot masks, unreferenced views."""

import numba
import numpy as np
import pytest
from scipy import ndimage

from lookup import layout
from lookup._intrinsics import blend_creep, blend_rows, borrow, int16_words, lowest_bit
from lookup.format import POSE_FIELD_INDEX


def _parts(rng, shape=(5, 4, 1), nslot=3):
    ty, roll, yaw = (np.sort(rng.uniform(-1, 1, n)) for n in shape)
    values = rng.normal(size=shape + (nslot, layout.NFIELD))
    k = POSE_FIELD_INDEX["k_hertz"]
    values[..., k] = np.abs(values[..., k]) + 0.1
    real = rng.random(shape + (nslot,)) < 0.3
    near = ndimage.binary_dilation(real, structure=np.ones((3, 3, 3, 1), bool))
    valid = np.where(real, 1, np.where(near, 2, 0)).astype(np.uint8)  # contacts, continued
    log_ab = np.linspace(-1.0, 1.0, 3)
    s, t, sigma = np.linspace(0, 1, 4), np.linspace(0, 1, 3), np.linspace(-1, 1, 5)
    F = rng.normal(size=(3, 4, 3, 5, 3))
    kalker_log_ab = np.linspace(-2.0, 2.0, 6)
    kalker_c = rng.uniform(1.0, 5.0, (6, 3))
    return dict(ty=ty, roll=roll, yaw=yaw, values=values, valid=valid, log_ab=log_ab, s=s, t=t,
                sigma=sigma, F=F, kalker_log_ab=kalker_log_ab, kalker_c=kalker_c)


def test_pack_unpack_round_trip_and_read_only():
    p = _parts(np.random.default_rng(1))
    pk = layout.pack(**p, creep_scale=3.0, G=8e10)
    got = layout.unpack(pk)
    F = p.pop("F")
    k = POSE_FIELD_INDEX["k_hertz"]
    p["values"][..., k][p["valid"] == 0] = 0.0  # the block marks an empty slot by k_hertz = 0
    np.testing.assert_array_equal(got["held"], p.pop("valid") != 0)
    for name, want in p.items():
        if name == "kalker_log_ab":  # rebuilt from the first node and 1/step
            np.testing.assert_allclose(got[name], want, rtol=0, atol=1e-15)
            continue
        np.testing.assert_array_equal(got[name], want)
    # the creep block: int16 fixed point, each output's largest |value| (ghosts included) at
    # CREEP_QMAX - CREEP_QMARGIN quanta, a node off by half a quantum at most, the ghosts the
    # integer quadratics of the rounded nodes
    E = layout.creep_extended(F)
    np.testing.assert_allclose(got["F_scale"], np.abs(E).max(axis=(0, 1, 2, 3)) / 32735,
                               rtol=1e-15)
    assert np.abs(got["F_int16"]).max() <= 32767
    assert np.all(np.abs(got["F"] - F) <= 0.5 * got["F_scale"] * (1 + 1e-12))
    np.testing.assert_array_equal(got["F_int16"],
                                  layout.creep_extended(np.rint(F / got["F_scale"])))
    assert pk[layout.H_LENGTH] == pk.size and pk[layout.H_VERSION] == layout.PACK_VERSION
    assert (pk[layout.H_SCALE], pk[layout.H_G], layout.slot_count(pk)) == (3.0, 8e10, 3)
    with pytest.raises(ValueError):
        pk[0] = 2.0  # the kernels rely on the block not changing under them
    assert pk.ctypes.data % 64 == 0 and pk[layout.H_A] % 8 == 0  # records start on lines
    assert layout.RECORD_A == 8  # the forces read one line per corner and slot


def test_cell_masks_are_the_slots_at_the_eight_corners():
    """Word 0: the slots with a contact at a corner; word 1: those of them without one at
    every corner (the cells where the kernels read the fold margin)."""
    p = _parts(np.random.default_rng(2))
    v = p["valid"]
    masks = layout.cell_masks(v)
    assert masks.shape == (4, 3, 1, layout.CELL_WORDS)  # a length-one yaw axis: one cell
    assert np.count_nonzero(masks[..., 1]) > 0
    for i0, i1 in np.ndindex(4, 3):
        corners = v[i0:i0 + 2, i1:i1 + 2, 0].reshape(-1, v.shape[3]) == 1
        some, every = corners.any(axis=0), corners.all(axis=0)
        assert int(masks[i0, i1, 0, 0]) == sum(1 << s for s in np.flatnonzero(some))
        assert int(masks[i0, i1, 0, 1]) == sum(1 << s for s in np.flatnonzero(some & ~every))


def test_pack_refuses_inconsistent_parts():
    p = _parts(np.random.default_rng(3))
    p["F"] = p["F"][:, :-1]
    with pytest.raises(ValueError, match="creep F"):
        layout.pack(**p, creep_scale=3.0, G=8e10)
    p = _parts(np.random.default_rng(3))
    p["values"][0, 0, 0, 0, POSE_FIELD_INDEX["k_hertz"]] = 0.0
    p["valid"][0, 0, 0, 0] = 1
    with pytest.raises(ValueError, match="k_hertz <= 0 or NaN where valid"):
        layout.pack(**p, creep_scale=3.0, G=8e10)
    p = _parts(np.random.default_rng(3))
    p["valid"][1, 1, 0, 0] = 1
    p["valid"][2, 2, 0, 0] = 0  # a corner of a cell with a contact, without continued values
    with pytest.raises(ValueError, match="were not continued"):
        layout.pack(**p, creep_scale=3.0, G=8e10)
    p = _parts(np.random.default_rng(3))
    p["F"][1, 2, 0, 3, 1] = np.inf
    with pytest.raises(ValueError, match="not finite"):
        layout.pack(**p, creep_scale=3.0, G=8e10)
    p = _parts(np.random.default_rng(3))
    p["sigma"], p["F"] = p["sigma"][:4], p["F"][:, :, :, :4]  # no node at sigma = 0
    with pytest.raises(ValueError, match="odd count"):
        layout.pack(**p, creep_scale=3.0, G=8e10)
    p = _parts(np.random.default_rng(3))
    p["kalker_log_ab"][2] += 0.1
    with pytest.raises(ValueError, match="kalker: need a uniform axis"):
        layout.pack(**p, creep_scale=3.0, G=8e10)


@numba.njit
def _through_borrow(a):
    b = borrow(a)
    b[0] += 1.0  # writes reach the array
    return b.sum()


def test_borrow_views_contiguous_arrays_and_passes_others():
    a = np.arange(6.0)
    assert _through_borrow(a) == 16.0 and a[0] == 1.0
    strided = np.arange(12.0)[::2]  # not C-contiguous: returned as it is
    assert _through_borrow(strided) == 31.0 and strided[0] == 1.0


@numba.njit
def _blend(src, q, w, scale, dst, s, col, nf):
    blend_rows(src, (q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7]),
               (w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7]), scale, dst, s, col, nf)


@pytest.mark.parametrize("nf", [1, 4, 11, 12, 19])
def test_blend_rows_gives_the_bits_of_the_scalar_tree(nf):
    """The 4-wide blend (C-contiguous rows) and the scalar loop (strided rows) both equal the
    scalar tree ((w0 p0 + w1 p1) + (w2 p2 + w3 p3)) + ((w4 p4 + ...)) times scale, bit for bit,
    into columns col .. col + nf - 1; the other columns are not written."""
    rng = np.random.default_rng(4)
    src = rng.normal(size=400)
    q = rng.integers(0, 400 - 19, 8)
    w = rng.random(8)
    scale = 1.0 / w.sum()
    want = np.zeros(nf)
    for f in range(nf):
        p = src[q + f] * w
        want[f] = (((p[0] + p[1]) + (p[2] + p[3])) + ((p[4] + p[5]) + (p[6] + p[7]))) * scale
    for col in (0, 19 - nf):
        for dst in (np.full((3, 19), 7.0), np.full((3, 38), 7.0)[:, ::2]):
            _blend(src, q, w, scale, dst, 1, col, nf)
            np.testing.assert_array_equal(dst[1, col:col + nf], want)
            assert (np.delete(dst[1], np.s_[col:col + nf]) == 7.0).all()
            assert (dst[[0, 2]] == 7.0).all()


def test_creep_block_ghosts_reproduce_quadratics_and_the_sigma_halves():
    """The extended block (`creep_extended`): t before s, a ghost node at both ends of s and of
    each sigma half, on the quadratic through the 3 nodes next to it (a quadratic in s, and in
    sigma on each side of 0 with a kink at 0, is continued exactly), the halves sharing the
    node sigma = 0; `creep_nodes` inverts it; a 2-node axis gets linear ghosts."""
    s, t = np.linspace(0, 1, 5), np.linspace(0, 1, 3)
    sigma = np.linspace(-1, 1, 7)
    ab = np.array([-1.0, 1.0])

    def f(ab, s, t, sig):
        return (1 + ab) * (0.3 + s - 2 * s**2) * (1 + t) + np.where(sig < 0, 3 * sig**2 - sig,
                                                                     -sig**2 + 2 * sig)
    g = np.meshgrid(ab, s, t, sigma, indexing="ij")
    F = np.stack([f(*g), 2 * f(*g), -f(*g)], axis=-1)
    E = layout.creep_extended(F)
    assert E.shape == (2, 3, 5 + 2, 7 + 5, 3)
    se = np.concatenate([[-0.25], s, [1.25]])
    lo = np.concatenate([[-1 - 1 / 3], sigma[:4], [1 / 3]])  # the lower half and its ghosts
    hi = np.concatenate([[-1 / 3], sigma[3:], [1 + 1 / 3]])
    ge = np.meshgrid(ab, t, se, np.concatenate([lo, hi]), indexing="ij")
    sign = np.concatenate([np.full(6, -1.0), np.full(6, 1.0)])  # which side's quadratic
    want = (1 + ge[0]) * (0.3 + ge[2] - 2 * ge[2]**2) * (1 + ge[1]) + np.where(
        sign < 0, 3 * ge[3]**2 - ge[3], -ge[3]**2 + 2 * ge[3])
    np.testing.assert_allclose(E[..., 0], want, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(layout.creep_nodes(E), F)
    two = layout.creep_extended(F[:, :2, :, :3])  # s of 2 nodes, sigma halves of 2
    np.testing.assert_allclose(two[:, :, 0], 2 * two[:, :, 1] - two[:, :, 2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(two[:, :, :, 0], 2 * two[:, :, :, 1] - two[:, :, :, 2], rtol=0,
                               atol=1e-12)


@numba.njit
def _creep_sum(pk, p, d0, d1, d2, w, a, b):
    return blend_creep(int16_words(pk), p, d0, d1, d2, (w[0], w[1], w[2], w[3]),
                       (a[0], a[1], a[2], a[3]), (b[0], b[1], b[2], b[3]))


def test_blend_creep_is_the_weighted_sum_of_its_16_rows():
    """Each output i: sum over corners c and s rows r of w_c a_r sum_j b_j row[3 j + i], the
    row of 12 int16 at p + (c & 1) d0 + (c >> 1) d1 + r d2 (float32 arithmetic: to 1e-6 of the
    sum of |terms|); one-hot weights give a node's int16 value exactly."""
    rng = np.random.default_rng(5)
    q = rng.integers(-32767, 32768, 4000).astype(np.int16)
    pk = np.zeros(1000)
    pk.view(np.int16)[:] = q
    wide = q.astype(np.float64)
    d0, d1, d2 = 1500, 400, 37
    for _ in range(20):
        p = int(rng.integers(0, 4000 - d0 - d1 - 3 * d2 - 16))
        w, a, b = rng.normal(size=4), rng.normal(size=4), rng.normal(size=4)
        want = np.zeros(3)
        scale = np.zeros(3)
        for c in range(4):
            for r in range(4):
                o = p + (c & 1) * d0 + (c >> 1) * d1 + r * d2
                for j in range(4):
                    term = w[c] * a[r] * b[j] * wide[o + 3 * j:o + 3 * j + 3]
                    want += term
                    scale += np.abs(term)
        np.testing.assert_array_less(np.abs(np.array(_creep_sum(pk, p, d0, d1, d2, w, a, b))
                                            - want), 1e-6 * scale)
    one = np.eye(4)
    for c, r, j in ((0, 0, 0), (3, 2, 1), (1, 3, 3)):
        o = p + (c & 1) * d0 + (c >> 1) * d1 + r * d2 + 3 * j
        np.testing.assert_array_equal(_creep_sum(pk, p, d0, d1, d2, one[c], one[r], one[j]),
                                      wide[o:o + 3])


@numba.njit
def _lowest_bits(xs):
    out = np.empty(xs.size, dtype=np.int64)
    for i in range(xs.size):
        out[i] = lowest_bit(xs[i])
    return out


def test_lowest_bit_is_the_index_of_the_lowest_set_bit():
    rng = np.random.default_rng(9)
    xs = np.concatenate([1 << np.arange(63), rng.integers(1, 2**62, 1000)]).astype(np.int64)
    want = [(int(x) & -int(x)).bit_length() - 1 for x in xs]
    np.testing.assert_array_equal(_lowest_bits(xs), want)
