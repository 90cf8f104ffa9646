"""lookup.open_table / Table: integrity refusals, exact multilinear interpolation, masks, policies.

The tables here are synthetic, written with tablegen.table.writer.TableWriter, with analytic
contents: every pose field is a trilinear function of (ty, roll, yaw), the creep table a multilinear
function of (ln a/b, sx, sy, sphi) that has the format's symmetries and the kalker/ c_ij linear
functions of ln(a/b), so trilinear/quadrilinear/linear interpolation must reproduce them exactly
everywhere (not only at nodes).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from lookup import OutsideTableError, TableError, layout, open_table
from lookup import format as fmt
from tablegen.table.output import TableExistsError
from tablegen.table.writer import TableWriter

TY = np.array([-0.01, -0.004, 0.0, 0.003, 0.01])  # non-uniform: bisection path
ROLL = np.array([-0.002, 0.0, 0.002])  # uniform: direct index path
YAW = np.array([-0.01, 0.0, 0.01])
NSLOT = 2
TY_FLANGE = 0.003  # slot 1 holds a contact at the nodes ty >= TY_FLANGE only
TY_FOLD = 0.0012  # ... and between nodes where ty >= TY_FOLD (its fold margin crosses 0 there)
LOG_AB = np.log(np.array([0.25, 0.5, 1.0, 2.0, 4.0]))
CS = np.linspace(0.0, 1.0, 5)
CT = np.linspace(0.0, 1.0, 4)
CSIGMA = np.linspace(-1.0, 1.0, 5)
CREEP_SCALE = 0.8
SPIN_EXPONENT = 0.75
MAGNITUDE_EXPONENT = 1.0  # FASTSIM's creep map (lookup.similarity)
S_POWER = 4.0 / 3.0
S_SPLIT = 2  # the s node at which the creep block splits its s axis
S_WARP = 1.0  # the strength of the s axis's warp about it
_Q = (CS[S_SPLIT] / 0.1) ** 2  # (sk / the warp's width)^2
#: the warp's slope at s = 0 (the bump's slope at -sk less its chord's): the table's s is this
#: times the magnitude axis there
WARP_SLOPE0 = 1.0 + S_WARP * ((1.0 - _Q) / (1.0 + _Q) ** 2 - 1.0 / (1.0 + _Q))
#: the synthetic creep table's slope along its s at s = 0: FASTSIM's no-slip -(4/pi) u,
#: with s = M / (p c) to first order on the magnitude axis, times the warp's slope
CREEP_K = 4.0 / math.pi * CREEP_SCALE * S_POWER / WARP_SLOPE0
KALKER_LOG_AB = np.linspace(LOG_AB[0], LOG_AB[-1], 9)
G = 8.0e10

BASE = {  # (slot 0, slot 1) base values and relative variation of each field
    "gap": ((0.0, 0.0), 0.0),
    "y_wheel": ((0.0, -0.03), 0.1),
    "y_rail": ((-0.01, -0.035), 0.1),
    "y_contact": ((0.75, 0.72), 0.01),
    "z_contact": ((0.0, 0.01), 0.1),
    "x_contact": ((0.0, 0.002), 0.5),
    "gamma": ((0.025, 1.1), 0.2),
    "r": ((0.46, 0.475), 0.01),
    "A": ((1.1, 4.0), 0.05),
    "B": ((3.0, 6.0), 0.2),
    "R_wheel": ((1.0, 0.02), 0.1),
    "R_rail": ((0.3, 0.015), 0.1),
    "a1": ((1.3e-4, 0.6e-4), 0.1),
    "b1": ((1.0e-4, 0.9e-4), 0.1),
    "k_hertz": ((1.0e11, 1.6e11), 0.1),
    "a_over_b": ((1.3, 0.67), 0.1),
    "c11": ((4.5, 4.0), 0.05),
    "c22": ((3.9, 3.5), 0.05),
    "c23": ((1.6, 1.2), 0.05),
}


def trilinear_shape(ty, roll, yaw):
    """A trilinear function of the pose with all product terms, O(1) on the grid."""
    u, v, w = np.asarray(ty) / 0.01, np.asarray(roll) / 0.002, np.asarray(yaw) / 0.01
    return 0.5 * u + 0.3 * v - 0.2 * w + 0.15 * u * v - 0.1 * v * w + 0.05 * u * w + 0.1 * u * v * w


def pose_field(name, slot, ty, roll, yaw):
    """Analytic value of a pose field (slot 1's gap decreases towards the flange)."""
    if name == "gap":
        if slot == 0:
            return np.zeros(np.broadcast(ty, roll, yaw).shape)
        return 2e-5 * (1.5 - np.asarray(ty) / 0.01) + 1e-6 * trilinear_shape(ty, roll, yaw)
    if name == "margin":
        if slot == 0:
            return 1e-3 * (1.0 + 0.1 * trilinear_shape(ty, roll, yaw))
        return 0.01 * (np.broadcast_arrays(ty, roll, yaw)[0] - TY_FOLD)
    (b0, b1), rel = BASE[name]
    base = b0 if slot == 0 else b1
    return base * (1.0 + rel * trilinear_shape(ty, roll, yaw))


def creep_atol(F: np.ndarray) -> float:
    """How far the runtime's creep values may be off the function its nodes sample, where the
    interpolant reproduces it: the int16 fixed point of the packed block
    (`lookup.layout.creep_quantised`) rounds a node by half a quantum (the largest |value| of an
    output, ghost nodes included, over CREEP_QMAX - CREEP_QMARGIN), the Catmull-Rom weights
    (sum of |w| <= 1.25 per axis) carry that to 1.5625 half quanta, and the float32 sums add
    < 1e-6 of the largest value."""
    q = float(np.abs(layout.creep_extended(F)).max()) / (layout.CREEP_QMAX - layout.CREEP_QMARGIN)
    return 1.5625 * 0.5 * q + 1e-6 * q * layout.CREEP_QMAX


def creep_fn(log_ab, s, t, sigma):
    """A multilinear (fx, fy, mz) on the stored creep box (ln a/b, s, t, sigma), all product
    terms present; roughly the linear law fx = -(4/pi) ux, fy = -(4/pi) uy near s = 0 (where
    s = M / (p c) times the warp's slope `WARP_SLOPE0` to first order)."""
    k = CREEP_K
    fx = -k * s * (1.0 - t) + 0.3 * s * t * sigma + 0.02 * log_ab * s * sigma
    fy = -k * s * t + 0.2 * s * sigma - 0.01 * log_ab * t * sigma
    mz = -0.5 * s * sigma + 0.1 * log_ab * s * t + 0.05 * log_ab * sigma
    return fx, fy, mz


def kalker_fn(log_ab):
    """Analytic (c11, c22, c23) of the kalker/ group: linear in ln(a/b), Kalker-like values."""
    lab = np.asarray(log_ab)
    return 4.2 + 0.3 * lab, 3.7 + 0.5 * lab, 1.4 + 0.4 * lab


def fold(ux, uy, uphi, ab):
    """Test oracle for the creep coordinates (docs/FORMAT.md), written with numpy:
    returns (s, t, sigma, sign_x, sign_y)."""
    sx = np.where(ux < 0, -1.0, 1.0)
    ux, uy, uphi = ux * sx, uy * sx, uphi * sx
    sy = np.where(uy < 0, -1.0, 1.0)
    # the spin weighted by (a/b)^q above a/b = 1, (a/b)^(1 - q) below (format version 9); the
    # magnitude's by (a/b)^qm above, sqrt(a/b) below
    uy, uphi = uy * sy, uphi * sy * ab ** np.where(ab > 1, SPIN_EXPONENT, 1.0 - SPIN_EXPONENT)
    m = ux + uy + np.abs(uphi)
    M = ux + uy + np.abs(uphi) * ab ** np.where(ab > 1, MAGNITUDE_EXPONENT - SPIN_EXPONENT,
                                                SPIN_EXPONENT - 0.5)
    s = 1.0 - (CREEP_SCALE / (M + CREEP_SCALE)) ** (1.0 / S_POWER)
    sk, w = CS[S_SPLIT], 0.1  # the warp about the split: a bump less its chords
    bump = lambda x: x / (1.0 + (x / w) ** 2)  # noqa: E731
    chord = np.where(s < sk, bump(-sk) * (sk - s) / sk, bump(1.0 - sk) * (s - sk) / (1.0 - sk))
    s = s + S_WARP * (bump(s - sk) - chord)
    return (s, uy / (ux + uy), uphi / m, sx, sx * sy)


def root_attrs():
    return {
        "wheel": "SYNTH-W",
        "rail": "SYNTH-R",
        "wheel_sha256": "0" * 64,
        "rail_sha256": "1" * 64,
        "placement": {"gauge": 1.435, "flange_back": 1.36, "inclination": 0.025, "r0": 0.46,
                      "gauge_depth": 0.014},
        "material": {"E": 2.1e11, "nu": 0.28, "G": G},
        "grids": {"note": "synthetic analytic test table"},
        "fastsim": {"scheme": "none (analytic)", "nx": 0, "ny": 0},
        "sign_convention": "forces of the rail on the wheel (docs/CONVENTIONS.md)",
        "creep_scale": CREEP_SCALE,
        "creep_spin_exponent": SPIN_EXPONENT,
        "creep_magnitude_exponent": MAGNITUDE_EXPONENT,
        "creep_s_power": S_POWER,
        "creep_s_split": S_SPLIT,
        "creep_s_warp": S_WARP,
        "pose_shear": 0.0,
    }


def write_synthetic(path, fmt_name="zarr", finalize=True, pose_override=None, creep=None,
                    kalker_log_ab=KALKER_LOG_AB, shear=0.0):
    """Write the analytic table; returns the path.

    ``pose_override``: {field: f(slot, T, R, Y)} replacing analytic fields; ``creep``:
    (log_ab, s, t, sigma, F) replacing the analytic creep table (without an s split if it has
    fewer than 6 s nodes); ``kalker_log_ab``: the
    kalker/ nodes (c_ij of `kalker_fn` there); ``shear``: the root attribute pose_shear (the
    fields are functions of the grid coordinates (ty_eff, roll, yaw))."""
    pose_override = pose_override or {}
    attrs = {**root_attrs(), "pose_shear": shear}
    if creep is not None and creep[1].size < 6:  # too few s nodes for a split
        attrs["creep_s_split"] = attrs["creep_s_warp"] = 0
    w = TableWriter.create(path, fmt=fmt_name, attrs=attrs)
    T, R, Y = np.meshgrid(TY, ROLL, YAW, indexing="ij")
    dims = fmt.POSE_DIMS
    for name, ax in (("ty_eff", TY), ("roll", ROLL), ("yaw", YAW)):
        spec = fmt.POSE_COORDS[name]
        w.require_array(f"pose/{name}", ax.shape, "f8", ax.shape, spec.dims, spec.units,
                        spec.long_name)
        w.write(f"pose/{name}", (slice(None),), ax)
    w.require_array("pose/slot", (NSLOT,), "i8", (NSLOT,), ("slot",), "1", "slot")
    w.write("pose/slot", (slice(None),), np.arange(NSLOT))
    valid = np.ones(T.shape + (NSLOT,), dtype=np.uint8)
    # slot 1: contacts at ty >= TY_FLANGE, its fields continued onto the cell's lower corners
    valid[..., 1] = np.where(T >= TY_FLANGE, fmt.VALID_CONTACT,
                             np.where(T >= 0.0, fmt.VALID_CONTINUED, fmt.VALID_NONE))
    chunks = (2, 2, 3, NSLOT)
    for name, spec in fmt.POSE_FIELDS.items():
        fn = pose_override.get(name, lambda s, T, R, Y, n=name: pose_field(n, s, T, R, Y))
        vals = np.stack([fn(s, T, R, Y) for s in range(NSLOT)], axis=-1)
        vals[valid == 0] = np.nan
        w.require_array(f"pose/{name}", vals.shape, "f8", chunks, dims, spec.units,
                        spec.long_name)
        w.write(f"pose/{name}", (slice(None),) * 4, vals)
    w.require_array("pose/valid", valid.shape, "u1", chunks, dims, "1", "valid", fill_value=0)
    w.write("pose/valid", (slice(None),) * 4, valid)
    w.require_array("pose/dz", T.shape, "f8", chunks[:3], dims[:3], "m", "dz")
    w.write("pose/dz", (slice(None),) * 3, 1e-3 * trilinear_shape(T, R, Y))
    if creep is None:
        L, S1, S2, S3 = np.meshgrid(LOG_AB, CS, CT, CSIGMA, indexing="ij")
        creep = (LOG_AB, CS, CT, CSIGMA, np.stack(creep_fn(L, S1, S2, S3), axis=-1))
    for name, ax in zip(fmt.CREEP_COORDS, creep[:4], strict=True):
        spec = fmt.CREEP_COORDS[name]
        w.require_array(f"creep/{name}", ax.shape, "f8", ax.shape, spec.dims, spec.units,
                        spec.long_name)
        w.write(f"creep/{name}", (slice(None),), ax)
    F = creep[4]
    w.require_array("creep/F", F.shape, "f8", (1,) + F.shape[1:], fmt.CREEP_DIMS, "1", "F")
    w.write("creep/F", (slice(None),) * 5, F)
    spec = fmt.CREEP_COMPONENT
    w.require_array("creep/component", (3,), spec.dtype, (3,), spec.dims, spec.units,
                    spec.long_name)
    w.write("creep/component", (slice(None),), np.array(fmt.CREEP_COMPONENTS))
    spec = fmt.KALKER_COORD
    w.require_array("kalker/log_ab", kalker_log_ab.shape, "f8", kalker_log_ab.shape, spec.dims,
                    spec.units, spec.long_name)
    w.write("kalker/log_ab", (slice(None),), kalker_log_ab)
    for (name, spec), c in zip(fmt.KALKER_ARRAYS.items(), kalker_fn(kalker_log_ab), strict=True):
        w.require_array(f"kalker/{name}", c.shape, "f8", c.shape, spec.dims, spec.units,
                        spec.long_name)
        w.write(f"kalker/{name}", (slice(None),), c)
    if finalize:
        w.finalize()
    else:
        w.close()
    return Path(path)


@pytest.fixture(scope="module")
def zarr_table(tmp_path_factory):
    return write_synthetic(tmp_path_factory.mktemp("t") / "synth.zarr")


@pytest.fixture(scope="module")
def table(zarr_table):
    return open_table(zarr_table)


def random_poses(rng, n, ty_lo=TY[0], ty_hi=TY[-1]):
    return (rng.uniform(ty_lo, ty_hi, n), rng.uniform(ROLL[0], ROLL[-1], n),
            rng.uniform(YAW[0], YAW[-1], n))


# -- refusals ---------------------------------------------------------------------------------
def test_incomplete_table_is_refused(tmp_path):
    path = write_synthetic(tmp_path / "half.zarr", finalize=False)
    with pytest.raises(TableError, match="incomplete"):
        open_table(path)


def test_foreign_format_version_is_refused(tmp_path):
    path = write_synthetic(tmp_path / "v.zarr")
    meta = path / "zarr.json"
    doc = json.loads(meta.read_text())
    doc["attributes"]["format_version"] = fmt.FORMAT_VERSION + 1
    meta.write_text(json.dumps(doc))
    with pytest.raises(TableError, match=f"format_version {fmt.FORMAT_VERSION + 1}"):
        open_table(path)


def test_nonuniform_kalker_axis_is_refused(tmp_path):
    x = KALKER_LOG_AB.copy()
    x[3] += 0.1 * (x[4] - x[3])
    path = write_synthetic(tmp_path / "k.zarr", kalker_log_ab=x)
    with pytest.raises(TableError, match="kalker/log_ab must be uniform"):
        open_table(path)


def test_deleted_chunk_is_refused_naming_the_array(tmp_path):
    path = write_synthetic(tmp_path / "lost.zarr")
    chunk = path / "pose" / "gamma" / "c" / "1" / "0" / "0" / "0"
    assert chunk.is_file()
    chunk.unlink()  # zarr would read it back as NaN fill without complaint
    with pytest.raises(TableError, match="'pose/gamma'"):
        open_table(path)


def test_altered_chunk_is_refused_naming_the_array(tmp_path):
    path = write_synthetic(tmp_path / "bad.zarr")
    chunk = path / "creep" / "F" / "c" / "2" / "0" / "0" / "0" / "0"
    raw = bytearray(chunk.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    chunk.write_bytes(bytes(raw))
    with pytest.raises(TableError, match="'creep/F'"):
        open_table(path)


def test_altered_hdf5_data_is_refused(tmp_path):
    import h5py

    path = write_synthetic(tmp_path / "bad.h5", "hdf5")
    with h5py.File(path, "r+") as fh:
        fh["pose/r"][0, 0, 0, 0] += 1e-9
    with pytest.raises(TableError, match="'pose/r'"):
        open_table(path)


def test_not_a_table_is_refused(tmp_path):
    (tmp_path / "x.h5").write_bytes(b"not hdf5 at all")
    with pytest.raises(TableError, match="neither"):
        open_table(tmp_path / "x.h5")
    with pytest.raises(TableError, match="no such table"):
        open_table(tmp_path / "missing.zarr")


def test_writer_refuses_to_overwrite_without_force(zarr_table, tmp_path):
    with pytest.raises(TableExistsError, match="a complete table exists"):
        TableWriter.create(zarr_table, attrs=root_attrs())
    half = write_synthetic(tmp_path / "half.zarr", finalize=False)
    with pytest.raises(TableExistsError, match="resume"):
        TableWriter.create(half, attrs=root_attrs())


# -- interpolation ----------------------------------------------------------------------------
def test_nodes_are_reproduced_exactly(table):
    T, R, Y = np.meshgrid(TY, ROLL, YAW, indexing="ij")
    geo = table.geometry(T, R, Y)
    for name in fmt.POSE_FIELD_NAMES:
        for s in range(NSLOT):
            want = pose_field(name, s, T, R, Y)
            want = np.where(geo["valid"][..., s], want, np.nan)
            np.testing.assert_array_equal(geo[name][..., s], want, err_msg=name)
    np.testing.assert_array_equal(geo["valid"][..., 1], T >= TY_FLANGE)


def test_trilinear_fields_are_exact_between_nodes(table):
    rng = np.random.default_rng(1)
    t, r, y = random_poses(rng, 500)
    geo = table.geometry(t, r, y)
    assert geo["valid"][:, 0].all() and not geo["outside"].any()
    for name in fmt.POSE_FIELD_NAMES:
        np.testing.assert_allclose(geo[name][:, 0], pose_field(name, 0, t, r, y),
                                   rtol=1e-13, atol=1e-18, err_msg=name)
    full = t >= TY_FOLD
    np.testing.assert_array_equal(geo["valid"][:, 1], full)
    for name in fmt.POSE_FIELD_NAMES:
        np.testing.assert_allclose(geo[name][full, 1], pose_field(name, 1, t, r, y)[full],
                                   rtol=1e-13, atol=1e-18, err_msg=name)


def test_fold_margin_decides_a_slot_inside_its_cell(table):
    """In the cell [0, TY_FLANGE] slot 1 holds a contact at its upper face only, its fields
    continued onto the lower corners: the slot is valid exactly where its interpolated fold
    margin is >= 0 (ty >= TY_FOLD), there with the trilinear values of all 8 corners, and NaN
    below."""
    rng = np.random.default_rng(2)
    n = 400
    t = rng.uniform(0.0, TY_FLANGE, n)
    _, r, y = random_poses(rng, n)
    geo = table.geometry(t, r, y)
    np.testing.assert_array_equal(geo["valid"][:, 1], t >= TY_FOLD)
    on = geo["valid"][:, 1]
    assert 0 < on.sum() < n
    for name in ("gamma", "a1", "y_contact", "gap", "k_hertz"):
        want = pose_field(name, 1, t, r, y)
        np.testing.assert_allclose(geo[name][on, 1], want[on], rtol=1e-13, err_msg=name)
        assert np.isnan(geo[name][~on, 1]).all()


def test_creep_exact_with_symmetries_over_the_full_domain(table):
    """Folding (odd symmetry, mirror) plus the interpolant (exact for it) reproduces the analytic
    symmetric function at random points of all eight sign octants."""
    rng = np.random.default_rng(3)
    n = 2000
    ab = np.exp(rng.uniform(LOG_AB[0], LOG_AB[-1], n))
    u = rng.standard_normal((3, n)) * rng.choice([0.01, 1.0, 30.0], (3, n))
    fx, fy, mz, flags = table.creep(ab, *u)
    s, t, sigma, sign_x, sign_y = fold(*u, ab)
    want = np.array(creep_fn(np.log(ab), s, t, sigma)) * np.array([sign_x, sign_y, sign_y])
    atol = creep_atol(table.F)
    for got, exp in zip((fx, fy, mz), want, strict=True):
        np.testing.assert_allclose(got, exp, rtol=1e-12, atol=atol)
    assert not flags.any()


def test_creep_full_sliding_limit_and_nodes(table):
    fx, fy, mz, _ = table.creep(1.0, np.inf, 0.0, 0.0)
    assert fx == pytest.approx(creep_fn(0.0, 1.0, 0.0, 0.0)[0], abs=creep_atol(table.F))
    fx2, *_ = table.creep(1.0, -np.inf, 0.0, 0.0)
    assert fx2 == -fx


def test_creep_point_turns_a_nan_creepage_into_nan_forces(table):
    """Inside numba code nothing validates: a NaN reduced creepage reaches the cell search of
    s, t, sigma (no clamp there), which must give NaN forces from cell 0, not a read outside
    the table; the same query with the NaN replaced is finite."""
    from lookup.kernels import creep_point

    pk = table.kernel_args()
    for u in ([math.nan, 0.1, 0.1], [0.1, math.nan, 0.1], [0.1, 0.1, math.nan]):
        fx, fy, mz, outside = creep_point(pk, 1.0, *u)
        assert math.isnan(fx) and math.isnan(fy) and math.isnan(mz) and not outside
    assert all(math.isfinite(v) for v in creep_point(pk, 1.0, 0.1, 0.1, 0.1)[:3])


def test_kalker_is_linear_in_ln_ab_and_clamped_at_its_ends(table):
    """The forces' c_ij (`Table.kalker`): the analytic linear functions of ln(a/b) are
    reproduced everywhere between the nodes; beyond the ends, the end nodes' values."""
    rng = np.random.default_rng(5)
    lab = np.concatenate([KALKER_LOG_AB, rng.uniform(KALKER_LOG_AB[0], KALKER_LOG_AB[-1], 500)])
    got = table.kalker(np.exp(lab))
    for name, want in zip(fmt.KALKER_ARRAYS, kalker_fn(lab), strict=True):
        np.testing.assert_allclose(got[name], want, rtol=1e-13, err_msg=name)
    ends = table.kalker([1e-3, 1e3])
    for name, want in zip(fmt.KALKER_ARRAYS, kalker_fn(KALKER_LOG_AB[[0, -1]]), strict=True):
        np.testing.assert_allclose(ends[name], want, rtol=1e-15, err_msg=name)
    with pytest.raises(ValueError, match="a_over_b must be finite and > 0"):
        table.kalker(0.0)


# -- out of range -----------------------------------------------------------------------------
def test_outside_raise_is_default_and_names_the_axis(table):
    with pytest.raises(OutsideTableError, match=r"ty = 0\.02"):
        table.geometry([0.0, 0.02], 0.0, 0.0)
    with pytest.raises(OutsideTableError, match="a_over_b"):
        table.creep(10.0, 0.1, 0.1, 0.1)


def test_outside_clamp_flags_and_equals_the_edge(table):
    geo = table.geometry([0.02, 0.005], [0.0, 0.01], 0.0, outside="clamp")
    np.testing.assert_array_equal(geo["outside"], [True, True])
    edge = table.geometry([TY[-1], 0.005], [0.0, ROLL[-1]], 0.0)
    for name in fmt.POSE_FIELD_NAMES:
        np.testing.assert_array_equal(geo[name], edge[name])
    inside = table.geometry(0.001, 0.0, 0.0, outside="clamp")
    assert not inside["outside"]
    c = table.creep(10.0, 0.1, 0.1, 0.1, outside="clamp")
    e = table.creep(4.0, 0.1, 0.1, 0.1)
    assert c.outside and c.fx == e.fx and c.mz == e.mz


def test_outside_nan_policy(table):
    geo = table.geometry([0.02, 0.0], 0.0, 0.0, outside="nan")
    np.testing.assert_array_equal(geo["outside"], [True, False])
    assert np.isnan(geo["gamma"][0]).all() and not geo["valid"][0].any()
    assert np.isfinite(geo["gamma"][1, 0])
    c = table.creep([10.0, 1.0], 0.1, 0.1, 0.1, outside="nan")
    assert np.isnan(c.fx[0]) and np.isfinite(c.fx[1])


def test_bad_arguments_give_clear_errors(table):
    with pytest.raises(ValueError, match="outside='wrap'"):
        table.geometry(0.0, 0.0, 0.0, outside="wrap")
    with pytest.raises(ValueError, match="ty must be finite; got nan"):
        table.geometry(np.nan, 0.0, 0.0)
    with pytest.raises(ValueError, match="side='middle'"):
        table.geometry(0.0, 0.0, 0.0, side="middle")
    with pytest.raises(ValueError, match="a_over_b must be finite and > 0"):
        table.creep(-1.0, 0.0, 0.0, 0.0)


def test_right_side_is_the_mirror(table):
    rng = np.random.default_rng(4)
    t, r, y = random_poses(rng, 50)
    left = table.geometry(-t, -r, -y)
    right = table.geometry(t, r, y, side="right")
    np.testing.assert_array_equal(right["gamma"], left["gamma"])
    np.testing.assert_array_equal(right["y_contact"], -left["y_contact"])
    np.testing.assert_array_equal(right["valid"], left["valid"])


# -- formats ----------------------------------------------------------------------------------
def test_hdf5_and_zarr_hold_identical_data(zarr_table, tmp_path):
    h5 = open_table(write_synthetic(tmp_path / "synth.h5", "hdf5"))
    z = open_table(zarr_table)
    assert h5.storage == "hdf5" and z.storage == "zarr"
    np.testing.assert_array_equal(h5.kernel_args(), z.kernel_args())
    assert h5.attrs["manifest"] == z.attrs["manifest"]
    assert h5.attrs["placement"] == z.attrs["placement"]


def test_xarray_sees_named_dimensions(zarr_table):
    xr = pytest.importorskip("xarray")
    ds = xr.open_zarr(zarr_table, group="pose", consolidated=False)
    assert ds["gamma"].dims == fmt.POSE_DIMS
    assert ds["gamma"].attrs["units"] == "rad"
    np.testing.assert_array_equal(ds["ty_eff"].values, TY)
    creep = xr.open_zarr(zarr_table, group="creep", consolidated=False)
    assert creep["F"].dims == fmt.CREEP_DIMS
    kalker = xr.open_zarr(zarr_table, group="kalker", consolidated=False)
    assert kalker["c11"].dims == ("log_ab",)


def test_info_summarises_the_table(table):
    text = table.info()
    assert "SYNTH-W" in text and "SYNTH-R" in text
    assert f"{TY.size:>4} nodes" in text and "creep_scale c = 0.8" in text


def test_gaps_are_exact_where_the_lowest_contact_changes_inside_a_cell(tmp_path):
    """The nodes hold clearances (gap - dz), the runtime subtracts their minimum over the
    served slots: two contacts whose clearances are linear in ty swap the lowest one at
    ty = 6.5 mm, inside the cell [3, 10] mm, and every gap comes out exact (0 for the lowest).
    Interpolating the min-relative gaps themselves (kinked at the swap) errs by 3.5 um there."""
    a = 1e-3  # m of clearance per m of ty
    clear = {"gap": lambda s, T, R, Y: a * T if s == 0 else a * (0.013 - T)}
    table = open_table(write_synthetic(tmp_path / "t.zarr", pose_override=clear))
    ty = np.linspace(0.0031, 0.0099, 69)
    geo = table.geometry(ty, 0.0005, -0.003)
    assert geo["valid"].all()
    c0, c1 = a * ty, a * (0.013 - ty)
    lowest = np.minimum(c0, c1)
    np.testing.assert_allclose(geo["gap"][:, 0], c0 - lowest, rtol=0, atol=1e-15)
    np.testing.assert_allclose(geo["gap"][:, 1], c1 - lowest, rtol=0, atol=1e-15)
    assert (geo["gap"].min(axis=1) == 0.0).all()
    # what interpolating the min-relative gaps between the nodes 3 and 10 mm would give
    t = (ty - 0.003) / 0.007
    g0 = [a * x - min(a * x, a * (0.013 - x)) for x in (0.003, 0.01)]
    kinked = (1 - t) * g0[0] + t * g0[1]
    assert np.abs(kinked - (c0 - lowest)).max() > 3e-6


def test_a_sheared_grid_serves_its_box_and_clamps_onto_it(tmp_path):
    """pose_shear k: the first axis is ty_eff = ty + k roll. The box served is the largest ty
    range inside the parallelogram (lookup.format.pose_box); a pose outside it is clamped onto
    it (ty first) and flagged, or refused under outside='raise', naming ty."""
    k = 0.5
    table = open_table(write_synthetic(tmp_path / "t.zarr", shear=k))
    lo, hi = TY[0] + k * ROLL[-1], TY[-1] - k * ROLL[-1]  # roll axis symmetric
    assert table.shear == k and np.allclose(table.ty_range, (lo, hi), rtol=0, atol=1e-18)
    # a node of the grid is the pose (ty_eff - k roll, roll, yaw): exact there
    i, j, m = 3, 0, 2
    ty = TY[i] - k * ROLL[j]
    geo = table.geometry(ty, ROLL[j], YAW[m])
    want = pose_field("gamma", 0, TY[i], ROLL[j], YAW[m])
    np.testing.assert_allclose(geo["gamma"][0], want, rtol=1e-14)
    inside = table.geometry(hi, ROLL[j], YAW[m], outside="clamp")
    beyond = table.geometry(hi + 1e-3, ROLL[j], YAW[m], outside="clamp")
    assert beyond["outside"] and not inside["outside"]
    np.testing.assert_array_equal(beyond["gamma"], inside["gamma"])
    with pytest.raises(OutsideTableError, match="ty = .* outside the table's"):
        table.geometry(lo - 1e-4, 0.0, 0.0)


def test_a_clearance_quadratic_in_yaw_is_served_exactly(tmp_path):
    """A yawed flange contact's clearance is nearly quadratic in yaw (-1.6 m/rad^2 on S1002/
    UIC60): the runtime adds the yaw second difference's quadratic to the trilinear value, so
    a quadratic is exact between the nodes, where the trilinear value missed it by q h^2/8
    (25 um here)."""
    q = -2.0  # m/rad^2
    clear = {"gap": lambda s, T, R, Y: q * Y**2 + 3e-4 * R if s == 0 else 1e-4 + 1e-3 * T}
    table = open_table(write_synthetic(tmp_path / "t.zarr", pose_override=clear))
    yaw = np.linspace(-0.0099, 0.0099, 41)
    T, R = 0.005, 0.0007
    geo = table.geometry(T, R, yaw)
    assert geo["valid"].all()
    want = (1e-4 + 1e-3 * T) - (q * yaw**2 + 3e-4 * R)  # slot 1 above slot 0, the lowest
    np.testing.assert_allclose(geo["gap"][:, 1], want, rtol=0, atol=1e-15)
    assert (geo["gap"][:, 0] == 0.0).all()


def test_a_shear_that_leaves_no_ty_to_serve_is_refused(tmp_path):
    """ty_eff spans 20 mm and the roll axis 4 mrad: a shear of 10 m/rad would need 40 mm."""
    with pytest.raises(TableError, match="serves no ty"):
        open_table(write_synthetic(tmp_path / "t.zarr", shear=10.0))
