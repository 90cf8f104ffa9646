"""Accuracy check of a table: the table path (`lookup`) against the direct path
(`tablegen.mechanics.direct`).

On random samples the builder never saw (continuous uniform draws, so almost surely no grid
node), the runtime interpolation is compared with the same contact search, Hertz, Kalker and
creep model the builder ran. The direct path is rebuilt from the table's own attributes: profiles
(by name, their SHA-256 must match the table's), placement, material, ``max_contacts`` and the
creep model (``creep_model``: FASTSIM with its discretisation scheme, bound, nx, ny, or Kalker's
exact theory with its solver grid ``exact`` at the table's nu). The direct path therefore has
the table's model and discretisation, and the check measures the *interpolation* error of the
table only, not the model's discretisation error (see ``python -m tablegen.mechanics.fastsim``
and ``python -m tablegen.mechanics.exact`` for those). An exact table's check costs the exact
solver's ~36 ms per creep sample and per end-to-end contact (one core).

Sections (all force errors are fractions of mu N: 0.002 = 0.2 %):

1. ``creep`` — the creep table alone. a/b log-uniform over the table's range; reduced
   creepages uniform in the table's own coordinates (`lookup.similarity`): the magnitude axis
   s uniform on (0, 1) (no slip to full sliding), lateral share |uy|/(|ux| + |uy|) uniform on
   (0, 1), spin share w/m uniform on (-1, 1), random signs (every octant: the symmetries are
   checked too).
   Error: |(dfx, dfy)|, the vector norm of the tangential force error in units of mu N;
   ``mz``: |dMz| in units of mu N sqrt(ab). A FASTSIM table is also compared with the exact
   theory (at the table's nu, the exact solver's default grid) on the first ``exact_samples``
   of these samples (default 300: ~11 s on one core): ``vs_exact``, what a user gives up by
   choosing FASTSIM (FASTSIM's model error, with the table's interpolation error).
   ``creep_sweeps`` (:func:`check_sweeps`): the same comparison along pure-creepage sweeps
   (issue 18's creep curves: pure xi, pure eta, pure spin, eta with spin, reduced creepage
   from 1e-2 to 1e4, i.e. from the linear regime to full sliding, at a/b = 0.1, 0.3, 1, 3,
   10), its max per a/b and sweep.
2. ``pose`` — the pose table alone, at poses uniform over the table's (ty, roll, yaw) box.
   Contacts are matched by position (|dy_wheel| + |dy_rail| <= ``MATCH_TOL``, nearest first);
   errors of the matched ones per field (``POSE_ERROR_FIELDS``), and the counts of contacts
   present in one path only.
3. ``end_to_end`` — random pose, wheel load N ~ U(20, 150) kN, friction mu ~ U(0.1, 0.6),
   creepages xi, eta log-uniform in magnitude over 1e-5 .. 2e-2 and spin phi over
   1e-3 .. 3 1/m with random signs (linear regime to full sliding), the same for each contact of
   the pose: `lookup.Table.forces` vs `tablegen.mechanics.direct.contact_forces`. Error per contact:
   |(dFx, dFy)| / (mu N_k), N_k the larger of the two paths' loads of that contact; a loaded
   contact present in one path only counts with its whole force (``unmatched``;
   ``unmatched_loaded`` those of them carrying ``LOADED_SHARE`` of N or more).
   ``force_wheel``: the same |(dFx, dFy)| over mu N (N the wheel load: what a light contact's
   error means for the wheel); ``force_loaded``: the per-contact error of the contacts that
   carry at least ``LOADED_SHARE`` (1 %) of N in one of the paths (a contact of 70 N on a
   100 kN wheel errs by tens of % of its own mu N_k while the wheel does not notice);
   ``normal``: |dN_k| / N. Contacts whose a/b lies outside the
   creep table's range are clamped by the runtime: they are reported apart
   (``outside_creep_range``), not in the stats.
4. ``near_jumps`` — sections 2 and 3 restricted to the pose-grid cells in which a contact jump
   happens, detected from the table itself (:func:`jump_cells`: the lowest slot differs
   between the corners of the cell, or a slot that can carry load at one corner is invalid at
   another). Such cells are rare, so
   ``samples // 4`` extra poses are drawn inside them; ``pose`` and ``end_to_end`` above hold
   the samples *away* from jumps only.

``check_table`` returns (and ``--json`` writes) a dict::

    {"table": path, "seconds": float, "seed": int, "at_nodes": bool, "quick": bool,
     "direct": {"wheel", "rail", "fastsim": {scheme, bound, nx, ny}, "max_contacts",
                "creep_model", "exact": {nx, ny} (exact tables only)},
     "creep": {"model", "force": STATS, "mz": STATS, "seconds",
               "vs_exact": {"force": STATS, "mz": STATS, "n_samples", "nu",
                            "exact": {nx, ny}, "seconds"} (null for an exact table)},
     "creep_sweeps": {"a_over_b": [...], "sweeps": [names], "max": [[per sweep] per a/b],
                      "force": STATS, "points", "range", "seconds"},
     "pose": {"fields": {name: STATS + "unit"}, "n_poses", "n_direct", "n_table",
              "unmatched_direct", "unmatched_table", "poses_disagree", "seconds"},
     "end_to_end": {"force": STATS, "force_wheel": STATS, "force_loaded": STATS,
                    "normal": STATS, "n_poses", "unmatched", "unmatched_loaded",
                    "outside_creep_range": STATS, "no_direct_contact", "seconds"},
     "near_jumps": {"jump_cells", "cells", "pose": {...as pose}, "end_to_end": {...}},
     "targets": {name: {"value", "target", "met"}} (QUICK_TARGETS for a quick table,
                 EXACT_TARGETS for an exact-theory one),
     "worst": [{"section", "error", "inputs": {...}, "table": {...}, "direct": {...}}, ...],
     "samples": {"creep": {...}, "end_to_end": {...}, "near_jumps": {...}, "pose": {...},
                 "pose_near_jumps": {...}}}

with STATS = {"max", "p99", "median", "n"} (None when n = 0). ``worst`` lists the ten worst
samples of each of creep, pose (by |d gamma|), end_to_end and near-jump end_to_end, with
inputs in SI. ``samples`` holds the per-sample inputs and errors for the error maps of
`tablegen.plots`: creep (a_over_b, s, sigma, error, mz_error); creep_sweeps (a_over_b,
sweep, u, error); end_to_end and near_jumps per
contact (ty, roll, yaw, error, matched: false for a contact in one path only); pose and
pose_near_jumps per matched contact (ty, roll, yaw, gamma_error in rad, 4 significant digits)
and ``one_path``: the poses with contacts in one path only (ty, roll, yaw, and the counts
``direct``, ``table`` of such contacts).

``at_nodes=True`` samples grid nodes instead (creep at random nodes, mapped to reduced
creepages by `lookup.similarity.creep_from_coordinates`, with random signs; poses at pose-grid
nodes): a self-consistency test of the build (pose errors must be
zero; the end-to-end error is then the creep interpolation alone).
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

from lookup import Table, open_table
from tablegen.check.report import (
    EXACT_TARGETS,
    QUICK_TARGETS,
    TARGETS,
    failures,
    is_quick,
    report,
    targets,
    write_json,
)
from tablegen.check.sampling import jump_cells, jump_poses, near_jump, node_poses, uniform_poses
from tablegen.check.sections import (
    EXACT_SAMPLES,
    MATCH_TOL,
    POSE_ERROR_FIELDS,
    SWEEP_POINTS,
    CheckError,
    DirectModel,
    check_creep,
    check_end_to_end,
    check_pose,
    check_sweeps,
    direct_model,
    stats,
)

__all__ = [
    "CheckError",
    "DEFAULT_SAMPLES",
    "DirectModel",
    "MATCH_TOL",
    "POSE_ERROR_FIELDS",
    "QUICK_EXACT_SAMPLES",
    "QUICK_SAMPLES",
    "QUICK_SWEEP_POINTS",
    "SWEEP_POINTS",
    "EXACT_TARGETS",
    "QUICK_TARGETS",
    "TARGETS",
    "check_table",
    "direct_model",
    "failures",
    "jump_cells",
    "report",
    "stats",
    "write_json",
]


DEFAULT_SAMPLES = 4000
"""creep and pose samples of a check (end to end: a quarter of them)"""
QUICK_SAMPLES = 800
"""the same for a `--quick` table (`is_quick`): its 171 poses and 2025 creep nodes need fewer
samples for stable statistics (its check takes about 15 s instead of minutes)"""
QUICK_EXACT_SAMPLES = 50
"""creep samples of a `--quick` table also compared with the exact theory (`EXACT_SAMPLES`)"""
QUICK_SWEEP_POINTS = 20
"""points per creep sweep of a `--quick` table (`SWEEP_POINTS`)"""


def check_table(table: Table | str | os.PathLike, samples: int | None = None, seed: int = 0,
                end_to_end_samples: int | None = None, at_nodes: bool = False,
                progress: bool = False, exact_samples: int | None = None,
                sweep_points: int | None = None) -> dict[str, Any]:
    """Run sections 1–4 (module docstring) and return the result dict.

    ``samples``: creep and pose samples (default `DEFAULT_SAMPLES`, `QUICK_SAMPLES` for a
    `--quick` table); ``end_to_end_samples`` (default ``samples // 4``, each costs one direct
    contact search + FASTSIM): end-to-end poses; ``samples // 4`` extra pose and
    ``end_to_end_samples // 4`` extra end-to-end samples inside jump cells; ``seed`` of the
    random generator; ``at_nodes``: sample grid nodes (self-consistency); ``exact_samples``:
    creep samples of a FASTSIM table also compared with the exact theory (default
    `EXACT_SAMPLES`, `QUICK_EXACT_SAMPLES` for a quick table); ``sweep_points``: points per
    creep sweep (default `SWEEP_POINTS`, `QUICK_SWEEP_POINTS` for a quick table; 0: none, an
    exact table's sweeps cost ~36 ms per point and core); ``progress``: each section's
    progress on stderr (`tablegen.progress`). A quick table is compared against
    `QUICK_TARGETS` (``result["quick"]``), an exact-theory table against `EXACT_TARGETS`, any
    other against `TARGETS`.
    """
    t0 = time.perf_counter()
    if not isinstance(table, Table):
        table = open_table(table)
    quick = is_quick(table.attrs)
    if samples is None:
        samples = QUICK_SAMPLES if quick else DEFAULT_SAMPLES
    if exact_samples is None:
        exact_samples = QUICK_EXACT_SAMPLES if quick else EXACT_SAMPLES
    if sweep_points is None:
        sweep_points = QUICK_SWEEP_POINTS if quick else SWEEP_POINTS
    if samples < 1:
        raise CheckError(f"samples must be >= 1, got {samples}")
    ne = samples // 4 if end_to_end_samples is None else int(end_to_end_samples)
    if ne < 0:
        raise CheckError(f"end_to_end_samples must be >= 0, got {ne}")
    model = direct_model(table)
    rng = np.random.default_rng(seed)
    cells = jump_cells(table)

    creep, worst_c, samp_c = check_creep(table, model, rng, samples, at_nodes, exact_samples,
                                         progress=progress)
    sweeps, samp_s = check_sweeps(table, model, sweep_points, progress=progress)

    def poses(n: int) -> tuple[np.ndarray, ...]:
        return node_poses(table, rng, n) if at_nodes else uniform_poses(table, rng, n)

    def split(p: tuple[np.ndarray, ...], extra: tuple[np.ndarray, ...]):
        near = near_jump(table, cells, *p)
        away = tuple(v[~near] for v in p)
        close = tuple(np.concatenate((v[near], x)) for v, x in zip(p, extra, strict=True))
        return away, close

    njump = 0 if at_nodes else samples // 4
    away, close = split(poses(samples), jump_poses(table, cells, rng, njump))
    pose, worst_p, samp_p = check_pose(table, model, *away, progress=progress)
    pose_near, worst_pn, samp_pn = check_pose(table, model, *close, section="pose_near_jumps",
                                              progress=progress)

    ejump = 0 if at_nodes else ne // 4
    away, close = split(poses(ne), jump_poses(table, cells, rng, ejump))
    e2e, worst_e, samp_e = check_end_to_end(table, model, rng, *away, progress=progress)
    e2e_near, worst_en, samp_en = check_end_to_end(table, model, rng, *close, progress=progress,
                                                   section="near_jumps")
    near = {"jump_cells": int(cells.sum()), "cells": int(cells.size), "pose": pose_near,
            "end_to_end": e2e_near}
    return {
        "table": str(table.path),
        "build_identity": str(table.attrs.get("build_identity", "")),
        "seconds": time.perf_counter() - t0,
        "seed": int(seed),
        "at_nodes": bool(at_nodes),
        "quick": quick,
        "direct": model.describe(),
        "creep": creep,
        "creep_sweeps": sweeps,
        "pose": pose,
        "end_to_end": e2e,
        "near_jumps": near,
        "targets": targets(creep, e2e, quick, table.creep_model == "exact", pose, near, sweeps),
        "worst": worst_c + worst_p + worst_pn + worst_e + worst_en,
        "samples": {"creep": samp_c, "creep_sweeps": samp_s, "end_to_end": samp_e,
                    "near_jumps": samp_en, "pose": samp_p, "pose_near_jumps": samp_pn},
    }
