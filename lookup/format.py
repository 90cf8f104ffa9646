"""The table layout (docs/FORMAT.md), in one place: names, dimensions, units, version, checks.

`tablegen.table.writer` writes with these names and `lookup.table` reads with them; nothing else
should spell an array name or a unit. Everything is SI (m, rad, N, Pa, 1/m).

Storage: a zarr v3 group (default) or an HDF5 file with the same hierarchy. Root attributes of an
HDF5 table are stored as JSON text (HDF5 attributes cannot hold nested dicts); zarr stores them
natively. Every array carries the attributes `units`, `long_name` and its dimension names
(zarr v3 array metadata `dimension_names`; HDF5 attribute `dimension_names`).

Integrity: the root attribute `manifest` maps every array path to its shape, dtype and the
SHA-256 of its little-endian C-order bytes (`array_sha256`). zarr reads a lost chunk back as the
fill value without complaint, so the manifest is what makes a lost or altered chunk detectable.
The root attribute `complete` is written last, after the manifest.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

FORMAT_NAME = "wheelrail-table"
FORMAT_VERSION = 2  # 2: the kalker/ group (c_ij over ln(a/b)) the forces read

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
    "manifest",
    "complete",
)


class TableError(ValueError):
    """A table that cannot be served: incomplete, foreign, corrupt or malformed."""


class OutsideTableError(ValueError):
    """A query outside the table's axes under the policy ``outside="raise"``."""


@dataclass(frozen=True)
class ArraySpec:
    """Name, dimension names, unit, long name and dtype of one table array."""

    dims: tuple[str, ...]
    units: str
    long_name: str
    dtype: str = "float64"


POSE_DIMS: tuple[str, ...] = ("ty", "roll", "yaw", "slot")

#: Coordinates of the pose table (group ``pose``).
POSE_COORDS: dict[str, ArraySpec] = {
    "ty": ArraySpec(("ty",), "m", "lateral shift of the wheelset (+y = to the left)"),
    "roll": ArraySpec(("roll",), "rad", "wheelset roll angle (> 0 lifts the left wheel)"),
    "yaw": ArraySpec(("yaw",), "rad", "wheelset yaw angle (> 0 turns the axle front left)"),
    "slot": ArraySpec(("slot",), "1", "contact slot (one physical contact per slot)", "int64"),
}

#: Float fields of the pose table, shape (ty, roll, yaw, slot). The runtime packs them, in this
#: order, into one array with the fields innermost; kernels address them by `POSE_FIELD_INDEX`.
#: The first `FORCES_NFIELD` are those `lookup.kernels.forces_point` reads (it interpolates
#: only these; it takes c11, c22, c23 from the `KALKER_ARRAYS` at the interpolated a/b).
POSE_FIELDS: dict[str, ArraySpec] = {
    "gap": ArraySpec(POSE_DIMS, "m", "undeformed separation above the pose's first touch"),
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
}
#: Optional pose fields (stored by some builders, not used by the runtime: Mz comes from the
#: creep table).
OPTIONAL_POSE_FIELDS: dict[str, ArraySpec] = {
    "c33": ArraySpec(POSE_DIMS, "1", "Kalker coefficient c33"),
}
POSE_FIELD_NAMES: tuple[str, ...] = tuple(POSE_FIELDS)
FORCES_NFIELD = 8
POSE_FIELD_INDEX: dict[str, int] = {name: i for i, name in enumerate(POSE_FIELD_NAMES)}

POSE_VALID = ArraySpec(POSE_DIMS, "1", "1 = this slot holds a contact at this pose", "uint8")
POSE_DZ = ArraySpec(("ty", "roll", "yaw"), "m", "vertical wheelset centre position at first touch")

CREEP_DIMS: tuple[str, ...] = ("log_ab", "s", "t", "sigma", "component")
CREEP_COORDS: dict[str, ArraySpec] = {
    "log_ab": ArraySpec(("log_ab",), "1", "ln(a/b)"),
    "s": ArraySpec(("s",), "1", "mapped creepage magnitude m/(m+c), m = |ux|+|uy|+|uphi|"),
    "t": ArraySpec(("t",), "1", "lateral share of the translational creepage |uy|/(|ux|+|uy|)"),
    "sigma": ArraySpec(("sigma",), "1", "spin share uphi/m (after folding ux, uy >= 0)"),
}
CREEP_F = ArraySpec(
    CREEP_DIMS, "1", "normalised FASTSIM forces (Fx/(mu N), Fy/(mu N), Mz/(mu N sqrt(ab)))"
)
#: Stored quarter domain of the creep table (docs/FORMAT.md §creep).
CREEP_DOMAIN: dict[str, tuple[float, float]] = {
    "s": (0.0, 1.0),
    "t": (0.0, 1.0),
    "sigma": (-1.0, 1.0),
}
CREEP_SCALE_ATTR = "creep_scale"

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
    *(pose_path(n) for n in ("ty", "roll", "yaw", "valid", *POSE_FIELD_NAMES)),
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
    raise TableError(f"{p}: no such table")


def decode_hdf5_attrs(raw: Mapping[str, Any], where: str) -> dict[str, Any]:
    """Root attributes of an HDF5 table (stored as JSON text) as Python values."""
    out: dict[str, Any] = {}
    for key, value in raw.items():
        text = value.decode() if isinstance(value, bytes) else value
        try:
            out[key] = json.loads(text)
        except (TypeError, json.JSONDecodeError) as exc:
            raise TableError(f"{where}: root attribute {key!r} is not JSON text: {exc}") from None
    return out


def read_root_attrs(path: str | os.PathLike) -> dict[str, Any]:
    """Root attributes of a table (zarr or HDF5) without reading any array."""
    where = str(path)
    if storage_format(path) == "zarr":
        meta = Path(path) / "zarr.json"
        try:
            doc = json.loads(meta.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise TableError(f"{meta}: unreadable group metadata: {exc}") from None
        return dict(doc.get("attributes", {}))
    import h5py

    try:
        with h5py.File(path, "r") as fh:
            return decode_hdf5_attrs(dict(fh.attrs), where)
    except OSError as exc:
        raise TableError(f"{where}: unreadable HDF5 file: {exc}") from None


def is_complete(path: str | os.PathLike) -> bool:
    """True if ``path`` holds a table whose completion marker is set (checksums not verified)."""
    try:
        return read_root_attrs(path).get("complete") is True
    except TableError:
        return False


def array_sha256(values: np.ndarray) -> str:
    """SHA-256 (hex) of an array's little-endian C-order bytes, independent of the storage."""
    arr = np.asarray(values)
    arr = np.ascontiguousarray(arr, dtype=arr.dtype.newbyteorder("<"))
    return hashlib.sha256(arr.tobytes(order="C")).hexdigest()


def manifest_entry(values: np.ndarray) -> dict[str, Any]:
    """Manifest record of one array: shape, dtype name, checksum."""
    arr = np.asarray(values)
    return {"shape": list(arr.shape), "dtype": arr.dtype.name, "sha256": array_sha256(arr)}


def check_root_attrs(attrs: Mapping[str, Any], where: str) -> None:
    """Refuse a table whose root attributes are not those of a complete table of this version.

    ``where`` names the table (its path) in the message.
    """
    if attrs.get("format") != FORMAT_NAME:
        raise TableError(
            f"{where}: not a {FORMAT_NAME!r} table (attribute format={attrs.get('format')!r})"
        )
    version = attrs.get("format_version")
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
    if missing:
        raise TableError(f"{where}: root attributes missing: {', '.join(missing)}")
    manifest = attrs["manifest"]
    if not isinstance(manifest, Mapping):
        raise TableError(f"{where}: attribute manifest is not a mapping")
    absent = [name for name in RUNTIME_ARRAYS if name not in manifest]
    if absent:
        raise TableError(f"{where}: arrays the runtime needs are not in the manifest: {absent}")
    material = attrs["material"]
    if not isinstance(material, Mapping) or "G" not in material:
        raise TableError(f"{where}: attribute material lacks the shear modulus G")
    scale = attrs[CREEP_SCALE_ATTR]
    if not isinstance(scale, int | float) or not scale > 0:
        raise TableError(f"{where}: root attribute {CREEP_SCALE_ATTR}={scale!r} must be > 0")


def check_array(name: str, values: np.ndarray, entry: Mapping[str, Any], where: str) -> None:
    """Refuse an array that does not match its manifest entry (names the array)."""
    arr = np.asarray(values)
    if list(arr.shape) != list(entry["shape"]):
        raise TableError(
            f"{where}: array {name!r} has shape {arr.shape}, manifest says {tuple(entry['shape'])}"
        )
    if arr.dtype.name != entry["dtype"]:
        raise TableError(
            f"{where}: array {name!r} has dtype {arr.dtype.name}, manifest says {entry['dtype']}"
        )
    if array_sha256(arr) != entry["sha256"]:
        raise TableError(
            f"{where}: array {name!r} does not match its manifest checksum "
            "(a lost or corrupted chunk); rebuild the table"
        )
