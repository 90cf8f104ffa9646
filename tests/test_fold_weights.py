"""The fold weights of the pose interpolation (`lookup.interp._fold_weights`): next to a
contact's fold its fields move like the square root of the distance to the fold, which the
trilinear blend cannot follow; the fold weights reproduce linear + beta sqrt(margin) exactly."""

import numpy as np

from lookup import layout, points
from lookup.format import POSE_FIELD_INDEX as PI

H = 0.1  # grid step of every axis (m, rad, rad): the node index is the coordinate / H
SHAPE = (7, 4, 3)


def _margin(i, j, k):
    """A planar fold surface in index space, slanted across all three axes (grid steps)."""
    return 3.3 - i - 0.4 * j + 0.3 * k


def _field(i, j, k, beta):
    """Linear in the pose plus beta sqrt(margin) where the contact exists; beyond its fold
    (margin < 0, the continued nodes) the linear part, as `fold_seeds` continues it."""
    return 0.2 + 0.03 * i - 0.02 * j + 0.01 * k + beta * np.sqrt(np.maximum(_margin(i, j, k),
                                                                             0.0))


def _pack():
    i, j, k = np.indices(SHAPE)
    values = np.zeros(SHAPE + (1, layout.NFIELD))
    values[..., 0, :] = 1.0
    values[..., 0, PI["k_hertz"]] = 1e10
    values[..., 0, PI["margin"]] = _margin(i, j, k)
    values[..., 0, PI["gap"]] = 1e-5 * (1.0 + i + j + k)  # linear: the trilinear blend's
    values[..., 0, PI["gamma"]] = _field(i, j, k, 0.05)  # record A
    values[..., 0, PI["y_wheel"]] = _field(i, j, k, -0.02)  # record B
    valid = np.where(_margin(i, j, k) >= 0.0, 1, 2)[..., None].astype(np.uint8)
    axes = [H * np.arange(n) for n in SHAPE]
    return layout.pack(*axes, values, valid, np.linspace(-1.0, 1.0, 3), np.linspace(0, 1, 4),
                       np.linspace(0, 1, 3), np.linspace(-1, 1, 5),
                       np.zeros((3, 4, 3, 5, 3)), 3.0, 8e10, np.linspace(-2.0, 2.0, 6),
                       np.full((6, 3), 2.0))


def _geometry(pk, x):
    out = np.zeros((1, layout.NFIELD))
    valid = np.zeros(1, dtype=np.bool_)
    points.geometry_point(pk, H * x[0], H * x[1], H * x[2], False, False, out, valid)
    return out[0], bool(valid[0])


def test_fold_weights_reproduce_linear_plus_sqrt_margin_next_to_the_fold():
    """At random poses of the cells within `layout.FOLD_NEAR` steps of the fold, gamma (pose
    block A) and y_wheel (block B) equal linear + beta sqrt(margin) to rounding, where the
    trilinear blend of the same nodes is off by up to 1e-3, and beyond the fold (the lone
    slot is still served there) they are the linear part; the margin stays trilinear."""
    pk = _pack()
    rng = np.random.default_rng(3)
    x = rng.uniform(0.0, 1.0, (4000, 3)) * (np.array(SHAPE) - 1)
    near = tested = 0
    worst_trilinear = 0.0
    for q in x:
        cell = np.minimum(np.floor(q).astype(int), np.array(SHAPE) - 2)
        corners = [_margin(*(cell + c)) for c in np.ndindex(2, 2, 2)]
        if min(abs(m) for m in corners) >= layout.FOLD_NEAR:
            continue
        near += 1
        got, valid = _geometry(pk, q)
        mu = _margin(*q)
        # the only slot, served beyond its fold too (the slot of largest margin) in a cell
        # where it holds a contact at a corner
        assert valid == (max(corners) >= 0.0)
        if not valid:
            continue
        tested += mu >= 0.0
        np.testing.assert_allclose(got[PI["margin"]], mu, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got[PI["gamma"]], _field(*q, 0.05), rtol=0, atol=1e-12)
        np.testing.assert_allclose(got[PI["y_wheel"]], _field(*q, -0.02), rtol=0, atol=1e-12)
        t = q - cell
        tri = sum(np.prod(np.where(c, t, 1.0 - t)) * _field(*(cell + c), 0.05)
                  for c in map(np.array, np.ndindex(2, 2, 2)))
        worst_trilinear = max(worst_trilinear, abs(tri - _field(*q, 0.05)))
    assert near > 1000 and tested > 500
    assert worst_trilinear > 1e-3  # what the trilinear blend alone would serve


def test_far_from_the_fold_the_weights_are_trilinear():
    """Cells whose corners are all FOLD_NEAR steps or more from the fold are not flagged (cell
    mask word 1) and blend trilinearly: exact for the linear gap, and for gamma the trilinear
    value of its nodes."""
    pk = _pack()
    masks = layout.cell_masks(np.ones(SHAPE + (1,), dtype=np.uint8),
                              _margin(*np.indices(SHAPE))[..., None])
    for cell in np.ndindex(*(n - 1 for n in SHAPE)):
        corners = [_margin(*(np.array(cell) + c)) for c in np.ndindex(2, 2, 2)]
        assert int(masks[cell][1]) == (1 if min(abs(m) for m in corners) < layout.FOLD_NEAR
                                       else 0)
    cell = np.array([0, 0, 1])
    assert min(_margin(*(cell + c)) for c in np.ndindex(2, 2, 2)) >= layout.FOLD_NEAR
    t = np.array([0.3, 0.6, 0.2])
    got, valid = _geometry(pk, cell + t)
    tri = sum(np.prod(np.where(c, t, 1.0 - t)) * _field(*(cell + c), 0.05)
              for c in map(np.array, np.ndindex(2, 2, 2)))
    assert valid
    np.testing.assert_allclose(got[PI["gamma"]], tri, rtol=0, atol=1e-13)
    np.testing.assert_allclose(got[PI["margin"]], _margin(*(cell + t)), rtol=0, atol=1e-13)


def _bent_margin(i, j, k):
    """A fold surface that bends along yaw like a yawed flange flank's (a parabola in the yaw
    index, 0.12 steps of ty per yaw step squared), slanted along roll: every margin under
    `layout.MARGIN_CAP` on the (4, 3, 5) grid."""
    return 1.3 - 0.9 * i + 0.1 * j + 0.12 * (k - 2.0) ** 2


def test_the_margin_follows_a_fold_that_bends_along_yaw():
    """Next to a fold the runtime adds the margin's parabola along yaw (`layout.margin_bends`)
    to its trilinear value, so a fold surface that bends like a parabola in yaw is placed
    exactly between the yaw nodes too: the served margin equals the quadratic to rounding,
    where the trilinear blend misses it by up to 0.12/4 of a step (the fold by 0.033 steps of
    ty, 2.5 um on the default grid). A margin at its cap bends nothing."""
    shape = (4, 3, 5)
    i, j, k = np.indices(shape)
    m = _bent_margin(i, j, k)
    assert np.abs(m).max() < layout.MARGIN_CAP
    values = np.zeros(shape + (1, layout.NFIELD))
    values[..., 0, :] = 1.0
    values[..., 0, PI["k_hertz"]] = 1e10
    values[..., 0, PI["margin"]] = m
    values[..., 0, PI["gap"]] = 1e-5 * (1.0 + i + j)
    valid = np.where(m >= 0.0, 1, 2)[..., None].astype(np.uint8)
    axes = [H * np.arange(n) for n in shape]
    pk = layout.pack(*axes, values, valid, np.linspace(-1.0, 1.0, 3), np.linspace(0, 1, 4),
                     np.linspace(0, 1, 3), np.linspace(-1, 1, 5), np.zeros((3, 4, 3, 5, 3)),
                     3.0, 8e10, np.linspace(-2.0, 2.0, 6), np.full((6, 3), 2.0))
    np.testing.assert_allclose(layout.unpack(pk)["margin_bends"][..., :-1, 0], 0.24, atol=1e-14)
    rng = np.random.default_rng(4)
    worst_trilinear = 0.0
    # the cells of the first two ty steps: the slot holds a contact at a corner of each
    for q in rng.uniform(0.0, 1.0, (400, 3)) * (np.array(shape) - 1) * [2 / 3, 1, 1]:
        got, _ = _geometry(pk, q)
        np.testing.assert_allclose(got[PI["margin"]], _bent_margin(*q), rtol=0, atol=1e-12)
        cell = np.minimum(np.floor(q).astype(int), np.array(shape) - 2)
        t = q - cell
        tri = sum(np.prod(np.where(c, t, 1.0 - t)) * _bent_margin(*(cell + c))
                  for c in map(np.array, np.ndindex(2, 2, 2)))
        worst_trilinear = max(worst_trilinear, abs(tri - _bent_margin(*q)))
    assert worst_trilinear > 0.025
    capped = np.where(m > 1.0, layout.MARGIN_CAP, m)
    bends = layout.margin_bends(capped[..., None], axes[2])[..., 0]
    d2 = capped[:, :, :-2] - 2 * capped[:, :, 1:-1] + capped[:, :, 2:]
    assert np.all(bends[:, :, 1:-1][(capped[:, :, :-2] == layout.MARGIN_CAP)
                                    | (capped[:, :, 2:] == layout.MARGIN_CAP)] == 0.0)
    assert np.any(bends[:, :, 1:-1] == d2)
