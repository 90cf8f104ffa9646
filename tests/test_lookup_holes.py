"""Validity rule of the pose interpolation in a cell where a contact exists at some corners only:
the slot's interpolated fold margin decides; no pose between contact nodes loses all contacts."""

import numpy as np

from lookup.format import POSE_FIELD_INDEX, VALID_CONTACT, VALID_CONTINUED
from lookup.kernels import NFIELD, geometry_point
from lookup.layout import pack


def _args(valid, margin):
    """Packed table of a 2x2x1 pose grid with three slots (only the pose part is used):
    ``valid`` codes and ``margin`` (2, 2, 1, 3); slot s has gamma = 0.1 (s + 1)."""
    ty = np.array([0.0, 1e-3])
    roll = np.array([0.0, 1e-3])
    yaw = np.array([0.0])
    P = np.zeros((2, 2, 1, 3, NFIELD))
    P[..., POSE_FIELD_INDEX["k_hertz"]] = np.where(valid > 0, 1e10, 0.0)
    P[..., POSE_FIELD_INDEX["margin"]] = margin
    for s in range(3):
        P[..., s, POSE_FIELD_INDEX["gamma"]] = 0.1 * (s + 1)
    s, t, sigma = np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.array([-1.0, 0.0, 1.0])
    F = np.zeros((1, 2, 2, 3, 3))  # a creep part, unused here
    kalker = np.array([-1.0, 1.0]), np.full((2, 3), 3.0)  # unused here
    pk = pack(ty, roll, yaw, P, valid, np.array([0.0]), s, t, sigma, F, 3.0, 8e10, *kalker)
    # writable, as a C host's buffer: the geometry_point specialisation tests/test_cabi.py and
    # the per-point loops of tests/test_equivalence.py compile (one compilation, not two)
    return pk.copy()


def _query(args, ty, roll):
    out = np.empty((3, NFIELD))
    valid = np.empty(3, dtype=np.bool_)
    geometry_point(args, ty, roll, 0.0, False, False, out, valid)
    return out[:, POSE_FIELD_INDEX["gamma"]], valid


def test_the_fold_margin_decides_where_a_contact_exists_inside_its_cell():
    """Slot 0 holds a contact on the ty0 side, slot 1 on the ty1 side, each continued onto the
    other side with a margin linear in ty through zero at ty = 0.4 mm (slot 0) and 0.3 mm
    (slot 1): slot 0 alone below 0.3 mm, both between, slot 1 alone above 0.4 mm."""
    v = np.zeros((2, 2, 1, 3), dtype=np.uint8)
    m = np.zeros((2, 2, 1, 3))
    v[0, :, 0, 0], v[1, :, 0, 0] = VALID_CONTACT, VALID_CONTINUED
    m[0, :, 0, 0], m[1, :, 0, 0] = 0.4, -0.6  # zero at 0.4 of the cell
    v[1, :, 0, 1], v[0, :, 0, 1] = VALID_CONTACT, VALID_CONTINUED
    m[1, :, 0, 1], m[0, :, 0, 1] = 0.7, -0.3  # zero at 0.3 of the cell
    args = _args(v, m)
    for ty, want in ((0.2e-3, [True, False, False]), (0.35e-3, [True, True, False]),
                     (0.7e-3, [False, True, False])):
        gamma, valid = _query(args, ty, 0.5e-3)
        assert valid.tolist() == want, ty
        np.testing.assert_allclose(gamma[valid], (0.1 * np.arange(1, 4))[valid], rtol=1e-15)
        assert np.isnan(gamma[~valid]).all()


def test_no_pose_between_contact_nodes_loses_all_contacts():
    """Three slots, each a contact at one corner only and continued with margins that are
    negative at the query: the slot of the largest interpolated margin is served, alone."""
    v = np.full((2, 2, 1, 3), VALID_CONTINUED, dtype=np.uint8)
    m = np.full((2, 2, 1, 3), -1.0)
    v[0, 0, 0, 0] = v[1, 0, 0, 1] = v[1, 1, 0, 2] = VALID_CONTACT
    m[0, 0, 0, 0] = m[1, 0, 0, 1] = m[1, 1, 0, 2] = 0.1
    args = _args(v, m)
    gamma, valid = _query(args, 0.6e-3, 0.5e-3)  # weights 0.2, 0.3, 0.3: slot 0 lowest
    assert valid.tolist() == [False, True, False] or valid.tolist() == [False, False, True]
    s = int(np.flatnonzero(valid)[0])
    assert abs(gamma[s] - 0.1 * (s + 1)) < 1e-15 and np.isnan(np.delete(gamma, s)).all()


def test_empty_cell_stays_empty():
    v = np.zeros((2, 2, 1, 3), dtype=np.uint8)
    _, valid = _query(_args(v, np.zeros(v.shape)), 0.5e-3, 0.5e-3)
    assert not valid.any()
