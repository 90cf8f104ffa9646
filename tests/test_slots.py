"""Slot assignment: one physical contact per slot across the pose grid."""

import numpy as np

from tablegen.table.slots import assign_slots, scatter_to_slots

MM = 1e-3


def _synthetic(nty=21, nroll=3, nyaw=2):
    """Three branches: a tread contact everywhere, a flange contact for ty > 0.4 of the range
    (appears), a field-side contact for ty < −0.3 (vanishes). Candidates sorted by wheel y."""
    ty = np.linspace(-1, 1, nty)
    ncand = 3
    yw = np.full((nty, nroll, nyaw, ncand), np.nan)
    for i, t in enumerate(ty):
        for j in range(nroll):
            for k in range(nyaw):
                c = [t * 2 * MM + j * 0.1 * MM]  # tread, moves smoothly
                if t > 0.4:
                    c.append(-35 * MM + t * MM)  # flange
                if t < -0.3:
                    c.append(20 * MM + t * MM)  # field side
                c = sorted(c)
                yw[i, j, k, : len(c)] = c
    yr = -yw * 0.5
    return ty, yw, yr


def test_each_slot_holds_one_branch_and_branches_never_share():
    _, yw, yr = _synthetic()
    slots = assign_slots(yw, yr, tol=2 * MM)
    nslots = slots.max() + 1
    # Flange and field branches are never at the same or neighbouring poses: they may share a slot.
    assert nslots == 2
    ys = scatter_to_slots(yw, slots, nslots)
    # Within one slot, neighbouring poses hold nearby wheel positions (one branch).
    for axis in range(3):
        d = np.abs(np.diff(ys, axis=axis))
        assert np.nanmax(d) < 2 * MM
    # The tread branch is present at every pose and owns slot 0.
    assert np.all(np.isfinite(ys[..., 0]))
    assert np.nanmax(np.abs(ys[..., 0])) < 3 * MM
    # No slot holds the flange and the field branch at neighbouring poses.
    flange = ys < -30 * MM
    field = ys > 15 * MM
    assert not np.any(flange[..., 0] | field[..., 0])
    for s in range(nslots):
        assert not _adjacent(flange[..., s], field[..., s])


def _adjacent(a, b):
    """True if a node of mask a neighbours a node of mask b along any axis."""
    for axis in range(a.ndim):
        sl0 = [slice(None)] * a.ndim
        sl1 = [slice(None)] * a.ndim
        sl0[axis] = slice(0, -1)
        sl1[axis] = slice(1, None)
        if np.any(a[tuple(sl0)] & b[tuple(sl1)]) or np.any(b[tuple(sl0)] & a[tuple(sl1)]):
            return True
    return False


def test_candidate_order_change_is_followed():
    """When a new candidate sorts before the tracked one, the slot follows the contact, not k."""
    _, yw, yr = _synthetic()
    slots = assign_slots(yw, yr, tol=2 * MM)
    # At the last ty the flange candidate is k = 0 and the tread k = 1; at ty = 0 the tread k = 0.
    assert slots[-1, 0, 0, 1] == slots[10, 0, 0, 0]
    assert slots[-1, 0, 0, 0] != slots[10, 0, 0, 0]


def test_jump_between_neighbours_is_not_linked():
    """A contact that jumps by more than tol between two poses starts a new branch (new slot)."""
    yw = np.full((6, 1, 1, 1), np.nan)
    yw[:3, 0, 0, 0] = [0.0, 0.1 * MM, 0.2 * MM]
    yw[3:, 0, 0, 0] = [-20 * MM, -20.1 * MM, -20.2 * MM]
    slots = assign_slots(yw, np.zeros_like(yw), tol=2 * MM)
    assert slots[0, 0, 0, 0] == slots[2, 0, 0, 0]
    assert slots[3, 0, 0, 0] == slots[5, 0, 0, 0]
    assert slots[2, 0, 0, 0] != slots[3, 0, 0, 0]


def test_scatter_round_trip():
    _, yw, yr = _synthetic()
    slots = assign_slots(yw, yr)
    ys = scatter_to_slots(yw, slots, slots.max() + 1)
    assert np.array_equal(np.sort(ys[np.isfinite(ys)]), np.sort(yw[np.isfinite(yw)]))
