"""The check's result (`tablegen.check`): targets, the --max-error gate, JSON, printed report."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from tablegen.check.sections import LOADED_SHARE

__all__ = ["EXACT_TARGETS", "QUICK_TARGETS", "TARGETS", "TARGET_UNITS", "failures", "is_quick",
           "report", "targets", "write_json"]

#: Targets for the default table, fractions of mu N (Mz: of mu N sqrt(ab)).
TARGETS = {"creep_p99": 0.001, "creep_max": 0.005, "creep_mz_p99": 0.005,
           "end_to_end_p99": 0.003,
           # issue 18: the pure-creepage sweeps (creep curves), max over every point
           "creep_sweeps_max": 0.003,
           # issue 17: the pose table away from jumps (gamma in rad, b1 relative) and the
           # forces near the contact jumps (per contact of mu N_k, of the wheel's mu N, N_k of N)
           "pose_gamma_p99": 0.5e-3, "pose_b1_p99": 0.01,
           "near_jumps_contact_p99": 0.03, "near_jumps_wheel_p99": 0.01,
           "near_jumps_normal_p99": 0.01,
           # ... and no contact carrying >= 1 % of the wheel load in one path only
           "near_jumps_one_path": 0}
#: Targets in a unit other than % (name -> (unit, factor from the stored value)).
TARGET_UNITS = {"pose_gamma_p99": ("mrad", 1e3), "near_jumps_one_path": ("contacts", 1)}
#: Targets for a `--quick` table (coarse grids, `tablegen.table.grid.QUICK_POSE` and
#: `QUICK_CREEP`): what its check measured, with a margin (S1002/UIC60, the quick sample
#: counts, seeds 0, 1, 2, 2026-12-18: creep p99 10.6-11.7 %, max 15-24 %, Mz p99 16-23 %,
#: end-to-end p99 4-10 %). A quick table missing them is broken, not merely coarse.
QUICK_TARGETS = {"creep_p99": 0.15, "creep_max": 0.35, "creep_mz_p99": 0.30,
                 "end_to_end_p99": 0.15}
#: Targets for an exact-theory table (`creep_model` "exact") against the exact direct path:
#: issue 19's creep p99 0.3 % and max 1 %; Mz and end to end as the default table's.
EXACT_TARGETS = {**TARGETS, "creep_p99": 0.003, "creep_max": 0.01}


def is_quick(attrs: dict[str, Any]) -> bool:
    """Whether a table's root attributes record the `--quick` grids (pose and creep)."""
    from dataclasses import asdict

    from tablegen.table.grid import QUICK_CREEP, QUICK_POSE

    grids = attrs.get("grids") or {}
    pose = {k: asdict(getattr(QUICK_POSE, k)) for k in ("ty", "roll", "yaw")}
    stored = grids.get("pose") or {}
    return ({k: stored.get(k) for k in pose} == pose
            and grids.get("creep") == asdict(QUICK_CREEP))


def targets(creep: dict, end_to_end: dict, quick: bool = False, exact: bool = False,
            pose: dict | None = None, near: dict | None = None,
            sweeps: dict | None = None) -> dict[str, dict]:
    """{name: {"value", "target", "met"}} of the creep and end-to-end sections (away from
    jumps) and, given, the pose section (away from jumps), the near-jump section and the creep
    sweeps, against
    `QUICK_TARGETS` for a quick table (creep and end to end only), `EXACT_TARGETS` for an
    exact-theory one, else `TARGETS`."""
    goal = QUICK_TARGETS if quick else EXACT_TARGETS if exact else TARGETS
    values = {
        "creep_p99": creep["force"]["p99"],
        "creep_max": creep["force"]["max"],
        "creep_mz_p99": creep["mz"]["p99"],
        "end_to_end_p99": end_to_end["force"]["p99"],
    }
    if pose is not None:
        fields = pose["fields"]
        values.update(pose_gamma_p99=fields["gamma"]["p99"], pose_b1_p99=fields["b1"]["p99"])
    if sweeps is not None:
        values["creep_sweeps_max"] = sweeps["force"]["max"]
    if near is not None:
        e = near["end_to_end"]
        values.update(near_jumps_contact_p99=e["force"]["p99"],
                      near_jumps_wheel_p99=e["force_wheel"]["p99"],
                      near_jumps_normal_p99=e["normal"]["p99"],
                      near_jumps_one_path=e["unmatched_loaded"])
    return {k: {"value": v, "target": goal[k],
                "met": None if v is None else bool(v <= goal[k])}
            for k, v in values.items() if k in goal}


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
_SHARE = f"{100 * LOADED_SHARE:g} %"  # a loaded contact's share of the wheel load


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
             f"only ({e['unmatched_loaded']} of them with >= {_SHARE} of N), "
             f"{e['no_direct_contact']} poses without a direct Hertzian contact"]
    if not e["n_poses"]:
        return lines
    return lines + [
        f"{'  |dF_k|/(mu N_k) per contact [%]':<{_W}s}{_pct(e['force'])}",
        f"{'  |dF_k|/(mu N), N the wheel load [%]':<{_W}s}{_pct(e['force_wheel'])}",
        f"{f'  |dF_k|/(mu N_k), contacts >= {_SHARE} of N [%]':<{_W}s}"
        f"{_pct(e['force_loaded'])}",
        f"{'  |dN_k|/N [%]':<{_W}s}{_pct(e['normal'])}",
        f"{'  a/b outside creep table, clamped [%]':<{_W}s}{_pct(e['outside_creep_range'])}",
    ]


def _sweep_lines(w: dict | None) -> list[str]:
    """The creep table along the pure-creepage sweeps: max |dF|/(mu N) per a/b and sweep."""
    if not w or not w["a_over_b"]:
        return []
    lo, hi = w["range"]
    head = "".join(f"{n:>10s}" for n in w["sweeps"])
    return [f"creep sweeps (reduced creepage {lo:g} to {hi:g}, {w['points']} points each): "
            f"max |dF|/(mu N) [%]", f"{'  a/b':<12s}{head}",
            *(f"  {a:<10.3g}" + "".join(f"{100 * e:10.4f}" for e in row)
              for a, row in zip(w["a_over_b"], w["max"], strict=True))]


def _model(direct: dict) -> str:
    """The direct path's creep model in words."""
    if direct.get("creep_model") == "exact":
        e = direct["exact"]
        return f"exact theory {e['nx']}x{e['ny']} (extrapolated)"
    f = direct["fastsim"]
    return f"FASTSIM {f['scheme']} {f.get('bound', 'parabolic')} {f['nx']}x{f['ny']}"


def _vs_exact_lines(v: dict | None) -> list[str]:
    """The FASTSIM table against the exact theory (what choosing FASTSIM gives up)."""
    if v is None:
        return []
    e = v["exact"]
    return [f"FASTSIM table vs Kalker's exact theory (nu {v['nu']:g}, {e['nx']}x{e['ny']} "
            f"extrapolated) on {v['n_samples']} of these samples, {v['seconds']:.1f} s: what "
            "choosing FASTSIM gives up",
            f"{'  |dF|/(mu N) [%]':<{_W}s}{_pct(v['force'])}",
            f"{'  |dMz|/(mu N sqrt(ab)) [%]':<{_W}s}{_pct(v['mz'])}"]


def _kind(r: dict[str, Any]) -> str:
    if r.get("quick"):
        return "quick"
    return "exact-theory" if r["direct"].get("creep_model") == "exact" else "default"


def report(result: dict[str, Any]) -> str:
    """Human-readable summary of a check result."""
    r = result
    d = r["direct"]
    head = f"{'':<{_W}s}{'max':>10s} {'p99':>10s} {'median':>10s} {'n':>7s}"
    quick = bool(r.get("quick"))
    lines = [
        f"check of {r['table']} ({'grid nodes' if r['at_nodes'] else 'random off-grid samples'},"
        f" seed {r['seed']}, {r['seconds']:.1f} s)",
        *(["QUICK TABLE (built with --quick: coarse grids for smoke tests): compared against "
           "the quick-table targets, not the default table's"] if quick else []),
        f"direct path: {d['wheel']} on {d['rail']}, {_model(d)} (the table's own model and "
        "discretisation: the errors are interpolation errors only)",
        head,
        "creep table:",
        f"{'  |dF|/(mu N) [%]':<{_W}s}{_pct(r['creep']['force'])}",
        f"{'  |dMz|/(mu N sqrt(ab)) [%]':<{_W}s}{_pct(r['creep']['mz'])}",
        *_vs_exact_lines(r["creep"].get("vs_exact")),
        *_sweep_lines(r.get("creep_sweeps")),
        *_pose_lines(r["pose"], "pose table, away from jumps"),
        *_e2e_lines(r["end_to_end"], "end to end, away from jumps"),
        f"near contact jumps ({r['near_jumps']['jump_cells']} of {r['near_jumps']['cells']} pose "
        "cells):",
        *_pose_lines(r["near_jumps"]["pose"], "pose table, near jumps"),
        *_e2e_lines(r["near_jumps"]["end_to_end"], "end to end, near jumps"),
        f"targets ({_kind(r)} table):",
    ]
    for name, t in r["targets"].items():
        unit, f = TARGET_UNITS.get(name, ("%", 100.0))
        digits = 0 if unit == "contacts" else 4
        v = "n/a" if t["value"] is None else f"{f * t['value']:.{digits}f} {unit}"
        met = {True: "met", False: "NOT met", None: "n/a"}[t["met"]]
        lines.append(f"  {name:<22s} {v:>14s}  target <= {f * t['target']:g} {unit}  {met}")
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
