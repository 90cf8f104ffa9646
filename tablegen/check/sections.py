"""Sections 1-3 of the check (`tablegen.check`): creep table, pose table, end to end.

Each compares the table path (`lookup`) with the direct path rebuilt from the table's own
attributes (:func:`direct_model`) on the samples it is given, and returns its summary, its
worst cases and, where the error maps need them, its samples.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from lookup import Table
from lookup.similarity import creep_coordinates, split_warp
from tablegen.check.sampling import (
    CREEP_RANGE,
    LOAD_RANGE,
    MU_RANGE,
    SPIN_RANGE,
    creepages_at,
    node_creepages,
    signed_log_uniform,
)
from tablegen.contact.placement import Placement
from tablegen.errors import TablegenError
from tablegen.mechanics.creep_model import CreepModel
from tablegen.mechanics.direct import DirectForces, Material, contact_forces, pose_contacts
from tablegen.profiles import Profile, load
from tablegen.progress import Progress

__all__ = ["EXACT_SAMPLES", "LOADED_SHARE", "MATCH_TOL", "NWORST", "POSE_ERROR_FIELDS",
           "SWEEP_AB", "SWEEP_POINTS", "SWEEP_RANGE", "SWEEPS", "CheckError", "DirectModel",
           "check_creep", "check_end_to_end", "check_pose", "check_sweeps", "compact",
           "direct_forces", "direct_model", "stats", "vs_exact"]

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

NWORST = 10
LOADED_SHARE = 0.01
"""Share of the wheel load from which a contact counts as loaded in ``force_loaded`` (the
share below which issue 17 lets a contact exist in one path only)."""
EXACT_SAMPLES = 300
"""creep samples of a FASTSIM table also compared with the exact theory (~36 ms each on one
core: ~11 s on one core, half that on two threads)"""


class CheckError(TablegenError, ValueError):
    """The check cannot reproduce the table's direct path (profile changed, no samples...)."""


@dataclass(frozen=True)
class DirectModel:
    """Everything the direct path needs, reconstructed from a table's attributes (SI):
    ``creep`` is the table's creep model (FASTSIM's settings, or the exact theory's grid at
    the table's nu)."""

    wheel: Profile
    rail: Profile
    placement: Placement
    material: Material
    creep: CreepModel
    max_contacts: int

    scheme = property(lambda self: self.creep.scheme)
    bound = property(lambda self: self.creep.bound)
    nx = property(lambda self: self.creep.nx)
    ny = property(lambda self: self.creep.ny)

    def describe(self) -> dict[str, Any]:
        exact = self.creep.exact_settings
        return {"wheel": self.wheel.name, "rail": self.rail.name,
                "fastsim": {"scheme": self.scheme, "bound": self.bound, "nx": self.nx,
                            "ny": self.ny},
                "max_contacts": self.max_contacts, "creep_model": self.creep.name,
                **({"exact": exact} if exact else {})}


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
    return DirectModel(wheel=profiles["wheel"], rail=profiles["rail"],
                       placement=Placement(**a["placement"]),
                       material=Material(E=float(mat["E"]), nu=float(mat["nu"])),
                       creep=CreepModel.of_attrs(a),
                       max_contacts=int(a.get("max_contacts", table.nslot)))


def direct_forces(model: DirectModel, ty: float, roll: float, yaw: float, N: float, xi: float,
                  eta: float, phi: float, mu: float) -> DirectForces:
    """The direct path at one pose with the table's creep model (FASTSIM with its scheme,
    bound, nx, ny, or the exact theory with its grid): `tablegen.mechanics.direct.
    contact_forces`. Raises ValueError where there is no Hertzian contact."""
    return contact_forces(model.wheel, model.rail, ty, roll, yaw, N, xi, eta, phi, mu,
                          model.placement, model.material, max_contacts=model.max_contacts,
                          creep=model.creep)


def stats(err: np.ndarray) -> dict[str, float | int | None]:
    """{"max", "p99", "median", "n"} of the finite values of ``err`` (None when empty)."""
    e = np.asarray(err, dtype=float).ravel()
    e = e[np.isfinite(e)]
    if e.size == 0:
        return {"max": None, "p99": None, "median": None, "n": 0}
    return {"max": float(e.max()), "p99": float(np.percentile(e, 99)),
            "median": float(np.median(e)), "n": int(e.size)}


def _in_chunks(fn, arrays: tuple[np.ndarray, ...], bar: Progress, parts: int = 20):
    """``fn(*arrays)`` computed on about ``parts`` consecutive slices (elementwise functions
    only: the result is the same), ``bar`` advanced by each slice's length. ``fn`` returns a
    tuple of arrays or a dict of arrays (first axis: the samples)."""
    n = arrays[0].shape[0]
    step = max(1, -(-n // parts))
    outs = []
    for i in range(0, max(n, 1), step):
        outs.append(fn(*(a[i:i + step] for a in arrays)))
        bar.update(min(step, n - i))
    if isinstance(outs[0], dict):
        return {k: np.concatenate([o[k] for o in outs]) for k in outs[0]}
    return tuple(np.concatenate([o[j] for o in outs]) for j in range(len(outs[0])))


def check_creep(table: Table, model: DirectModel, rng: np.random.Generator, n: int,
                at_nodes: bool = False, exact_samples: int = EXACT_SAMPLES,
                progress: bool = False) -> tuple[dict, list[dict], dict]:
    """Section 1: creep table vs the direct normalised forces of the table's own creep model
    (`DirectModel.creep`). Returns (summary, worst, samples).

    Random samples: a/b log-uniform over the table's range; the table's magnitude axis s
    (`lookup.similarity`) uniform on (0, 1) (no slip to full sliding), the lateral share t
    uniform on (0, 1), the spin share sigma uniform on (-1, 1), random signs (every octant, so the
    symmetries are checked too). The s samples are uniform on the magnitude axis before the
    table's warp about its split (`lookup.similarity.split_warp`): the same distribution for a
    table with and without it. A FASTSIM table is also compared with the exact theory (at the
    table's nu, the exact solver's default grid) on the first ``exact_samples`` samples:
    ``summary["vs_exact"]`` (:func:`vs_exact`; None for an exact table).
    """
    t0 = time.perf_counter()
    if at_nodes:
        lab = table.log_ab[rng.integers(0, table.log_ab.size, n)]
        ux, uy, uphi, _ = node_creepages(table, rng, np.exp(lab))
    else:
        lab = rng.uniform(table.log_ab[0], table.log_ab[-1], n)
        _, _, _, _, sk, beta = table.creep_map  # s uniform before the table's warp
        s = np.array([split_warp(v, sk, beta) for v in rng.uniform(0.0, 1.0, n)])
        ux, uy, uphi = creepages_at(s, rng.uniform(0.0, 1.0, n), rng.uniform(-1.0, 1.0, n),
                                    np.exp(lab), table.creep_map, rng)
    ab = np.exp(lab)
    got = table.creep(ab, ux, uy, uphi, outside="clamp")
    with Progress(n, "check creep", "samples", progress) as bar:
        fx, fy, mz = _in_chunks(model.creep.normalised, (ux, uy, uphi, ab), bar)
    ef = np.hypot(got.fx - fx, got.fy - fy)
    em = np.abs(got.mz - mz)
    coords = np.array([creep_coordinates(float(a), float(b), float(g), float(r),
                                         table.creep_map)
                       for a, b, g, r in zip(ux, uy, uphi, ab, strict=True)]).reshape(-1, 5)
    s_map = coords[:, 0]  # the table's coordinates, sigma unfolded: w/m with the query's sign
    sigma = coords[:, 2] * coords[:, 4]
    order = np.argsort(-ef)[:NWORST]
    worst = [{"section": "creep", "error": float(ef[k]),
              "inputs": {"a_over_b": float(ab[k]), "ux": float(ux[k]), "uy": float(uy[k]),
                         "uphi": float(uphi[k]), "s": float(s_map[k])},
              "table": {"fx": float(got.fx[k]), "fy": float(got.fy[k]), "mz": float(got.mz[k])},
              "direct": {"fx": float(fx[k]), "fy": float(fy[k]), "mz": float(mz[k])}}
             for k in order]
    samples = {"a_over_b": ab.tolist(), "s": s_map.tolist(), "sigma": sigma.tolist(),
               "error": ef.tolist(), "mz_error": em.tolist()}
    summary = {"model": model.creep.name, "force": stats(ef), "mz": stats(em),
               "seconds": time.perf_counter() - t0}
    k = min(n, exact_samples)
    summary["vs_exact"] = (vs_exact(got.fx[:k], got.fy[:k], got.mz[:k], ux[:k], uy[:k],
                                    uphi[:k], ab[:k], model.material.nu, progress)
                           if model.creep.name == "fastsim" and k > 0 else None)
    return summary, worst, samples


SWEEP_AB = (0.1, 0.3, 1.0, 3.0, 10.0)
"""ellipse ratios a/b of the pure-creepage sweeps (those inside the table's range are swept)"""
SWEEP_RANGE = (1e-2, 1e4)
"""reduced creepage u of the sweeps, from the linear regime to full sliding (-)"""
SWEEP_POINTS = 400
"""log-spaced points per sweep: 400 resolve the sharp turn of a slender ellipse's pure-spin
curve (at a/b = 10 the √(a/b)-weighted table errs 1.35 % of mu N there, which 80 points
stepped over: 0.69 %)"""
#: The sweeps: name -> the reduced creepages (ux, uy, uphi) at magnitude u (spin unweighted).
SWEEPS = {"xi": (1.0, 0.0, 0.0), "eta": (0.0, 1.0, 0.0), "phi": (0.0, 0.0, 1.0),
          "eta_phi": (0.0, 1.0, 1.0)}


def check_sweeps(table: Table, model: DirectModel, points: int = SWEEP_POINTS,
                 progress: bool = False) -> tuple[dict, dict]:
    """Section 1b: the creep table along pure-creepage sweeps (issue 18's creep curves), table
    vs the direct normalised forces of its own model: at each a/b of `SWEEP_AB` inside the
    table's range, ``(ux, uy, uphi) = u * SWEEPS[name]`` for ``points`` values of u log-spaced
    over `SWEEP_RANGE` (pure xi, pure eta, pure spin, eta with spin). Returns (summary,
    samples): summary {"a_over_b": [...], "sweeps": [names], "max": [[max |dF|/(mu N) per
    sweep] per a/b], "force": STATS of all points, "points", "range", "seconds"}; samples per
    point (a_over_b, sweep, u, error)."""
    t0 = time.perf_counter()
    lo, hi = np.exp(table.log_ab[0]), np.exp(table.log_ab[-1])
    abs_ = [a for a in SWEEP_AB if lo <= a <= hi] if points > 0 else []
    u = np.geomspace(*SWEEP_RANGE, points)
    names = list(SWEEPS)
    ab = np.repeat(abs_, len(names) * points)
    k = np.tile(np.repeat(np.arange(len(names)), points), len(abs_))
    uu = np.tile(u, len(abs_) * len(names))
    dirs = np.array([SWEEPS[n] for n in names])[k]
    ux, uy, uphi = (uu * dirs[:, j] for j in range(3))
    got = table.creep(ab, ux, uy, uphi)
    with Progress(ab.size, "check creep sweeps", "points", progress) as bar:
        fx, fy, _ = _in_chunks(model.creep.normalised, (ux, uy, uphi, ab), bar)
    ef = np.hypot(got.fx - fx, got.fy - fy)
    worst = (ef.reshape(len(abs_), len(names), points).max(axis=2) if abs_
             else np.zeros((0, len(names))))
    summary = {"a_over_b": [float(a) for a in abs_], "sweeps": names, "max": worst.tolist(),
               "force": stats(ef), "points": int(points), "range": list(SWEEP_RANGE),
               "seconds": time.perf_counter() - t0}
    samples = {"a_over_b": ab.tolist(), "sweep": [names[i] for i in k], "u": uu.tolist(),
               "error": ef.tolist()}
    return summary, samples


def vs_exact(fx: np.ndarray, fy: np.ndarray, mz: np.ndarray, ux: np.ndarray, uy: np.ndarray,
             uphi: np.ndarray, ab: np.ndarray, nu: float, progress: bool = False) -> dict:
    """A FASTSIM table's normalised forces ``fx, fy, mz`` at reduced creepages ``ux, uy,
    uphi`` and ``ab`` against Kalker's exact theory at ``nu`` (the solver's default grid): what
    a user gives up by choosing FASTSIM. {"force": STATS of |dF|/(mu N), "mz": STATS of
    |dMz|/(mu N sqrt(ab)), "n_samples", "nu", "exact": solver grid, "seconds"}."""
    t0 = time.perf_counter()
    exact = CreepModel("exact", nu=nu)
    with Progress(ux.size, "check creep vs exact theory", "samples", progress) as bar:
        ex, ey, em = _in_chunks(exact.normalised, (ux, uy, uphi, ab), bar)
    return {"force": stats(np.hypot(fx - ex, fy - ey)), "mz": stats(np.abs(mz - em)),
            "n_samples": int(ux.size), "nu": float(nu), "exact": exact.exact_settings,
            "seconds": time.perf_counter() - t0}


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


def compact(values) -> list[float]:
    """``values`` rounded to 4 significant digits, as a JSON list (the error maps' samples)."""
    return [float(f"{v:.4g}") for v in np.asarray(values, dtype=float).ravel()]


def check_pose(table: Table, model: DirectModel, ty: np.ndarray, roll: np.ndarray,
               yaw: np.ndarray, section: str = "pose", progress: bool = False
               ) -> tuple[dict, list[dict], dict]:
    """Section 2 on the given poses: pose table vs direct search + Hertz + Kalker. Returns
    (summary, worst, samples): per matched contact its pose and |d gamma| (rad), and per pose
    with contacts in one path only its pose and the counts (``one_path``)."""
    t0 = time.perf_counter()
    n = ty.size
    errs: dict[str, list[float]] = {k: [] for k in POSE_ERROR_FIELDS}
    where: list[tuple[int, int, int]] = []
    lone: list[tuple[int, int, int]] = []
    counts = {"n_poses": int(n), "n_direct": 0, "n_table": 0, "unmatched_direct": 0,
              "unmatched_table": 0, "poses_disagree": 0}
    if n:
        with Progress(n, f"check {section}", "poses", progress) as bar:
            d = _in_chunks(lambda *p: pose_contacts(model.wheel, model.rail, *p,
                                                    model.placement, model.material,
                                                    model.max_contacts), (ty, roll, yaw), bar)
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
            if nd != len(pairs) or nt != len(pairs):
                lone.append((k, nd - len(pairs), nt - len(pairs)))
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
    at = np.array([k for k, _, _ in where], dtype=int)
    one = np.array([k for k, _, _ in lone], dtype=int)
    samples = {"ty": compact(ty[at]), "roll": compact(roll[at]), "yaw": compact(yaw[at]),
               "gamma_error": compact(errs["gamma"]),
               "one_path": {"ty": compact(ty[one]), "roll": compact(roll[one]),
                            "yaw": compact(yaw[one]), "direct": [nd for _, nd, _ in lone],
                            "table": [nt for _, _, nt in lone]}}
    return {"fields": fields, **counts, "seconds": time.perf_counter() - t0}, worst, samples


def check_end_to_end(table: Table, model: DirectModel, rng: np.random.Generator,
                     ty: np.ndarray, roll: np.ndarray, yaw: np.ndarray,
                     progress: bool = False, section: str = "end_to_end"
                     ) -> tuple[dict, list[dict], dict]:
    """Section 3 on the given poses with random load, friction and creepages (module doc)."""
    t0 = time.perf_counter()
    n = ty.size
    N = rng.uniform(*LOAD_RANGE, n)
    mu = rng.uniform(*MU_RANGE, n)
    xi = signed_log_uniform(rng, *CREEP_RANGE, n)
    eta = signed_log_uniform(rng, *CREEP_RANGE, n)
    phi = signed_log_uniform(rng, *SPIN_RANGE, n)
    ab_lo, ab_hi = math.exp(table.log_ab[0]), math.exp(table.log_ab[-1])
    err, err_w, err_n, err_l, err_out, rows = [], [], [], [], [], []
    unmatched = 0
    unmatched_loaded = 0  # of them carrying >= LOADED_SHARE of the wheel load
    no_direct = 0
    if n:
        res = table.forces(ty, roll, yaw, xi[:, None], eta[:, None], phi[:, None], mu[:, None],
                           N=N, outside="clamp")
        geo = table.geometry(ty, roll, yaw, outside="clamp")
    bar = Progress(n, f"check {section}", "poses", progress)
    for k in range(n):
        bar.update(1)
        try:
            d = direct_forces(model, float(ty[k]), float(roll[k]), float(yaw[k]), float(N[k]),
                              float(xi[k]), float(eta[k]), float(phi[k]), float(mu[k]))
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
                unmatched_loaded += max(Nd, Nt) >= LOADED_SHARE * N[k]
            if outside:
                err_out.append(e)
                continue
            err.append(e)
            err_w.append(e * max(Nd, Nt) / N[k])
            err_n.append(abs(Nt - Nd) / N[k])
            if max(Nd, Nt) >= LOADED_SHARE * N[k]:
                err_l.append(e)
            rows.append({"section": section, "error": e, "matched": i is not None and j is not None,
                         "inputs": {"ty": float(ty[k]), "roll": float(roll[k]),
                                    "yaw": float(yaw[k]), "N": float(N[k]), "mu": float(mu[k]),
                                    "xi": float(xi[k]), "eta": float(eta[k]),
                                    "phi": float(phi[k])},
                         "table": _force_dict(res, k, j, geo),
                         "direct": _direct_dict(d, i)})
    bar.close()
    e = np.array(err)
    worst = [rows[m] for m in np.argsort(-e)[:NWORST]] if rows else []
    samples = {"ty": [r["inputs"]["ty"] for r in rows], "roll": [r["inputs"]["roll"] for r in rows],
               "yaw": [r["inputs"]["yaw"] for r in rows], "error": err,
               "matched": [r["matched"] for r in rows]}
    summary = {"force": stats(e), "force_wheel": stats(np.array(err_w)),
               "force_loaded": stats(np.array(err_l)),
               "normal": stats(np.array(err_n)), "n_poses": int(n),
               "unmatched": unmatched, "unmatched_loaded": int(unmatched_loaded),
               "outside_creep_range": stats(np.array(err_out)),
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
