"""Validity rule of the pose interpolation at a cell where contacts change slot."""

import numpy as np

from lookup.format import POSE_FIELD_INDEX
from lookup.kernels import NFIELD, geometry_point
from lookup.layout import pack


def _args(valid):
    """Packed table of a 2x2x1 pose grid with three slots (only the pose part is used)."""
    ty = np.array([0.0, 1e-3])
    roll = np.array([0.0, 1e-3])
    yaw = np.array([0.0])
    P = np.zeros((2, 2, 1, 3, NFIELD))
    P[..., POSE_FIELD_INDEX["k_hertz"]] = 1e10  # nonzero where valid (the block's flag)
    for s in range(3):
        P[..., s, POSE_FIELD_INDEX["gamma"]] = 0.1 * (s + 1)  # slot s: gamma = 0.1 (s + 1)
    s, t, sigma = np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.array([-1.0, 1.0])
    F = np.zeros((1, 2, 2, 2, 3))  # a creep part, unused here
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


def test_no_pose_between_contact_nodes_loses_all_contacts():
    v = np.zeros((2, 2, 1, 3), dtype=bool)
    v[0, 0, 0, 0] = v[1, 0, 0, 1] = v[1, 1, 0, 2] = True  # three slots, one corner each
    v[0, 1, 0, 0] = True  # slot 0 also at (ty0, roll1): weight 0.4 at the query below
    args = _args(v)
    gamma, valid = _query(args, 0.6e-3, 0.5e-3)  # weights: slot0 0.4, slot1 0.3, slot2 0.3
    assert valid.tolist() == [True, False, False]
    assert abs(gamma[0] - 0.1) < 1e-15 and np.isnan(gamma[1:]).all()  # slot 0 alone, no blend


def test_half_weight_rule_is_kept_where_a_slot_reaches_it():
    v = np.zeros((2, 2, 1, 3), dtype=bool)
    v[0, :, 0, 0] = True  # slot 0 on the ty0 side
    v[1, :, 0, 1] = True  # slot 1 on the ty1 side
    args = _args(v)
    gamma, valid = _query(args, 0.3e-3, 0.5e-3)
    assert valid.tolist() == [True, False, False] and abs(gamma[0] - 0.1) < 1e-15
    gamma, valid = _query(args, 0.7e-3, 0.5e-3)
    assert valid.tolist() == [False, True, False] and abs(gamma[1] - 0.2) < 1e-15


def test_empty_cell_stays_empty():
    args = _args(np.zeros((2, 2, 1, 3), dtype=bool))
    _, valid = _query(args, 0.5e-3, 0.5e-3)
    assert not valid.any()
