"""The table layout (docs/FORMAT.md), in one place: names, dimensions, units, version, checks.

`tablegen.table.writer` writes with these names and `lookup.table` reads with them; nothing else
should spell an array name or a unit. Everything is SI (m, rad, N, Pa, 1/m).

Storage: a zarr v3 group (default) or an HDF5 file with the same hierarchy. The root attributes
are JSON values: zarr stores them as such, an HDF5 table as native HDF5 attributes and groups
(`lookup.hdf5_attrs`, readable without a JSON parser); both read back identically. Every array
carries the attributes `units`, `long_name` and its dimension names (zarr v3 array metadata
`dimension_names`; HDF5 attribute `dimension_names` and dimension scales).

Integrity: the root attribute `manifest` maps every array path to its shape, dtype and the
SHA-256 of its little-endian C-order bytes (`array_sha256`). zarr reads a lost chunk back as the
fill value without complaint, so the manifest is what makes a lost or altered chunk detectable.
The root attribute `complete` is written last, after the manifest.

The root attributes are in the check too: `attributes_sha256` is the SHA-256 of the canonical
JSON of every other root attribute but `complete` (`attributes_sha256`, the manifest included),
so an edited shear modulus, creep scale, gauge or profile hash is refused at open like an
altered chunk; `build_identity` is the SHA-256 of the configuration attributes
(`IDENTITY_ATTRS`, `config_identity`), checked at open as well. Before any data is read, the
declared shape, dtype and chunking of every array are compared with the manifest and the
format's expectations (`check_declared`): a crafted table cannot make the open allocate more
than its arrays' declared size, nor decode millions of chunks.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

FORMAT_NAME = "wheelrail-table"
#: The one statement of the format version (the writer writes it, `check_root_attrs` refuses
#: any other). 2: the kalker/ group (c_ij over ln(a/b)) the forces read; 3: pose/margin and
#: continued slots, native HDF5 attributes and dimension scales, zarr consolidated metadata,
#: creep/component labels; 4: the sheared pose axis ty_eff = ty + pose_shear * roll; 5: the
#: continued values next to a fold hold the fields' linear part (the fold weights' input); 6: the
#: creep table's spin weight (a/b)^q above a/b = 1, root attribute creep_spin_exponent; 7: the
#: creep map's magnitude exponent and s power, and the split of the s axis (root attributes
#: creep_magnitude_exponent, creep_s_power, creep_s_split); 8: the s axis's warp about its split
#: (root attribute creep_s_warp).
FORMAT_VERSION = 9

#: Root attributes every complete table holds (docs/FORMAT.md §Root attributes).
REQUIRED_ATTRS: tuple[str, ...] = (
    "format",
    "format_version",
    "tablegen_version",
    "created",
    "wheel",
    "rail",
    "wheel_sha256",
    "rail_sha256",
    "placement",
    "material",
    "grids",
    "fastsim",
    "sign_convention",
    "units",
    "creep_scale",
    "creep_spin_exponent",
    "creep_magnitude_exponent",
    "creep_s_power",
    "creep_s_split",
    "creep_s_warp",
    "pose_shear",
    "manifest",
    "build_identity",
    "attributes_sha256",
    "complete",
)

#: The configuration attributes (`tablegen.table.build.BuildConfig.describe`) whose canonical
#: JSON `build_identity` hashes (``grids`` without the ``nslots`` the assembly adds).
IDENTITY_ATTRS: tuple[str, ...] = (
    "wheel", "rail", "wheel_sha256", "rail_sha256", "placement", "material", "grids", "fastsim",
    "max_contacts", "creep_model", "exact",
)
#: Identity attributes newer than the first tables of this version, with the value those
#: tables imply (a FASTSIM creep table, no exact solver): hashed only when they differ from it,
#: so the identities of FASTSIM tables (and their --resume) are those of before.
IDENTITY_DEFAULTS: dict[str, Any] = {"creep_model": "fastsim", "exact": None}
#: The creep models a table's ``creep_model`` may name (the theory that filled creep/F).
CREEP_MODELS: tuple[str, ...] = ("fastsim", "exact")
#: Root attributes outside `attributes_sha256` (the marker written after it, and itself).
UNHASHED_ATTRS: tuple[str, ...] = ("complete", "attributes_sha256")
#: Largest root-attribute document read (bytes): a table's is about 10 kB.
MAX_ATTRS_BYTES = 16 * 2**20
#: Largest node count of a table axis (as tablegen's grids).
MAX_AXIS_NODES = 1_000_000
#: An array cut into more than `MANY_CHUNKS` chunks must hold `MIN_CHUNK_ELEMENTS` per chunk on
#: average (the writer's chunks hold 64 at the very least): a crafted chunking of one element
#: per chunk of a large array would take hours to decode.
MANY_CHUNKS = 4096
MIN_CHUNK_ELEMENTS = 64


class TableError(ValueError):
    """A table that cannot be served: incomplete, foreign, corrupt or malformed."""


class OutsideTableError(ValueError):
    """A query outside the table's axes under the policy ``outside="raise"``."""


@dataclass(frozen=True)
class ArraySpec:
    """Name, dimension names, unit, long name and dtype of one table array; a flag array's
    meanings (CF ``flag_meanings`` of the values 0, 1, ...)."""

    dims: tuple[str, ...]
    units: str
    long_name: str
    dtype: str = "float64"
    flag_meanings: tuple[str, ...] = ()


POSE_DIMS: tuple[str, ...] = ("ty_eff", "roll", "yaw", "slot")

#: Root attribute: the shear k (m/rad) of the pose grid. Its first axis is the effective lateral
#: shift ty_eff = ty + k roll, not ty: rolling the wheelset by roll moves the wheel over the
#: rail by about r0 roll, so the contact jumps and the flange root lie along lines of constant
#: ty + r0 roll, which the sheared grid makes parallel to its roll axis (k = r0; k = 0 is a
#: plain ty axis). The table serves the rectangle `pose_box` inside the parallelogram.
POSE_SHEAR_ATTR = "pose_shear"

#: Coordinates of the pose table (group ``pose``).
POSE_COORDS: dict[str, ArraySpec] = {
    "ty_eff": ArraySpec(("ty_eff",), "m", "effective lateral shift ty + pose_shear * roll "
                        "(ty: lateral shift of the wheelset, +y = to the left)"),
    "roll": ArraySpec(("roll",), "rad", "wheelset roll angle (> 0 lifts the left wheel)"),
    "yaw": ArraySpec(("yaw",), "rad", "wheelset yaw angle (> 0 turns the axle front left)"),
    "slot": ArraySpec(("slot",), "1", "contact slot (one physical contact per slot)", "int64"),
}

#: Float fields of the pose table, shape (ty, roll, yaw, slot). The runtime packs them, in this
#: order, into one array with the fields innermost; kernels address them by `POSE_FIELD_INDEX`.
#: The first `FORCES_NFIELD` are those `lookup.kernels.forces_point` reads (it interpolates
#: only these; it takes c11, c22, c23 from the `KALKER_ARRAYS` at the interpolated a/b).
POSE_FIELDS: dict[str, ArraySpec] = {
    "gap": ArraySpec(POSE_DIMS, "m", "clearance gap - dz: the undeformed separation above the "
                     "pose's first touch minus pose/dz (smooth through contact jumps; the "
                     "runtime subtracts the minimum over the pose's contacts)"),
    "gamma": ArraySpec(POSE_DIMS, "rad", "contact angle (tangent plane in the track y-z plane)"),
    "y_contact": ArraySpec(POSE_DIMS, "m", "contact point, lateral, pair/track frame"),
    "z_contact": ArraySpec(POSE_DIMS, "m", "contact point, vertical, pair/track frame"),
    "x_contact": ArraySpec(POSE_DIMS, "m", "longitudinal offset of the contact from the axle"),
    "a1": ArraySpec(POSE_DIMS, "m/N^(1/3)", "Hertz semi-axis along x per unit load^(1/3)"),
    "b1": ArraySpec(POSE_DIMS, "m/N^(1/3)", "Hertz semi-axis along y per unit load^(1/3)"),
    "k_hertz": ArraySpec(POSE_DIMS, "N/m^1.5", "Hertz stiffness, N = k delta^1.5"),
    "c11": ArraySpec(POSE_DIMS, "1", "Kalker coefficient c11"),
    "c22": ArraySpec(POSE_DIMS, "1", "Kalker coefficient c22"),
    "c23": ArraySpec(POSE_DIMS, "1", "Kalker coefficient c23"),
    "y_wheel": ArraySpec(POSE_DIMS, "m", "contact point, wheel profile coordinate"),
    "y_rail": ArraySpec(POSE_DIMS, "m", "contact point, rail profile coordinate"),
    "r": ArraySpec(POSE_DIMS, "m", "rolling radius"),
    "A": ArraySpec(POSE_DIMS, "1/m", "longitudinal relative curvature A = cos(gamma)/(2 r)"),
    "B": ArraySpec(POSE_DIMS, "1/m", "transverse relative curvature B = (1/Rw + 1/Rr)/2"),
    "R_wheel": ArraySpec(POSE_DIMS, "m", "transverse radius of the wheel, positive convex"),
    "R_rail": ArraySpec(POSE_DIMS, "m", "transverse radius of the rail, positive convex"),
    "a_over_b": ArraySpec(POSE_DIMS, "1", "ellipse ratio a/b"),
    "margin": ArraySpec(POSE_DIMS, "1",
                        "fold margin: signed distance to the contact's fold in grid steps, "
                        ">= 0 where the contact exists"),
}
#: Optional pose fields (stored by some builders, not used by the runtime: Mz comes from the
#: creep table).
OPTIONAL_POSE_FIELDS: dict[str, ArraySpec] = {
    "c33": ArraySpec(POSE_DIMS, "1", "Kalker coefficient c33"),
}
POSE_FIELD_NAMES: tuple[str, ...] = tuple(POSE_FIELDS)
FORCES_NFIELD = 8
POSE_FIELD_INDEX: dict[str, int] = {name: i for i, name in enumerate(POSE_FIELD_NAMES)}

POSE_VALID = ArraySpec(POSE_DIMS, "1", "1 = this slot holds a contact at this pose, 2 = its "
                       "fields continued onto a pose without it (margin < 0)", "uint8",
                       ("no_contact", "contact", "continued"))
VALID_NONE, VALID_CONTACT, VALID_CONTINUED = 0, 1, 2
POSE_DZ = ArraySpec(("ty_eff", "roll", "yaw"), "m",
                    "vertical wheelset centre position at first touch")

CREEP_DIMS: tuple[str, ...] = ("log_ab", "s", "t", "sigma", "component")
CREEP_COORDS: dict[str, ArraySpec] = {
    "log_ab": ArraySpec(("log_ab",), "1", "ln(a/b)"),
    "s": ArraySpec(("s",), "1", "mapped creepage magnitude 1-(c/(M+c))^(1/p), M = |ux|+|uy|+"
                                "|w| r (lookup.similarity)"),
    "t": ArraySpec(("t",), "1", "lateral share of the translational creepage |uy|/(|ux|+|uy|)"),
    "sigma": ArraySpec(("sigma",), "1", "spin share uphi/m (after folding ux, uy >= 0)"),
}
#: Labels of creep/F's last dimension (a coordinate of text: xarray's F.sel(component="fy")).
CREEP_COMPONENTS: tuple[str, ...] = ("fx", "fy", "mz")
CREEP_COMPONENT = ArraySpec(("component",), "1", "component of creep/F: fx = Fx/(mu N), "
                            "fy = Fy/(mu N), mz = Mz/(mu N sqrt(ab))", "str")
CREEP_F = ArraySpec(
    CREEP_DIMS, "1", "normalised creep forces (Fx/(mu N), Fy/(mu N), Mz/(mu N sqrt(ab))) of the "
    "root attribute creep_model"
)
#: Stored quarter domain of the creep table (docs/FORMAT.md §creep).
CREEP_DOMAIN: dict[str, tuple[float, float]] = {
    "s": (0.0, 1.0),
    "t": (0.0, 1.0),
    "sigma": (-1.0, 1.0),
}
CREEP_SCALE_ATTR = "creep_scale"
#: Root attribute: the exponent q of the creep table's spin weight, (a/b)^q above a/b = 1
#: ((a/b)^(1 - q) below, since format version 9; `lookup.similarity.spin_weight`), in
#: [SPIN_EXPONENT_RANGE].
CREEP_SPIN_ATTR = "creep_spin_exponent"
SPIN_EXPONENT_RANGE = (0.0, 2.0)
#: Root attributes of the creep map's magnitude axis (`lookup.similarity`): the exponent qm of
#: the magnitude's spin weight (in [SPIN_EXPONENT_RANGE]), the power p >= 1 of
#: s = 1 - (c/(M + c))^(1/p) (at most S_POWER_MAX), and the s node at which the creep block
#: splits its s axis (0: none; else 2 .. n_s - 3).
CREEP_QM_ATTR = "creep_magnitude_exponent"
CREEP_SPOW_ATTR = "creep_s_power"
CREEP_SPLIT_ATTR = "creep_s_split"
S_POWER_MAX = 4.0
#: Root attribute: the strength beta of the s axis's warp about its split (0: none; in
#: [0, S_WARP_MAX], a monotone coordinate: `lookup.similarity.split_warp`, `warp_ok`).
CREEP_WARP_ATTR = "creep_s_warp"
S_WARP_MAX = 4.0
S_WARP_WIDTH = 0.1
"""Width w of the s axis's warp about its split (`lookup.similarity.split_warp`), in s."""


def warp_ok(sk: float, beta: float) -> bool:
    """The s warp about the split ``sk`` of strength ``beta`` (`lookup.similarity.split_warp`)
    is a valid table coordinate: beta in [0, S_WARP_MAX] (0 also without a split) and its
    slope at least a quarter everywhere (the bump's slope is >= -1/8, its chords' are
    1/(1 + (sk/w)^2) and 1/(1 + ((1 - sk)/w)^2)). Plain Python (`lookup.layout` compiles
    it): the CLI checks a grid without loading numba."""
    if not 0.0 <= beta <= S_WARP_MAX:
        return False
    if beta == 0.0:
        return True
    if not 0.0 < sk < 1.0:
        return False
    chord = max(1.0 / (1.0 + (sk / S_WARP_WIDTH) ** 2),
                1.0 / (1.0 + ((1.0 - sk) / S_WARP_WIDTH) ** 2))
    return 1.0 - beta * (0.125 + chord) >= 0.25

#: Kalker's coefficients as functions of ln(a/b) alone (at the table's Poisson ratio), on a
#: uniform axis (group ``kalker``): the forces take c11, c22, c23 from here by linear
#: interpolation at the contact's a/b, as the creep table is a function of a/b too.
KALKER_COORD = ArraySpec(("log_ab",), "1", "ln(a/b), uniform")
KALKER_ARRAYS: dict[str, ArraySpec] = {
    "c11": ArraySpec(("log_ab",), "1", "Kalker coefficient c11"),
    "c22": ArraySpec(("log_ab",), "1", "Kalker coefficient c22"),
    "c23": ArraySpec(("log_ab",), "1", "Kalker coefficient c23"),
}

WHEELSET_ARRAYS: dict[str, ArraySpec] = {
    "y": ArraySpec(("y",), "m", "lateral wheelset shift"),
    "delta_r": ArraySpec(("y",), "m", "rolling radius difference r_left - r_right"),
    "gamma_left": ArraySpec(("y",), "rad", "contact angle, left wheel"),
    "gamma_right": ArraySpec(("y",), "rad", "contact angle, right wheel"),
    "roll": ArraySpec(("y",), "rad", "wheelset roll angle"),
    "z": ArraySpec(("y",), "m", "vertical wheelset centre position"),
    "amplitude": ArraySpec(("amplitude",), "m", "lateral amplitude"),
    "conicity": ArraySpec(("amplitude",), "1", "equivalent conicity"),
}


def pose_box(ty_eff: tuple[float, float], roll: tuple[float, float],
             shear: float) -> tuple[float, float]:
    """The ty range (m) a sheared pose grid serves: the largest [lo, hi] with ty + shear * roll
    inside ``ty_eff`` = (first, last node) for every roll in ``roll`` = (first, last node).
    With shear 0 it is the ty_eff axis itself."""
    lo_k, hi_k = sorted((shear * roll[0], shear * roll[1]))
    return ty_eff[0] - lo_k, ty_eff[1] - hi_k


def pose_path(name: str) -> str:
    """Array path of a pose-table array (coordinate or field)."""
    return f"pose/{name}"


def creep_path(name: str) -> str:
    """Array path of a creep-table array."""
    return f"creep/{name}"


def kalker_path(name: str) -> str:
    """Array path of a kalker-group array (``log_ab`` or a coefficient)."""
    return f"kalker/{name}"


def wheelset_path(name: str) -> str:
    """Array path of a wheelset-function array."""
    return f"wheelset/{name}"


#: Arrays the runtime needs; a table lacking one is refused.
RUNTIME_ARRAYS: tuple[str, ...] = (
    *(pose_path(n) for n in ("ty_eff", "roll", "yaw", "valid", *POSE_FIELD_NAMES)),
    *(creep_path(n) for n in (*CREEP_COORDS, "F")),
    *(kalker_path(n) for n in ("log_ab", *KALKER_ARRAYS)),
)


def storage_format(path: str | os.PathLike) -> str:
    """'zarr' for a directory holding zarr.json, 'hdf5' for an HDF5 file; TableError otherwise."""
    p = Path(path)
    if p.is_dir():
        if (p / "zarr.json").is_file():
            return "zarr"
        raise TableError(f"{p}: a directory but not a zarr v3 group (no zarr.json)")
    if p.is_file():
        with open(p, "rb") as fh:
            if fh.read(8) == b"\x89HDF\r\n\x1a\n":
                return "hdf5"
        raise TableError(f"{p}: neither a zarr v3 directory nor an HDF5 file")
    if p.exists():
        raise TableError(f"{p}: not a regular file or directory (a device, a socket?), so not a "
                         "table")
    raise TableError(f"{p}: no such table")


def read_root_attrs(path: str | os.PathLike) -> dict[str, Any]:
    """Root attributes of a table (zarr or HDF5) without reading any array."""
    where = str(path)
    if storage_format(path) == "zarr":
        meta = Path(path) / "zarr.json"
        try:
            if meta.stat().st_size > MAX_ATTRS_BYTES:
                raise TableError(f"{meta}: group metadata of {meta.stat().st_size} bytes, more "
                                 f"than a table's ({MAX_ATTRS_BYTES} at most)")
            doc = json.loads(meta.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
            raise TableError(f"{meta}: unreadable group metadata: {exc}") from None
        attrs = doc.get("attributes", {}) if isinstance(doc, dict) else None
        if not isinstance(attrs, dict):
            raise TableError(f"{meta}: group metadata without an attribute mapping")
        return dict(attrs)
    import h5py

    from lookup.hdf5_attrs import read_attrs

    try:
        with h5py.File(path, "r") as fh:
            return read_attrs(fh, where, MAX_ATTRS_BYTES)
    except (OSError, RecursionError, KeyError) as exc:
        raise TableError(f"{where}: unreadable HDF5 file: {exc}") from None


def is_complete(path: str | os.PathLike) -> bool:
    """True if ``path`` holds a table whose completion marker is set (checksums not verified)."""
    try:
        return read_root_attrs(path).get("complete") is True
    except TableError:
        return False


TEXT = "str"


def dtype_name(dtype: Any) -> str:
    """The manifest's name of a dtype: numpy's (float64, uint8, ...), `TEXT` for any text
    array (zarr reads it as numpy's StringDType, h5py as bytes or objects)."""
    dtype = np.dtype(dtype)
    return TEXT if dtype.kind in "TSUO" else dtype.name


def array_sha256(values: np.ndarray) -> str:
    """SHA-256 (hex) of an array's little-endian C-order bytes, independent of the storage (a
    text array: of the canonical JSON of its elements in C order)."""
    arr = np.asarray(values)
    if dtype_name(arr.dtype) == TEXT:
        return hashlib.sha256(canonical_json(
            [v.decode() if isinstance(v, bytes) else str(v) for v in arr.ravel().tolist()]
        )).hexdigest()
    arr = np.ascontiguousarray(arr, dtype=arr.dtype.newbyteorder("<"))
    return hashlib.sha256(arr.tobytes(order="C")).hexdigest()


def manifest_entry(values: np.ndarray) -> dict[str, Any]:
    """Manifest record of one array: shape, dtype name (`dtype_name`), checksum."""
    arr = np.asarray(values)
    return {"shape": list(arr.shape), "dtype": dtype_name(arr.dtype),
            "sha256": array_sha256(arr)}


def canonical_json(value: Any) -> bytes:
    """The canonical JSON bytes of an attribute value (sorted keys, no spaces, ASCII)."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=True).encode()


def attributes_sha256(attrs: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of the canonical JSON of the root attributes but `UNHASHED_ATTRS`."""
    return hashlib.sha256(canonical_json(
        {k: v for k, v in attrs.items() if k not in UNHASHED_ATTRS})).hexdigest()


def config_identity(description: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of a build configuration's description (`IDENTITY_ATTRS`): the
    ``build_identity`` of its table, and what a resumed build must match. An attribute of
    `IDENTITY_DEFAULTS` at its default value is not hashed."""
    d = {k: v for k, v in description.items()
         if not (k in IDENTITY_DEFAULTS and v == IDENTITY_DEFAULTS[k])}
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


def identity_of_attrs(attrs: Mapping[str, Any]) -> str:
    """`config_identity` recomputed from a table's root attributes."""
    d = {k: attrs.get(k, IDENTITY_DEFAULTS.get(k)) for k in IDENTITY_ATTRS}
    if isinstance(d["grids"], Mapping):
        d["grids"] = {k: v for k, v in d["grids"].items() if k != "nslots"}
    return config_identity(d)


_ARRAY_NAME = re.compile(r"[A-Za-z0-9_]{1,64}(/[A-Za-z0-9_]{1,64}){0,3}")


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _check_attr_types(attrs: Mapping[str, Any], where: str) -> None:
    """Refuse root attributes of the wrong JSON type (each named) before anything uses them."""
    kinds = {"wheel": str, "rail": str, "wheel_sha256": str, "rail_sha256": str,
             "tablegen_version": str, "created": str, "sign_convention": str,
             "build_identity": str, "attributes_sha256": str, "placement": Mapping,
             "material": Mapping, "grids": Mapping, "fastsim": Mapping, "units": Mapping,
             "manifest": Mapping}
    if not _number(attrs[POSE_SHEAR_ATTR]):
        raise TableError(f"{where}: root attribute {POSE_SHEAR_ATTR!r} must be a finite number "
                         f"(m/rad), got {str(attrs[POSE_SHEAR_ATTR])[:40]!r}")
    for key, kind in kinds.items():
        if not isinstance(attrs[key], kind):
            what = "a mapping" if kind is Mapping else "text"
            raise TableError(f"{where}: root attribute {key!r} must be {what}, got "
                             f"{type(attrs[key]).__name__}")
    model = attrs.get("creep_model", IDENTITY_DEFAULTS["creep_model"])
    if model not in CREEP_MODELS:
        raise TableError(f"{where}: root attribute 'creep_model' = {str(model)[:40]!r} is not "
                         f"one of {', '.join(CREEP_MODELS)}")
    if model == "exact" and not (isinstance(attrs.get("exact"), Mapping) and all(
            isinstance(attrs["exact"].get(k), int) for k in ("nx", "ny"))):
        raise TableError(f"{where}: an exact table's root attribute 'exact' must be "
                         "{nx: int, ny: int} (its solver grid)")
    for key in ("placement", "material"):
        bad = [k for k, v in attrs[key].items() if not _number(v)]
        if bad:
            raise TableError(f"{where}: root attribute {key!r}: {bad[0]!r} = "
                             f"{attrs[key][bad[0]]!r} is not a finite number")
    for name, entry in attrs["manifest"].items():
        if not _ARRAY_NAME.fullmatch(name):
            raise TableError(f"{where}: manifest entry {name[:80]!r} is not an array path of "
                             "the format (group/name: letters, digits, '_')")
        ok = (isinstance(entry, Mapping) and isinstance(entry.get("shape"), list)
              and all(isinstance(n, int) and not isinstance(n, bool) and n >= 0
                      for n in entry["shape"])
              and isinstance(entry.get("dtype"), str) and isinstance(entry.get("sha256"), str))
        if not ok:
            raise TableError(f"{where}: manifest entry {name!r} is not {{shape: [int...], "
                             f"dtype: str, sha256: str}}: {str(entry)[:120]}")


def check_root_attrs(attrs: Mapping[str, Any], where: str, verify: bool = True) -> None:
    """Refuse a table whose root attributes are not those of a complete table of this version.

    ``where`` names the table (its path) in the message. With ``verify``, the attributes must
    match their checksum (`attributes_sha256`) and the configuration its ``build_identity``.
    """
    version = attrs.get("format_version")
    if attrs.get("format") == json.dumps(FORMAT_NAME):  # HDF5 attributes as JSON text
        raise TableError(
            f"{where}: format_version {version} (an HDF5 table of an older tablegen, its "
            f"attributes JSON text) is not supported by this lookup (it reads format_version "
            f"{FORMAT_VERSION}); rebuild the table (tablegen build ... --force)")
    if attrs.get("format") != FORMAT_NAME:
        raise TableError(
            f"{where}: not a {FORMAT_NAME!r} table (attribute format={attrs.get('format')!r})"
        )
    if version != FORMAT_VERSION:
        raise TableError(
            f"{where}: format_version {version!r} is not supported by this lookup "
            f"(it reads format_version {FORMAT_VERSION}); rebuild the table with a matching "
            "tablegen or use a matching lookup"
        )
    if attrs.get("complete") is not True:
        raise TableError(
            f"{where}: the table is incomplete (no completion marker): an interrupted build? "
            "Finish it with `tablegen build ... --resume`"
        )
    missing = [k for k in REQUIRED_ATTRS if k not in attrs]
    if missing == ["attributes_sha256"]:
        raise TableError(f"{where}: root attribute attributes_sha256 missing: a table of an "
                         "older tablegen, whose metadata is outside the integrity check; "
                         "rebuild it (tablegen build ... --force)")
    if missing:
        raise TableError(f"{where}: root attributes missing: {', '.join(missing)}")
    _check_attr_types(attrs, where)
    if verify and attributes_sha256(attrs) != attrs["attributes_sha256"]:
        raise TableError(f"{where}: the root attributes do not match their checksum "
                         "(attributes_sha256): edited or corrupted metadata; rebuild the table")
    if verify and identity_of_attrs(attrs) != attrs["build_identity"]:
        raise TableError(f"{where}: the configuration attributes do not match build_identity "
                         "(edited metadata); rebuild the table")
    manifest = attrs["manifest"]
    absent = [name for name in RUNTIME_ARRAYS if name not in manifest]
    if absent:
        raise TableError(f"{where}: arrays the runtime needs are not in the manifest: {absent}")
    material = attrs["material"]
    if not isinstance(material, Mapping) or "G" not in material:
        raise TableError(f"{where}: attribute material lacks the shear modulus G")
    if not _number(material["G"]) or not material["G"] > 0:
        raise TableError(f"{where}: material G = {material['G']!r} Pa must be a positive number")
    scale = attrs[CREEP_SCALE_ATTR]
    if not _number(scale) or not scale > 0:
        raise TableError(f"{where}: root attribute {CREEP_SCALE_ATTR}={scale!r} must be > 0")
    lo, hi = SPIN_EXPONENT_RANGE
    for key in (CREEP_SPIN_ATTR, CREEP_QM_ATTR):
        q = attrs[key]
        if not _number(q) or not lo <= q <= hi:
            raise TableError(f"{where}: root attribute {key}={q!r} must be a number in "
                             f"[{lo:g}, {hi:g}]")
    p = attrs[CREEP_SPOW_ATTR]
    if not _number(p) or not 1.0 <= p <= S_POWER_MAX:
        raise TableError(f"{where}: root attribute {CREEP_SPOW_ATTR}={p!r} must be a number in "
                         f"[1, {S_POWER_MAX:g}]")
    j = attrs[CREEP_SPLIT_ATTR]
    if not _number(j) or j != int(j) or j < 0:
        raise TableError(f"{where}: root attribute {CREEP_SPLIT_ATTR}={j!r} must be 0 or a node "
                         "index >= 2")
    beta = attrs[CREEP_WARP_ATTR]
    if not _number(beta) or not 0.0 <= beta <= S_WARP_MAX or (beta > 0 and j == 0):
        raise TableError(f"{where}: root attribute {CREEP_WARP_ATTR}={beta!r} must be a number "
                         f"in [0, {S_WARP_MAX:g}], 0 without an s split")


def check_array(name: str, values: np.ndarray, entry: Mapping[str, Any], where: str) -> None:
    """Refuse an array that does not match its manifest entry (names the array)."""
    arr = np.asarray(values)
    if list(arr.shape) != list(entry["shape"]):
        raise TableError(
            f"{where}: array {name!r} has shape {arr.shape}, manifest says {tuple(entry['shape'])}"
        )
    if dtype_name(arr.dtype) != entry["dtype"]:
        raise TableError(
            f"{where}: array {name!r} has dtype {dtype_name(arr.dtype)}, manifest says "
            f"{entry['dtype']}"
        )
    if array_sha256(arr) != entry["sha256"]:
        raise TableError(
            f"{where}: array {name!r} does not match its manifest checksum "
            "(a lost or corrupted chunk); rebuild the table"
        )


#: Every array of the format by path: its spec (dims, dtype).
ARRAY_SPECS: dict[str, ArraySpec] = {
    **{pose_path(n): s for n, s in POSE_COORDS.items()},
    **{pose_path(n): s for n, s in POSE_FIELDS.items()},
    **{pose_path(n): s for n, s in OPTIONAL_POSE_FIELDS.items()},
    pose_path("valid"): POSE_VALID,
    pose_path("dz"): POSE_DZ,
    **{creep_path(n): s for n, s in CREEP_COORDS.items()},
    creep_path("F"): CREEP_F,
    creep_path("component"): CREEP_COMPONENT,
    kalker_path("log_ab"): KALKER_COORD,
    **{kalker_path(n): s for n, s in KALKER_ARRAYS.items()},
    **{wheelset_path(n): s for n, s in WHEELSET_ARRAYS.items()},
}


@dataclass(frozen=True)
class Declared:
    """What a store declares of an array before any of its data is read."""

    shape: tuple[int, ...]
    dtype: str
    chunks: tuple[int, ...]


def check_declared(declared: Mapping[str, Declared], manifest: Mapping[str, Any], where: str,
                   max_slots: int, available_bytes: int | None = None) -> None:
    """Refuse a table whose declared array metadata is not the format's, before reading data.

    Each array must declare the manifest's shape and dtype, the format's dtype and number of
    dimensions, a chunking of 1 ... shape nodes per dimension holding `MIN_CHUNK_ELEMENTS` on
    average; the axes at most `MAX_AXIS_NODES` nodes, the dimensions named alike the same
    length (the pose fields (ty, roll, yaw, slot) with at most ``max_slots`` slots, creep/F
    its four axes and 3 components); the whole at most ``available_bytes`` / 2 (the open
    holds a packed copy besides). A crafted table is refused in milliseconds, not after hours
    of decoding or an exhausted memory.
    """
    lengths: dict[str, tuple[int, str]] = {}  # dimension name -> (length, array that set it)
    total = 0
    for name in sorted(declared):
        d = declared[name]
        entry = manifest[name]
        if list(d.shape) != list(entry["shape"]) or d.dtype != entry["dtype"]:
            raise TableError(f"{where}: array {name!r} declares shape {d.shape} dtype {d.dtype}, "
                             f"the manifest says {tuple(entry['shape'])} {entry['dtype']}")
        spec = ARRAY_SPECS.get(name)
        if spec is not None:
            if d.dtype != dtype_name(spec.dtype):
                raise TableError(f"{where}: array {name!r} has dtype {d.dtype}, the format's is "
                                 f"{dtype_name(spec.dtype)}")
            if len(d.shape) != len(spec.dims):
                raise TableError(f"{where}: array {name!r} has {len(d.shape)} dimensions, the "
                                 f"format's {spec.dims}")
            for dim, n in zip(spec.dims, d.shape, strict=True):
                if dim == "component":
                    if n != 3:
                        raise TableError(f"{where}: array {name!r} has {n} components, not 3")
                    continue
                limit = max_slots if dim == "slot" else MAX_AXIS_NODES
                least = 0 if name.startswith("wheelset/") else 1  # conicity may be empty
                if not least <= n <= limit:
                    raise TableError(f"{where}: array {name!r}: dimension {dim!r} of {n} nodes "
                                     f"(the format allows {least} to {limit})")
                key = f"{name.split('/')[0]}:{dim}"  # kalker/ has its own log_ab
                seen = lengths.setdefault(key, (n, name))
                if seen[0] != n:
                    raise TableError(f"{where}: array {name!r} has {n} along {dim!r}, "
                                     f"{seen[1]!r} has {seen[0]}")
        try:
            itemsize = np.dtype(d.dtype).itemsize
        except TypeError:
            raise TableError(f"{where}: array {name!r} has an unknown dtype {d.dtype!r}") from None
        size = math.prod(d.shape)
        total += size * itemsize
        if len(d.chunks) != len(d.shape) or any(
                not 1 <= c <= max(n, 1) for c, n in zip(d.chunks, d.shape, strict=False)
                if n > 0):
            raise TableError(f"{where}: array {name!r} declares chunks {d.chunks} for shape "
                             f"{d.shape} (1 to the shape's length per dimension expected)")
        nchunks = math.prod(-(-n // max(c, 1)) for n, c in zip(d.shape, d.chunks, strict=True))
        if nchunks > MANY_CHUNKS and size < nchunks * MIN_CHUNK_ELEMENTS:
            raise TableError(f"{where}: array {name!r} is cut into {nchunks} chunks of "
                             f"{math.prod(d.chunks)} elements: not a table's chunking")
    if available_bytes is not None and 2 * total > available_bytes:
        raise TableError(f"{where}: the arrays declare {total / 2**30:.2f} GiB, this machine "
                         f"has {available_bytes / 2**30:.2f} GiB available: too large to open")


def available_memory() -> int | None:
    """Bytes of memory available (Linux MemAvailable; else free pages), None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, AttributeError):
        return None
