"""Slot assignment: follow each physical contact (a local minimum of the gap) through the pose grid.

The contact search returns, at every pose, its candidates in wheel-position order. Interpolating
"candidate k" between two poses would blend two different contact points wherever a candidate
appears or vanishes (contact jumps, two-point contact). Instead each candidate is linked to its
counterpart at the neighbouring poses (along ty, roll and yaw) when their wheel and rail positions
are within ``tol``; the linked sets are the *branches* (connected components, never two
candidates of one pose). Branches then get slots by greedy colouring: two branches that occur at
the same pose or at neighbouring poses never share a slot, so a slot interpolated over a grid
cell always holds one branch. Slot 0 is the branch present at the most poses.
"""

from __future__ import annotations

import itertools

import numpy as np


def _find(parent: np.ndarray, i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def assign_slots(y_wheel: np.ndarray, y_rail: np.ndarray, tol: float = 2.0e-3) -> np.ndarray:
    """Slot index of every candidate.

    Parameters
    ----------
    y_wheel, y_rail : (nty, nroll, nyaw, ncand) arrays, m
        Candidate positions on the wheel and rail profiles, NaN where there is no candidate.
    tol : m
        Largest jump of (|Δy_wheel| + |Δy_rail|) between neighbouring poses for two candidates to
        be the same physical contact.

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
            for i, j in _greedy_match(cost, tol):
                union(n0 * ncand + k0[i], n1 * ncand + k1[j])

    roots = {r: _find(parent, r) for r in members}  # members keys are roots already
    comp_nodes = {r: np.fromiter(members[r], dtype=np.int64) for r in roots}
    order = sorted(comp_nodes, key=lambda r: (-comp_nodes[r].size, r))

    # Neighbourhood occupancy: for each node, the set of colours used by branches at the node or
    # at any of its face neighbours.
    used = [set() for _ in range(node_index.size)]
    neighbours = _face_neighbours(grid_shape)
    slot_of_root: dict[int, int] = {}
    for r in order:
        nodes = comp_nodes[r]
        near = set(nodes.tolist())
        for n in nodes:
            near.update(neighbours[n])
        taken: set[int] = set()
        for n in near:
            taken |= used[n]
        s = next(c for c in itertools.count() if c not in taken)
        slot_of_root[r] = s
        for n in nodes:
            used[n].add(s)

    slots = np.full(nflat, -1, dtype=np.int64)
    for i in np.flatnonzero(valid.reshape(-1)):
        slots[i] = slot_of_root[_find(parent, i)]
    return slots.reshape(shape)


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


def _face_neighbours(grid_shape: tuple[int, ...]) -> list[list[int]]:
    """Flat indices of the face neighbours of every node of a 3-D grid."""
    idx = np.arange(int(np.prod(grid_shape))).reshape(grid_shape)
    out: list[list[int]] = [[] for _ in range(idx.size)]
    for axis in range(3):
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis] = slice(0, grid_shape[axis] - 1)
        hi[axis] = slice(1, None)
        for a, b in zip(idx[tuple(lo)].ravel(), idx[tuple(hi)].ravel(), strict=True):
            out[a].append(int(b))
            out[b].append(int(a))
    return out


def scatter_to_slots(values: np.ndarray, slots: np.ndarray, nslots: int) -> np.ndarray:
    """Reorder candidate-ordered ``values`` (…, ncand) into slot order (…, nslots), NaN
    elsewhere."""
    out = np.full(values.shape[:-1] + (nslots,), np.nan, dtype=np.float64)
    idx = np.nonzero(slots >= 0)
    out[idx[:-1] + (slots[idx],)] = values[idx]
    return out
