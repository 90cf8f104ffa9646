"""lookup.cabi from C: examples/c_host/loop.c, compiled with the system compiler and loaded with
ctypes, loops over the cfuncs in plain C; its results equal the Python API bit for bit, and
lookup/lookup.h agrees with the Python constants."""

from __future__ import annotations

import ctypes
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lookup import cabi, layout, open_table
from lookup.format import FORCES_NFIELD, POSE_FIELD_NAMES
from tests.guard import guarded

ROOT = Path(__file__).resolve().parents[1]
LOOP_C = ROOT / "examples" / "c_host" / "loop.c"

_P = ctypes.c_void_p
_I = ctypes.c_int
_L = ctypes.c_long
_D = ctypes.c_double
_W = ctypes.c_longlong  # the table's length in words
_SIGNATURES = {
    "run_creep": [_P, _P, _W, _L, _P, _P, _P, _P, _P, _P],
    "run_geometry": [_P, _P, _W, _L, _P, _P, _P, _I, _I, _P, _P, _P],
    "run_forces": [_P, _P, _W, _L, _P, _P, _P, _P, _P, _P, _P, _P, _I, _I, _I, _P, _P, _P, _P, _P],
}


def _ptr(a: np.ndarray) -> int:
    assert a.flags.c_contiguous
    return a.ctypes.data


@pytest.fixture(scope="module")
def lib(tmp_path_factory) -> ctypes.CDLL:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.fail("no C compiler on PATH (cc or gcc): this test needs one to build "
                    "examples/c_host/loop.c")
    so = tmp_path_factory.mktemp("c_host") / "libloop.so"
    cmd = [cc, "-O2", "-shared", "-fPIC", "-std=c99", "-Wall", "-Wextra", "-Werror",
           f"-I{ROOT}", str(LOOP_C), "-o", str(so)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, f"{' '.join(cmd)} failed:\n{res.stdout}{res.stderr}"
    lib = ctypes.CDLL(str(so))
    for name, argtypes in _SIGNATURES.items():
        fn = getattr(lib, name)
        fn.argtypes = argtypes
        fn.restype = _L
    return lib


@pytest.fixture(scope="module")
def table(quick_table):
    return open_table(quick_table)


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def assert_same_bits(c: np.ndarray, py: np.ndarray, what: str) -> None:
    """Equal as float64 bit patterns (so also the sign of zeros and the NaNs)."""
    assert c.shape == py.shape, what
    diff = _bits(c) != _bits(py)
    assert not diff.any(), (f"{what}: {np.count_nonzero(diff)} of {diff.size} differ, "
                            f"e.g. C {c[diff][:3]} Python {py[diff][:3]}")


def _signed_log(rng, n: int, lo: float, hi: float) -> np.ndarray:
    return rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(lo, hi, n)


def _creep_queries(table, n: int, seed: int) -> tuple[np.ndarray, ...]:
    """a/b over the table's range and 0.5 beyond it in ln; reduced creepages from 1e-4 (linear)
    to 1e4 (full sliding), both signs, with zeros and infinities mixed in."""
    rng = np.random.default_rng(seed)
    ab = np.exp(rng.uniform(table.log_ab[0] - 0.5, table.log_ab[-1] + 0.5, n))
    u = []
    for _ in range(3):
        v = _signed_log(rng, n, -4.0, 4.0)
        v[rng.random(n) < 0.1] = 0.0
        v[rng.random(n) < 0.03] = np.inf
        v[rng.random(n) < 0.03] = -np.inf
        u.append(v)
    return ab, *u


def _poses(table, n: int, right: bool, seed: int) -> tuple[np.ndarray, ...]:
    """Poses over the table's axes and 8 % of their span beyond (mirrored for the right
    wheel, which reads the table at -ty, -roll, -yaw)."""
    rng = np.random.default_rng(seed)
    sign = -1.0 if right else 1.0
    out = []
    for ax in (table.ty_eff, table.roll, table.yaw):
        span = ax[-1] - ax[0]
        out.append(sign * rng.uniform(ax[0] - 0.08 * span, ax[-1] + 0.08 * span, n))
    return tuple(out)


def test_header_file_is_the_generated_header():
    assert cabi.HEADER_PATH.read_text() == cabi.C_HEADER, (
        "lookup/lookup.h differs from lookup.cabi.C_HEADER: run `python -m lookup.cabi`")


def test_header_defines_agree_with_the_python_constants():
    text = cabi.HEADER_PATH.read_text()
    defines = {m[1]: int(m[2]) for m in
               re.finditer(r"^#define (LOOKUP_\w+) \(?(-?\d+)\)?", text, re.M)}
    scalars = {"PACK_VERSION": layout.PACK_VERSION, "HEADER": layout.HEADER,
               "H_VERSION": layout.H_VERSION, "H_NSLOT": layout.H_NSLOT,
               "H_NFIELD": layout.H_NFIELD, "H_LENGTH": layout.H_LENGTH,
               "ERR_LAYOUT": cabi.ERR_LAYOUT, "NFIELD": layout.NFIELD,
               "NFORCE": layout.NFORCE, "NRESULTANT": layout.NRESULTANT,
               "FORCES_NFIELD": FORCES_NFIELD}
    for name, value in scalars.items():
        assert defines.pop(f"LOOKUP_{name}") == value, name
    for prefix, names in (("FIELD", POSE_FIELD_NAMES), ("FORCE", layout.FORCE_FIELDS),
                          ("RES", layout.RESULTANT_FIELDS)):
        cols = {k: v for k, v in defines.items() if k.startswith(f"LOOKUP_{prefix}_")}
        assert cols == {f"LOOKUP_{prefix}_{n.upper()}": i for i, n in enumerate(names)}, prefix
        for k in cols:
            del defines[k]
    assert not defines, f"#defines the test does not check: {sorted(defines)}"
    for fn in ("lookup_creep_fn", "lookup_geometry_fn", "lookup_forces_fn"):
        assert f"typedef int (*{fn})" in text
    assert set(cabi.addresses()) == {"lookup_creep", "lookup_geometry", "lookup_forces"}
    assert all(isinstance(a, int) and a != 0 for a in cabi.addresses().values())


def _run_creep(lib, pk: np.ndarray, ab, ux, uy, uphi):
    n = ab.size
    out = np.full((n, 3), -7.0)
    flags = np.full(n, 9, dtype=np.uint8)
    rc = lib.run_creep(cabi.addresses()["lookup_creep"], _ptr(pk), pk.size, n, _ptr(ab), _ptr(ux),
                       _ptr(uy), _ptr(uphi), _ptr(out), _ptr(flags))
    return rc, out, flags


def test_creep_from_c_equals_the_python_api(lib, table):
    ab, ux, uy, uphi = _creep_queries(table, 600, seed=11)
    rc, out, flags = _run_creep(lib, table.kernel_args(), ab, ux, uy, uphi)
    py = table.creep(ab, ux, uy, uphi, outside="clamp")
    assert rc == np.count_nonzero(py.outside)
    assert 0 < rc < ab.size  # both in range and clamped queries were asked
    np.testing.assert_array_equal(flags.astype(bool), py.outside)
    assert_same_bits(out, np.stack([py.fx, py.fy, py.mz], axis=1), "creep (fx, fy, mz)")
    assert np.isfinite(out).all() and (np.abs(out[:, 0]) > 0.5).any()  # sliding reached


@pytest.mark.parametrize("right", [False, True])
@pytest.mark.parametrize("nan_outside", [False, True])
def test_geometry_from_c_equals_the_python_api(lib, table, right, nan_outside):
    n, nslot = 300, table.nslot
    ty, roll, yaw = _poses(table, n, right, seed=21 + right)
    out = np.full((n, nslot, layout.NFIELD), -7.0)
    valid = np.full((n, nslot), 9, dtype=np.uint8)
    flags = np.full(n, 9, dtype=np.uint8)
    pk = table.kernel_args()
    rc = lib.run_geometry(cabi.addresses()["lookup_geometry"], _ptr(pk), pk.size, n,
                          _ptr(ty), _ptr(roll), _ptr(yaw), int(right), int(nan_outside),
                          _ptr(out), _ptr(valid), _ptr(flags))
    side = "right" if right else "left"
    py = table.geometry(ty, roll, yaw, side=side, outside="nan" if nan_outside else "clamp")
    assert rc == np.count_nonzero(py["outside"]) and 0 < rc < n
    np.testing.assert_array_equal(flags.astype(bool), py["outside"])
    np.testing.assert_array_equal(valid.astype(bool), py["valid"])
    assert valid.any()
    for i, name in enumerate(POSE_FIELD_NAMES):
        assert_same_bits(out[:, :, i], py[name], f"geometry {name}")


@pytest.mark.parametrize("right", [False, True])
@pytest.mark.parametrize("mode", ["N", "approach", "nan"])
def test_forces_from_c_equals_the_python_api(lib, table, right, mode):
    """Random poses (some outside), creepages of every regime, friction (some zero) and loads
    (some zero); by total load, by approach, and with the 'nan' policy (Python also blanks the
    forces of a contact whose a/b left the creep table: applied to the C result here)."""
    n, nslot = 300, table.nslot
    rng = np.random.default_rng(31 + right + 2 * len(mode))
    ty, roll, yaw = _poses(table, n, right, seed=41 + right)
    xi = _signed_log(rng, n * nslot, -6.0, -1.0).reshape(n, nslot)
    eta = _signed_log(rng, n * nslot, -6.0, -1.0).reshape(n, nslot)
    phi = _signed_log(rng, n * nslot, -3.0, 1.0).reshape(n, nslot)
    mu = np.where(rng.random((n, nslot)) < 0.1, 0.0, rng.uniform(0.05, 0.5, (n, nslot)))
    approach = mode == "approach"
    if approach:
        load = rng.uniform(-2e-5, 2e-4, n)
    else:
        load = np.where(rng.random(n) < 0.05, 0.0, rng.uniform(0.0, 1.2e5, n))
    nan_outside = mode == "nan"
    out = np.full((n, nslot, layout.NFORCE), -7.0)
    res = np.full((n, layout.NRESULTANT), -7.0)
    valid = np.full((n, nslot), 9, dtype=np.uint8)
    cflags = np.full((n, nslot), 9, dtype=np.uint8)
    flags = np.full(n, 9, dtype=np.uint8)
    pk = table.kernel_args()
    rc = lib.run_forces(cabi.addresses()["lookup_forces"], _ptr(pk), pk.size, n,
                        _ptr(ty), _ptr(roll), _ptr(yaw), _ptr(xi), _ptr(eta), _ptr(phi),
                        _ptr(mu), _ptr(load), int(approach), int(right), int(nan_outside),
                        _ptr(out), _ptr(res), _ptr(valid), _ptr(cflags), _ptr(flags))
    side = "right" if right else "left"
    kw = {"approach": load} if approach else {"N": load}
    py = table.forces(ty, roll, yaw, xi, eta, phi, mu, side=side,
                      outside="nan" if nan_outside else "clamp", **kw)
    assert rc == np.count_nonzero(py["outside"]) and 0 < rc < n
    np.testing.assert_array_equal(flags.astype(bool), py["outside"])
    np.testing.assert_array_equal(valid.astype(bool), py["valid"])
    np.testing.assert_array_equal(cflags.astype(bool), py["creep_outside"])
    if nan_outside:
        bad = cflags.astype(bool) & valid.astype(bool)
        out[bad, :3] = np.nan
        res[bad.any(axis=1), :3] = np.nan
    for i, name in enumerate(layout.FORCE_FIELDS):
        assert_same_bits(out[:, :, i], py[name], f"forces {name}")
    for i, name in enumerate(layout.RESULTANT_FIELDS):
        assert_same_bits(res[:, i], py[name], f"resultant {name}")
    loaded = valid.astype(bool) & (out[:, :, 3] > 0) & (mu > 0)
    assert loaded.sum() > n // 4 and (out[:, :, 0][loaded] != 0).all()


@pytest.mark.parametrize("word", ["H_VERSION", "H_NFIELD"])
def test_a_foreign_layout_gives_the_error_code_and_leaves_outputs(lib, table, word):
    bad = table.kernel_args().copy()
    bad[getattr(layout, word)] += 1.0
    ab, ux, uy, uphi = (np.ones(4) for _ in range(4))
    rc, out, flags = _run_creep(lib, bad, ab, ux, uy, uphi)
    assert rc == cabi.ERR_LAYOUT == -1
    assert (out == -7.0).all() and (flags == 9).all()
    nslot, z = table.nslot, np.zeros(4)
    geo = np.full((4, nslot, layout.NFIELD), -7.0)
    valid = np.full((4, nslot), 9, dtype=np.uint8)
    rc = lib.run_geometry(cabi.addresses()["lookup_geometry"], _ptr(bad), bad.size, 4, _ptr(z),
                          _ptr(z), _ptr(z), 0, 0, _ptr(geo), _ptr(valid), _ptr(flags))
    assert rc == cabi.ERR_LAYOUT and (geo == -7.0).all() and (valid == 9).all()
    c = np.zeros((4, nslot))
    load = np.full(4, 1e4)
    fout = np.full((4, nslot, layout.NFORCE), -7.0)
    res = np.full((4, layout.NRESULTANT), -7.0)
    rc = lib.run_forces(cabi.addresses()["lookup_forces"], _ptr(bad), bad.size, 4, _ptr(z), _ptr(z),
                        _ptr(z), _ptr(c), _ptr(c), _ptr(c), _ptr(c), _ptr(load), 0,
                        0, 0, _ptr(fout), _ptr(res), _ptr(valid), _ptr(valid), _ptr(flags))
    assert rc == cabi.ERR_LAYOUT and (fout == -7.0).all() and (res == -7.0).all()
    assert (valid == 9).all() and (flags == 9).all()


def test_cabi_imports_no_generator_or_analysis_library():
    code = (
        "import sys, lookup.cabi\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
        "('tablegen', 'matplotlib', 'xarray', 'dask'))\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr


def _hostile(pk: np.ndarray):
    """(name, buffer, words) a host might pass by mistake or by malice (issue 20, item 6)."""
    out = [("no words", pk, 0), ("shorter than the header", pk, layout.HEADER - 1),
           ("header only", pk, layout.HEADER), ("half a table", pk, pk.size // 2),
           ("one word short", pk, pk.size - 1)]
    for name, word, value in (("nslot 60", layout.H_NSLOT, 60.0),
                              ("creep block past the end", layout.H_F, pk[layout.H_LENGTH]),
                              ("pose records past the end", layout.H_A, pk[layout.H_LENGTH]),
                              ("kalker nodes 1e9", layout.H_NK, 1e9),
                              ("roll count 0", layout.H_NROLL, 0.0)):
        b = pk.copy()
        b[word] = value
        out.append((name, b, b.size))
    return out


def test_truncated_or_crafted_buffers_are_refused_before_any_read(lib, table):
    """Every function checks the block against the words the host passes: a short or crafted
    buffer gives LOOKUP_ERR_LAYOUT with the outputs untouched. Each buffer ends at an
    unreadable page (`tests.guard`): a read beyond ``words`` is a segfault, not a pass."""
    pk = table.kernel_args()
    nslot, z = table.nslot, np.zeros(2)
    for name, buf, words in _hostile(pk):
        own = guarded(buf[:words])
        out = np.full((2, 3), -7.0)
        flags = np.full(2, 9, dtype=np.uint8)
        rc = lib.run_creep(cabi.addresses()["lookup_creep"], _ptr(own), words, 2, _ptr(z + 1.0),
                           _ptr(z), _ptr(z), _ptr(z), _ptr(out), _ptr(flags))
        creep_refused = not name.startswith(("nslot", "pose", "kalker", "roll"))
        if creep_refused:
            assert rc == cabi.ERR_LAYOUT and (out == -7.0).all(), name
        else:  # a defect outside the creep part: the creep lookup reads none of it
            assert rc == 0 and np.isfinite(out).all(), name
        geo = np.full((2, nslot, layout.NFIELD), -7.0)
        valid = np.full((2, nslot), 9, dtype=np.uint8)
        rc = lib.run_geometry(cabi.addresses()["lookup_geometry"], _ptr(own), words, 2, _ptr(z),
                              _ptr(z), _ptr(z), 0, 0, _ptr(geo), _ptr(valid), _ptr(flags))
        if not name.startswith(("creep", "kalker")):
            assert rc == cabi.ERR_LAYOUT and (geo == -7.0).all() and (valid == 9).all(), name
        c = np.zeros((2, nslot))
        fout = np.full((2, nslot, layout.NFORCE), -7.0)
        res = np.full((2, layout.NRESULTANT), -7.0)
        rc = lib.run_forces(cabi.addresses()["lookup_forces"], _ptr(own), words, 2, _ptr(z),
                            _ptr(z), _ptr(z), _ptr(c), _ptr(c), _ptr(c), _ptr(c), _ptr(z + 1e4),
                            0, 0, 0, _ptr(fout), _ptr(res), _ptr(valid), _ptr(valid),
                            _ptr(flags))
        assert rc == cabi.ERR_LAYOUT and (fout == -7.0).all() and (res == -7.0).all(), name


def test_garbage_axis_values_are_served_from_inside_the_block(lib, table):
    """Axis values are not counts or extents: the per-call check lets them through (a few ns),
    and the kernels clamp every index they compute from them, so a NaN or infinite 1/step
    gives numbers read from inside the buffer (which ends at a PROT_NONE page), not a crash."""
    pk = table.kernel_args()
    nslot = table.nslot
    z = np.zeros(2)
    for word in (layout.H_INVH_TY, layout.H_INVH_ROLL, layout.H_INVH_S, layout.H_KINVH):
        for value in (np.nan, np.inf, 1e300):
            b = pk.copy()
            b[word] = value
            own = guarded(b)
            geo = np.full((2, nslot, layout.NFIELD), -7.0)
            valid = np.full((2, nslot), 9, dtype=np.uint8)
            flags = np.full(2, 9, dtype=np.uint8)
            rc = lib.run_geometry(cabi.addresses()["lookup_geometry"], _ptr(own), own.size, 2,
                                  _ptr(z + 1e-3), _ptr(z), _ptr(z), 0, 0, _ptr(geo),
                                  _ptr(valid), _ptr(flags))
            assert rc >= 0, (word, value)
            c = np.full((2, nslot), 1e-3)
            fout = np.full((2, nslot, layout.NFORCE), -7.0)
            res = np.full((2, layout.NRESULTANT), -7.0)
            rc = lib.run_forces(cabi.addresses()["lookup_forces"], _ptr(own), own.size, 2,
                                _ptr(z + 1e-3), _ptr(z), _ptr(z), _ptr(c), _ptr(c), _ptr(c),
                                _ptr(c + 0.3), _ptr(z + 1e4), 0, 0, 0, _ptr(fout), _ptr(res),
                                _ptr(valid), _ptr(valid), _ptr(flags))
            assert rc >= 0, (word, value)
