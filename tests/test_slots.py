"""Slot assignment: one physical contact per slot across the pose grid."""

import numpy as np

from tablegen.table.slots import assign_slots, continue_slots, fold_distance, scatter_to_slots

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


def test_a_fast_contact_is_linked_through_sub_steps_and_a_true_jump_is_not():
    """A contact that moves 3 mm between two nodes (faster than tol), smoothly in between, is one
    branch when the probe's sub-steps show the way; without a probe it is two. A jump (the probe
    finds no contact in between at the positions on the way) stays two branches."""
    ty = np.arange(4) * 0.2 * MM
    yw = np.full((4, 1, 1, 1), np.nan)
    yw[:, 0, 0, 0] = [0.0, 0.5 * MM, 3.5 * MM, 4.0 * MM]  # fast between nodes 1 and 2
    yr = np.zeros_like(yw)
    axes = (ty, np.zeros(1), np.zeros(1))

    def smooth(t, r, y):
        return np.interp(t, ty, yw[:, 0, 0, 0])[:, None], np.zeros((t.size, 1))

    def jump(t, r, y):  # the contact sits at the node values, then jumps
        return np.where(t < 0.3 * MM, 0.5 * MM, 3.5 * MM)[:, None], np.zeros((t.size, 1))

    assert len(set(assign_slots(yw, yr, probe=smooth, axes=axes).ravel())) == 1
    assert len(set(assign_slots(yw, yr).ravel())) == 2
    assert len(set(assign_slots(yw, yr, probe=jump, axes=axes).ravel())) == 2


def test_continued_fields_are_exact_for_linear_fields_and_the_margin_crosses_at_the_fold():
    """A contact that exists for ty <= 0.45 + 0.1 roll (a fold inside the cells [0.4, 0.6] of
    ty): its continued
    values of fields linear in the pose are those linear functions (linear extrapolation along
    each axis, also at the diagonal corners), its margin (linear, zero at the fold) crosses zero
    at the fold, positive fields stay positive, and only the nodes sharing a cell with a contact
    are continued."""
    ty = np.arange(8) * 0.2
    roll = np.arange(3) * 0.5
    yaw = np.arange(2) * 1.0
    T, R, Y = np.meshgrid(ty, roll, yaw, indexing="ij")
    lin = (1.0 + 2.0 * T - 0.5 * R + 0.25 * Y)[..., None]
    margin = (0.45 + 0.1 * R - T)[..., None]  # the fold surface slants across roll
    present = margin >= 0
    k = (0.1 - 0.2 * T)[..., None]  # positive on the contact's nodes, negative extrapolated
    values = {name: np.where(present, v, np.nan) for name, v in
              (("gap", lin), ("margin", margin), ("k_hertz", k))}
    continued = continue_slots(values, present)
    box = np.zeros_like(present)
    box[:4, :, :] = True  # nodes sharing a cell with a contact: ty index <= 3, all roll/yaw
    np.testing.assert_array_equal(continued, box & ~present)
    held = present | continued
    np.testing.assert_allclose(values["gap"][held], lin[held], rtol=1e-14)
    np.testing.assert_allclose(values["margin"][held], margin[held], atol=1e-14)
    assert (values["k_hertz"][held] > 0).all()
    assert np.isnan(values["gap"][~held]).all()


def test_fold_distance_puts_the_zero_where_the_folds_cross_the_edges():
    """A planar fold surface x + 0.5 y = 2.3 (index space) cut on every crossing edge: the
    sign is the side; a node with crossings on both axes has the plane's distance (one with
    a crossing on one axis only, the distance along it, which is more); the linear
    interpolation along each crossing edge is zero within a tenth of the edge of the
    crossing."""
    shape = (6, 5, 1, 1)
    i, j, _, _ = np.indices(shape)
    level = 2.3 - (i + 0.5 * j)  # > 0: the contact's side
    present = level > 0
    crossings = []
    for axis, step in ((0, (1, 0)), (1, (0, 1))):
        for p in zip(*np.nonzero(present[..., 0, 0]), strict=True):
            a = (p[0] + step[0], p[1] + step[1])
            if a[0] < shape[0] and a[1] < shape[1] and not present[(*a, 0, 0)]:
                lp, la = level[(*p, 0, 0)], level[(*a, 0, 0)]
                crossings.append(((*p, 0), (*a, 0), 0, axis, lp / (lp - la)))
    d = fold_distance(present, crossings)
    assert (d[present] > 0).all() and (d[~present] <= 0).all()
    want = np.abs(level) / np.hypot(1.0, 0.5)
    axes_cut = {}
    for p, a, s, axis, _ in crossings:
        for n in (p, a):
            axes_cut.setdefault((*n, s), set()).add(axis)
    for node, cut in axes_cut.items():
        if cut == {0, 1}:
            np.testing.assert_allclose(abs(d[node]), want[node], rtol=1e-12)
        else:
            assert abs(d[node]) >= want[node] - 1e-12
    for p, a, s, _, z in crossings:
        dp, da = d[(*p, s)], d[(*a, s)]
        assert abs(dp / (dp - da) - z) < 0.1


def test_fold_seeds_continue_the_linear_part_of_a_square_root_field():
    """A contact that exists for ty < 1.6 (nodes at ty = 0, 1, 2, 3): its angle is linear plus
    0.05 sqrt(1.6 - ty), as a folding minimum's position and angle move. `fold_seeds` follows
    it along the edge 1 -> 2 in sub-steps and seeds node 2 with the linear part continued
    (0.14: what the fold weights of `lookup.interp` need beyond the fold), where a straight
    line through the sub-steps would miss it by 0.007; the fold's place on the edge is 0.6."""
    from tablegen.table.slots import fold_seeds

    ty = np.arange(4.0)
    axes = (ty, np.zeros(1), np.zeros(1))
    fold = 1.6

    def fields(t):
        on = t < fold
        d = np.sqrt(np.where(on, fold - t, np.nan))
        return {"y_wheel": 1e-3 * d, "y_rail": -1e-3 * d, "gamma": 0.1 + 0.02 * t + 0.05 * d,
                "margin": np.where(on, 0.01 * (fold - t), np.nan)}

    def contacts_at(t, roll, yaw):
        return {k: v[:, None] for k, v in fields(np.asarray(t, dtype=float)).items()}

    present = (ty < fold)[:, None, None, None]
    values = {k: v[:, None, None, None] for k, v in fields(ty).items()}
    seeds, crossings = fold_seeds(values, present, axes, contacts_at)
    assert [(c[0], c[1], c[4]) for c in crossings] == [((1, 0, 0), (2, 0, 0), c[4])
                                                       for c in crossings]
    assert abs(crossings[0][4] - 0.6) < 1e-9
    np.testing.assert_allclose(seeds["gamma"][2, 0, 0, 0], 0.1 + 0.02 * 2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(seeds["y_wheel"][2, 0, 0, 0], 0.0, rtol=0, atol=1e-12)
    lam = np.arange(1, 20) / 32  # the sub-steps where the contact exists
    g = fields(1.0 + lam)["gamma"] - fields(np.array([1.0]))["gamma"]
    line = fields(np.array([1.0]))["gamma"][0] + np.sum(lam * g) / np.sum(lam * lam)
    assert abs(line - 0.14) > 0.005
