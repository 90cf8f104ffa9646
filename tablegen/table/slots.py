"""Slot assignment: follow each physical contact (a local minimum of the gap) through the pose grid.

The contact search returns, at every pose, its candidates in wheel-position order. Interpolating
"candidate k" between two poses would blend two different contact points wherever a candidate
appears or vanishes (contact jumps, two-point contact). Instead each candidate is linked to its
counterpart at the neighbouring poses (along ty, roll and yaw) when their wheel and rail positions
are within ``tol``; the linked sets are the *branches* (connected components, never two
candidates of one pose). Branches then get slots by greedy colouring: two branches that come
within two grid steps of each other never share a slot, so a slot interpolated over a grid cell,
with its values continued onto the corners where its contact does not exist
(`continue_slots`), always holds one branch. Slot 0 is the branch present at the most poses.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
from scipy import ndimage

from lookup.format import POSE_FIELDS
from lookup.layout import MARGIN_CAP


def _find(parent: np.ndarray, i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


Probe = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
"""A contact search at poses (ty, roll, yaw) (n,) returning (y_wheel, y_rail) (n, ncand)."""

SUBSTEPS = 8
"""Sub-steps of a grid edge that `assign_slots` searches where a contact moves too far."""


def assign_slots(y_wheel: np.ndarray, y_rail: np.ndarray, tol: float = 2.0e-3,
                 probe: Probe | None = None, axes: tuple[np.ndarray, ...] | None = None,
                 far: float = 10e-3) -> np.ndarray:
    """Slot index of every candidate.

    Parameters
    ----------
    y_wheel, y_rail : (nty, nroll, nyaw, ncand) arrays, m
        Candidate positions on the wheel and rail profiles, NaN where there is no candidate.
    tol : m
        Largest jump of (|Δy_wheel| + |Δy_rail|) between neighbouring poses for two candidates to
        be the same physical contact.
    probe, axes, far :
        A contact search (`Probe`) and the pose axes (ty, roll, yaw) of the grid. Near a fold a
        contact moves fast (like the square root of the distance to it): where candidates
        left unmatched at both ends of a grid edge are within ``far`` (m) of each other, the
        edge is searched at ``SUBSTEPS`` sub-steps and two candidates are the same contact
        when a chain of sub-step matches within ``tol`` joins them.

    Returns
    -------
    (nty, nroll, nyaw, ncand) int array: the slot of each candidate, −1 where there is none.
    """
    shape = y_wheel.shape
    grid_shape, ncand = shape[:3], shape[3]
    valid = np.isfinite(y_wheel)
    nflat = int(np.prod(shape))
    parent = np.arange(nflat)
    members: dict[int, set[int]] = {
        i: {i // ncand} for i in np.flatnonzero(valid.reshape(-1))
    }  # root -> set of node indices
    node_index = np.arange(int(np.prod(grid_shape))).reshape(grid_shape)

    def union(a: int, b: int) -> None:
        ra, rb = _find(parent, a), _find(parent, b)
        if ra == rb or members[ra] & members[rb]:
            return  # same branch already, or merging would put two candidates of a pose together
        if len(members[ra]) < len(members[rb]):
            ra, rb = rb, ra
        parent[rb] = ra
        members[ra] |= members.pop(rb)

    yw = y_wheel.reshape(-1, ncand)
    yr = y_rail.reshape(-1, ncand)
    doubtful = []  # (n0, n1, axis, free candidates at n0, at n1): edges to search in sub-steps
    for axis in range(3):
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis] = slice(0, grid_shape[axis] - 1)
        hi[axis] = slice(1, None)
        pairs = zip(node_index[tuple(lo)].ravel(), node_index[tuple(hi)].ravel(), strict=True)
        for n0, n1 in pairs:
            k0 = np.flatnonzero(np.isfinite(yw[n0]))
            k1 = np.flatnonzero(np.isfinite(yw[n1]))
            if k0.size == 0 or k1.size == 0:
                continue
            cost = np.abs(yw[n0, k0][:, None] - yw[n1, k1][None, :]) + np.abs(
                yr[n0, k0][:, None] - yr[n1, k1][None, :]
            )
            matched = _greedy_match(cost, tol)
            for i, j in matched:
                union(n0 * ncand + k0[i], n1 * ncand + k1[j])
            free0 = sorted(set(range(k0.size)) - {i for i, _ in matched})
            free1 = sorted(set(range(k1.size)) - {j for _, j in matched})
            if probe is not None and free0 and free1 and cost[np.ix_(free0, free1)].min() < far:
                doubtful.append((n0, n1, axis, k0[free0], k1[free1]))
    if doubtful:
        for a, b in _chain_links(doubtful, yw, yr, grid_shape, axes, probe, tol):
            union(a, b)

    roots = {r: _find(parent, r) for r in members}  # members keys are roots already
    comp_nodes = {r: np.fromiter(members[r], dtype=np.int64) for r in roots}
    order = sorted(comp_nodes, key=lambda r: (-comp_nodes[r].size, r))

    # Colours: two branches whose nodes come within two steps of each other (the 5x5x5 box)
    # never share a slot: a slot continued onto the nodes around its branch
    # (`continue_slots`, one box step) then never meets another branch of the same slot.
    used = np.zeros(grid_shape, dtype=np.int64)  # per node, the bits of the slots there
    slot_of_root: dict[int, int] = {}
    for r in order:
        idx = np.unravel_index(comp_nodes[r], grid_shape)
        lo = [max(int(i.min()) - 2, 0) for i in idx]
        hi = [min(int(i.max()) + 3, n) for i, n in zip(idx, grid_shape, strict=True)]
        box = tuple(slice(a, b) for a, b in zip(lo, hi, strict=True))
        mask = np.zeros([b - a for a, b in zip(lo, hi, strict=True)], dtype=bool)
        mask[tuple(i - a for i, a in zip(idx, lo, strict=True))] = True
        reach = ndimage.binary_dilation(mask, structure=np.ones((3, 3, 3), bool), iterations=2)
        taken = int(np.bitwise_or.reduce(used[box][reach], initial=0))
        s = next(c for c in itertools.count() if not (taken >> c) & 1)
        slot_of_root[r] = s
        used[idx] |= 1 << s

    slots = np.full(nflat, -1, dtype=np.int64)
    for i in np.flatnonzero(valid.reshape(-1)):
        slots[i] = slot_of_root[_find(parent, i)]
    return slots.reshape(shape)


def _chain_links(doubtful, yw, yr, grid_shape, axes, probe, tol) -> list[tuple[int, int]]:
    """Flat candidate pairs (n0 * ncand + k0, n1 * ncand + k1) of the doubtful edges that a chain
    of matches within ``tol`` over the edge's sub-steps joins (one probe for all edges)."""
    ncand = yw.shape[1]
    f = np.arange(1, SUBSTEPS) / SUBSTEPS
    poses = []
    for n0, n1, axis, _, _ in doubtful:
        i0 = np.unravel_index(n0, grid_shape)
        i1 = np.unravel_index(n1, grid_shape)
        p = [np.full(f.size, ax[i]) for ax, i in zip(axes, i0, strict=True)]
        p[axis] = axes[axis][i0[axis]] + f * (axes[axis][i1[axis]] - axes[axis][i0[axis]])
        poses.append(p)
    ty, roll, yaw = (np.concatenate([p[a] for p in poses]) for a in range(3))
    pw, pr = probe(ty, roll, yaw)
    links = []
    for e, (n0, n1, _, free0, free1) in enumerate(doubtful):
        rows = [(yw[n0], yr[n0])]
        rows += [(pw[e * f.size + m], pr[e * f.size + m]) for m in range(f.size)]
        rows.append((yw[n1], yr[n1]))
        for k in free0:  # follow candidate k of n0 through the sub-steps
            at = k
            for (aw, ar), (bw, br) in itertools.pairwise(rows):
                kb = np.flatnonzero(np.isfinite(bw))
                ka = np.flatnonzero(np.isfinite(aw))
                if kb.size == 0 or at not in ka:
                    at = -1
                    break
                cost = (np.abs(aw[ka][:, None] - bw[kb][None, :])
                        + np.abs(ar[ka][:, None] - br[kb][None, :]))
                nxt = {ka[i]: kb[j] for i, j in _greedy_match(cost, tol)}
                at = nxt.get(at, -1)
                if at < 0:
                    break
            if at in free1:
                links.append((n0 * ncand + k, n1 * ncand + at))
    return links


def _greedy_match(cost: np.ndarray, tol: float) -> list[tuple[int, int]]:
    """Pairs (i, j) matched by increasing cost, each row and column at most once, cost < tol."""
    pairs = []
    taken_i: set[int] = set()
    taken_j: set[int] = set()
    for flat in np.argsort(cost, axis=None):
        i, j = divmod(int(flat), cost.shape[1])
        if cost[i, j] >= tol:
            break
        if i in taken_i or j in taken_j:
            continue
        pairs.append((i, j))
        taken_i.add(i)
        taken_j.add(j)
    return pairs


def scatter_to_slots(values: np.ndarray, slots: np.ndarray, nslots: int) -> np.ndarray:
    """Reorder candidate-ordered ``values`` (…, ncand) into slot order (…, nslots), NaN
    elsewhere."""
    out = np.full(values.shape[:-1] + (nslots,), np.nan, dtype=np.float64)
    idx = np.nonzero(slots >= 0)
    out[idx[:-1] + (slots[idx],)] = values[idx]
    return out


#: Pose fields that are positive wherever a contact exists: their continued values are kept
#: above a fraction of the values they continue.
POSITIVE_FIELDS = ("a1", "b1", "k_hertz", "c11", "c22", "c23", "a_over_b", "r", "A")


def continue_slots(values: dict[str, np.ndarray], present: np.ndarray,
                   seeds: dict[str, np.ndarray] | None = None) -> np.ndarray:
    """Continue every slot's fields onto the nodes around it where it holds no contact.

    A slot interpolated over a pose cell needs values at all 8 corners, also at those where its
    contact does not exist (it appears or folds away inside the cell). These *continued* nodes
    (every node sharing a cell with a node of the slot) get the fields extrapolated from the
    slot's own nodes: linearly along each axis from the two nearest nodes on one side (averaged
    over the axes and sides that have them; constant from one node where a second is missing),
    in rounds outwards (face neighbours first, then the nodes diagonal to the slot). Where the
    contact stops is not decided here: `fold_distance` gives the table's fold margin.

    ``values`` name -> (nty, nroll, nyaw, nslot) arrays, NaN where ``present`` is False; changed
    in place. ``seeds`` (`fold_seeds`): values to take instead of the extrapolation where they
    are finite. Returns the (nty, nroll, nyaw, nslot) bool mask of the continued nodes.
    """
    seeds = seeds or {}
    grid = present.shape[:3]
    near = _dilate(present, grid)
    todo = near & ~present
    filled = present.copy()
    continued = np.zeros_like(present)
    while todo.any():
        # this round: the nodes to do with a filled face neighbour
        new = todo & _dilate(filled, grid, face=True)
        if not new.any():
            break
        for name, v in values.items():
            # (inf radii of straight profile segments make NaN here: the constant is taken)
            lin = np.zeros(v.shape)
            nlin = np.zeros(v.shape)
            const = np.zeros(v.shape)
            nconst = np.zeros(v.shape)
            for axis in range(3):
                for step in (1, -1):
                    v1, f1 = _shift(v, filled, axis, step)
                    v2, f2 = _shift(v, filled, axis, 2 * step)
                    both = f1 & f2 & np.isfinite(v1) & np.isfinite(v2)
                    with np.errstate(invalid="ignore"):
                        lin += np.where(both, 2.0 * v1 - v2, 0.0)
                    nlin += both
                    one = f1 & np.isfinite(v1)
                    const += np.where(one, v1, 0.0)
                    nconst += one
            with np.errstate(invalid="ignore", divide="ignore"):
                est = np.where(nlin > 0, lin / nlin, const / nconst)
                if name in seeds:
                    est = np.where(np.isfinite(seeds[name]), seeds[name], est)
                if name in POSITIVE_FIELDS:
                    est = np.maximum(est, 0.25 * const / nconst)
            v[new] = est[new]
        filled |= new
        continued |= new
        todo &= ~new
    return continued


SQRT_FIELDS = tuple(n for n in POSE_FIELDS if n not in ("gap", "margin"))
"""Fields that move like the square root of the distance to a fold near it: functions of the
contact's place on the profiles, which moves so (every pose field but the clearance and the
margin: those the runtime blends with its fold weights, `lookup.interp._fold_values`)."""

FOLD_SUBSTEPS = 32
"""Sub-steps of a grid edge over which `fold_seeds` follows a contact towards its fold."""


def fold_seeds(values: dict[str, np.ndarray], present: np.ndarray,
               axes: tuple[np.ndarray, ...],
               contacts_at: Callable[[np.ndarray, np.ndarray, np.ndarray], dict],
               tol: float = 2.0e-3, margin: str = "margin"
               ) -> tuple[dict[str, np.ndarray], list[tuple]]:
    """Continued values at the nodes next to a fold, and the folds' places on the grid edges,
    from a search inside the edges.

    On every grid edge from a node where a slot holds a contact to one where it does not, the
    contact is followed (nearest candidate within ``tol`` of wheel plus rail position) over the
    ``FOLD_SUBSTEPS`` sub-steps of the edge with ``contacts_at`` (the pose-table fields at poses
    (ty, roll, yaw), (n, ncand) each, ``margin`` among them: `tablegen.mechanics.direct.
    fold_margin`). That margin, linear near the fold, gives the fold's place on the edge
    (extrapolated from the last two points where the contact exists, within the next
    sub-step; half a sub-step past the last one where it does not fall). Near the fold the
    fields move like the square root of the distance to it: each of `SQRT_FIELDS` is fitted
    (least squares, through the node's value) by linear + beta sqrt(fold - lambda) over the
    sub-steps, and continued by its linear part (what the runtime's fold weights reproduce
    with the margin's square root, `lookup.interp._fold_weights`); the others (the clearance,
    smooth through the fold) by the line from the node that fits them best.
    Returns (seeds, crossings): name -> (nty, nroll, nyaw, nslot) seeds of the fields other
    than ``margin``, NaN where there is none (several edges into one node: their mean); per
    edge (node with the contact, node without, slot, axis, the fold's place as a fraction of
    the edge from the first node), for
    `fold_distance`.
    """
    grid = present.shape[:3]
    edges = []  # (node with the contact, node without, slot)
    for axis in range(3):
        n = grid[axis]
        for step in (1, -1):
            here = [slice(None)] * 4
            there = [slice(None)] * 4
            here[axis] = slice(0, n - 1) if step > 0 else slice(1, n)
            there[axis] = slice(1, n) if step > 0 else slice(0, n - 1)
            cut = present[tuple(here)] & ~present[tuple(there)]
            for i in np.argwhere(cut):
                p = tuple(i[:3]) if step > 0 else tuple(i[:3] + np.eye(3, dtype=int)[axis])
                a = list(p)
                a[axis] += step
                edges.append((p, tuple(a), int(i[3]), axis))
    names = [k for k in values if k != margin]
    out = {k: np.full(present.shape, np.nan) for k in names}
    crossings = []
    if not edges:
        return out, crossings
    f = np.arange(1, FOLD_SUBSTEPS) / FOLD_SUBSTEPS
    pose = [np.concatenate([ax[p[d]] + f * (ax[a[d]] - ax[p[d]]) for p, a, _, _ in edges])
            for d, ax in enumerate(axes)]
    res = contacts_at(*pose)
    total = {k: np.zeros(present.shape) for k in names}
    count = {k: np.zeros(present.shape) for k in names}
    for e, (p, a, s, axis) in enumerate(edges):
        at = (*p, s)
        yw, yr = values["y_wheel"][at], values["y_rail"][at]
        lam, marg, found = [0.0], [values[margin][at]], []
        for m in range(f.size):
            r = e * f.size + m
            cost = np.abs(res["y_wheel"][r] - yw) + np.abs(res["y_rail"][r] - yr)
            if not np.any(cost < tol):
                break
            k = int(np.nanargmin(cost))
            yw, yr = res["y_wheel"][r, k], res["y_rail"][r, k]
            lam.append(f[m])
            marg.append(res[margin][r, k])
            found.append((r, k))
        node = (*a, s)
        if len(lam) >= 2 and marg[-1] < marg[-2]:  # the margin falls towards the fold
            # the line through the last two points, its zero at most one sub-step further
            zero = lam[-1] + marg[-1] * (lam[-1] - lam[-2]) / (marg[-2] - marg[-1])
            zero = min(zero, lam[-1] + 1.0 / FOLD_SUBSTEPS, 1.0 - 1e-3)
        else:  # gone (or not folding) within the next sub-step: half-way to it
            zero = min(lam[-1] + 0.5 / FOLD_SUBSTEPS, 1.0 - 1e-3)
        crossings.append((p, a, s, axis, zero))
        if found:
            x = np.array(lam[1:])
            rows, cols = (np.array(v) for v in zip(*found, strict=True))
            for name in names:
                v0 = values[name][at]
                with np.errstate(invalid="ignore"):  # inf radii: NaN, not a seed
                    dv = res[name][rows, cols] - v0
                    if name in SQRT_FIELDS and x.size >= 2 and np.all(np.isfinite(dv)):
                        # dv = c1 lam + beta (sqrt(zero - lam) - sqrt(zero)); the seed is the
                        # linear part at the far node, v0 - beta sqrt(zero) + c1
                        rho = np.sqrt(np.maximum(zero - x, 0.0)) - np.sqrt(zero)
                        (c1, beta), *_ = np.linalg.lstsq(np.column_stack([x, rho]), dv,
                                                         rcond=None)
                        seed = v0 - beta * np.sqrt(zero) + c1
                    else:
                        seed = v0 + np.sum(x * dv) / np.sum(x * x)
                total[name][node] += seed
                count[name][node] += 1
    with np.errstate(invalid="ignore"):
        for name in names:
            out[name] = np.where(count[name] > 0, total[name] / count[name], np.nan)
    return out, crossings


def fold_distance(present: np.ndarray, crossings: list[tuple], far: float = MARGIN_CAP
                  ) -> np.ndarray:
    """Signed distance (grid steps, in index space) of every node to its slot's fold surface,
    > 0 where the slot holds a contact: the table's ``margin``, whose trilinear interpolation
    then crosses zero where the folds cross the cell's edges (exactly for a plane).

    From the ``crossings`` of `fold_seeds`: per node and axis the nearest fold on its edges
    (fraction z of the edge), the distance to the plane with those axis intercepts
    1 / sqrt(sum 1 / z_axis^2), then at most one step more than a face neighbour's, capped at
    ``far``. ``present`` (nty, nroll, nyaw, nslot) bool. Returns an array of that shape."""
    shape = present.shape
    lam = np.full((3,) + shape, np.inf)
    for p, a, s, axis, z in crossings:
        lam[axis][(*p, s)] = min(lam[axis][(*p, s)], z)
        lam[axis][(*a, s)] = min(lam[axis][(*a, s)], 1.0 - z)
    with np.errstate(divide="ignore"):
        d = 1.0 / np.sqrt((1.0 / lam**2).sum(axis=0))
    for _ in range(2):
        for axis in range(3):
            for step in (1, -1):
                nb, ok = _shift(d, np.ones(shape, dtype=bool), axis, step)
                d = np.where(ok, np.minimum(d, nb + 1.0), d)
    d = np.minimum(d, far)
    return np.where(present, d, -d)


def _shift(v: np.ndarray, filled: np.ndarray, axis: int, step: int
           ) -> tuple[np.ndarray, np.ndarray]:
    """(v, filled) at node index + ``step`` along ``axis`` (NaN, False beyond the grid)."""
    out = np.full(v.shape, np.nan)
    f = np.zeros(filled.shape, dtype=bool)
    n = v.shape[axis]
    if abs(step) < n:
        src = [slice(None)] * v.ndim
        dst = [slice(None)] * v.ndim
        if step > 0:
            src[axis], dst[axis] = slice(step, None), slice(0, n - step)
        else:
            src[axis], dst[axis] = slice(0, n + step), slice(-step, None)
        out[tuple(dst)] = v[tuple(src)]
        f[tuple(dst)] = filled[tuple(src)]
    return out, f


def _dilate(mask: np.ndarray, grid: tuple[int, ...], face: bool = False) -> np.ndarray:
    """Nodes within one step of ``mask`` along the first three axes (the 3x3x3 box, or the
    face neighbours only with ``face``)."""
    out = mask.copy()
    if face:
        for axis in range(3):
            for step in (1, -1):
                out |= _shift(np.zeros(mask.shape), mask, axis, step)[1]
        return out
    for axis in range(3):
        cur = out.copy()
        for step in (1, -1):
            out |= _shift(np.zeros(mask.shape), cur, axis, step)[1]
    return out
