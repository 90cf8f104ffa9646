"""The packed table of the runtime: round trip, per-cell slot masks, unreferenced views."""

import numba
import numpy as np
import pytest
from scipy import ndimage

from lookup import layout
from lookup._intrinsics import blend_pairs, blend_rows, borrow, lowest_bit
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
    p["F"] = p["F"].astype(np.float32)  # the block holds the creep forces in float32
    k = POSE_FIELD_INDEX["k_hertz"]
    p["values"][..., k][p["valid"] == 0] = 0.0  # the block marks an empty slot by k_hertz = 0
    np.testing.assert_array_equal(got["held"], p.pop("valid") != 0)
    for name, want in p.items():
        if name == "kalker_log_ab":  # rebuilt from the first node and 1/step
            np.testing.assert_allclose(got[name], want, rtol=0, atol=1e-15)
            continue
        np.testing.assert_array_equal(got[name], want)
    assert got["F"].dtype == np.float32
    # t paired: at t cell j, nodes j and j + 1 side by side
    np.testing.assert_array_equal(got["F_paired"][:, :, :, :, 0], p["F"][:, :, :-1])
    np.testing.assert_array_equal(got["F_paired"][:, :, :, :, 1], p["F"][:, :, 1:])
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
    p["F"][1, 2, 0, 3, 1] = 1e39  # finite in float64, not in the block's float32
    with pytest.raises(ValueError, match="not finite in float32"):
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


@numba.njit
def _pairs(src, q, w, t, d):
    return blend_pairs(src, (q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7]),
                       (w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7]), t, d)


def test_blend_pairs_gives_the_bits_of_the_scalar_lerp_and_tree():
    """Each output i: the tree of w_c ((1 - t) src[q_c + i] + t src[q_c + d + i]) over the 8
    corner groups, bit for bit (sigma step d = 3 and the packed block's 6); t = 0 and t = 1
    return the first and second node exactly, and a group that ends the array reads only one
    value past it (the packed block's closing zero); the float32 nodes are widened exactly,
    the arithmetic is float64."""
    rng = np.random.default_rng(5)
    src = rng.normal(size=97).astype(np.float32)  # the packed block's float32 creep forces
    wide = src.astype(np.float64)
    for d in (3, 6):
        q = rng.integers(0, 97 - 4 - d, 8)
        q[7] = 97 - 4 - d  # the last group: its fourth lane reads src[96], the closing value
        w = rng.random(8)
        for t in (0.0, 0.37, 1.0):
            want = []
            for i in range(3):
                p = w * ((1.0 - t) * wide[q + i] + t * wide[q + d + i])
                want.append(((p[0] + p[1]) + (p[2] + p[3])) + ((p[4] + p[5]) + (p[6] + p[7])))
            np.testing.assert_array_equal(_pairs(src, q, w, t, d), want)
        one = np.zeros(8)
        one[2] = 1.0
        np.testing.assert_array_equal(_pairs(src, q, one, 0.0, d), src[q[2]:q[2] + 3])
        np.testing.assert_array_equal(_pairs(src, q, one, 1.0, d), src[q[2] + d:q[2] + d + 3])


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
