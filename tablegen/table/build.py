"""Build a contact table: pose table, normalised creep table and wheelset functions.

The work is cut into independent tasks (one pose task per (roll, yaw) line over all ty, one creep
task per ellipse ratio, one wheelset task). Each finished task is saved atomically in a work folder
beside the table (``<table>.work/``), so a killed build resumes with ``resume=True`` and redoes
only what is missing. An incomplete table (no completion marker: lookup refuses it) marks the
output at the start; when every task is done the table is written anew from the work folder and
marked complete. The rule for an existing output is `tablegen.table.output.check_output`. Tasks run
serially, in a local process pool, or on a dask.distributed cluster; the result is identical.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from collections.abc import Callable, Iterable
from contextlib import ExitStack
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from lookup import format as fmt
from lookup.similarity import creep_from_coordinates
from tablegen.contact.placement import Placement
from tablegen.contact.search import PairGeometry
from tablegen.extras import require
from tablegen.mechanics.creep_model import CreepModel
from tablegen.mechanics.direct import Material, pose_contacts
from tablegen.mechanics.exact import DEFAULT_N
from tablegen.mechanics.fastsim import TABLE_NX, TABLE_NY
from tablegen.mechanics.kalker import coefficient_table
from tablegen.profiles import Profile
from tablegen.table.grid import CreepGrid, GridError, PoseGrid
from tablegen.table.output import (
    BuildError,
    OutputLock,
    check_output,
    creep_cache_entry,
    output_format,
    read_creep_cache,
    work_dir,
)
from tablegen.table.shipped_creep import shipped_creep
from tablegen.table.slots import (
    assign_slots,
    continue_slots,
    fold_distance,
    fold_seeds,
    scatter_to_slots,
)
from tablegen.table.writer import TableWriter

SIGN_CONVENTION = (
    "Forces and moments are exerted by the rail on the wheel, in the contact frame (x rolling "
    "direction, y lateral in the tangent plane, z along the contact normal). Creepages are rigid "
    "slip velocities of the wheel relative to the rail over the rolling speed. Linear limit: "
    "Fx = -G a b c11 xi, Fy = -G a b c22 eta - G (ab)^1.5 c23 phi. Pose table: left wheel on the "
    "left rail, track frame x forward, y left, z up; the right pair is its mirror y -> -y: right "
    "wheel at (ty, roll, yaw) reads the table at (-ty, -roll, -yaw) with lateral quantities "
    "negated."
)

@dataclass(frozen=True)
class BuildConfig:
    """Everything a table depends on. SI units. ``creep_model`` fills the creep table
    (`tablegen.mechanics.creep_model`): "fastsim" (``scheme``, ``bound``, ``nx``, ``ny``,
    ``fastsim_grid``: "adaptive" or "fixed", `tablegen.mechanics.fastsim.element_grid`) or
    "exact" (Kalker's exact theory on ``exact_nx x exact_ny`` elements at ``material.nu``)."""

    wheel: Profile
    rail: Profile
    placement: Placement = field(default_factory=Placement)
    pose: PoseGrid | None = None
    creep: CreepGrid = field(default_factory=CreepGrid)
    material: Material = field(default_factory=Material)
    scheme: str = "midpoint"
    bound: str = "parabolic"
    nx: int = TABLE_NX
    ny: int = TABLE_NY
    max_contacts: int = 4
    wheelset_y_step: float = 0.1e-3
    creep_model: str = "fastsim"
    exact_nx: int = DEFAULT_N
    exact_ny: int = DEFAULT_N
    fastsim_grid: str = "adaptive"

    def __post_init__(self) -> None:
        self.creep_theory()  # refuses an unknown model or an exact grid it cannot solve

    def creep_theory(self) -> CreepModel:
        """The model and settings that compute the creep table's nodes."""
        return CreepModel(self.creep_model, self.scheme, self.bound, self.nx, self.ny,
                          self.material.nu, self.exact_nx, self.exact_ny, self.fastsim_grid)

    def describe(self) -> dict:
        """JSON-able description (also the identity a resumed build must match): the root
        attributes ``creep_model`` and, for an exact table, ``exact`` (its solver grid) among
        them."""
        pose = self.pose
        exact = self.creep_theory().exact_settings
        return {
            "wheel": self.wheel.name,
            "rail": self.rail.name,
            "wheel_sha256": self.wheel.sha256,
            "rail_sha256": self.rail.sha256,
            "placement": asdict(self.placement),
            "material": {**asdict(self.material), "G": self.material.G},
            "grids": {
                "pose": {**{k: asdict(getattr(pose, k)) for k in ("ty", "roll", "yaw")},
                         "shear": pose.shear},
                "creep": asdict(self.creep),
                "wheelset_y_step": self.wheelset_y_step,
            },
            "fastsim": {"scheme": self.scheme, "bound": self.bound, "nx": self.nx, "ny": self.ny,
                        "grid": self.fastsim_grid},
            "max_contacts": self.max_contacts,
            "creep_model": self.creep_model,
            **({"exact": exact} if exact else {}),
        }

    def identity(self) -> str:
        """`lookup.format.config_identity` of `describe` (the table's ``build_identity``)."""
        return fmt.config_identity(self.describe())


@dataclass
class BuildSummary:
    path: Path
    poses: int
    contacts: int
    slots: int
    creep_points: int
    seconds: float
    bytes_on_disk: int
    tasks_run: int
    tasks_reused: int

    def text(self) -> str:
        return (
            f"table      {self.path}\n"
            f"poses      {self.poses}  ({self.contacts} contacts in {self.slots} slots)\n"
            f"creep      {self.creep_points} points\n"
            f"tasks      {self.tasks_run} run, {self.tasks_reused} reused (interrupted run or "
            "creep cache)\n"
            f"time       {self.seconds:.1f} s\n"
            f"size       {self.bytes_on_disk / 1e6:.1f} MB on disk"
        )


# --------------------------------------------------------------------------- tasks (pure)


def creep_task(log_ab: float, s: np.ndarray, t: np.ndarray, sigma: np.ndarray,
               cmap: tuple[float, ...], model: CreepModel) -> np.ndarray:
    """The normalised forces of ``model`` on the (s, t, sigma) block at one ellipse ratio
    (creep map ``cmap`` = (c, q, qm, p, sk, beta): `lookup.similarity`):
    (ns, nt, nsigma, 3). The exact solver runs on one thread (the tasks run in parallel)."""
    gs, gt, gg = np.meshgrid(s, t, sigma, indexing="ij")
    ab = float(np.exp(log_ab))
    u = np.array([creep_from_coordinates(float(a), float(b), float(c), ab, cmap)
                  for a, b, c in zip(gs.ravel(), gt.ravel(), gg.ravel(), strict=True)])
    ab = np.full(u.shape[0], ab)
    fx, fy, mz = model.normalised(u[:, 0], u[:, 1], u[:, 2], ab, threads=1)
    return np.stack([fx, fy, mz], axis=-1).reshape(gs.shape + (3,))


def pose_task(wheel: Profile, rail: Profile, placement: Placement, material: Material,
              ty: np.ndarray, roll: float, yaw: float, max_contacts: int) -> dict[str, np.ndarray]:
    """Contact search + Hertz + Kalker over one ty line: fields (nty, max_contacts), dz (nty,)."""
    n = ty.size
    return pose_contacts(wheel, rail, ty, np.full(n, roll), np.full(n, yaw), placement, material,
                         max_contacts)


def wheelset_task(wheel: Profile, rail: Profile, placement: Placement, y: np.ndarray,
                  amplitudes: np.ndarray) -> dict[str, np.ndarray]:
    """Rigid wheelset functions on y and the equivalent conicity on the amplitudes."""
    from tablegen.contact.conicity import max_amplitude
    from tablegen.contact.wheelset import wheelset_functions

    wf = wheelset_functions(wheel, rail, y, placement=placement)
    out = {k: np.asarray(getattr(wf, k), dtype=float)
           for k in ("delta_r", "gamma_left", "gamma_right", "roll", "z")}
    amplitudes = amplitudes[amplitudes <= max_amplitude(y, out["delta_r"])]
    out["amplitude"] = amplitudes
    out["conicity"] = wf.equivalent_conicity(amplitudes)
    return out


# --------------------------------------------------------------------------- execution


class _Runner:
    """Runs (key, fn, args) tasks serially, in a process pool, or on dask; yields (key, result).

    ``warm`` (fn, args) runs first on every worker (once per local process, `Client.run` on a
    cluster) and yields (None, None) per worker, then (None, READY) once before the tasks are
    submitted: the numba kernels compile or load from the cache on the workers first, so that
    the progress of the tasks measures their own cost (a cluster build sat at 2 % with a
    54-minute ETA while its workers compiled)."""

    READY = "ready"

    def __init__(self, workers: int, scheduler: object | None):
        self.workers = workers
        self.scheduler = scheduler

    def size(self) -> int:
        """The number of workers (dask: those connected now)."""
        if self.scheduler is not None:
            return max(1, len(self.scheduler.scheduler_info().get("workers", {})))
        return max(1, self.workers)

    def run(self, tasks: list[tuple[str, Callable, tuple]],
            warm: tuple[Callable, tuple] | None = None) -> Iterable[tuple[str | None, object]]:
        if not tasks:
            return
        if self.scheduler is not None:
            require("dask.distributed", "dask", "a build on a dask cluster (--scheduler)")
            from dask.distributed import as_completed

            client = self.scheduler  # a Client: `build` connects to an address itself
            if warm is not None:
                for _ in client.run(warm[0], *warm[1]):
                    yield None, None
                yield None, self.READY
            futures = {client.submit(fn, *args, key=f"tablegen-{key}-{id(self)}", pure=False): key
                       for key, fn, args in tasks}
            try:
                for fut in as_completed(futures):
                    yield futures[fut], fut.result()
            except BaseException:  # as below: the tasks not yet run must not run on
                client.cancel(list(futures))
                raise
        elif self.workers > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor, as_completed

            # spawned, not forked: a process that already ran numba's parallel code holds GNU
            # OpenMP threads, and a forked child of it dies ("fork() called from a process
            # already using GNU OpenMP"); the tasks are module functions, their arguments pickle
            with ProcessPoolExecutor(self.workers,
                                     mp_context=multiprocessing.get_context("spawn")) as pool:
                if warm is not None:  # one each: they start together, each takes seconds
                    for fut in as_completed([pool.submit(warm[0], *warm[1])
                                             for _ in range(self.workers)]):
                        fut.result()
                        yield None, None
                    yield None, self.READY
                futs = {pool.submit(fn, *args): key for key, fn, args in tasks}
                try:
                    for fut in as_completed(futs):
                        yield futs[fut], fut.result()
                except BaseException:  # a failed task or an interrupt: report it now, do not
                    pool.shutdown(wait=False, cancel_futures=True)  # run the queued tasks first
                    raise
        else:
            if warm is not None:
                warm[0](*warm[1])
                yield None, None
                yield None, self.READY
            for key, fn, args in tasks:
                yield key, fn(*args)


def warm_task(wheel: Profile, rail: Profile, placement: Placement, material: Material,
              model: CreepModel | None, cmap: tuple[float, ...]) -> None:
    """Compile (or load from numba's cache) the kernels of the pose tasks and, with a
    ``model``, of the creep tasks (creep map ``cmap``):
    one pose at ty = 0 and one creep node at the middle of (s, t, sigma) at a/b = 1, results
    discarded."""
    pose_task(wheel, rail, placement, material, np.zeros(1), 0.0, 0.0, 1)
    if model is not None:
        creep_task(0.0, np.array([0.5]), np.array([0.5]), np.array([0.5]), cmap, model)


def _save_atomic(path: Path, arrays: dict[str, np.ndarray]) -> None:
    tmp = path.with_suffix(".tmp.npz")
    with open(tmp, "wb") as f:
        np.savez(f, **arrays)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def estimate_bytes(config: BuildConfig) -> int:
    """Peak memory of the assembly step (bytes): pose fields in candidate and slot order + creep."""
    pose = config.pose.size * config.max_contacts * (len(fmt.POSE_FIELDS) + 2) * 8 * 3
    creep = config.creep.size * 3 * 8 * 2
    return pose + creep


def _check_resources(config: BuildConfig, out: Path) -> None:
    need = estimate_bytes(config)
    avail_mem = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    if need > 0.8 * avail_mem:
        raise BuildError(
            f"this grid needs about {need / 2**30:.1f} GiB of memory, the machine has "
            f"{avail_mem / 2**30:.1f} GiB free: use a coarser grid"
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    free_disk = shutil.disk_usage(out.parent).free
    if need / 3 > 0.9 * free_disk:
        raise BuildError(
            f"this table needs up to {need / 3 / 2**30:.1f} GiB on disk, {out.parent} has "
            f"{free_disk / 2**30:.1f} GiB free"
        )


def build(config: BuildConfig, out: str | os.PathLike, fmt_name: str | None = None,
          workers: int = 1, scheduler: str | object | None = None, resume: bool = False,
          force: bool = False, progress: bool = True,
          log: Callable[[str], None] | None = None) -> BuildSummary:
    """Build the table of ``config`` into ``out``.

    ``fmt_name`` "zarr" or "hdf5", None: the one ``out``'s suffix names (.zarr, .h5, .hdf5;
    `tablegen.table.output.output_format`, which refuses a mismatch). ``workers`` local
    processes (1 = serial), or ``scheduler`` (a dask.distributed address or Client). ``resume``
    continues an interrupted build of the same configuration; ``force`` replaces an existing
    table. ``log`` receives the creep phase's estimate (`creep_plan`) before it starts, where
    creep points are left to compute. Returns a :class:`BuildSummary`.
    """
    if config.pose is None:
        raise GridError("BuildConfig.pose is required")
    t0 = time.perf_counter()
    out = Path(out)
    fmt_name = output_format(out, fmt_name)
    work = work_dir(out)
    ident = config.identity()
    check_output(out, resume, force, config.describe())
    client = _connect(scheduler) if isinstance(scheduler, str) else None  # before any write
    try:
        _check_resources(config, out)  # creates out's folder
        with OutputLock(out):  # the whole life of the build: no other build mixes its results
            check_output(out, resume, force, config.describe())  # as it is now, under the lock
            return _build_locked(config, out, work, ident, fmt_name, workers,
                                 client or scheduler, resume, force, progress, log, t0)
    finally:
        if client is not None:
            client.close()


SCHEDULER_TIMEOUT = 10.0
"""Seconds a build waits for its dask scheduler to answer before it gives up."""


def _connect(address: str):
    """A dask.distributed Client of the scheduler at ``address``; BuildError (one line, nothing
    written) where it does not answer within `SCHEDULER_TIMEOUT`."""
    require("dask.distributed", "dask", "a build on a dask cluster (--scheduler)")
    from dask.distributed import Client

    try:
        return Client(address, timeout=SCHEDULER_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise BuildError(f"cannot reach the dask scheduler at {address} within "
                         f"{SCHEDULER_TIMEOUT:g} s ({type(exc).__name__}: {exc}): is it running "
                         "(`dask scheduler`)? Nothing was written") from None


def _build_locked(config: BuildConfig, out: Path, work: Path, ident: str, fmt_name: str,
                  workers: int, scheduler, resume: bool, force: bool, progress: bool,
                  log: Callable[[str], None] | None, t0: float) -> BuildSummary:
    if not resume:
        shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True, exist_ok=True)
    ident_file = work / "config.json"
    if ident_file.exists():
        try:
            found = json.loads(ident_file.read_text())["identity"]
        except (ValueError, KeyError, TypeError):  # a file cut short by a kill, or edited
            raise BuildError(f"{ident_file} is damaged (not the identity of a build): use "
                             "--force to start over") from None
        if found != ident:
            raise BuildError(
                f"{work} belongs to a build with another configuration: use --force to start over"
            )
    else:  # atomically: a kill leaves either no file or the whole one
        tmp = ident_file.with_suffix(".json.tmp")
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(json.dumps({"identity": ident, **config.describe()}, indent=1))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, ident_file)

    attrs = _attributes(config, ident)
    if resume and out.exists():
        fmt_name = fmt.storage_format(out)  # a resume finishes the table in its own format
    else:  # an incomplete table at `out` from now on: the build has started
        TableWriter.create(out, fmt=fmt_name, attrs=attrs, force=force).close()

    tasks = _tasks(config)
    cache = creep_cache_path(config, out.parent)
    _restore_creep(cache, config, work)
    todo = [t for t in tasks if not (work / f"{t[0]}.npz").exists()]
    creep_left = sum(t[0].startswith("creep_") for t in todo)
    if creep_left and log is not None:
        log(creep_plan(config, creep_left, workers, scheduler is not None))
    from tablegen.progress import Progress

    cost = _task_costs(config)
    total = sum(cost.values())
    runner = _Runner(workers, scheduler)
    theory = config.creep_theory() if creep_left else None  # no creep kernel when none is left
    results = runner.run(todo, (warm_task, (config.wheel, config.rail, config.placement,
                                            config.material, theory,
                                            config.creep.creep_map)))
    done = len(tasks) - len(todo)
    n = runner.size() if todo else 0
    with ExitStack() as bars:
        warm = bars.enter_context(Progress(
            n, f"build {out.name}: starting {n} worker{'s' * (n > 1)} (numba)", "workers",
            enabled=progress and n > 0))
        for key, result in results:
            if key is None:  # the warm-up (`_Runner`): the tasks' bar starts when it ends
                if result is None:
                    warm.update(1)
                    continue
                warm.close()
                bar = bars.enter_context(Progress(
                    total, f"build {out.name}", enabled=progress,
                    initial=total - sum(cost[t[0]] for t in todo),
                    bar_format="{desc}: {percentage:3.0f}%|{bar}| {postfix} "
                               "[{elapsed}<{remaining}]"))
                continue
            _save_atomic(work / f"{key}.npz", result if isinstance(result, dict) else {"F": result})
            done += 1
            bar.update(cost[key], f"{done}/{len(tasks)} tasks")

    stats = _assemble(config, out, fmt_name, work, attrs)
    _store_creep(cache, config, work)
    shutil.rmtree(work)
    size = _disk_size(out)
    return BuildSummary(out, config.pose.size, stats["contacts"], stats["slots"], config.creep.size,
                        time.perf_counter() - t0, size, len(todo), len(tasks) - len(todo))


def creep_cache_path(config: BuildConfig, folder: Path) -> Path:
    """Where the creep table of ``config`` is cached (``folder/.creep-cache/<key>.npz``).

    A FASTSIM creep table depends on neither the profiles nor the material, so tables of other
    profile pairs reuse it: its key hashes the creep grid, the FASTSIM scheme, bound and
    discretisation, and the source of the code that computes it (a changed FASTSIM or
    coordinate map is never served from an old cache). An exact one depends on Poisson's ratio
    too: its key hashes the model, the creep grid, nu, the solver grid and the source of the
    exact solver, of Kalker's coefficients (its reduced creepages' conversion) and of the
    coordinate map.
    """
    from lookup import similarity
    from tablegen.mechanics import exact, fastsim, kalker

    theory = config.creep_theory()
    if theory.name == "exact":
        key = {"model": "exact", "grid": asdict(config.creep), "nu": config.material.nu,
               "nx": theory.exact_nx, "ny": theory.exact_ny}
        sources = [Path(m.__file__) for m in (exact, kalker, similarity)]
        sources.append(Path(kalker.__file__).parents[1] / "data" / "kalker_cij.csv")
    else:  # the key of every FASTSIM cache before the exact model: they stay valid
        key = {"grid": asdict(config.creep), "scheme": config.scheme, "bound": config.bound,
               "nx": config.nx, "ny": config.ny, "elements": config.fastsim_grid}
        sources = [Path(m.__file__) for m in (fastsim, similarity)]
    h = hashlib.sha256(json.dumps(key, sort_keys=True).encode())
    for path in sources:
        h.update(path.read_bytes())
    return folder / ".creep-cache" / f"{h.hexdigest()[:16]}.npz"


def _restore_creep(cache: Path, config: BuildConfig, work: Path) -> None:
    """Seed the work folder's creep tasks from the cache, if it holds this creep table, else
    from the shipped exact creep table of this grid and nu, if there is one
    (`tablegen.table.shipped_creep`)."""
    F = read_creep_cache(cache, cache.stem, (config.creep.n_ab,))
    theory = config.creep_theory()
    if F is None and theory.name == "exact":
        F = shipped_creep(config.creep, config.material.nu, theory.exact_nx, theory.exact_ny)
    if F is None:
        return
    for i in range(F.shape[0]):
        if not (work / f"creep_{i:04d}.npz").exists():
            _save_atomic(work / f"creep_{i:04d}.npz", {"F": F[i]})


def _store_creep(cache: Path, config: BuildConfig, work: Path) -> None:
    if cache.exists():
        return
    F = np.stack([np.load(work / f"creep_{i:04d}.npz")["F"] for i in range(config.creep.n_ab)])
    try:  # the cache is an optimisation: a folder that cannot hold it costs a warning only
        cache.parent.mkdir(parents=True, exist_ok=True)
        _save_atomic(cache, creep_cache_entry(F, cache.stem))
    except OSError as exc:
        import warnings

        warnings.warn(f"creep cache {cache} not stored: {exc}", RuntimeWarning, stacklevel=2)


def _tasks(config: BuildConfig) -> list[tuple[str, Callable, tuple]]:
    pose = config.pose
    roll, yaw = pose.roll.values(), pose.yaw.values()
    ax = config.creep.axes()
    tasks: list[tuple[str, Callable, tuple]] = []
    for i, lab in enumerate(ax["log_ab"]):
        tasks.append((f"creep_{i:04d}", creep_task,
                      (float(lab), ax["s"], ax["t"], ax["sigma"], config.creep.creep_map,
                       config.creep_theory())))
    for j, r in enumerate(roll):
        for k, w in enumerate(yaw):
            tasks.append((f"pose_{j:04d}_{k:04d}", pose_task,
                          (config.wheel, config.rail, config.placement, config.material,
                           pose.ty_nodes(float(r)), float(r), float(w), config.max_contacts)))
    tasks.append(("wheelset", wheelset_task,
                  (config.wheel, config.rail, config.placement, _wheelset_y(config),
                   _amplitudes())))
    return tasks


def _task_costs(config: BuildConfig) -> dict[str, float]:
    """Rough single-core cost of each task (s), so that the progress bar's ETA is meaningful:
    the creep model's `CreepModel.seconds_per_point` per creep point (FASTSIM ≈ 7e-9 s per
    element, exact ≈ 36 ms at its default grid), the search ≈ 1.1 ms per pose, the wheelset
    functions ≈ 30 ms per y (measured on the 2-core development machine)."""
    creep = config.creep
    per_ab = creep.n_s * creep.n_t * creep.n_sigma * config.creep_theory().seconds_per_point()
    nty = config.pose.shape[0]
    cost = {f"creep_{i:04d}": per_ab for i in range(creep.n_ab)}
    for j in range(config.pose.shape[1]):
        for k in range(config.pose.shape[2]):
            cost[f"pose_{j:04d}_{k:04d}"] = nty * 1.1e-3
    cost["wheelset"] = _wheelset_y(config).size * 0.03
    return cost


LONG_CREEP_PHASE = 600.0
"""s: a creep phase estimated longer than this is announced with ways to shorten it"""


def creep_plan(config: BuildConfig, tasks: int, workers: int, cluster: bool) -> str:
    """The creep phase's estimate, said before it starts: ``tasks`` creep tasks (one a/b each)
    left to compute with ``config``'s model on ``workers`` local processes (or a dask
    cluster); past `LONG_CREEP_PHASE` with the options that shorten it."""
    theory = config.creep_theory()
    c = config.creep
    points = tasks * c.n_s * c.n_t * c.n_sigma
    one_core = points * theory.seconds_per_point()
    rounds = -(-tasks // max(1, workers))  # equal tasks: the slowest worker runs this many
    where = ("on the dask cluster: one core's time over its cores" if cluster else
             f"≈ {_duration(one_core * rounds / tasks)} on {workers} local worker"
             + ("s" if workers > 1 else ""))
    text = (f"creep phase: {points} points of the {theory.name} model at ≈ "
            f"{theory.seconds_per_point() * 1e3:.3g} ms per point and core: "
            f"{_duration(one_core)} on one core, {where}")
    if one_core > LONG_CREEP_PHASE:
        text += (f"\n  the creep grid ({c.n_ab} a/b x {c.n_s} s x {c.n_t} t x {c.n_sigma} "
                 "sigma nodes) sets this time: a coarser --creep-grid N_ABxN_SxN_TxN_SIGMA "
                 "(e.g. 11x21x11x21) costs in proportion to its nodes, --scheduler spreads it "
                 "over a dask cluster; the result is cached (.creep-cache beside the table) "
                 "for every later table of this creep grid"
                 + (" and nu" if theory.name == "exact" else ""))
    return text


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def _wheelset_y(config: BuildConfig) -> np.ndarray:
    ty = config.pose.ty
    half = max(abs(ty.start), abs(ty.stop))
    n = max(1, int(round(half / config.wheelset_y_step)))  # >= 3 nodes, also for ty = 0 alone
    return config.wheelset_y_step * np.arange(-n, n + 1)


def _amplitudes() -> np.ndarray:
    """Amplitudes of the equivalent conicity: 0.5 to 10 mm (EN 15302 reports 1–6 mm), cut at the
    largest amplitude the wheelset's Δr function covers."""
    return np.arange(0.5, 10.01, 0.25) * 1e-3


def _attributes(config: BuildConfig, ident: str) -> dict:
    d = config.describe()
    return {
        **d,
        "build_identity": ident,
        "sign_convention": SIGN_CONVENTION,
        "conventions": "docs/CONVENTIONS.md of the tablegen source",
    }


def _put(w: TableWriter, path: str, spec: fmt.ArraySpec, values: np.ndarray,
         chunks: tuple[int, ...] | None = None) -> None:
    """Create array ``path`` with the format's dims/units/long name and store ``values``."""
    values = np.asarray(values, dtype=spec.dtype)
    chunks = tuple(max(1, c) for c in (chunks or values.shape))  # an empty array: chunks of 1
    w.require_array(path, values.shape, spec.dtype, chunks, spec.dims, spec.units,
                    spec.long_name, fill_value=0 if values.dtype.kind in "iu" else np.nan,
                    flag_meanings=spec.flag_meanings)
    w.write(path, (slice(None),) * values.ndim, values)


def _assemble(config: BuildConfig, out: Path, fmt_name: str, work: Path, attrs: dict) -> dict:
    """Gather the task results, assign slots, write a new table (replacing the incomplete one of
    the start), mark it complete."""
    pose = config.pose
    shear = pose.shear
    axes = {"ty_eff": pose.ty_eff(), "roll": pose.roll.values(),
            "yaw": pose.yaw.values()}
    grid_axes = (axes["ty_eff"], axes["roll"], axes["yaw"])
    nty, nr, nw = pose.shape
    mc = config.max_contacts
    raw = {k: np.full((nty, nr, nw, mc), np.nan) for k in fmt.POSE_FIELDS}
    dz = np.full((nty, nr, nw), np.nan)
    for j in range(nr):
        for k in range(nw):
            with np.load(work / f"pose_{j:04d}_{k:04d}.npz") as z:
                for name in fmt.POSE_FIELDS:
                    raw[name][:, j, k, :] = z[name]
                dz[:, j, k] = z["dz"]
    # the stored gap is the clearance gap - dz: smooth through a jump, where the gap above the
    # lowest contact has a kink (lookup.interp subtracts the minimum over the valid slots)
    raw["gap"] = raw["gap"] - dz[..., None]
    geom = PairGeometry(config.wheel, config.rail, config.placement)

    # the slot tracking interpolates poses on the grid's axes (ty_eff, roll, yaw): the searches
    # take ty = ty_eff - shear roll (linear, so a grid edge is a segment of poses)
    def probe(ty_eff, roll, yaw):
        r = geom.search_batch(ty_eff - shear * roll, roll, yaw, mc)
        return r["y_wheel"], r["y_rail"]

    slots = assign_slots(raw["y_wheel"], raw["y_rail"], probe=probe, axes=grid_axes)
    nslots = int(slots.max()) + 1 if np.any(slots >= 0) else 1

    w = TableWriter.create(out, fmt=fmt_name, force=True,
                           attrs={**attrs, "grids": {**attrs["grids"], "nslots": nslots},
                                  fmt.CREEP_SCALE_ATTR: config.creep.scale,
                                  fmt.CREEP_SPIN_ATTR: config.creep.spin_exponent,
                                  fmt.CREEP_QM_ATTR: config.creep.magnitude_exponent,
                                  fmt.CREEP_SPOW_ATTR: config.creep.s_power,
                                  fmt.CREEP_SPLIT_ATTR: config.creep.split_node,
                                  fmt.CREEP_WARP_ATTR: config.creep.s_warp,
                                  fmt.POSE_SHEAR_ATTR: shear})
    chunks = (min(nty, 64), min(nr, 4), min(nw, 4), nslots)
    for name, values in {**axes, "slot": np.arange(nslots)}.items():
        _put(w, fmt.pose_path(name), fmt.POSE_COORDS[name], values)
    slotted = {name: scatter_to_slots(raw[name], slots, nslots) for name in fmt.POSE_FIELDS}
    valid = np.isfinite(slotted["y_wheel"])

    def contacts_at(u, r, y):
        d = pose_contacts(config.wheel, config.rail, u - shear * r, r, y, config.placement,
                          config.material, mc)
        return {**d, "gap": d["gap"] - d["dz"][:, None]}  # the clearance, as stored

    seeds, crossings = fold_seeds(slotted, valid, grid_axes, contacts_at)
    fields = {k: v for k, v in slotted.items() if k != "margin"}
    continued = continue_slots(fields, valid, seeds=seeds)
    # the stored margin: the signed distance to the fold (its zero where the search put it)
    slotted["margin"] = np.where(valid | continued, fold_distance(valid, crossings), np.nan)
    for name, spec in fmt.POSE_FIELDS.items():
        _put(w, fmt.pose_path(name), spec, slotted[name], chunks)
    code = np.where(valid, fmt.VALID_CONTACT, np.where(continued, fmt.VALID_CONTINUED,
                                                       fmt.VALID_NONE))
    _put(w, fmt.pose_path("valid"), fmt.POSE_VALID, code, chunks)
    _put(w, fmt.pose_path("dz"), fmt.POSE_DZ, dz, chunks[:3])

    ax = config.creep.axes()
    F = np.stack([np.load(work / f"creep_{i:04d}.npz")["F"] for i in range(ax["log_ab"].size)])
    for name, spec in fmt.CREEP_COORDS.items():
        _put(w, fmt.creep_path(name), spec, ax[name])
    _put(w, fmt.creep_path("F"), fmt.CREEP_F, F, (1,) + F.shape[1:])
    _put(w, fmt.creep_path("component"), fmt.CREEP_COMPONENT, np.array(fmt.CREEP_COMPONENTS))

    # c_ij over ln(a/b), spanning the creep axis and every contact of the pose table and the
    # values continued from them (an interpolated a1/b1 lies between the corners' values, so
    # the forces never leave it)
    lab = np.log(slotted["a_over_b"][valid | continued])
    x, cij = coefficient_table(min(ax["log_ab"][0], lab.min(initial=np.inf)),
                               max(ax["log_ab"][-1], lab.max(initial=-np.inf)), config.material.nu)
    _put(w, fmt.kalker_path("log_ab"), fmt.KALKER_COORD, x)
    for name, spec in fmt.KALKER_ARRAYS.items():
        _put(w, fmt.kalker_path(name), spec, cij[name])

    with np.load(work / "wheelset.npz") as z:
        ws = {"y": _wheelset_y(config), **{k: z[k] for k in z.files}}
    for name, spec in fmt.WHEELSET_ARRAYS.items():
        _put(w, fmt.wheelset_path(name), spec, ws[name])
    w.finalize()
    return {"contacts": int(valid.sum()), "slots": nslots}


def _disk_size(path: Path) -> int:
    if path.is_file():
        return path.stat().st_size
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())
