"""Accuracy check of a table: the table path (`lookup`) against the direct path
(`tablegen.mechanics.direct`).

On random samples the builder never saw (continuous uniform draws, so almost surely no grid
node), the runtime interpolation is compared with the same contact search, Hertz, Kalker and
FASTSIM the builder ran. The direct path is rebuilt from the table's own attributes: profiles
(by name, their SHA-256 must match the table's), placement, material, ``max_contacts`` and the
FASTSIM discretisation (scheme, nx, ny). The direct FASTSIM therefore has the table's
discretisation, and the check measures the *interpolation* error of the table only, not the
FASTSIM discretisation error (see ``python -m tablegen.mechanics.fastsim`` for that).

Sections (all force errors are fractions of mu N: 0.002 = 0.2 %):

1. ``creep`` — the creep table alone. a/b log-uniform over the table's range; reduced
   creepages of L1 magnitude m = |ux| + |uy| + |uphi| with s = m/(m + c) uniform on (0, 1)
   (no slip to full sliding), lateral share |uy|/(|ux| + |uy|) uniform on (0, 1), spin share
   uphi/m uniform on (-1, 1), random signs (every octant: the symmetries are checked too).
   Error: |(dfx, dfy)|, the vector norm of the tangential force error in units of mu N;
   ``mz``: |dMz| in units of mu N sqrt(ab).
2. ``pose`` — the pose table alone, at poses uniform over the table's (ty, roll, yaw) box.
   Contacts are matched by position (|dy_wheel| + |dy_rail| <= ``MATCH_TOL``, nearest first);
   errors of the matched ones per field (``POSE_ERROR_FIELDS``), and the counts of contacts
   present in one path only.
3. ``end_to_end`` — random pose, wheel load N ~ U(20, 150) kN, friction mu ~ U(0.1, 0.6),
   creepages xi, eta log-uniform in magnitude over 1e-5 .. 2e-2 and spin phi over
   1e-3 .. 3 1/m with random signs (linear regime to full sliding), the same for each contact of
   the pose: `lookup.Table.forces` vs `tablegen.mechanics.direct.contact_forces`. Error per contact:
   |(dFx, dFy)| / (mu N_k), N_k the larger of the two paths' loads of that contact; a loaded
   contact present in one path only counts with its whole force (``unmatched``).
   ``force_wheel``: the same |(dFx, dFy)| over mu N (N the wheel load: what a light contact's
   error means for the wheel); ``normal``: |dN_k| / N. Contacts whose a/b lies outside the
   creep table's range are clamped by the runtime: they are reported apart
   (``outside_creep_range``), not in the stats.
4. ``near_jumps`` — sections 2 and 3 restricted to the pose-grid cells in which a contact jump
   happens, detected from the table itself (:func:`jump_cells`: the lowest slot differs
   between the corners of the cell, or a slot that can carry load at one corner is invalid at
   another). Such cells are rare, so
   ``samples // 4`` extra poses are drawn inside them; ``pose`` and ``end_to_end`` above hold
   the samples *away* from jumps only.

``check_table`` returns (and ``--json`` writes) a dict::

    {"table": path, "seconds": float, "seed": int, "at_nodes": bool,
     "direct": {"wheel", "rail", "fastsim": {scheme, nx, ny}, "max_contacts"},
     "creep": {"force": STATS, "mz": STATS, "seconds"},
     "pose": {"fields": {name: STATS + "unit"}, "n_poses", "n_direct", "n_table",
              "unmatched_direct", "unmatched_table", "poses_disagree", "seconds"},
     "end_to_end": {"force": STATS, "force_wheel": STATS, "normal": STATS, "n_poses",
                    "unmatched",
                    "outside_creep_range": STATS, "no_direct_contact", "seconds"},
     "near_jumps": {"jump_cells", "cells", "pose": {...as pose}, "end_to_end": {...}},
     "targets": {name: {"value", "target", "met"}},
     "worst": [{"section", "error", "inputs": {...}, "table": {...}, "direct": {...}}, ...],
     "samples": {"creep": {...}, "end_to_end": {...}}}

with STATS = {"max", "p99", "median", "n"} (None when n = 0). ``worst`` lists the ten worst
samples of each of creep, pose (by |d gamma|), end_to_end and near-jump end_to_end, with
inputs in SI. ``samples`` holds the per-sample inputs and errors for the error maps of
`tablegen.plots`.

``at_nodes=True`` samples grid nodes instead (creep at random nodes, mapped to reduced
creepages by `lookup.similarity.creep_from_coordinates`, with random signs; poses at pose-grid
nodes): a self-consistency test of the build (pose errors must be
zero; the end-to-end error is then the creep interpolation alone).
"""

from __future__ import annotations

import inspect
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lookup import Table, open_table
from tablegen.contact.placement import Placement
from tablegen.errors import TablegenError
from tablegen.mechanics.direct import Material, contact_forces, pose_contacts
from tablegen.mechanics.fastsim import fastsim_normalised_batch
from tablegen.profiles import Profile, load

__all__ = [
    "CheckError",
    "DirectModel",
    "MATCH_TOL",
    "POSE_ERROR_FIELDS",
    "TARGETS",
    "check_table",
    "direct_model",
    "failures",
    "jump_cells",
    "report",
    "stats",
    "write_json",
]

MATCH_TOL = 3.0e-3
"""m: largest |dy_wheel| + |dy_rail| for a table contact and a direct contact to be the same."""

#: Pose-table fields compared in section 2: name -> (unit, relative?). Relative errors are
#: |table/direct - 1|; the others absolute differences in the unit.
POSE_ERROR_FIELDS: dict[str, tuple[str, bool]] = {
    "gamma": ("rad", False),
    "r": ("m", False),
    "y_wheel": ("m", False),
    "y_rail": ("m", False),
    "y_contact": ("m", False),
    "z_contact": ("m", False),
    "x_contact": ("m", False),
    "gap": ("m", False),
    "a1": ("1", True),
    "b1": ("1", True),
    "k_hertz": ("1", True),
}

#: Issue 7 targets for the default table, fractions of mu N.
TARGETS = {"creep_p99": 0.002, "creep_max": 0.005, "end_to_end_p99": 0.005}

LOAD_RANGE = (20e3, 150e3)  # N
MU_RANGE = (0.1, 0.6)
CREEP_RANGE = (1e-5, 2e-2)  # |xi|, |eta|
SPIN_RANGE = (1e-3, 3.0)  # |phi|, 1/m
NWORST = 10


class CheckError(TablegenError, ValueError):
    """The check cannot reproduce the table's direct path (profile changed, no samples...)."""


@dataclass(frozen=True)
class DirectModel:
    """Everything the direct path needs, reconstructed from a table's attributes (SI)."""

    wheel: Profile
    rail: Profile
    placement: Placement
    material: Material
    scheme: str
    bound: str
    nx: int
    ny: int
    max_contacts: int

    def describe(self) -> dict[str, Any]:
        return {"wheel": self.wheel.name, "rail": self.rail.name,
                "fastsim": {"scheme": self.scheme, "bound": self.bound, "nx": self.nx,
                            "ny": self.ny},
                "max_contacts": self.max_contacts}

    def fastsim_options(self) -> dict[str, Any]:
        """Keyword arguments of the direct FASTSIM calls (the table's discretisation)."""
        opts = {"nx": self.nx, "ny": self.ny, "scheme": self.scheme}
        if "bound" in inspect.signature(contact_forces).parameters:
            opts["bound"] = self.bound
        return opts


def direct_model(table: Table) -> DirectModel:
    """The direct path of ``table``: its profiles (SHA-256 verified), placement, material, FASTSIM.

    Raises CheckError if a profile cannot be found or its file differs from the one the table
    was built from (the check would then compare two different geometries).
    """
    a = table.attrs
    profiles = {}
    for kind in ("wheel", "rail"):
        name = a[kind]
        try:
            p = load(name, kind=kind)
        except Exception as exc:
            raise CheckError(
                f"table {table.path}: cannot load its {kind} profile {name!r}: {exc}"
            ) from None
        if p.sha256 != a[f"{kind}_sha256"]:
            raise CheckError(
                f"table {table.path} was built from {kind} {name!r} with sha256 "
                f"{a[kind + '_sha256'][:16]}..., the profile found now ({p.source}) has "
                f"{p.sha256[:16]}...: the profile changed since the build, the check would "
                "compare different geometries (rebuild the table)"
            )
        profiles[kind] = p
    mat = a["material"]
    fs = a["fastsim"]
    model = DirectModel(wheel=profiles["wheel"], rail=profiles["rail"],
                        placement=Placement(**a["placement"]),
                        material=Material(E=float(mat["E"]), nu=float(mat["nu"])),
                        scheme=str(fs["scheme"]), bound=str(fs.get("bound", "parabolic")),
                        nx=int(fs["nx"]), ny=int(fs["ny"]),
                        max_contacts=int(a.get("max_contacts", table.nslot)))
    if model.bound != "parabolic" and "bound" not in model.fastsim_options():
        raise CheckError(f"table {table.path} uses the FASTSIM traction bound {model.bound!r}; "
                         "tablegen.mechanics.direct.contact_forces cannot reproduce it")
    return model


def stats(err: np.ndarray) -> dict[str, float | int | None]:
    """{"max", "p99", "median", "n"} of the finite values of ``err`` (None when empty)."""
    e = np.asarray(err, dtype=float).ravel()
    e = e[np.isfinite(e)]
    if e.size == 0:
        return {"max": None, "p99": None, "median": None, "n": 0}
    return {"max": float(e.max()), "p99": float(np.percentile(e, 99)),
            "median": float(np.median(e)), "n": int(e.size)}


# ------------------------------------------------------------------------------ contact jumps


def _axes(table: Table) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return table.ty, table.roll, table.yaw


def jump_cells(table: Table, max_load: float = LOAD_RANGE[1]) -> np.ndarray:
    """Pose-grid cells holding a contact jump: bool (max(nty-1,1), max(nroll-1,1), max(nyaw-1,1)).

    A cell is flagged when the lowest slot (smallest gap) is not the same at all its corners
    (the running contact jumps), or when a slot that can carry load at one corner (valid, with
    a gap below the approach ``max_load`` (N) gives the lowest contact there) is invalid at
    another (a loaded contact appears or vanishes inside the cell). Candidates too high above
    the lowest one to ever touch are ignored: their appearance changes no force.
    """
    values, valid = table.pose_values, table.pose_valid
    gap = np.where(valid, values[..., _field_index("gap")], np.inf)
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


def _near_jump(table: Table, cells: np.ndarray, ty, roll, yaw) -> np.ndarray:
    idx = tuple(_cell_of(ax, v) for ax, v in zip(_axes(table), (ty, roll, yaw), strict=True))
    return cells[idx]


# ------------------------------------------------------------------------------ sampling


def _uniform_poses(table: Table, rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    return tuple(rng.uniform(ax[0], ax[-1], n) for ax in _axes(table))


def _node_poses(table: Table, rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    return tuple(ax[rng.integers(0, ax.size, n)] for ax in _axes(table))


def _jump_poses(table: Table, cells: np.ndarray, rng: np.random.Generator,
                n: int) -> tuple[np.ndarray, ...]:
    """``n`` poses uniform inside randomly chosen jump cells."""
    where = np.argwhere(cells)
    if where.size == 0 or n == 0:
        return tuple(np.empty(0) for _ in range(3))
    pick = where[rng.integers(0, len(where), n)]
    out = []
    for d, ax in enumerate(_axes(table)):
        i = pick[:, d]
        if ax.size < 2:
            out.append(np.full(n, ax[0]))
        else:
            out.append(ax[i] + rng.uniform(0.0, 1.0, n) * (ax[i + 1] - ax[i]))
    return tuple(out)


def _signed_log_uniform(rng: np.random.Generator, lo: float, hi: float, n: int) -> np.ndarray:
    mag = np.exp(rng.uniform(math.log(lo), math.log(hi), n))
    return np.where(rng.random(n) < 0.5, -mag, mag)


# ------------------------------------------------------------------------------ 1. creep


def _creepages(s: np.ndarray, t: np.ndarray, sigma: np.ndarray, ab: np.ndarray, c: float,
               rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reduced creepages at creep-table coordinates (s, t, sigma) and ellipse ratios ``ab``
    (the runtime's own inverse map, `lookup.similarity.creep_from_coordinates`), with random
    signs (all octants)."""
    from lookup.similarity import creep_from_coordinates

    u = np.array([creep_from_coordinates(float(a), float(b), float(g), float(r), c)
                  for a, b, g, r in zip(s, t, sigma, ab, strict=True)]).reshape(-1, 3).T
    flip = rng.random(s.size) < 0.5
    flip_y = flip != (rng.random(s.size) < 0.5)
    return (np.where(flip, -u[0], u[0]), np.where(flip_y, -u[1], u[1]),
            np.where(flip_y == flip, u[2], -u[2]))


def _node_creepages(table: Table, rng: np.random.Generator, ab: np.ndarray):
    """Random nodes of the creep table (s, t, sigma) at ellipse ratios ``ab``, as reduced
    creepages with random signs; also returns the node coordinates."""
    axes = (table.s, table.t, table.sigma)
    coords = [ax[rng.integers(0, ax.size, ab.size)] for ax in axes]
    return (*_creepages(*coords, ab, table.creep_scale, rng), coords)


def check_creep(table: Table, model: DirectModel, rng: np.random.Generator, n: int,
                at_nodes: bool = False) -> tuple[dict, list[dict], dict]:
    """Section 1: creep table vs direct normalised FASTSIM. Returns (summary, worst, samples).

    Random samples: a/b log-uniform over the table's range; the creepage magnitude mapped as
    s = m/(m + c) uniform on (0, 1) (no slip to full sliding), the lateral share t uniform on
    (0, 1), the spin share sigma uniform on (-1, 1), random signs (every octant, so the
    symmetries are checked too).
    """
    t0 = time.perf_counter()
    c = table.creep_scale
    if at_nodes:
        lab = table.log_ab[rng.integers(0, table.log_ab.size, n)]
        ux, uy, uphi, _ = _node_creepages(table, rng, np.exp(lab))
    else:
        lab = rng.uniform(table.log_ab[0], table.log_ab[-1], n)
        ux, uy, uphi = _creepages(rng.uniform(0.0, 1.0, n), rng.uniform(0.0, 1.0, n),
                                  rng.uniform(-1.0, 1.0, n), np.exp(lab), c, rng)
    ab = np.exp(lab)
    got = table.creep(ab, ux, uy, uphi, outside="clamp")
    fx, fy, mz = fastsim_normalised_batch(ux, uy, uphi, ab, model.nx, model.ny, model.scheme,
                                          model.bound)
    ef = np.hypot(got.fx - fx, got.fy - fy)
    em = np.abs(got.mz - mz)
    m = np.abs(ux) + np.abs(uy) + np.abs(uphi)
    s_map = np.where(np.isfinite(m), m / (m + c), 1.0)
    sigma = np.where(m > 0, uphi / np.where(m > 0, m, 1.0), 0.0)
    order = np.argsort(-ef)[:NWORST]
    worst = [{"section": "creep", "error": float(ef[k]),
              "inputs": {"a_over_b": float(ab[k]), "ux": float(ux[k]), "uy": float(uy[k]),
                         "uphi": float(uphi[k]), "s": float(s_map[k])},
              "table": {"fx": float(got.fx[k]), "fy": float(got.fy[k]), "mz": float(got.mz[k])},
              "direct": {"fx": float(fx[k]), "fy": float(fy[k]), "mz": float(mz[k])}}
             for k in order]
    samples = {"a_over_b": ab.tolist(), "s": s_map.tolist(), "sigma": sigma.tolist(),
               "error": ef.tolist(), "mz_error": em.tolist()}
    summary = {"force": stats(ef), "mz": stats(em), "seconds": time.perf_counter() - t0}
    return summary, worst, samples


# ------------------------------------------------------------------------------ 2. pose


def _match(dw: np.ndarray, dr: np.ndarray, tw: np.ndarray, tr: np.ndarray) -> list[tuple[int, int]]:
    """Greedy nearest matching of direct (dw, dr) and table (tw, tr) contacts within MATCH_TOL."""
    di = np.flatnonzero(np.isfinite(dw))
    ti = np.flatnonzero(np.isfinite(tw))
    if di.size == 0 or ti.size == 0:
        return []
    cost = np.abs(dw[di][:, None] - tw[ti][None, :]) + np.abs(dr[di][:, None] - tr[ti][None, :])
    pairs = []
    used_d, used_t = set(), set()
    for flat in np.argsort(cost, axis=None):
        i, j = np.unravel_index(flat, cost.shape)
        if cost[i, j] > MATCH_TOL:
            break
        if i in used_d or j in used_t:
            continue
        used_d.add(i)
        used_t.add(j)
        pairs.append((int(di[i]), int(ti[j])))
    return pairs


def check_pose(table: Table, model: DirectModel, ty: np.ndarray, roll: np.ndarray,
               yaw: np.ndarray, section: str = "pose") -> tuple[dict, list[dict]]:
    """Section 2 on the given poses: pose table vs direct search + Hertz + Kalker."""
    t0 = time.perf_counter()
    n = ty.size
    errs: dict[str, list[float]] = {k: [] for k in POSE_ERROR_FIELDS}
    where: list[tuple[int, int, int]] = []
    counts = {"n_poses": int(n), "n_direct": 0, "n_table": 0, "unmatched_direct": 0,
              "unmatched_table": 0, "poses_disagree": 0}
    if n:
        d = pose_contacts(model.wheel, model.rail, ty, roll, yaw, model.placement,
                          model.material, model.max_contacts)
        g = table.geometry(ty, roll, yaw, outside="clamp")
        for k in range(n):
            dmask = np.isfinite(d["k_hertz"][k])
            tmask = g["valid"][k]
            pairs = _match(np.where(dmask, d["y_wheel"][k], np.nan), d["y_rail"][k],
                           np.where(tmask, g["y_wheel"][k], np.nan), g["y_rail"][k])
            nd, nt = int(dmask.sum()), int(tmask.sum())
            counts["n_direct"] += nd
            counts["n_table"] += nt
            counts["unmatched_direct"] += nd - len(pairs)
            counts["unmatched_table"] += nt - len(pairs)
            counts["poses_disagree"] += int(nd != len(pairs) or nt != len(pairs))
            for i, j in pairs:
                where.append((k, i, j))
                for name, (_, rel) in POSE_ERROR_FIELDS.items():
                    tv, dv = g[name][k, j], d[name][k, i]
                    errs[name].append(abs(tv / dv - 1.0) if rel else abs(tv - dv))
    fields = {name: {**stats(np.array(v)), "unit": POSE_ERROR_FIELDS[name][0]}
              for name, v in errs.items()}
    worst = []
    if where:
        eg = np.array(errs["gamma"])
        for m in np.argsort(-eg)[:NWORST]:
            k, i, j = where[m]
            worst.append({"section": section, "error": float(eg[m]), "unit": "rad",
                          "inputs": {"ty": float(ty[k]), "roll": float(roll[k]),
                                     "yaw": float(yaw[k])},
                          "table": {f: float(g[f][k, j]) for f in ("gamma", "y_wheel", "gap")},
                          "direct": {f: float(d[f][k, i]) for f in ("gamma", "y_wheel", "gap")}})
    return {"fields": fields, **counts, "seconds": time.perf_counter() - t0}, worst


# ------------------------------------------------------------------------------ 3. end to end


def check_end_to_end(table: Table, model: DirectModel, rng: np.random.Generator,
                     ty: np.ndarray, roll: np.ndarray, yaw: np.ndarray,
                     progress: bool = False, section: str = "end_to_end"
                     ) -> tuple[dict, list[dict], dict]:
    """Section 3 on the given poses with random load, friction and creepages (module doc)."""
    t0 = time.perf_counter()
    n = ty.size
    N = rng.uniform(*LOAD_RANGE, n)
    mu = rng.uniform(*MU_RANGE, n)
    xi = _signed_log_uniform(rng, *CREEP_RANGE, n)
    eta = _signed_log_uniform(rng, *CREEP_RANGE, n)
    phi = _signed_log_uniform(rng, *SPIN_RANGE, n)
    ab_lo, ab_hi = math.exp(table.log_ab[0]), math.exp(table.log_ab[-1])
    err, err_w, err_n, err_out, rows = [], [], [], [], []
    unmatched = 0
    no_direct = 0
    if n:
        res = table.forces(ty, roll, yaw, xi[:, None], eta[:, None], phi[:, None], mu[:, None],
                           N=N, outside="clamp")
        geo = table.geometry(ty, roll, yaw, outside="clamp")
    from tqdm.auto import tqdm

    for k in tqdm(range(n), desc=f"check {section}", disable=not progress, unit="pose"):
        try:
            d = contact_forces(model.wheel, model.rail, float(ty[k]), float(roll[k]),
                               float(yaw[k]), float(N[k]), xi[k], eta[k], phi[k], float(mu[k]),
                               model.placement, model.material,
                               max_contacts=model.max_contacts, **model.fastsim_options())
        except ValueError:
            no_direct += 1
            continue
        on = res["valid"][k] & (res["N"][k] > 0)
        tw = np.where(on, geo["y_wheel"][k], np.nan)
        pairs = _match(d.y_wheel, d.y_rail, tw, geo["y_rail"][k])
        md = {i for i, _ in pairs}
        mt = {j for _, j in pairs}
        items = [(i, j) for i, j in pairs]
        items += [(i, None) for i in range(d.N.size) if i not in md]
        items += [(None, j) for j in np.flatnonzero(on) if j not in mt]
        for i, j in items:
            Fd = (d.Fx[i], d.Fy[i]) if i is not None else (0.0, 0.0)
            Nd = d.N[i] if i is not None else 0.0
            Ft = (res["Fx"][k, j], res["Fy"][k, j]) if j is not None else (0.0, 0.0)
            Nt = res["N"][k, j] if j is not None else 0.0
            e = math.hypot(Ft[0] - Fd[0], Ft[1] - Fd[1]) / (mu[k] * max(Nd, Nt))
            outside = False
            if j is not None:
                r_ab = res["a"][k, j] / res["b"][k, j]
                outside = bool(res["creep_outside"][k, j]) or not (ab_lo <= r_ab <= ab_hi)
            if i is not None:
                r_ab = d.a[i] / d.b[i]
                outside = outside or not (ab_lo <= r_ab <= ab_hi)
            if i is None or j is None:
                unmatched += 1
            if outside:
                err_out.append(e)
                continue
            err.append(e)
            err_w.append(e * max(Nd, Nt) / N[k])
            err_n.append(abs(Nt - Nd) / N[k])
            rows.append({"section": section, "error": e, "matched": i is not None and j is not None,
                         "inputs": {"ty": float(ty[k]), "roll": float(roll[k]),
                                    "yaw": float(yaw[k]), "N": float(N[k]), "mu": float(mu[k]),
                                    "xi": float(xi[k]), "eta": float(eta[k]),
                                    "phi": float(phi[k])},
                         "table": _force_dict(res, k, j, geo),
                         "direct": _direct_dict(d, i)})
    e = np.array(err)
    worst = [rows[m] for m in np.argsort(-e)[:NWORST]] if rows else []
    samples = {"ty": [r["inputs"]["ty"] for r in rows], "roll": [r["inputs"]["roll"] for r in rows],
               "yaw": [r["inputs"]["yaw"] for r in rows], "error": err}
    summary = {"force": stats(e), "force_wheel": stats(np.array(err_w)),
               "normal": stats(np.array(err_n)), "n_poses": int(n),
               "unmatched": unmatched, "outside_creep_range": stats(np.array(err_out)),
               "no_direct_contact": no_direct, "seconds": time.perf_counter() - t0}
    return summary, worst, samples


def _force_dict(res: dict, k: int, j: int | None, geo: dict) -> dict | None:
    if j is None:
        return None
    return {"Fx": float(res["Fx"][k, j]), "Fy": float(res["Fy"][k, j]),
            "N": float(res["N"][k, j]), "gamma": float(res["gamma"][k, j]),
            "y_wheel": float(geo["y_wheel"][k, j]),
            "a_over_b": float(res["a"][k, j] / res["b"][k, j])}


def _direct_dict(d, i: int | None) -> dict | None:
    if i is None:
        return None
    return {"Fx": float(d.Fx[i]), "Fy": float(d.Fy[i]), "N": float(d.N[i]),
            "gamma": float(d.gamma[i]), "y_wheel": float(d.y_wheel[i]),
            "a_over_b": float(d.a[i] / d.b[i])}


# ------------------------------------------------------------------------------ all of it


def check_table(table: Table | str | os.PathLike, samples: int = 4000, seed: int = 0,
                end_to_end_samples: int | None = None, at_nodes: bool = False,
                progress: bool = False) -> dict[str, Any]:
    """Run sections 1–4 (module docstring) and return the result dict.

    ``samples``: creep and pose samples; ``end_to_end_samples`` (default ``samples // 4``,
    each costs one direct contact search + FASTSIM): end-to-end poses; ``samples // 4`` extra
    pose and ``end_to_end_samples // 4`` extra end-to-end samples inside jump cells; ``seed``
    of the random generator; ``at_nodes``: sample grid nodes (self-consistency).
    """
    t0 = time.perf_counter()
    if not isinstance(table, Table):
        table = open_table(table)
    if samples < 1:
        raise CheckError(f"samples must be >= 1, got {samples}")
    ne = samples // 4 if end_to_end_samples is None else int(end_to_end_samples)
    if ne < 0:
        raise CheckError(f"end_to_end_samples must be >= 0, got {ne}")
    model = direct_model(table)
    rng = np.random.default_rng(seed)
    cells = jump_cells(table)

    creep, worst_c, samp_c = check_creep(table, model, rng, samples, at_nodes)

    def poses(n: int) -> tuple[np.ndarray, ...]:
        return _node_poses(table, rng, n) if at_nodes else _uniform_poses(table, rng, n)

    def split(p: tuple[np.ndarray, ...], extra: tuple[np.ndarray, ...]):
        near = _near_jump(table, cells, *p)
        away = tuple(v[~near] for v in p)
        close = tuple(np.concatenate((v[near], x)) for v, x in zip(p, extra, strict=True))
        return away, close

    njump = 0 if at_nodes else samples // 4
    away, close = split(poses(samples), _jump_poses(table, cells, rng, njump))
    pose, worst_p = check_pose(table, model, *away)
    pose_near, worst_pn = check_pose(table, model, *close, section="pose_near_jumps")

    ejump = 0 if at_nodes else ne // 4
    away, close = split(poses(ne), _jump_poses(table, cells, rng, ejump))
    e2e, worst_e, samp_e = check_end_to_end(table, model, rng, *away, progress=progress)
    e2e_near, worst_en, samp_en = check_end_to_end(table, model, rng, *close, progress=progress,
                                                   section="near_jumps")
    targets = {
        "creep_p99": creep["force"]["p99"],
        "creep_max": creep["force"]["max"],
        "end_to_end_p99": e2e["force"]["p99"],
    }
    return {
        "table": str(table.path),
        "seconds": time.perf_counter() - t0,
        "seed": int(seed),
        "at_nodes": bool(at_nodes),
        "direct": model.describe(),
        "creep": creep,
        "pose": pose,
        "end_to_end": e2e,
        "near_jumps": {"jump_cells": int(cells.sum()), "cells": int(cells.size),
                       "pose": pose_near, "end_to_end": e2e_near},
        "targets": {k: {"value": v, "target": TARGETS[k],
                        "met": None if v is None else bool(v <= TARGETS[k])}
                    for k, v in targets.items()},
        "worst": worst_c + worst_p + worst_pn + worst_e + worst_en,
        "samples": {"creep": samp_c, "end_to_end": samp_e, "near_jumps": samp_en},
    }


def failures(result: dict[str, Any], max_error: float) -> list[str]:
    """Gate: messages for each of creep max and end-to-end p99 (away from jumps) above
    ``max_error`` (fraction of mu N); empty if the table passes."""
    out = []
    for label, v in (("creep table max", result["creep"]["force"]["max"]),
                     ("end-to-end p99 away from jumps", result["end_to_end"]["force"]["p99"])):
        if v is None:
            out.append(f"{label}: no samples")
        elif v > max_error:
            out.append(f"{label} {100 * v:.3f} % of mu N exceeds --max-error {100 * max_error:g} %")
    return out


def write_json(result: dict[str, Any], path: str | os.PathLike) -> None:
    """Write the result dict as JSON (schema in the module docstring)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(result, indent=1, allow_nan=False))


_W = 44  # label column of the printed report


def _pct(s: dict) -> str:
    if not s["n"]:
        return "  (no samples)"
    return (f"{100 * s['max']:10.4f} {100 * s['p99']:10.4f} {100 * s['median']:10.4f} "
            f"{s['n']:7d}")


def _si(s: dict, scale: float) -> str:
    if not s["n"]:
        return "  (no samples)"
    return (f"{s['max'] * scale:10.4g} {s['p99'] * scale:10.4g} {s['median'] * scale:10.4g} "
            f"{s['n']:7d}")


_POSE_SCALE = {"rad": (1e3, "mrad"), "m": (1e6, "µm"), "1": (100.0, "%")}


def _pose_lines(p: dict, title: str) -> list[str]:
    lines = [f"{title}: {p['n_poses']} poses, contacts {p['n_direct']} direct / {p['n_table']} "
             f"table; in one path only: {p['unmatched_direct']} direct, {p['unmatched_table']} "
             f"table ({p['poses_disagree']} poses disagree)"]
    if not p["n_poses"]:
        return lines
    for name, s in p["fields"].items():
        scale, unit = _POSE_SCALE[s["unit"]]
        label = f"  {name} ({'relative' if s['unit'] == '1' else 'absolute'}) [{unit}]"
        lines.append(f"{label:<{_W}s}{_si(s, scale)}")
    return lines


def _e2e_lines(e: dict, title: str) -> list[str]:
    lines = [f"{title}: {e['n_poses']} poses, {e['unmatched']} loaded contacts in one path "
             f"only, {e['no_direct_contact']} poses without a direct Hertzian contact"]
    if not e["n_poses"]:
        return lines
    return lines + [
        f"{'  |dF_k|/(mu N_k) per contact [%]':<{_W}s}{_pct(e['force'])}",
        f"{'  |dF_k|/(mu N), N the wheel load [%]':<{_W}s}{_pct(e['force_wheel'])}",
        f"{'  |dN_k|/N [%]':<{_W}s}{_pct(e['normal'])}",
        f"{'  a/b outside creep table, clamped [%]':<{_W}s}{_pct(e['outside_creep_range'])}",
    ]


def report(result: dict[str, Any]) -> str:
    """Human-readable summary of a check result."""
    r = result
    d = r["direct"]
    f = d["fastsim"]
    head = f"{'':<{_W}s}{'max':>10s} {'p99':>10s} {'median':>10s} {'n':>7s}"
    lines = [
        f"check of {r['table']} ({'grid nodes' if r['at_nodes'] else 'random off-grid samples'},"
        f" seed {r['seed']}, {r['seconds']:.1f} s)",
        f"direct path: {d['wheel']} on {d['rail']}, FASTSIM {f['scheme']} {f['nx']}x{f['ny']} "
        "(the table's own discretisation: the errors are interpolation errors only)",
        head,
        "creep table:",
        f"{'  |dF|/(mu N) [%]':<{_W}s}{_pct(r['creep']['force'])}",
        f"{'  |dMz|/(mu N sqrt(ab)) [%]':<{_W}s}{_pct(r['creep']['mz'])}",
        *_pose_lines(r["pose"], "pose table, away from jumps"),
        *_e2e_lines(r["end_to_end"], "end to end, away from jumps"),
        f"near contact jumps ({r['near_jumps']['jump_cells']} of {r['near_jumps']['cells']} pose "
        "cells):",
        *_pose_lines(r["near_jumps"]["pose"], "pose table, near jumps"),
        *_e2e_lines(r["near_jumps"]["end_to_end"], "end to end, near jumps"),
        "targets (default table):",
    ]
    for name, t in r["targets"].items():
        v = "n/a" if t["value"] is None else f"{100 * t['value']:.4f} %"
        met = {True: "met", False: "NOT met", None: "n/a"}[t["met"]]
        lines.append(f"  {name:<16s} {v:>12s}  target <= {100 * t['target']:g} %  {met}")
    lines.append("worst cases:")
    for w in r["worst"]:
        if w["section"] == "creep":
            i = w["inputs"]
            lines.append(f"  creep      {100 * w['error']:8.4f} %  a/b={i['a_over_b']:.4g} "
                         f"u=({i['ux']:+.4g}, {i['uy']:+.4g}, {i['uphi']:+.4g}) s={i['s']:.4f}")
        elif w["section"].startswith("pose"):
            i = w["inputs"]
            lines.append(f"  {w['section']:<10s} {1e3 * w['error']:8.4f} mrad  "
                         f"ty={1e3 * i['ty']:+.3f} mm roll={1e3 * i['roll']:+.3f} "
                         f"yaw={1e3 * i['yaw']:+.3f} mrad")
        else:
            i = w["inputs"]
            lines.append(f"  {w['section']:<10s} {100 * w['error']:8.4f} %  ty={1e3 * i['ty']:+.3f}"
                         f" mm roll={1e3 * i['roll']:+.3f} yaw={1e3 * i['yaw']:+.3f} mrad "
                         f"N={i['N'] / 1e3:.1f} kN mu={i['mu']:.2f} xi={i['xi']:+.2e} "
                         f"eta={i['eta']:+.2e} phi={i['phi']:+.2e}/m"
                         + ("" if w["matched"] else " (contact in one path only)"))
    return "\n".join(lines)
