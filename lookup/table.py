"""Open a contact table and evaluate it: geometry, normalised creep forces, contact forces.

    table = open_table("tables/S1002_UIC60.zarr")      # zarr or HDF5; verified
    geo = table.geometry(ty, roll, yaw)                 # per slot fields, (..., nslot)
    res = table.forces(ty, roll, yaw, xi, eta, phi, mu=0.3, N=80e3)

Conventions (docs/CONVENTIONS.md): SI throughout; pose of the wheelset (ty > 0 to the left,
roll > 0 lifts the left wheel, yaw > 0 turns the front left); forces of the rail on the wheel in
the contact frame (x rolling direction, z the normal from rail to wheel, y = z x x); linear limit
Fx = -G a b c11 xi, Fy = -G a b c22 eta - G (ab)^1.5 c23 phi.

Left and right wheel (``side=``): the table holds the left pair; ``side="right"`` reads it at
the mirrored pose (-ty, -roll, -yaw). The right contact's frame is right-handed with its normal
(+sin g, cos g) in track (y, z) and lateral axis (cos g, -sin g): creepages eta, phi and results
Fy, Mz are those of the mirrored left pair with the sign changed; gamma is the mirrored
(positive-on-the-tread) value; y_contact is returned in the track frame. Track-frame resultant:
left  (Fy_track, Fz_track) = Fy (cos g, sin g) + N (-sin g, cos g),
right (Fy_track, Fz_track) = Fy (cos g, -sin g) + N (sin g, cos g).

Interpolation: trilinear per slot (its values continued onto the corners of a cell where its
contact does not exist), a slot is valid where its interpolated fold margin is >= 0, or, where
no slot is, the slot of largest margin (two contacts never blended);
creep table Catmull-Rom (cubic) along s and sigma, linear along ln(a/b) and t, with the
symmetries (`lookup.interp`). Both are exact at nodes; the runtime holds the creep forces in
int16 fixed point (a quarter of the bytes of float64: the creep block is 7.4 MiB for the
default grid), so its nodes are the file's values rounded to 1/65534 of each output's largest
|value| (1.5e-5 of mu N for fx, fy: far below the interpolation error); ``Table.F`` holds
those values.

Out of range (``outside=``): "raise" (default, OutsideTableError naming the query and the
range), "clamp" (clamp to the table edge and flag in ``outside``), "nan" (NaN results, flagged).
The pose box is ``ty_range`` x the roll axis x the yaw axis: the pose grid's first axis is the
sheared ty_eff = ty + shear roll (`lookup.format.POSE_SHEAR_ATTR`), a clamped pose the nearest
one of the box.
Load sharing: N_k = k_k (delta - gap_k)^1.5 with a common approach delta, solved for the total
N (``N=``) or with delta given (``approach=``); then a = a1 N_k^(1/3), b = b1 N_k^(1/3),
p0 = 3 N_k/(2 pi a b), reduced creepages (`lookup.similarity`, with Kalker's c_ij of the
table's kalker/ group at a/b: `Table.kalker`), F = mu N_k f,
Mz = mu N_k sqrt(ab) mz. A table is immutable once open; reads are thread-safe.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from lookup import format as fmt
from lookup import layout, pipelines, points
from lookup.format import OutsideTableError, TableError

_POLICIES = ("raise", "clamp", "nan")
_SIDES = ("left", "right")


class CreepResult(NamedTuple):
    """Normalised forces: fx = Fx/(mu N), fy = Fy/(mu N), mz = Mz/(mu N sqrt(ab)); flags."""

    fx: np.ndarray
    fy: np.ndarray
    mz: np.ndarray
    outside: np.ndarray


def _read_zarr(path: Path, names: list[str], check) -> dict[str, np.ndarray]:
    """Read the arrays ``names`` of a zarr table; ``check`` sees their declared metadata
    ({name: `lookup.format.Declared`}) before any data is read."""
    import zarr

    try:
        root = zarr.open_group(str(path), mode="r", use_consolidated=False)
        arrays = {}
        for name in names:
            meta = path.joinpath(*name.split("/"), "zarr.json")
            if meta.is_file() and meta.stat().st_size > fmt.MAX_ATTRS_BYTES:
                raise TableError(f"{path}: array {name!r} has {meta.stat().st_size} bytes of "
                                 f"metadata, more than a table's ({fmt.MAX_ATTRS_BYTES} at most)")
            try:
                arr = root[name]
            except KeyError:
                raise TableError(f"{path}: array {name!r} listed in the manifest is missing"
                                 ) from None
            if not isinstance(arr, zarr.Array):
                raise TableError(f"{path}: {name!r} listed in the manifest is not an array")
            arrays[name] = arr
        check({name: fmt.Declared(tuple(int(n) for n in a.shape), fmt.dtype_name(a.dtype),
                                  tuple(int(c) for c in a.chunks))
               for name, a in arrays.items()})
    except TableError:
        raise
    except Exception as exc:  # malformed array metadata surfaces as an error of any type
        raise TableError(f"{path}: unreadable array metadata: {type(exc).__name__}: {exc}"
                         ) from None
    out = {}
    for name, arr in arrays.items():
        try:
            out[name] = np.asarray(arr[...])
        except Exception as exc:  # a damaged chunk surfaces as a codec error of any type
            raise TableError(
                f"{path}: array {name!r} cannot be read (a corrupted chunk?): "
                f"{type(exc).__name__}: {exc}"
            ) from None
    return out


def _read_hdf5(path: Path, names: list[str], check) -> dict[str, np.ndarray]:
    """As `_read_zarr`, for an HDF5 table."""
    import h5py

    out = {}
    try:
        fh = h5py.File(path, "r")
    except OSError as exc:
        raise TableError(f"{path}: unreadable HDF5 file: {exc}") from None
    with fh:
        arrays = {}
        for name in names:
            obj = fh.get(name)
            if obj is None:
                raise TableError(f"{path}: array {name!r} listed in the manifest is missing")
            if not isinstance(obj, h5py.Dataset):
                raise TableError(f"{path}: {name!r} listed in the manifest is not an array")
            arrays[name] = obj
        try:
            declared = {name: fmt.Declared(tuple(int(n) for n in a.shape), fmt.dtype_name(a.dtype),
                                           tuple(int(c) for c in (a.chunks or a.shape)))
                        for name, a in arrays.items()}
        except (TypeError, ValueError, OSError) as exc:
            raise TableError(f"{path}: unreadable array metadata: {exc}") from None
        check(declared)
        for name, arr in arrays.items():
            try:
                out[name] = np.asarray(arr[...])
            except (OSError, ValueError, TypeError) as exc:
                raise TableError(f"{path}: array {name!r} cannot be read: {exc}") from None
    return out


def _check_axis(name: str, axis: np.ndarray, where: str) -> np.ndarray:
    axis = np.ascontiguousarray(axis, dtype=np.float64)
    if axis.ndim != 1 or axis.size < 1 or not np.all(np.isfinite(axis)):
        raise TableError(f"{where}: axis {name!r} must be a non-empty finite 1-D array")
    if axis.size > 1 and not np.all(np.diff(axis) > 0):
        raise TableError(f"{where}: axis {name!r} is not strictly increasing")
    return axis


def _kalker_arrays(arrays: dict[str, np.ndarray], where: str) -> tuple[np.ndarray, np.ndarray]:
    """The kalker/ group: its uniform ln(a/b) axis and c11, c22, c23 (n, 3), checked."""
    x = _check_axis("kalker/log_ab", arrays[fmt.kalker_path("log_ab")], where)
    if x.size < 2 or layout.inv_step(x) == 0.0:
        raise TableError(f"{where}: kalker/log_ab must be uniform with two nodes at least")
    c = np.stack([np.asarray(arrays[fmt.kalker_path(n)], dtype=np.float64)
                  for n in fmt.KALKER_ARRAYS], axis=-1)
    if c.shape != (x.size, 3):
        raise TableError(f"{where}: kalker coefficients of shape {c.shape[:-1]}, "
                         f"kalker/log_ab has {x.size} nodes")
    if not np.all(np.isfinite(c) & (c > 0)):
        raise TableError(f"{where}: kalker/ holds non-finite or non-positive coefficients")
    return x, c


def open_table(path: str | os.PathLike, verify: bool = True) -> Table:
    """Open and validate a table (zarr directory or HDF5 file).

    Refuses (TableError) an incomplete table, another format or format version, arrays that
    do not match the manifest (shape, dtype, and with ``verify`` the SHA-256 of the data: a
    lost or corrupted chunk), and malformed axes. Loads the arrays the kernels use.
    """
    return Table(path, verify=verify)


class Table:
    """An open contact table (see the module docstring for conventions and policies)."""

    def __init__(self, path: str | os.PathLike, verify: bool = True):
        self.path = Path(path)
        where = str(self.path)
        try:
            self._open(where, verify)
        except TableError:
            raise
        except (TypeError, ValueError, KeyError, IndexError, AttributeError,
                OverflowError) as exc:  # a malformed table the checks above did not foresee
            raise TableError(f"{where}: malformed table ({type(exc).__name__}: {exc})") from None

    def _open(self, where: str, verify: bool) -> None:
        self.storage = fmt.storage_format(self.path)
        attrs = fmt.read_root_attrs(self.path)
        fmt.check_root_attrs(attrs, where, verify=verify)
        self.attrs: dict[str, Any] = attrs
        manifest = attrs["manifest"]
        names = sorted(manifest)
        reader = _read_zarr if self.storage == "zarr" else _read_hdf5

        def check(declared: dict[str, fmt.Declared]) -> None:
            fmt.check_declared(declared, manifest, where, layout.MAX_SLOTS,
                               fmt.available_memory())

        arrays = reader(self.path, names, check)
        for name in names:
            entry = manifest[name]
            if verify:
                fmt.check_array(name, arrays[name], entry, where)
            elif list(arrays[name].shape) != list(entry["shape"]):
                raise TableError(f"{where}: array {name!r} shape differs from the manifest")
        self._build(arrays, where)
        self._wheelset = {
            name.split("/", 1)[1]: arrays[name] for name in names if name.startswith("wheelset/")
        }

    def _build(self, arrays: dict[str, np.ndarray], where: str) -> None:
        p, c = fmt.pose_path, fmt.creep_path
        #: the first pose axis, ty_eff = ty + shear roll (m)
        self.ty_eff = _check_axis("pose/ty_eff", arrays[p("ty_eff")], where)
        self.roll = _check_axis("pose/roll", arrays[p("roll")], where)
        self.yaw = _check_axis("pose/yaw", arrays[p("yaw")], where)
        #: the pose grid's shear (m/rad, root attribute pose_shear)
        self.shear = float(self.attrs[fmt.POSE_SHEAR_ATTR])
        #: (lo, hi): the ty range (m) served at every roll of the roll axis (`lookup.format.
        #: pose_box`); the pose box is ty_range x roll axis x yaw axis (an empty range is
        #: refused by `lookup.layout.pack` below)
        self.ty_range = fmt.pose_box((self.ty_eff[0], self.ty_eff[-1]),
                                     (self.roll[0], self.roll[-1]), self.shear)
        shape3 = (self.ty_eff.size, self.roll.size, self.yaw.size)
        valid = np.ascontiguousarray(arrays[p("valid")], dtype=np.uint8)
        if valid.ndim != 4 or valid.shape[:3] != shape3:
            raise TableError(f"{where}: pose/valid has shape {valid.shape}, axes give {shape3}+")
        for name in fmt.POSE_FIELD_NAMES:
            if arrays[p(name)].shape != valid.shape:
                raise TableError(
                    f"{where}: pose/{name} has shape {arrays[p(name)].shape}, "
                    f"pose/valid {valid.shape}"
                )
        values = np.ascontiguousarray(
            np.stack([arrays[p(n)] for n in fmt.POSE_FIELD_NAMES], axis=-1), dtype=np.float64
        )
        if not np.isin(valid, (fmt.VALID_NONE, fmt.VALID_CONTACT, fmt.VALID_CONTINUED)).all():
            raise TableError(f"{where}: pose/valid holds codes other than 0, 1, 2")
        used = ("gap", "gamma", "a1", "b1", "k_hertz", "margin")
        on = valid != fmt.VALID_NONE
        for name in used:
            v = values[..., fmt.POSE_FIELD_INDEX[name]][on]
            signed = name in ("gap", "gamma", "margin")
            bad = ~np.isfinite(v) if signed else ~(np.isfinite(v) & (v > 0))
            if bad.any():
                raise TableError(
                    f"{where}: pose/{name} holds {np.count_nonzero(bad)} non-finite"
                    f"{'' if signed else ' or non-positive'} values where pose/valid is 1 or 2"
                )
        self.nslot = valid.shape[3]
        self.log_ab = _check_axis("creep/log_ab", arrays[c("log_ab")], where)
        creep_axes = []
        for name in ("s", "t", "sigma"):
            ax = _check_axis(f"creep/{name}", arrays[c(name)], where)
            lo, hi = fmt.CREEP_DOMAIN[name]
            if ax.size < 2 or abs(ax[0] - lo) > 1e-12 or abs(ax[-1] - hi) > 1e-12:
                raise TableError(
                    f"{where}: creep/{name} spans [{ax[0]}, {ax[-1]}], the format requires "
                    f"[{lo}, {hi}]"
                )
            creep_axes.append(ax)
        self.s, self.t, self.sigma = creep_axes
        F = np.ascontiguousarray(arrays[c("F")], dtype=np.float64)
        want = (self.log_ab.size, self.s.size, self.t.size, self.sigma.size, 3)
        if F.shape != want:
            raise TableError(f"{where}: creep/F has shape {F.shape}, axes give {want}")
        if not np.all(np.isfinite(F)):
            raise TableError(f"{where}: creep/F holds non-finite values")
        self.kalker_log_ab, self.kalker_c = _kalker_arrays(arrays, where)
        self.creep_scale = float(self.attrs[fmt.CREEP_SCALE_ATTR])
        #: the exponent q of the creep table's spin weight, (a/b)^q above a/b = 1 ((a/b)^(1 -
        #: q) below; `lookup.similarity.spin_weight`; root attribute ``creep_spin_exponent``)
        self.creep_spin_exponent = float(self.attrs[fmt.CREEP_SPIN_ATTR])
        #: the creep map's magnitude exponent qm and s power p (`lookup.similarity`), and the
        #: s node at which the creep block splits its s axis (0: none)
        self.creep_magnitude_exponent = float(self.attrs[fmt.CREEP_QM_ATTR])
        self.creep_s_power = float(self.attrs[fmt.CREEP_SPOW_ATTR])
        self.creep_s_split = int(self.attrs[fmt.CREEP_SPLIT_ATTR])
        #: the strength of the s axis's warp about the split (0: none; `split_warp`)
        self.creep_s_warp = float(self.attrs[fmt.CREEP_WARP_ATTR])
        #: (c, q, qm, p, sk, beta): the creep map of `lookup.similarity.creep_coordinates`,
        #: sk the s value of the split node (0: none)
        self.creep_map = (self.creep_scale, self.creep_spin_exponent,
                          self.creep_magnitude_exponent, self.creep_s_power,
                          self.creep_s_split / (self.s.size - 1) if self.creep_s_split else 0.0,
                          self.creep_s_warp)
        #: the theory that filled creep/F: "fastsim" or "exact" (Kalker's exact theory, at the
        #: table's material nu; root attribute ``creep_model``, absent in older FASTSIM tables)
        self.creep_model: str = str(self.attrs.get("creep_model",
                                                   fmt.IDENTITY_DEFAULTS["creep_model"]))
        self.G = float(self.attrs["material"]["G"])
        if not self.G > 0:
            raise TableError(f"{where}: material G = {self.G!r} Pa must be positive")
        if self.nslot > layout.MAX_SLOTS:
            raise TableError(f"{where}: {self.nslot} slots, the runtime holds {layout.MAX_SLOTS}")
        try:
            self._pk = layout.pack(self.ty_eff, self.roll, self.yaw, values, valid,
                                   self.log_ab, self.s, self.t, self.sigma, F, self.creep_scale,
                                   self.G, self.kalker_log_ab, self.kalker_c, self.shear,
                                   self.creep_spin_exponent, self.creep_magnitude_exponent,
                                   self.creep_s_power, self.creep_s_split, self.creep_s_warp)
        except ValueError as e:
            raise TableError(f"{where}: {e}") from None
        parts = layout.unpack(self._pk)
        #: (ty_eff, roll, yaw, slot) uint8 pose/valid codes (`lookup.format.VALID_CONTACT`, ...)
        self.pose_codes: np.ndarray = valid
        #: (ty_eff, roll, yaw, slot) bool: the slot holds a contact at the node
        self.pose_valid: np.ndarray = valid == fmt.VALID_CONTACT
        self.F: np.ndarray = parts["F"]  # (ab, s, t, sigma, 3): the node values the block holds
        #: (3,) the largest rounding of a node value of fx, fy (fractions of mu N) and mz (of
        #: mu N sqrt(ab)) in the block (half its int16 quantum, `lookup.layout.creep_quantised`):
        #: how far Table.F may be off the file's F
        self.creep_resolution: np.ndarray = 0.5 * parts["F_scale"]

    @property
    def pose_values(self) -> np.ndarray:
        """The pose fields (ty_eff, roll, yaw, slot, field) in `lookup.format.POSE_FIELD_NAMES`
        order, as packed (a new array from the block's two record blocks on each call)."""
        return layout.unpack(self._pk)["values"]

    # -- plain data for numba ------------------------------------------------------------------
    def kernel_args(self) -> np.ndarray:
        """The table as the one packed float64 array the `lookup.kernels` functions take
        (read-only; layout in `lookup.layout`)."""
        return self._pk

    # -- summary -------------------------------------------------------------------------------
    def info(self) -> str:
        """Human-readable summary in the CLI's units (mm, mrad, GPa, 1:n): profiles,
        placement, material, creep model, FASTSIM, grids and ranges (the table itself is in SI)."""
        a = self.attrs
        pl, mat = dict(a["placement"]), dict(a["material"])

        def rng(name: str, ax: np.ndarray, unit: str, scale: float = 1.0) -> str:
            v = ax * scale
            step = f", step {v[1] - v[0]:.6g}" if ax.size > 1 and np.allclose(
                np.diff(v), v[1] - v[0], rtol=1e-9, atol=0) else ""
            return f"  {name:<7} {ax.size:>4} nodes  [{v[0]:+.6g}, {v[-1]:+.6g}]{step} {unit}"

        incl = float(pl.get("inclination", 0.0))
        nvalid = int(np.count_nonzero(self.pose_valid))
        ncont = int(np.count_nonzero(self.pose_codes == fmt.VALID_CONTINUED))
        lines = [
            f"{self.path} ({self.storage}, {a['format']} v{a['format_version']}, "
            f"tablegen {a['tablegen_version']}, created {a['created']})",
            f"wheel {a['wheel']} (sha256 {str(a['wheel_sha256'])[:12]}...), "
            f"rail {a['rail']} (sha256 {str(a['rail_sha256'])[:12]}...)",
            f"placement gauge {1e3 * pl['gauge']:g} mm (at {1e3 * pl['gauge_depth']:g} mm "
            f"below the running surface), flange back {1e3 * pl['flange_back']:g} mm, "
            f"rail inclination {f'1:{1.0 / incl:.4g}' if incl > 0 else '0'}, "
            f"r0 {1e3 * pl['r0']:g} mm",
            f"material E {1e-9 * mat['E']:g} GPa, nu {mat['nu']:g}, G {1e-9 * mat['G']:.6g} GPa",
            f"creep model {self.creep_model}"
            + "".join(f", {k}={v}" for k, v in dict(a.get("exact") or {}).items())
            + (f" (at nu {mat['nu']:g})" if self.creep_model == "exact" else ""),
            "fastsim " + ", ".join(f"{k}={v}" for k, v in dict(a["fastsim"]).items())
            + (" (not the creep table's model)" if self.creep_model != "fastsim" else ""),
            f"pose grid: {self.nslot} slots, {nvalid} contacts, {ncont} continued (pose, slot) "
            "entries",
            rng("ty_eff", self.ty_eff, "mm", 1e3),
            f"  ty      served [{1e3 * self.ty_range[0]:+.6g}, {1e3 * self.ty_range[1]:+.6g}] mm "
            f"(ty_eff = ty + {self.shear:g} m/rad x roll)",
            rng("roll", self.roll, "mrad", 1e3),
            rng("yaw", self.yaw, "mrad", 1e3),
            f"creep grid (creep_scale c = {self.creep_scale:g}, spin weight (a/b)^"
            f"{self.creep_spin_exponent:g} above a/b = 1, magnitude's (a/b)^"
            f"{self.creep_magnitude_exponent:g}, s power {self.creep_s_power:.6g}, "
            + (f"s split at node {self.creep_s_split}, warp {self.creep_s_warp:g}"
               if self.creep_s_split else "no s split")
            + "):",
            rng("a/b", np.exp(self.log_ab), "-"),
            rng("s", self.s, "-"),
            rng("t", self.t, "-"),
            rng("sigma", self.sigma, "-"),
            "Kalker c11, c22, c23 (of the forces):",
            rng("a/b", np.exp(self.kalker_log_ab), "-"),
        ]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<Table {self.path} ({self.storage}), {self.nslot} slots>"

    def wheelset(self) -> dict[str, np.ndarray]:
        """The rigid wheelset functions (docs/FORMAT.md wheelset/), as stored; may be empty."""
        return {k: v.copy() for k, v in self._wheelset.items()}

    # -- evaluation ----------------------------------------------------------------------------
    def geometry(
        self,
        ty: Any,
        roll: Any,
        yaw: Any,
        side: str = "left",
        outside: str = "raise",
    ) -> dict[str, np.ndarray]:
        """Interpolated per-slot pose fields at poses ``ty`` (m), ``roll``, ``yaw`` (rad).

        Inputs broadcast to a shape S. Returns the fields of `lookup.format.POSE_FIELDS`
        (each S + (nslot,), NaN where the slot holds no contact), ``valid`` (S + (nslot,),
        bool) and ``outside`` (S, bool).
        """
        right = _side(side)
        policy = _policy(outside)
        shape, (t, r, y) = _broadcast_poses(ty, roll, yaw)
        self._check_range(t, r, y, right, policy)
        n = t.size
        out = np.empty((n, self.nslot, layout.NFIELD))
        valid = np.empty((n, self.nslot), dtype=np.bool_)
        flags = np.empty(n, dtype=np.bool_)
        pipelines.geometry_kernel(self._pk, t, r, y, right, policy == "nan", out, valid, flags)
        result = {
            name: out[:, :, i].reshape(shape + (self.nslot,))
            for i, name in enumerate(fmt.POSE_FIELD_NAMES)
        }
        result["valid"] = valid.reshape(shape + (self.nslot,))
        result["outside"] = flags.reshape(shape)
        return result

    def creep(
        self,
        a_over_b: Any,
        ux: Any,
        uy: Any,
        uphi: Any,
        outside: str = "raise",
    ) -> CreepResult:
        """Normalised FASTSIM forces from the creep table (symmetries applied).

        ``a_over_b`` > 0 ellipse ratio, ``ux, uy, uphi`` reduced creepages (unbounded; +-inf is
        full sliding; `lookup.similarity.reduced_creepages`). Returns (fx, fy, mz, outside) with
        fx = Fx/(mu N), fy = Fy/(mu N), mz = Mz/(mu N sqrt(ab)); ``outside`` flags a/b beyond
        the table's ellipse-ratio range.
        """
        policy = _policy(outside)
        arrs = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in
                                     (a_over_b, ux, uy, uphi)))
        shape = arrs[0].shape
        ab, u1, u2, u3 = (np.ascontiguousarray(v).ravel() for v in arrs)
        _require(ab, "a_over_b", lambda v: np.isfinite(v) & (v > 0), "finite and > 0")
        for name, v in (("ux", u1), ("uy", u2), ("uphi", u3)):
            _require(v, name, lambda v: ~np.isnan(v), "not NaN")
        lab = np.log(ab)
        if policy == "raise":
            _raise_outside("a_over_b", ab, np.exp(self.log_ab[0]), np.exp(self.log_ab[-1]), "",
                           (lab < self.log_ab[0]) | (lab > self.log_ab[-1]))
        out = np.empty((ab.size, 3))
        flags = np.empty(ab.size, dtype=np.bool_)
        pipelines.creep_kernel(self._pk, ab, u1, u2, u3, out, flags)
        if policy == "nan":
            out[flags] = np.nan
        cols = (layout.C_FX, layout.C_FY, layout.C_MZ)
        return CreepResult(*(out[:, i].reshape(shape) for i in cols), flags.reshape(shape))

    def kalker(self, a_over_b: Any) -> dict[str, np.ndarray]:
        """Kalker's c11, c22, c23 (-) the forces use at ellipse ratio ``a_over_b`` (> 0): linear
        in ln(a/b) between the table's kalker/ nodes, clamped to their range (which spans the
        creep table's and every contact of the pose table: the forces never leave it).
        Geometry's c_ij are the pose table's, trilinear in the pose; at a pose node the two
        agree to the kalker/ interpolation error."""
        ab = np.asarray(a_over_b, dtype=np.float64)
        _require(ab.ravel(), "a_over_b", lambda v: np.isfinite(v) & (v > 0), "finite and > 0")
        out = np.empty((ab.size, 3))
        points.kalker_kernel(self._pk, np.log(ab).ravel(), out)
        return {name: out[:, i].reshape(ab.shape) for i, name in enumerate(fmt.KALKER_ARRAYS)}

    def forces(
        self,
        ty: Any,
        roll: Any,
        yaw: Any,
        xi: Any,
        eta: Any,
        phi: Any,
        mu: Any,
        N: Any = None,
        approach: Any = None,
        side: str = "left",
        outside: str = "raise",
    ) -> dict[str, np.ndarray]:
        """Contact forces of one wheel at poses (ty, roll, yaw) (m, rad, rad), shape S.

        ``xi, eta`` (-), ``phi`` (1/m): each contact's creepages in its contact frame,
        broadcast to S + (nslot,); ``mu`` (-) friction, broadcast to S + (nslot,). Exactly one
        of ``N`` (total normal load of the wheel, N >= 0, shape S) or ``approach`` (common
        approach delta, m, shape S). Returns per contact (S + (nslot,)): the columns of
        `lookup.layout.FORCE_FIELDS` (Fx, Fy, Mz, N, a, b, p0, gamma, penetration, x/y/z
        positions), ``valid``, ``creep_outside``; per pose (S): `RESULTANT_FIELDS`
        (Fx_track, Fy_track, Fz_track, N_total, approach) and ``outside``.
        """
        right = _side(side)
        policy = _policy(outside)
        if (N is None) == (approach is None):
            raise ValueError("give exactly one of N (total normal load) or approach (m)")
        shape, (t, r, y) = _broadcast_poses(ty, roll, yaw)
        self._check_range(t, r, y, right, policy)
        n = t.size
        cshape = shape + (self.nslot,)
        names = ("xi", "eta", "phi", "mu")
        per_contact = [_broadcast_to(name, v, cshape).reshape(n, self.nslot)
                       for name, v in zip(names, (xi, eta, phi, mu), strict=True)]
        load_in = approach if N is None else N
        load = _broadcast_to("N" if N is not None else "approach", load_in, shape).ravel()
        block = np.concatenate([a.ravel() for a in per_contact] + [load])
        if not (np.isfinite(block).all() and per_contact[3].min(initial=0.0) >= 0
                and (N is None or load.min(initial=0.0) >= 0)):  # one test; details if it fails
            for name, a in zip(names, per_contact, strict=True):
                _require(a, name, np.isfinite, "finite")
            _require(per_contact[3], "mu", lambda v: v >= 0, ">= 0")
            _require(load, "load", np.isfinite, "finite")
            if N is not None:
                _require(load, "N", lambda v: v >= 0, ">= 0")
        out = np.empty((n, self.nslot, layout.NFORCE))
        res = np.empty((n, layout.NRESULTANT))
        valid = np.empty((n, self.nslot), dtype=np.bool_)
        flags = np.empty(n, dtype=np.bool_)
        cflags = np.empty((n, self.nslot), dtype=np.bool_)
        pipelines.forces_kernel(self._pk, t, r, y, *per_contact, load, N is None, right,
                              policy == "nan", out, res, valid, flags, cflags)
        if cflags.any():
            bad = cflags & valid
            if policy == "raise":
                k, s = np.argwhere(bad)[0]
                ratio = out[k, s, layout.O_A] / out[k, s, layout.O_B]
                raise OutsideTableError(
                    f"contact slot {s} of query {k}: a/b = {ratio:.6g} outside the creep "
                    f"table's [{np.exp(self.log_ab[0]):.6g}, {np.exp(self.log_ab[-1]):.6g}] "
                    "(use outside='clamp' or 'nan')"
                )
            if policy == "nan":
                out[bad, layout.O_FX:layout.O_MZ + 1] = np.nan
                res[bad.any(axis=1), layout.R_FX:layout.R_FZ + 1] = np.nan
        result = {
            name: out[:, :, i].reshape(cshape) for i, name in enumerate(layout.FORCE_FIELDS)
        }
        result.update(
            {name: res[:, i].reshape(shape) for i, name in enumerate(layout.RESULTANT_FIELDS)}
        )
        result["valid"] = valid.reshape(cshape)
        result["creep_outside"] = cflags.reshape(cshape)
        result["outside"] = flags.reshape(shape)
        return result

    def _check_range(self, t, r, y, right: bool, policy: str) -> None:
        if policy != "raise":
            return
        sign = -1.0 if right else 1.0
        note = " (right wheel: the table is read at -ty, -roll, -yaw)" if right else ""
        for name, v, (lo, hi), unit in (("ty", t, self.ty_range, "m"),
                                        ("roll", r, (self.roll[0], self.roll[-1]), "rad"),
                                        ("yaw", y, (self.yaw[0], self.yaw[-1]), "rad")):
            m = sign * v
            _raise_outside(name, m, lo, hi, unit + note, (m < lo) | (m > hi))


def _policy(outside: str) -> str:
    if outside not in _POLICIES:
        raise ValueError(f"outside={outside!r}: choose one of {_POLICIES}")
    return outside


def _side(side: str) -> bool:
    if side not in _SIDES:
        raise ValueError(f"side={side!r}: choose one of {_SIDES}")
    return side == "right"


def _require(values: np.ndarray, name: str, ok, what: str) -> None:
    good = ok(values)
    if not np.all(good):
        i = int(np.flatnonzero(~np.asarray(good).ravel())[0])
        raise ValueError(f"{name} must be {what}; got {float(values.ravel()[i])} at flat index {i}")


def _raise_outside(name, values, lo, hi, unit, mask) -> None:
    if np.any(mask):
        i = int(np.flatnonzero(mask.ravel())[0])
        raise OutsideTableError(
            f"{name} = {float(values.ravel()[i]):.6g} (query {i}) outside the table's "
            f"[{float(lo):.6g}, {float(hi):.6g}] {unit}; use outside='clamp' or 'nan' to accept "
            "with flags"
        )


def _broadcast_poses(ty, roll, yaw) -> tuple[tuple[int, ...], tuple[np.ndarray, ...]]:
    if all(isinstance(v, (float, int)) for v in (ty, roll, yaw)):  # one pose: no broadcasting
        flat = tuple(np.array([v], dtype=np.float64) for v in (ty, roll, yaw))
        if not all(math.isfinite(v) for v in (ty, roll, yaw)):
            for name, v in zip(("ty", "roll", "yaw"), flat, strict=True):
                _require(v, name, np.isfinite, "finite")
        return (), flat
    try:
        arrs = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (ty, roll, yaw)))
    except ValueError as exc:
        raise ValueError(f"ty, roll, yaw do not broadcast together: {exc}") from None
    flat = tuple(np.ascontiguousarray(a).ravel() for a in arrs)
    for name, v in zip(("ty", "roll", "yaw"), flat, strict=True):
        _require(v, name, np.isfinite, "finite")
    return arrs[0].shape, flat


def _broadcast_to(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a C-contiguous, writable float64 array of ``shape`` (the kernels only read
    it): a scalar, a broadcast and a full array all give the kernels one numba type, so one
    compilation of the forces pipeline (about a minute), the one a direct `forces_kernel`
    call with the user's own arrays compiles too, not one per mix of inputs (a read-only
    broadcast view of a full array was one more type)."""
    v = np.asarray(value, dtype=np.float64)
    if v.ndim == 0:
        return np.full(shape, v)
    try:
        b = np.broadcast_to(v, shape)
    except ValueError:
        raise ValueError(f"{name} of shape {v.shape} does not broadcast to {shape}") from None
    if v.shape == shape and v.flags.c_contiguous and v.flags.writeable:
        return v
    return np.array(b, order="C")
