"""`tablegen build WHEEL RAIL`: the click layer over :func:`tablegen.table.build.build`."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import click

from tablegen.cli.config import ConfigCommand, ConfigFileError, config_toml, file_settings
from tablegen.cli.paths import SafePath
from tablegen.table.grid import (
    DEFAULT_CREEP,
    DEFAULT_POSE,
    EXACT_CREEP,
    EXACT_SPIN_TURN,
    FASTSIM_SPIN_KINK,
    QUICK_CREEP,
    QUICK_POSE,
    CreepGrid,
    GridError,
    PoseGrid,
    parse_range,
    with_kink_scale,
)
from tablegen.units import GPA, MM, MRAD


def parse_inclination(text: str) -> float:
    """``1:40`` → 0.025 (tan of the rail cant); ``0`` for upright rails."""
    try:
        if ":" in text:
            a, b = (float(v) for v in text.split(":"))
            if a < 0 or b <= 0:
                raise ValueError
            return a / b
        value = float(text)
    except ValueError:
        raise click.BadParameter(f"expected a ratio like 1:40, got {text!r}") from None
    if not 0 <= value < 0.2:
        raise click.BadParameter(f"inclination {text!r} outside 0 … 1:5")
    return value


def placement_options(f):
    """The placement options shared by `build` and `geometry` (mm on the command line)."""
    f = click.option("--r0", type=click.FloatRange(300, 700), default=460.0, show_default=True,
                     help="nominal rolling radius [mm]")(f)
    f = click.option("--flange-back", type=click.FloatRange(1300, 1700), default=1360.0,
                     show_default=True, help="wheelset flange-back distance [mm]")(f)
    f = click.option("--gauge", type=click.FloatRange(1000, 1700), default=1435.0,
                     show_default=True,
                     help="track gauge at 14 mm below the running surface [mm]")(f)
    f = click.option("--inclination", default="1:40", show_default=True,
                     help="rail inclination (cant) towards the track centre, e.g. 1:20, 1:40")(f)
    return f


def make_placement(inclination: str, gauge: float, flange_back: float, r0: float):
    from tablegen.contact.placement import Placement

    return Placement(gauge=gauge * MM, flange_back=flange_back * MM,
                     inclination=parse_inclination(inclination), r0=r0 * MM)


def parse_creep_grid(text: str, base: CreepGrid, kink: float = FASTSIM_SPIN_KINK) -> CreepGrid:
    """``N_ABxN_SxN_TxN_SIGMA`` (node counts, e.g. ``11x21x11x21``) → ``base`` with these
    counts (its a/b range and creep map kept; with an s split, the scale that puts the
    model's spin kink ``kink`` at the split node of these counts,
    `tablegen.table.grid.with_kink_scale`)."""
    parts = text.lower().split("x")
    try:
        n_ab, n_s, n_t, n_sigma = (int(p) for p in parts)
    except ValueError:
        raise GridError(f"--creep-grid: expected N_ABxN_SxN_TxN_SIGMA node counts, e.g. "
                        f"11x21x11x21, got {text!r}") from None
    try:
        grid = dataclasses.replace(base, n_ab=n_ab, n_s=n_s, n_t=n_t, n_sigma=n_sigma)
        return with_kink_scale(grid, kink) if grid.s_split > 0 else grid
    except GridError as exc:
        raise GridError(f"--creep-grid {text!r}: {exc}") from None


_CREEP_SETTINGS = (("creep-ab-min", "ab_min"), ("creep-ab-max", "ab_max"),
                   ("creep-scale", "scale"), ("creep-spin-exponent", "spin_exponent"),
                   ("creep-magnitude-exponent", "magnitude_exponent"),
                   ("creep-s-power", "s_power"), ("creep-s-split", "s_split"),
                   ("creep-s-warp", "s_warp"))
_CONFIG_SETTINGS = (("fastsim-scheme", "scheme"), ("fastsim-bound", "bound"),
                    ("fastsim-grid", "fastsim_grid"),
                    ("wheelset-y-step", "wheelset_y_step"))
"""--config settings without an option: (key, field of CreepGrid / BuildConfig)"""


def _check_sha(ctx: click.Context, settings: dict, **profiles) -> None:
    """Refuse a profile of --config (not one of the command line) whose content differs from
    the file's ``wheel-sha256`` / ``rail-sha256``."""
    meta = ctx.meta["tablegen.config"]
    for kind, p in profiles.items():
        want = settings.get(f"{kind}-sha256")
        if want is not None and kind in meta["from_file"] and p.sha256 != want:
            raise ConfigFileError(
                f"{meta['path']}: {kind} {p.name!r} has sha256 {p.sha256[:16]}..., "
                f"the file's {kind}-sha256 is {want[:16]}...: the profile changed (remove "
                f"{kind}-sha256 from the file to build with it as it is now)")


def _axis_text(a, scale: float) -> str:
    return f"{a.start / scale:g}:{a.stop / scale:g}:{a.step / scale:g}"


def _quick_help() -> str:
    """--quick's help, from the quick grids themselves."""
    p, c = QUICK_POSE, QUICK_CREEP
    return (f"coarse grids for smoke tests (seconds): ty {_axis_text(p.ty, MM)} mm, roll "
            f"{_axis_text(p.roll, MRAD)} mrad, yaw {_axis_text(p.yaw, MRAD)} mrad; creep "
            f"{c.n_ab} a/b x "
            f"{c.n_s} x {c.n_t} x {c.n_sigma} (not the accuracy of the default table)")


_CONFIG_CHECKS = {  # the text options' parsers: a bad value in --config names file and key
    "ty": lambda v: parse_range(v, "ty", MM),
    "roll": lambda v: parse_range(v, "roll", MRAD),
    "yaw": lambda v: parse_range(v, "yaw", MRAD),
    "inclination": parse_inclination,
    "creep-grid": lambda v: parse_creep_grid(v, DEFAULT_CREEP),
}


@click.command("build", cls=ConfigCommand, config_checks=_CONFIG_CHECKS)
@click.argument("wheel", required=False)
@click.argument("rail", required=False)
@click.option("--config", "config_file", type=SafePath(exists=True, dir_okay=False,
                                                       path_type=Path), default=None,
              help="a TOML file of the build configuration (keys: these options, in their "
                   "units; `tablegen info TABLE --toml` writes one); options given here "
                   "override it")
@click.option("--print-config", is_flag=True,
              help="print the build configuration (file and options merged) as TOML and stop: "
                   "nothing is built")
@click.option("--out", type=SafePath(path_type=Path), default=None,
              help="output table; its suffix chooses the container: .zarr (a folder), .h5 or "
                   ".hdf5 (one file) [default: tables/WHEEL_RAIL.zarr, or .h5 with --format "
                   "hdf5]")
@click.option("--format", "fmt_name", type=click.Choice(["zarr", "hdf5"]), default=None,
              help="table container [default: the one --out's suffix names, else zarr]; a "
                   "suffix naming the other one is refused")
@click.option("--ty", default=None,
              help=f"lateral shift MIN:MAX:STEP [mm] (default {_axis_text(DEFAULT_POSE.ty, MM)}): "
                   "the box served; STEP is the step of the sheared axis ty_eff")
@click.option("--roll", default=None,
              help=f"roll MIN:MAX:STEP [mrad] (default {_axis_text(DEFAULT_POSE.roll, MRAD)})")
@click.option("--yaw", default=None,
              help=f"yaw MIN:MAX:STEP [mrad] (default {_axis_text(DEFAULT_POSE.yaw, MRAD)})")
@click.option("--shear", type=click.FloatRange(-10, 10), default=None,
              help="shear k of the pose grid [mm/mrad = m/rad]: its nodes lie on ty_eff = ty + "
                   "k roll, along which the contact jumps run (k = r0) [default: the "
                   "placement's r0; 0: a plain ty axis]")
@placement_options
@click.option("--young", type=click.FloatRange(1, 1e4), default=210.0, show_default=True,
              help="Young's modulus E of wheel and rail [GPa]")
@click.option("--poisson", type=click.FloatRange(0, 0.5, max_open=True), default=0.28,
              show_default=True, help="Poisson's ratio nu of wheel and rail [-]")
@click.option("--fastsim-nx", type=click.IntRange(2, 100_000), default=512, show_default=True,
              help="FASTSIM elements along the rolling direction (of the creep table)")
@click.option("--fastsim-ny", type=click.IntRange(2, 100_000), default=64, show_default=True,
              help="FASTSIM strips across the rolling direction")
@click.option("--creep-model", type=click.Choice(["fastsim", "exact"]), default="fastsim",
              show_default=True,
              help="theory of the creep table: FASTSIM, or Kalker's exact theory (CONTACT's; "
                   "about 36 ms per creep point and core, hours for the default creep grid: "
                   "see the estimate the build prints first)")
@click.option("--creep-grid", default=None,
              help="creep-table node counts N_ABxN_SxN_TxN_SIGMA (N_SIGMA odd) [default: "
                   f"{DEFAULT_CREEP.n_ab}x{DEFAULT_CREEP.n_s}x{DEFAULT_CREEP.n_t}x"
                   f"{DEFAULT_CREEP.n_sigma}; with --creep-model exact {EXACT_CREEP.n_ab}x"
                   f"{EXACT_CREEP.n_s}x{EXACT_CREEP.n_t}x{EXACT_CREEP.n_sigma}, the shipped exact "
                   f"table's at nu 0.28; with --quick {QUICK_CREEP.n_ab}x{QUICK_CREEP.n_s}x"
                   f"{QUICK_CREEP.n_t}x{QUICK_CREEP.n_sigma}]")
@click.option("--exact-nx", type=click.IntRange(4, 512), default=40, show_default=True,
              help="exact solver elements along the rolling direction (even; extrapolated "
                   "with the halved grid; cost ~ (nx ny)^2)")
@click.option("--exact-ny", type=click.IntRange(4, 512), default=40, show_default=True,
              help="exact solver elements across the rolling direction (even)")
@click.option("--max-contacts", type=click.IntRange(1, 16), default=4, show_default=True,
              help="contact candidates the search keeps per pose")
@click.option("--workers", type=click.IntRange(1, 512), default=None,
              help="local worker processes [default: all cores]")
@click.option("--scheduler", default=None,
              help="dask.distributed scheduler address, e.g. tcp://host:8786 "
              "(instead of local workers)")
@click.option("--resume", is_flag=True,
              help="finish an interrupted build of the same configuration")
@click.option("--force", is_flag=True, help="replace an existing table")
@click.option("--quick", is_flag=True, help=_quick_help())
@click.option("--no-progress", is_flag=True, help="no progress bar")
@click.pass_context
def build_command(ctx, wheel, rail, config_file, print_config, out, fmt_name, ty, roll, yaw,
                  shear, inclination, gauge, flange_back, r0, young, poisson, fastsim_nx,
                  fastsim_ny, creep_model, creep_grid, exact_nx, exact_ny, max_contacts, workers,
                  scheduler, resume, force, quick, no_progress):
    """Build the contact table of WHEEL on RAIL (profile names or files; or the wheel and
    rail of --config).

    Lengths are in mm, angles in mrad and E in GPa on the command line; the table is in SI.
    """
    from tablegen.profiles import load
    from tablegen.table.output import NothingToResume, check_output, output_format

    # Everything that can be refused is checked before the builder (and numba) is imported;
    # the errors (tablegen.errors.TablegenError) become one-line messages in tablegen.cli.
    base = QUICK_POSE if quick else DEFAULT_POSE
    placement = make_placement(inclination, gauge, flange_back, r0)
    pose = PoseGrid(
        ty=parse_range(ty, "ty", MM) if ty else base.ty,
        roll=parse_range(roll, "roll", MRAD) if roll else base.roll,
        yaw=parse_range(yaw, "yaw", MRAD) if yaw else base.yaw,
        shear=placement.r0 if shear is None else shear,
    )
    if wheel is None or rail is None:
        raise click.UsageError("missing WHEEL and RAIL: give them as arguments, or as wheel "
                               "and rail in a --config file")
    settings = file_settings(ctx)  # --config's settings that have no option (SI)
    creep = QUICK_CREEP if quick else EXACT_CREEP if creep_model == "exact" else DEFAULT_CREEP
    kink = EXACT_SPIN_TURN if creep_model == "exact" else FASTSIM_SPIN_KINK
    if creep_grid:
        creep = parse_creep_grid(creep_grid, creep, kink)
    fields = {f: settings[k] for k, f in _CREEP_SETTINGS if k in settings}
    creep = dataclasses.replace(creep, **fields)
    if {"s_split", "s_power"} & fields.keys() and "scale" not in fields:
        creep = with_kink_scale(creep, kink)  # the model's spin kink at the split node
    if creep_model == "exact" and (exact_nx % 2 or exact_ny % 2):
        raise click.BadParameter(f"{exact_nx} x {exact_ny}: the exact solver halves its grid "
                                 "(extrapolation), both must be even",
                                 param_hint="--exact-nx/--exact-ny")
    w = load(wheel, kind="wheel")
    r = load(rail, kind="rail")
    _check_sha(ctx, settings, wheel=w, rail=r)
    if "gauge-depth" in settings:
        placement = dataclasses.replace(placement, gauge_depth=settings["gauge-depth"])
    if out is None:
        out = Path("tables") / f"{w.name}_{r.name}{'.h5' if fmt_name == 'hdf5' else '.zarr'}"
    fmt_name = output_format(Path(out), fmt_name)

    def configuration():
        from tablegen.mechanics.direct import Material
        from tablegen.table.build import BuildConfig

        return BuildConfig(wheel=w, rail=r, pose=pose, placement=placement,
                           creep=creep, material=Material(E=young * GPA, nu=poisson),
                           nx=fastsim_nx, ny=fastsim_ny, max_contacts=max_contacts,
                           creep_model=creep_model, exact_nx=exact_nx, exact_ny=exact_ny,
                           **{f: settings[k] for k, f in _CONFIG_SETTINGS if k in settings})

    if print_config:
        click.echo(config_toml(configuration().describe()), nl=False)
        return

    try:
        check_output(Path(out), resume, force)
    except NothingToResume as exc:  # `make demo` run twice: done, not an error...
        try:  # ...if the table is this configuration's (else a BuildError naming what differs)
            check_output(Path(out), resume, force, configuration().describe())
        except NothingToResume:
            pass
        click.echo(str(exc))
        return

    from tablegen.table.build import build

    summary = build(configuration(), out, fmt_name=fmt_name,
                    workers=workers or os.cpu_count() or 1, scheduler=scheduler, resume=resume,
                    force=force, progress=not no_progress, log=click.echo)
    click.echo(summary.text())
