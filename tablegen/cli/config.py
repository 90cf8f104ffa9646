"""The build configuration as a TOML file: `tablegen build --config FILE` reads it, `tablegen
info TABLE --toml` (and `tablegen build ... --print-config`) writes it.

One flat TOML table in the command line's units (mm, mrad, GPa; docs/FORMAT.md lists the keys).
Its keys are the configuration options of `tablegen build` without their dashes (`OPTION_KEYS`),
plus settings the command line keeps at their defaults (`FILE_KEYS`). Options given on the
command line override the file; `--quick` given there replaces the file's grids. Unknown keys,
values of the wrong TOML type and values out of range are refused naming the file and the key.

Reading uses the standard library's ``tomllib``; writing is the small writer `config_toml` of
one flat table of strings and numbers (no dependency), every float written as the shortest
decimal that gives back the table's SI value exactly as the command line computes it, so that
the file rebuilds the same table (the same ``build_identity``).
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, get_args

import click
from click.core import ParameterSource

from tablegen.errors import TablegenError
from tablegen.units import GPA, MM, MRAD

__all__ = ["FILE_KEYS", "OPTION_KEYS", "ConfigFileError", "ConfigCommand", "config_toml",
           "file_settings", "read_config"]


class ConfigFileError(TablegenError, ValueError):
    """A build configuration file that cannot be used (the message names the file and key)."""


#: Keys that are `tablegen build` options (or its WHEEL, RAIL arguments), in its units.
OPTION_KEYS = ("wheel", "rail", "quick", "ty", "roll", "yaw", "shear", "inclination", "gauge",
               "flange-back", "r0", "young", "poisson", "creep-model", "creep-grid",
               "fastsim-nx", "fastsim-ny", "exact-nx", "exact-ny", "max-contacts")

#: Keys without an option: key -> (TOML type, unit, meaning). SI value = value x unit scale.
FILE_KEYS: dict[str, tuple[type, str, str]] = {
    "wheel-sha256": (str, "", "SHA-256 of the wheel profile: a profile of other content is "
                                "refused"),
    "rail-sha256": (str, "", "SHA-256 of the rail profile: a profile of other content is "
                               "refused"),
    "gauge-depth": (float, "mm", "depth of the gauge point below the rail top"),
    "creep-ab-min": (float, "", "smallest a/b of the creep table"),
    "creep-ab-max": (float, "", "largest a/b of the creep table"),
    "creep-scale": (float, "", "c of the creep table's magnitude axis s = 1 - (c/(M + c))^(1/p)"),
    "creep-spin-exponent": (float, "", "q of the creep table's spin weight (a/b)^q above a/b = 1 "
                                       "(0.75; exact: 0.5)"),
    "creep-magnitude-exponent": (float, "", "qm of the spin weight (a/b)^qm of the creep "
                                            "table's magnitude M (1)"),
    "creep-s-power": (float, "", "p of the creep table's magnitude axis (4/3)"),
    "creep-s-split": (float, "", "s at which the creep table splits its s axis (0.4, FASTSIM's "
                                 "spin kink, the exact theory's turn in exact builds; 0: none)"),
    "creep-s-warp": (float, "", "strength of the creep table's s warp about its split (2: "
                                "nodes 3 times denser there; 0: none, exact)"),
    "fastsim-scheme": (str, "", "FASTSIM's scheme: midpoint or kalker"),
    "fastsim-bound": (str, "", "FASTSIM's traction bound: parabolic or elliptic"),
    "fastsim-grid": (str, "", "FASTSIM's elements: adaptive (nx x ny shaped by a/b) or fixed"),
    "wheelset-y-step": (float, "mm", "spacing of the wheelset functions' lateral shifts"),
}

_GRID_KEYS = ("ty", "roll", "yaw", "creep-grid", "creep-ab-min", "creep-ab-max", "creep-scale",
              "creep-spin-exponent", "creep-magnitude-exponent", "creep-s-power", "creep-s-split",
              "creep-s-warp")
"""Keys a --quick given on the command line replaces."""

_SCALE = {"mm": MM, "mrad": MRAD, "GPa": GPA, "": 1.0}


def read_config(path: Path, cli_only: tuple[str, ...] = ()) -> dict[str, Any]:
    """The settings of the TOML file ``path`` by key, TOML types checked (`FILE_KEYS`' types
    here, the options' types by `ConfigCommand`); ConfigFileError naming the file: not TOML,
    a table inside, an unknown key (``cli_only``: options that are not configuration, named
    as such)."""
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigFileError(f"{path}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise ConfigFileError(f"cannot read {path}: {exc.strerror}") from None
    known = OPTION_KEYS + tuple(FILE_KEYS)
    for key, value in data.items():
        if isinstance(value, dict):
            raise ConfigFileError(f"{path}: [{key}]: the file is one flat table of build "
                                  "settings (key = value lines), without [sections]")
        if key in cli_only:
            raise ConfigFileError(f"{path}: {key!r} is not part of the build configuration: "
                                  f"give --{key} on the command line")
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigFileError(f"{path}: unknown key {key!r}{hint}; the keys are the build "
                                  f"options ({', '.join(OPTION_KEYS)}) and "
                                  f"{', '.join(FILE_KEYS)} (docs/FORMAT.md)")
        if key in FILE_KEYS:
            data[key] = _typed(path, key, value, FILE_KEYS[key][0])
    return data


def _typed(path: Path, key: str, value: Any, kind: type) -> Any:
    """``value`` if it has TOML type ``kind`` (float: any number; int: an integer), else
    ConfigFileError; numbers are returned as ``kind``."""
    names = {float: "a number", int: "an integer", str: "a string", bool: "true or false"}
    ok = (isinstance(value, kind) if kind in (str, bool) else
          isinstance(value, int | float) and not isinstance(value, bool)
          and (kind is float or isinstance(value, int)))
    if not ok:
        raise ConfigFileError(f"{path}: {key} = {value!r}: expected {names[kind]}")
    if kind is float and not math.isfinite(value):
        raise ConfigFileError(f"{path}: {key} = {value!r}: expected a finite number")
    return kind(value)


def _kind(param: click.Parameter) -> type:
    if isinstance(param.type, click.types.BoolParamType):
        return bool
    if isinstance(param.type, click.types.IntParamType):
        return int
    if isinstance(param.type, click.types.FloatParamType):
        return float
    return str


class ConfigCommand(click.Command):
    """A click command whose ``--config FILE`` (parameter ``config_file``) supplies every
    option of `OPTION_KEYS` not given on the command line. The options' own types check the
    file's values; ``check(key, value)`` of the command (``config_checks``) parses the text
    values (ranges, ratios, grids). Puts the `FILE_KEYS` settings (validated, in file units)
    and the keys taken from the file into ``ctx.meta["tablegen.config"]``."""

    def __init__(self, *args, config_checks: Mapping[str, Any] | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self.config_checks = dict(config_checks or {})

    def invoke(self, ctx: click.Context):
        path = ctx.params.get("config_file")
        ctx.meta["tablegen.config"] = {"path": path, "settings": {}, "from_file": set()}
        if path is not None:
            self._merge(ctx, Path(path))
        return super().invoke(ctx)

    def _merge(self, ctx: click.Context, path: Path) -> None:
        data = read_config(path, tuple(o.lstrip("-") for p in self.params for o in p.opts
                                       if o.startswith("--") and o[2:] not in OPTION_KEYS))
        given = {p.name for p in self.params
                 if ctx.get_parameter_source(p.name) in (ParameterSource.COMMANDLINE,
                                                         ParameterSource.ENVIRONMENT)}
        if "quick" in given and ctx.params.get("quick"):
            data = {k: v for k, v in data.items() if k not in _GRID_KEYS}
        params = {p.name: p for p in self.params}
        meta = ctx.meta["tablegen.config"]
        for key, value in data.items():
            name = key.replace("-", "_")
            if key in FILE_KEYS:
                meta["settings"][key] = value
                continue
            if name in given:
                continue
            param = params[name]
            value = _typed(path, key, value, _kind(param))
            if key in ("wheel", "rail") and (path.parent / value).is_file():
                value = str(path.parent / value)  # a file beside the TOML file
            try:
                value = param.type.convert(value, param, ctx)
                check = self.config_checks.get(key)
                if check is not None:
                    check(value)
            except (click.BadParameter, TablegenError) as exc:
                msg = exc.message if isinstance(exc, click.ClickException) else str(exc)
                raise ConfigFileError(f"{path}: {key} = {value!r}: {msg}") from None
            ctx.params[name] = value
            meta["from_file"].add(key)
        _check_settings(path, meta["settings"])


def _check_settings(path: Path, s: dict[str, Any]) -> None:
    """Range checks of the `FILE_KEYS` settings (the dataclasses check them again in SI)."""
    from lookup.format import S_POWER_MAX, S_WARP_MAX, SPIN_EXPONENT_RANGE
    from tablegen.mechanics.fastsim import Bound, Grid, Scheme

    q_lo, q_hi = SPIN_EXPONENT_RANGE
    rules = {"gauge-depth": (lambda v: 0 < v < 50, "a depth in mm (0 .. 50)"),
             "creep-ab-min": (lambda v: 0 < v < s.get("creep-ab-max", 30.0),
                              "0 < creep-ab-min < creep-ab-max (default 30)"),
             "creep-ab-max": (lambda v: v > s.get("creep-ab-min", 1 / 30), "above creep-ab-min"),
             "creep-scale": (lambda v: v > 0, "a positive number"),
             "creep-spin-exponent": (lambda v: q_lo <= v <= q_hi,
                                     f"a number in [{q_lo:g}, {q_hi:g}]"),
             "creep-magnitude-exponent": (lambda v: q_lo <= v <= q_hi,
                                          f"a number in [{q_lo:g}, {q_hi:g}]"),
             "creep-s-power": (lambda v: 1 <= v <= S_POWER_MAX,
                               f"a number in [1, {S_POWER_MAX:g}]"),
             "creep-s-split": (lambda v: 0 <= v < 1, "an s in [0, 1)"),
             "creep-s-warp": (lambda v: 0 <= v <= S_WARP_MAX, f"a number in [0, {S_WARP_MAX:g}]"),
             "fastsim-scheme": (lambda v: v in get_args(Scheme), " or ".join(get_args(Scheme))),
             "fastsim-bound": (lambda v: v in get_args(Bound), " or ".join(get_args(Bound))),
             "fastsim-grid": (lambda v: v in get_args(Grid), " or ".join(get_args(Grid))),
             "wheelset-y-step": (lambda v: 0 < v <= 1, "a spacing in mm (0 .. 1)"),
             "wheel-sha256": (_is_sha, "64 hex digits"), "rail-sha256": (_is_sha, "64 hex digits")}
    for key, value in s.items():
        ok, what = rules[key]
        if not ok(value):
            raise ConfigFileError(f"{path}: {key} = {value!r}: expected {what}")


def _is_sha(v: str) -> bool:
    return len(v) == 64 and all(c in "0123456789abcdef" for c in v)


def file_settings(ctx: click.Context) -> dict[str, Any]:
    """The `FILE_KEYS` settings of the command's --config file, in SI (scaled by their
    unit); {} without a file."""
    meta = ctx.meta.get("tablegen.config") or {}
    return {k: v * _SCALE[FILE_KEYS[k][1]] if FILE_KEYS[k][0] is float else v
            for k, v in meta.get("settings", {}).items()}


# --------------------------------------------------------------------------- writing


def _decimal(x: float, scale: float = 1.0) -> str:
    """The shortest decimal ``d`` with ``float(d) * scale == x`` (as the command line turns a
    value in its unit into SI); ConfigFileError if no decimal reproduces ``x`` exactly."""
    for digits in range(1, 18):
        text = repr(float(f"{x / scale:.{digits}g}"))  # 1360.0, not 1.36e+03
        if float(text) * scale == x:
            return text
    v = down = up = x / scale
    for _ in range(4):  # x / scale rounded: a neighbour may give x back
        down, up = math.nextafter(down, -math.inf), math.nextafter(up, math.inf)
        for c in (down, up):
            if c * scale == x:
                return repr(c)
    raise ConfigFileError(f"{x!r} (SI) has no decimal value in units of {scale:g} that the "
                          f"command line turns back into it exactly ({v!r})")


def _float(x: float, scale: float = 1.0) -> str:
    """A TOML float (`_decimal`: repr of a float, with its decimal point or exponent)."""
    return _decimal(float(x), scale)


def _string(text: str) -> str:
    """A TOML basic string."""
    out = []
    for c in str(text):
        if c in '"\\':
            out.append("\\" + c)
        elif ord(c) < 0x20 or ord(c) == 0x7F:
            out.append(f"\\u{ord(c):04x}")
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


def _axis(axis: Mapping[str, Any], scale: float) -> str:
    """MIN:MAX:STEP in the command line's unit (a one-node axis as the single value)."""
    start, stop, step = (float(axis[k]) for k in ("start", "stop", "step"))
    if start == stop and step == 1.0:  # what parse_range makes of a single value
        return _short(_decimal(start, scale))
    return ":".join(_short(_decimal(v, scale)) for v in (start, stop, step))


def _short(text: str) -> str:
    return text.removesuffix(".0")


def _inclination(x: float) -> str:
    if x > 0 and float(round(1 / x)) > 0 and 1.0 / round(1 / x) == x:
        return f"1:{round(1 / x)}"
    return _decimal(x)


def config_toml(description: Mapping[str, Any], title: str = "") -> str:
    """The build configuration ``description`` (`BuildConfig.describe`, or a table's root
    attributes) as the TOML text of `tablegen build --config`; ``title`` starts the header
    comment. Settings of `FILE_KEYS` at their defaults are left out (the creep grid's, those of
    the model's default grid: `EXACT_CREEP` for an exact table)."""
    from lookup.format import identity_of_attrs
    from tablegen.contact.placement import Placement
    from tablegen.table.build import BuildConfig
    from tablegen.table.grid import EXACT_CREEP, CreepGrid

    d = description
    pl, mat, grids = d["placement"], d["material"], d["grids"]
    creep, fs = grids["creep"], d["fastsim"]
    model = str(d.get("creep_model", "fastsim"))
    rows: list[tuple[str, str, str]] = [
        ("wheel", _string(d["wheel"]), ""), ("wheel-sha256", _string(d["wheel_sha256"]), ""),
        ("rail", _string(d["rail"]), ""), ("rail-sha256", _string(d["rail_sha256"]), ""),
        ("ty", _string(_axis(grids["pose"]["ty"], MM)), "mm, MIN:MAX:STEP"),
        ("roll", _string(_axis(grids["pose"]["roll"], MRAD)), "mrad"),
        ("yaw", _string(_axis(grids["pose"]["yaw"], MRAD)), "mrad"),
        ("shear", _float(grids["pose"]["shear"]), "mm/mrad: the grid's ty_eff = ty + shear roll"),
        ("inclination", _string(_inclination(float(pl["inclination"]))), "rail cant"),
        ("gauge", _float(pl["gauge"], MM), "mm"),
        ("flange-back", _float(pl["flange_back"], MM), "mm"),
        ("r0", _float(pl["r0"], MM), "mm"),
        ("young", _float(mat["E"], GPA), "GPa"),
        ("poisson", _float(mat["nu"]), ""),
        ("creep-model", _string(model), "fastsim or exact"),
        ("creep-grid", _string("x".join(str(int(creep[k])) for k in
                                        ("n_ab", "n_s", "n_t", "n_sigma"))),
         "N_AB x N_S x N_T x N_SIGMA"),
        ("fastsim-nx", str(int(fs["nx"])), ""), ("fastsim-ny", str(int(fs["ny"])), ""),
    ]
    if model == "exact":
        rows += [("exact-nx", str(int(d["exact"]["nx"])), ""),
                 ("exact-ny", str(int(d["exact"]["ny"])), "")]
    rows.append(("max-contacts", str(int(d["max_contacts"])), "contact candidates per pose"))
    dp, dc = Placement(), EXACT_CREEP if model == "exact" else CreepGrid()
    dcfg = BuildConfig.__dataclass_fields__
    extra = (("gauge-depth", pl["gauge_depth"], dp.gauge_depth, MM),
             ("creep-ab-min", creep["ab_min"], dc.ab_min, 1.0),
             ("creep-ab-max", creep["ab_max"], dc.ab_max, 1.0),
             ("creep-scale", creep["scale"], dc.scale, 1.0),
             ("creep-spin-exponent", creep["spin_exponent"], dc.spin_exponent, 1.0),
             ("creep-magnitude-exponent", creep["magnitude_exponent"], dc.magnitude_exponent, 1.0),
             ("creep-s-power", creep["s_power"], dc.s_power, 1.0),
             ("creep-s-split", creep["s_split"], dc.s_split, 1.0),
             ("creep-s-warp", creep["s_warp"], dc.s_warp, 1.0),
             ("wheelset-y-step", grids["wheelset_y_step"], dcfg["wheelset_y_step"].default, MM))
    for key, value, default, scale in extra:
        if float(value) != default:
            rows.append((key, _float(value, scale), FILE_KEYS[key][1]))
    for key, field in (("fastsim-scheme", "scheme"), ("fastsim-bound", "bound")):
        if fs.get(field, dcfg[field].default) != dcfg[field].default:
            rows.append((key, _string(fs[field]), ""))
    if fs.get("grid", "fixed") != dcfg["fastsim_grid"].default:  # absent: a fixed-grid table
        rows.append(("fastsim-grid", _string(fs.get("grid", "fixed")), ""))
    ident = identity_of_attrs({**d, "grids": {k: v for k, v in grids.items() if k != "nslots"}})
    head = [f"# {title or 'tablegen build configuration'}",
            "# `tablegen build --config FILE` builds it (options given on the command line "
            "override these values);",
            "# units of the command line: mm, mrad, GPa (docs/FORMAT.md)",
            f"# build_identity {ident}"]
    width = max(len(f"{k} = {v}") for k, v, c in rows if c)
    body = [f"{k} = {v}".ljust(width) + (f"  # {c}" if c else "") for k, v, c in rows]
    return "\n".join(head + [line.rstrip() for line in body]) + "\n"
