"""Benchmarks of one table on this machine: table lookup vs direct FASTSIM vs scipy RGI.

Measured in one run (best of ``repeat`` timings, after compilation; kernels single-threaded;
the creep lookup, RGI and the two direct FASTSIMs of the ratios timed in turns).
Each operation is timed on two clocks: the CPU time of the process (``seconds``, the cost of
the operation, used for the ratios and targets) and the wall time (``wall_seconds_per_op``,
which on a machine shared with other jobs also holds the time spent waiting for a core):

- ``fastsim_table``, ``fastsim_20x20``: direct normalised FASTSIM per contact at the table's
  discretisation (attrs ``fastsim``) and at 20 x 20,
  `tablegen.mechanics.fastsim.fastsim_normalised_batch` with one numba thread (the numba code
  alone, no Python per call);
- ``fastsim_scalar``: one Python call of `fastsim_normalised` at the table's discretisation;
- ``creep_lookup``: `lookup.kernels.creep_kernel` per query, random (a/b, ux, uy, uphi);
- ``rgi``: `scipy.interpolate.RegularGridInterpolator` (linear) batched on the same creep grid
  and values (4-D, the three outputs at once), on the same n queries as ``creep_lookup``,
  already mapped to the table's creep coordinates (its cost excludes the folding and mapping
  the lookup does; its cost per query grows with the batch: 683, 734, 798 ns at 10k, 50k,
  200k queries, measured in one run);
- ``forces_pose``, ``forces_contact``: `lookup.kernels.forces_kernel` (geometry + load sharing +
  creep for every slot) per wheel and per loaded contact, random poses, loads, creepages;
- ``forces_contact_trajectory``: the same on poses along a sinusoid (20 hunting cycles over
  the n poses, 80 % of the ty range, roll and yaw 30 % of theirs), consecutive poses close as in
  a time-stepping code;
- ``user_numba_creep``: a user's ``@njit`` loop calling `flexibilities`, `reduced_creepages` and
  `creep_point` per contact (the creep part of a dynamics code);
- ``user_numba_forces``: a user's ``@njit`` loop calling `forces_point` per wheel;
- ``scalar_forces_call``: one Python call of `Table.forces` at a single pose (the overhead a
  dynamics code pays when it does not batch);
- ``build_pose``, ``build_creep_point``: the builder's task functions on a small block
  (`tablegen.table.build.pose_task` over a ty line, `creep_task` at one a/b), per pose and per creep
  point, one process;
- ``creep_lookup_cold``, ``forces_contact_cold``: the same two kernels with the table out of
  the cache: the queries in chunks of `COLD_CHUNK`, each chunk on the next of several copies
  of the packed block in turn (``cold_copies``: so many that the parts the kernel reads, the
  creep block for the lookup and the whole table for the forces, hold together at least twice
  the host's L3, `host_caches`; 2 where it is unknown; at most `COLD_BYTES_MAX` of copies,
  ``cold_working_set`` says what they hold): each chunk finds its copy evicted (a dynamics
  code whose other data fill the cache between calls; where the table alone exceeds the L3,
  the plain forces figure is out of cache too). A kernel call per chunk adds about a µs per
  chunk, under 1 ns per query;
- ``memory``: bytes of the arrays the loaded table keeps (kernel arguments).

The host's caches (``host``: CPU model, L1d / L2 / L3 sizes per instance from Linux sysfs, what
``lscpu`` reports) are printed with the timings: the speeds depend on whether the L3 holds
the table.

Times are seconds per operation in the result dict (``BENCH_FIELDS``); the printed table shows
ns or µs (CPU and wall) and the ratios (CPU).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba
import numpy as np

from lookup import Table
from lookup.kernels import (
    FORCE_FIELDS,
    NFIELD,
    NFORCE,
    NRESULTANT,
    creep_kernel,
    creep_point,
    forces_kernel,
    forces_point,
    shear_modulus,
    slot_count,
)
from lookup.layout import unpack
from lookup.similarity import flexibilities, reduced_creepages

__all__ = ["BENCH_FIELDS", "RATIOS", "bench_table", "format_bench", "host_caches"]

#: Result keys (seconds per operation, except ``memory`` in bytes) and their descriptions.
BENCH_FIELDS: dict[str, str] = {
    "fastsim_table": "direct FASTSIM per contact, table discretisation (numba, 1 thread)",
    "fastsim_20x20": "direct FASTSIM per contact, 20 x 20 (numba, 1 thread)",
    "fastsim_scalar": "direct FASTSIM, one Python call, table discretisation",
    "creep_lookup": "creep table lookup per query (creep_kernel, batched)",
    "rgi": "scipy RegularGridInterpolator per query, same creep grid (batched)",
    "forces_pose": "full forces per wheel (forces_kernel, batched)",
    "forces_contact": "full forces per loaded contact (forces_kernel, batched)",
    "forces_contact_trajectory": "same, consecutive poses along a hunting trajectory",
    "creep_lookup_cold": "creep table lookup per query, table out of the cache",
    "forces_contact_cold": "full forces per loaded contact, table out of the cache",
    "user_numba_creep": "user @njit loop: similarity + creep_point per contact",
    "user_numba_forces": "user @njit loop: forces_point per wheel",
    "scalar_forces_call": "Table.forces, one Python call at one pose",
    "build_pose": "build: contact search + Hertz + Kalker per pose (pose_task)",
    "build_creep_point": "build: the table's creep model per creep point (creep_task)",
    "memory": "memory of the loaded table (bytes)",
}

#: Printed ratios: name -> (numerator, denominator, speed target or None).
RATIOS: dict[str, tuple[str, str, float | None]] = {
    "direct FASTSIM (table disc.) / creep lookup": ("fastsim_table", "creep_lookup", 1000.0),
    "direct FASTSIM 20x20 / creep lookup": ("fastsim_20x20", "creep_lookup", 50.0),
    "scipy RGI / creep lookup": ("rgi", "creep_lookup", 20.0),
    "direct FASTSIM (table disc.) / forces per contact": ("fastsim_table", "forces_contact", None),
}

#: Speed targets, seconds per operation.
TARGETS = {"creep_lookup": 60e-9, "forces_contact": 250e-9, "user_numba_creep": 150e-9,
           "creep_lookup_cold": 60e-9, "forces_contact_cold": 250e-9}
#: Queries per kernel call of the out-of-cache figures (each call on the next table copy).
COLD_CHUNK = 2000
#: Most bytes the table copies of the out-of-cache figures may take together.
COLD_BYTES_MAX = 2 * 2**30

_SIZE_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30}


def host_caches(root: str | Path = "/sys/devices/system/cpu/cpu0/cache") -> dict[str, int]:
    """The data and unified caches of CPU 0 from Linux sysfs (``index*/level``, ``type``,
    ``size``: what ``lscpu`` reads), bytes per instance by name ("L1d", "L2", "L3"); empty
    where sysfs does not say (another OS)."""
    out: dict[str, int] = {}
    for d in sorted(Path(root).glob("index*")):
        try:
            level = int((d / "level").read_text())
            kind = (d / "type").read_text().strip()
            size = (d / "size").read_text().strip()
        except (OSError, ValueError):
            continue
        m = re.fullmatch(r"(\d+)([KMG]?)", size)
        if kind == "Instruction" or m is None:
            continue
        out[f"L{level}d" if kind == "Data" else f"L{level}"] = int(m[1]) * _SIZE_UNITS[m[2]]
    return out


def _host() -> dict[str, Any]:
    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": model, "caches": host_caches()}


def cold_copies(read_bytes: int, table_bytes: int, l3: int | None) -> int:
    """Copies of a table of ``table_bytes``, of which a kernel reads ``read_bytes``, that
    together hold at least twice an L3 of ``l3`` bytes in what it reads (2 where the L3 is
    unknown); the copies at most `COLD_BYTES_MAX` together, and at least 2."""
    want = 2 if not l3 else -(-2 * l3 // max(read_bytes, 1)) + 1
    return max(2, min(want, COLD_BYTES_MAX // max(table_bytes, 1)))


def _aligned_copy(pk: np.ndarray) -> np.ndarray:
    """A read-only copy of a packed table on a 64-byte line, as `lookup.layout.pack` makes."""
    buf = np.empty(pk.size + 8)
    first = (-buf.ctypes.data % 64) // 8
    out = buf[first:first + pk.size]
    out[:] = pk
    out.setflags(write=False)
    return out


class _Clock:
    """Best-of timings of both clocks: wall (perf_counter) and CPU of the process (process_time).

    On a shared machine the CPU time is the cost of the operation; the wall time also holds
    the time the process waited for a core.
    """

    def __init__(self) -> None:
        self.wall: dict[str, float] = {}

    def best(self, key: str, fn: Callable[[], Any], repeat: int, per: int = 1) -> float:
        fn()  # compile / warm caches
        wall = cpu = math.inf
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            wall = min(wall, time.perf_counter() - t0)
            cpu = min(cpu, time.process_time() - c0)
        self.wall[key] = wall / per
        return cpu / per

    def best_interleaved(self, fns: dict[str, tuple[Callable[[], Any], int, int]]
                         ) -> dict[str, float]:
        """`best` of several operations {key: (fn, repeat, per)} timed in turns (a, b, c, a,
        b, c, ...), so that a ratio of two of them is not skewed by the machine's speed
        drifting between their measurements (this VM's does, by up to 2x within a minute).
        Each timed call follows an untimed one of the same operation, so that each runs with
        its own data in the caches, as in `best`."""
        wall = dict.fromkeys(fns, math.inf)
        cpu = dict.fromkeys(fns, math.inf)
        for i in range(max(r for _, r, _ in fns.values())):
            for key, (fn, repeat, _) in fns.items():
                if i < repeat:
                    fn()
                    t0, c0 = time.perf_counter(), time.process_time()
                    fn()
                    wall[key] = min(wall[key], time.perf_counter() - t0)
                    cpu[key] = min(cpu[key], time.process_time() - c0)
        for key, (_, _, per) in fns.items():
            self.wall[key] = wall[key] / per
        return {key: cpu[key] / per for key, (_, _, per) in fns.items()}


@numba.njit(cache=True)
def _user_creep_loop(args, a, b, p0, mu, c11, c22, c23, xi, eta, phi):
    """What a user's dynamics code does per contact: flexibilities, reduced creepages, lookup."""
    G = shear_modulus(args)
    acc = 0.0
    for k in range(a.shape[0]):
        L1, L2, L3 = flexibilities(a[k], b[k], G, c11[k], c22[k], c23[k])
        ux, uy, uphi = reduced_creepages(a[k], b[k], p0[k], mu[k], L1, L2, L3, xi[k], eta[k],
                                         phi[k])
        fx, fy, mz, _ = creep_point(args, a[k] / b[k], ux, uy, uphi)
        acc += fx + fy + mz
    return acc


@numba.njit(cache=True)
def _user_forces_loop(args, ty, roll, yaw, xi, eta, phi, mu, load):
    """A user's loop over wheels calling forces_point with its own work arrays."""
    nslot = slot_count(args)
    geo = np.empty((nslot, NFIELD))
    valid = np.empty(nslot, dtype=np.bool_)
    out = np.empty((nslot, NFORCE))
    res = np.empty(NRESULTANT)
    cflags = np.empty(nslot, dtype=np.bool_)
    acc = 0.0
    for k in range(ty.shape[0]):
        forces_point(args, ty[k], roll[k], yaw[k], xi[k], eta[k], phi[k], mu[k], load[k], False,
                     False, False, geo, valid, out, res, cflags)
        acc += res[1]
    return acc


def _creep_queries(table: Table, rng: np.random.Generator, n: int):
    lab = rng.uniform(table.log_ab[0], table.log_ab[-1], n)
    u = [np.tan(rng.uniform(-1.5, 1.5, n)) for _ in range(3)]  # reduced creepages, all regimes
    return np.exp(lab), u[0], u[1], u[2]


def _rgi_points(table: Table, ab, ux, uy, uphi) -> np.ndarray:
    """The queries in the table's creep coordinates (runtime's own map, for RGI)."""
    from lookup.similarity import creep_coordinates

    cmap = table.creep_map
    coords = np.array([creep_coordinates(float(a), float(b), float(g), float(r), cmap)[:3]
                       for a, b, g, r in zip(ux, uy, uphi, ab, strict=True)])
    return np.column_stack([np.log(ab), coords])


def _pose_queries(table: Table, rng: np.random.Generator, n: int):
    ty = rng.uniform(*table.ty_range, n)
    roll = rng.uniform(table.roll[0], table.roll[-1], n)
    yaw = rng.uniform(table.yaw[0], table.yaw[-1], n)
    shape = (n, table.nslot)
    xi = np.full(shape, 2e-3) * rng.uniform(-1, 1, (n, 1))
    eta = np.full(shape, 2e-3) * rng.uniform(-1, 1, (n, 1))
    phi = np.full(shape, 0.5) * rng.uniform(-1, 1, (n, 1))
    mu = np.full(shape, 0.3)
    load = rng.uniform(20e3, 150e3, n)
    return ty, roll, yaw, xi, eta, phi, mu, load


def table_memory(table: Table) -> int:
    """Bytes of the arrays the loaded table keeps for the kernels."""
    return int(table.kernel_args().nbytes)


def bench_table(table: Table, n: int = 200_000, repeat: int = 5, seed: int = 0,
                build_poses: int = 20) -> dict[str, Any]:
    """Run every measurement of the module docstring; returns {"table", "seconds": {...},
    "memory", "ratios": {...}, "targets": {...}, "n", "threads"}."""
    from scipy.interpolate import RegularGridInterpolator

    from tablegen.check import direct_model
    from tablegen.mechanics.fastsim import fastsim_normalised, fastsim_normalised_batch
    from tablegen.table.build import creep_task, pose_task

    t_start = time.perf_counter()
    rng = np.random.default_rng(seed)
    args = table.kernel_args()
    model = direct_model(table)
    sec: dict[str, float] = {}
    clock = _Clock()

    ab, ux, uy, uphi = _creep_queries(table, rng, n)
    out = np.empty((n, 3))
    flags = np.empty(n, dtype=np.bool_)
    pts = _rgi_points(table, ab, ux, uy, uphi)  # the lookup's n queries: the same batch
    rgi = RegularGridInterpolator((table.log_ab, table.s, table.t, table.sigma), table.F,
                                  method="linear")
    m1, m2 = 200, 20_000

    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:  # the ratios' operations in turns: the machine's speed drifts
        sec.update(clock.best_interleaved({
            "creep_lookup": (lambda: creep_kernel(args, ab, ux, uy, uphi, out, flags), repeat,
                             n),
            "rgi": (lambda: rgi(pts), repeat, n),
            "fastsim_20x20": (lambda: fastsim_normalised_batch(
                ux[:m2], uy[:m2], uphi[:m2], ab[:m2], 20, 20, model.scheme, model.bound),
                repeat, m2),
            "fastsim_table": (lambda: fastsim_normalised_batch(
                ux[:m1], uy[:m1], uphi[:m1], ab[:m1], model.nx, model.ny, model.scheme,
                model.bound), 2, m1),
        }))
    finally:
        numba.set_num_threads(threads)
    sec["fastsim_scalar"] = clock.best("fastsim_scalar", lambda: fastsim_normalised(
        ux[0], uy[0], uphi[0], ab[0], model.nx, model.ny, model.scheme, model.bound), repeat)

    ty, roll, yaw, xi, eta, phi, mu, load = _pose_queries(table, rng, n)
    fo = np.empty((n, table.nslot, NFORCE))
    res = np.empty((n, NRESULTANT))
    valid = np.empty((n, table.nslot), dtype=np.bool_)
    outside = np.empty(n, dtype=np.bool_)
    cflags = np.empty((n, table.nslot), dtype=np.bool_)

    def forces():
        forces_kernel(args, ty, roll, yaw, xi, eta, phi, mu, load, False, False, False, fo, res,
                      valid, outside, cflags)

    sec["forces_pose"] = clock.best("forces_pose", forces, repeat, n)
    loaded = max(int(np.count_nonzero(valid & (fo[:, :, 3] > 0))), 1)
    sec["forces_contact"] = sec["forces_pose"] * n / loaded
    clock.wall["forces_contact"] = clock.wall["forces_pose"] * n / loaded
    sec["user_numba_forces"] = clock.best(
        "user_numba_forces",
        lambda: _user_forces_loop(args, ty, roll, yaw, xi, eta, phi, mu, load), repeat, n)

    on = valid & (fo[:, :, 3] > 0)
    k, s = np.nonzero(on)
    geo = table.geometry(ty[k], roll[k], yaw[k], outside="clamp")
    cij = [np.ascontiguousarray(geo[c][np.arange(k.size), s]) for c in ("c11", "c22", "c23")]
    a_, b_, p0_ = (np.ascontiguousarray(fo[k, s, FORCE_FIELDS.index(f)]) for f in ("a", "b", "p0"))
    mus = np.full(k.size, 0.3)
    xis, etas, phis = (np.ascontiguousarray(v[k, s]) for v in (xi, eta, phi))
    sec["user_numba_creep"] = clock.best(
        "user_numba_creep",
        lambda: _user_creep_loop(args, a_, b_, p0_, mus, *cij, xis, etas, phis), repeat, k.size)

    phase = np.linspace(0.0, 40.0 * np.pi, n)
    box = (table.ty_range, table.roll, table.yaw)
    half = [0.5 * (a[-1] - a[0]) for a in box]
    mid = [0.5 * (a[-1] + a[0]) for a in box]
    path = (np.ascontiguousarray(mid[0] + 0.8 * half[0] * np.sin(phase)),
            np.ascontiguousarray(mid[1] + 0.3 * half[1] * np.sin(phase)),
            np.ascontiguousarray(mid[2] + 0.3 * half[2] * np.cos(phase)))

    def forces_path():
        forces_kernel(args, *path, xi, eta, phi, mu, load, False, False, False, fo, res,
                      valid, outside, cflags)

    t_path = clock.best("forces_contact_trajectory", forces_path, repeat, n)
    loaded_path = max(int(np.count_nonzero(valid & (fo[:, :, 3] > 0))), 1)
    sec["forces_contact_trajectory"] = t_path * n / loaded_path
    clock.wall["forces_contact_trajectory"] *= n / loaded_path
    sec["scalar_forces_call"] = clock.best(
        "scalar_forces_call",
        lambda: table.forces(0.5 * sum(table.ty_range), 0.0, 0.0, 1e-3, 0.0, 0.0, 0.3,
                             N=80e3, outside="clamp"), 20 * repeat)

    tyl = np.linspace(*table.ty_range, build_poses)
    sec["build_pose"] = clock.best("build_pose",
                                   lambda: pose_task(model.wheel, model.rail, model.placement,
                                                     model.material, tyl, 0.0, 0.0,
                                                     model.max_contacts), 2, build_poses)
    block = [np.linspace(ax[0], ax[-1], 4) for ax in (table.s, table.t, table.sigma)]
    npts = 4**3
    sec["build_creep_point"] = clock.best(
        "build_creep_point", lambda: creep_task(0.0, *block, table.creep_map, model.creep),
        2, npts)

    host = _host()
    l3 = host["caches"].get("L3")
    creep_bytes = unpack(args)["F_int16"].nbytes  # what the creep lookup reads
    n_copy = {"creep_lookup_cold": cold_copies(creep_bytes, args.nbytes, l3),
              "forces_contact_cold": cold_copies(args.nbytes, args.nbytes, l3)}
    copies = [args] + [_aligned_copy(args) for _ in range(max(n_copy.values()) - 1)]
    chunks = [slice(i, min(i + COLD_CHUNK, n)) for i in range(0, n, COLD_CHUNK)]

    def creep_cold():
        k = n_copy["creep_lookup_cold"]
        for j, c in enumerate(chunks):
            creep_kernel(copies[j % k], ab[c], ux[c], uy[c], uphi[c], out[c], flags[c])

    def forces_cold():
        k = n_copy["forces_contact_cold"]
        for j, c in enumerate(chunks):
            forces_kernel(copies[j % k], ty[c], roll[c], yaw[c], xi[c], eta[c], phi[c], mu[c],
                          load[c], False, False, False, fo[c], res[c], valid[c], outside[c],
                          cflags[c])

    sec["creep_lookup_cold"] = clock.best("creep_lookup_cold", creep_cold, repeat, n)
    t_cold = clock.best("forces_contact_cold", forces_cold, repeat, n)
    sec["forces_contact_cold"] = t_cold * n / loaded
    clock.wall["forces_contact_cold"] *= n / loaded

    copies.clear()  # the copies can be 2 GiB: free them before returning
    ratios = {name: sec[a] / sec[b] for name, (a, b, _) in RATIOS.items()}
    return {
        "table": str(table.path),
        "host": host,
        "cold_copies": n_copy,
        "cold_working_set": {"creep_lookup_cold": n_copy["creep_lookup_cold"] * creep_bytes,
                             "forces_contact_cold": n_copy["forces_contact_cold"] * args.nbytes},
        "n": n,
        "threads": threads,
        "seconds": sec,
        "wall_seconds_per_op": clock.wall,
        "memory": table_memory(table),
        "ratios": ratios,
        "targets": {k: {"value": sec[k], "target": v, "met": sec[k] <= v}
                    for k, v in TARGETS.items()},
        "ratio_targets": {name: {"value": ratios[name], "target": t, "met": ratios[name] >= t}
                          for name, (_, _, t) in RATIOS.items() if t is not None},
        "wall_seconds": time.perf_counter() - t_start,
    }


def _fmt_time(t: float) -> str:
    if t < 1e-6:
        return f"{t * 1e9:9.1f} ns"
    if t < 1e-3:
        return f"{t * 1e6:9.2f} µs"
    return f"{t * 1e3:9.2f} ms"


def format_bench(result: dict[str, Any]) -> str:
    """The printed benchmark table."""
    caches = result["host"]["caches"]
    sizes = ", ".join(f"{k} {v / 2**20:g} MiB" if v >= 2**20 else f"{k} {v / 2**10:g} KiB"
                      for k, v in caches.items()) or "caches unknown"
    lines = [f"bench of {result['table']} ({result['n']} random queries, best of repeats, "
             f"kernels on 1 thread; {result['wall_seconds']:.1f} s)",
             f"host: {result['host']['cpu']}; {sizes} (per instance); out of cache: the lookup "
             f"on {result['cold_copies']['creep_lookup_cold']} copies of the table in turn "
             f"(creep blocks {result['cold_working_set']['creep_lookup_cold'] / 2**20:.0f} MiB), "
             f"the forces on {result['cold_copies']['forces_contact_cold']} "
             f"({result['cold_working_set']['forces_contact_cold'] / 2**20:.0f} MiB)",
             f"  {'CPU':>12s}  {'wall':>12s}"]
    for key, text in BENCH_FIELDS.items():
        if key == "memory":
            lines.append(f"  {result['memory'] / 2**20:8.2f} MiB  {'':12s}  {text}")
        else:
            lines.append(f"  {_fmt_time(result['seconds'][key])}  "
                         f"{_fmt_time(result['wall_seconds_per_op'][key])}  {text}")
    lines.append("ratios (CPU time):")
    for name, v in result["ratios"].items():
        t = RATIOS[name][2]
        tail = "" if t is None else f"   (target >= {t:g}: {'met' if v >= t else 'NOT met'})"
        lines.append(f"  {v:10.1f} x  {name}{tail}")
    lines.append("speed targets (CPU time):")
    for k, t in result["targets"].items():
        lines.append(f"  {k:<18s} {_fmt_time(t['value'])}  target <= {_fmt_time(t['target'])}"
                     f"  {'met' if t['met'] else 'NOT met'}")
    return "\n".join(lines)
