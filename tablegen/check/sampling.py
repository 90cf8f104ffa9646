"""Sampling of the check (`tablegen.check`): poses, contact-jump cells, creepages, ranges.

Continuous uniform draws over the table's box (almost surely no grid node), grid nodes for the
self-consistency run, poses inside the pose-grid cells that hold a contact jump, and reduced
creepages mapped from creep-table coordinates by the runtime's own inverse map. SI units.
"""

from __future__ import annotations

import math

import numpy as np

from lookup import Table

__all__ = ["CREEP_RANGE", "LOAD_RANGE", "MU_RANGE", "SPIN_RANGE", "creepages_at", "jump_cells",
           "jump_poses", "near_jump", "node_creepages", "node_poses", "signed_log_uniform",
           "uniform_poses"]

LOAD_RANGE = (20e3, 150e3)  # N
MU_RANGE = (0.1, 0.6)
CREEP_RANGE = (1e-5, 2e-2)  # |xi|, |eta|
SPIN_RANGE = (1e-3, 3.0)  # |phi|, 1/m


def _axes(table: Table) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pose grid's axes (ty_eff, roll, yaw): cells and nodes are on these."""
    return table.ty_eff, table.roll, table.yaw


def _grid_to_pose(table: Table, u: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """ty (m) of the grid coordinates (ty_eff ``u``, ``roll``): u - shear roll."""
    return u - table.shear * roll


def _in_box(table: Table, ty: np.ndarray) -> np.ndarray:
    lo, hi = table.ty_range
    return (ty >= lo) & (ty <= hi)


def jump_cells(table: Table, max_load: float = LOAD_RANGE[1]) -> np.ndarray:
    """Pose-grid cells holding a contact jump: bool (max(nty-1,1), max(nroll-1,1), max(nyaw-1,1)).

    A cell is flagged when the lowest slot (smallest gap) is not the same at all its corners
    (the running contact jumps), or when a slot that can carry load at one corner (valid, with
    a gap below the approach ``max_load`` (N) gives the lowest contact there) is invalid at
    another (a loaded contact appears or vanishes inside the cell). Candidates too high above
    the lowest one to ever touch are ignored: their appearance changes no force.
    """
    values, valid = table.pose_values, table.pose_valid
    gap = np.where(valid, values[..., _field_index("gap")], np.inf)  # clearances (gap - dz)
    with np.errstate(invalid="ignore"):  # no contact at a node: inf - inf
        gap = gap - gap.min(axis=-1, keepdims=True)  # the gaps above the node's first touch
    lowest = np.where(valid.any(axis=-1), np.argmin(gap, axis=-1), -1)
    k = np.take_along_axis(values[..., _field_index("k_hertz")],
                           np.maximum(lowest, 0)[..., None], axis=-1)[..., 0]
    k = np.where(lowest >= 0, k, np.inf)  # no contact: nothing is loadable
    reach = (max_load / k) ** (2.0 / 3.0)  # approach of the lowest contact alone at max_load, m
    loadable = valid & (gap <= reach[..., None])
    n = lowest.shape
    ncell = tuple(max(m - 1, 1) for m in n)
    corners = []
    for c0 in (0, 1):
        for c1 in (0, 1):
            for c2 in (0, 1):
                corners.append(tuple(slice(min(c, m - 1), min(c, m - 1) + nc)
                                     for c, m, nc in zip((c0, c1, c2), n, ncell, strict=True)))
    ref = lowest[corners[0]]
    flag = np.zeros(ncell, dtype=bool)
    any_loadable = np.zeros(ncell + (valid.shape[-1],), dtype=bool)
    any_invalid = np.zeros_like(any_loadable)
    for sl in corners:
        flag |= lowest[sl] != ref
        any_loadable |= loadable[sl]
        any_invalid |= ~valid[sl]
    return flag | (any_loadable & any_invalid).any(axis=-1)


def _field_index(name: str) -> int:
    from lookup.format import POSE_FIELD_INDEX

    return POSE_FIELD_INDEX[name]


def _cell_of(axis: np.ndarray, x: np.ndarray) -> np.ndarray:
    if axis.size < 2:
        return np.zeros(np.shape(x), dtype=int)
    return np.clip(np.searchsorted(axis, x, side="right") - 1, 0, axis.size - 2)


def near_jump(table: Table, cells: np.ndarray, ty, roll, yaw) -> np.ndarray:
    """Whether the poses (ty, roll, yaw) lie in a cell of ``cells`` (`jump_cells`)."""
    u = np.asarray(ty) + table.shear * np.asarray(roll)
    idx = tuple(_cell_of(ax, v) for ax, v in zip(_axes(table), (u, roll, yaw), strict=True))
    return cells[idx]


def uniform_poses(table: Table, rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """``n`` poses uniform over the table's box (`lookup.Table.ty_range`, roll and yaw axes)."""
    return (rng.uniform(*table.ty_range, n), rng.uniform(table.roll[0], table.roll[-1], n),
            rng.uniform(table.yaw[0], table.yaw[-1], n))


def _inside(table: Table, draw, n: int) -> tuple[np.ndarray, ...]:
    """``n`` poses of ``draw(m)`` (grid coordinates u, roll, yaw) that lie in the box: draws
    until it has them, 64 rounds at most (a sheared grid's nodes and cells reach outside the
    box; fewer poses only where almost none of the draws lie in it)."""
    got: list[tuple[np.ndarray, ...]] = []
    have = 0
    for _ in range(64):
        u, r, y = draw(2 * (n - have) + 16)
        ty = _grid_to_pose(table, u, r)
        keep = _in_box(table, ty)
        got.append((ty[keep], r[keep], y[keep]))
        have += int(keep.sum())
        if have >= n:
            break
    return tuple(np.concatenate([g[d] for g in got])[:n] for d in range(3))


def node_poses(table: Table, rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """``n`` random grid nodes inside the table's box, as poses (ty, roll, yaw)."""
    return _inside(table, lambda m: tuple(ax[rng.integers(0, ax.size, m)]
                                          for ax in _axes(table)), n)


def jump_poses(table: Table, cells: np.ndarray, rng: np.random.Generator,
                n: int) -> tuple[np.ndarray, ...]:
    """``n`` poses uniform inside randomly chosen jump cells, inside the table's box."""
    where = np.argwhere(cells)
    if where.size == 0 or n == 0:
        return tuple(np.empty(0) for _ in range(3))

    def draw(m: int) -> tuple[np.ndarray, ...]:
        pick = where[rng.integers(0, len(where), m)]
        out = []
        for d, ax in enumerate(_axes(table)):
            i = pick[:, d]
            if ax.size < 2:
                out.append(np.full(m, ax[0]))
            else:
                out.append(ax[i] + rng.uniform(0.0, 1.0, m) * (ax[i + 1] - ax[i]))
        return tuple(out)

    return _inside(table, draw, n)


def signed_log_uniform(rng: np.random.Generator, lo: float, hi: float, n: int) -> np.ndarray:
    mag = np.exp(rng.uniform(math.log(lo), math.log(hi), n))
    return np.where(rng.random(n) < 0.5, -mag, mag)


def creepages_at(s: np.ndarray, t: np.ndarray, sigma: np.ndarray, ab: np.ndarray,
                 cmap: tuple[float, ...], rng: np.random.Generator
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reduced creepages at creep-table coordinates (s, t, sigma) and ellipse ratios ``ab``
    (the runtime's own inverse map, `lookup.similarity.creep_from_coordinates`, creep map
    ``cmap``), with random signs (all octants)."""
    from lookup.similarity import creep_from_coordinates

    u = np.array([creep_from_coordinates(float(a), float(b), float(g), float(r), cmap)
                  for a, b, g, r in zip(s, t, sigma, ab, strict=True)]).reshape(-1, 3).T
    flip = rng.random(s.size) < 0.5
    flip_y = flip != (rng.random(s.size) < 0.5)
    return (np.where(flip, -u[0], u[0]), np.where(flip_y, -u[1], u[1]),
            np.where(flip_y == flip, u[2], -u[2]))


def node_creepages(table: Table, rng: np.random.Generator, ab: np.ndarray):
    """Random nodes of the creep table (s, t, sigma) at ellipse ratios ``ab``, as reduced
    creepages with random signs; also returns the node coordinates."""
    axes = (table.s, table.t, table.sigma)
    coords = [ax[rng.integers(0, ax.size, ab.size)] for ax in axes]
    return (*creepages_at(*coords, ab, table.creep_map, rng),
            coords)
