"""C ABI of the runtime: the single-query kernels as numba ``cfunc``s a C host calls by pointer.

The packed table (`lookup.layout`, ``Table.kernel_args()``) is one C-contiguous float64 block,
so a host needs only a ``const double *`` to it, its length in words and the three function
addresses:

    import lookup, lookup.cabi
    table = lookup.open_table("tables/S1002_UIC60.zarr")
    pk = table.kernel_args()             # keep `table` (or `pk`) alive while C holds the pointer
    table_ptr = pk.ctypes.data           # const double *
    words = pk.size                      # long long: the block's length in float64 words
    fns = lookup.cabi.addresses()        # {"lookup_creep": address, "lookup_geometry": ...}

The C declarations (typedefs of the three function pointers, the column indices and the error
code) are `C_HEADER`, shipped as ``lookup/lookup.h`` (`HEADER_PATH`; ``python -m lookup.cabi``
rewrites it). The functions wrap `creep_point`, `geometry_point` and `forces_point` of
`lookup.points` and nothing else: units, frames, the right-wheel mirror, interpolation and the
out-of-range rules are theirs (and docs/CONVENTIONS.md). They hold no state and allocate nothing
(work arrays are the caller's), need no GIL and may run on several threads at once; the code
lives as long as this module stays imported. Like the kernels they do not validate inputs:
finite pose and creepages (reduced creepages may be +-inf), ``a_over_b > 0``, ``mu >= 0``,
``load >= 0`` with a total load. Each first checks the block against the length the host
passes (`lookup.layout.creep_ok`, `pose_ok`, `table_ok` for the part it reads: version word,
field count, every count, every part's offset and extent, from header words alone, a few ns)
and returns `ERR_LAYOUT` without touching its outputs, and without reading beyond ``words``,
if they fail: a truncated, crafted or foreign buffer is refused, never read out of bounds.
Axis values are not checked per call (`lookup.layout.layout_error` reports them): the kernels
clamp every index computed from them, so garbage values give garbage numbers from inside the
block.

Cached by numba, keyed on the sources (`lookup.numba_cache.source_key`: numba's own key would
miss a changed kernel); nothing is compiled at import, the first `addresses()` call compiles
for about half a minute. Compiled with numpy's error model (a division by zero gives inf/NaN as
in C: a ``cfunc`` cannot raise, it would print the exception and return an undefined value); on
valid input the results are those of the Python API bit for bit (tests/test_cabi.py).
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path

import numba
import numpy as np
from numba import types

from lookup.format import FORCES_NFIELD, POSE_FIELD_NAMES
from lookup.layout import (
    FORCE_FIELDS,
    H_LENGTH,
    H_NFIELD,
    H_NSLOT,
    H_VERSION,
    HEADER,
    MAX_SLOTS,
    NFIELD,
    NFORCE,
    NRESULTANT,
    PACK_VERSION,
    RESULTANT_FIELDS,
    creep_ok,
    pose_ok,
    table_ok,
)
from lookup.numba_cache import source_key
from lookup.points import creep_point, forces_point, geometry_point

# (and lookup_creep, lookup_geometry, lookup_forces: the cfuncs, compiled on first access)
__all__ = ["C_HEADER", "ERR_LAYOUT", "HEADER_PATH", "addresses", "functions", "write_header"]

#: Return code of every function when ``pk`` (of ``words`` float64 words) is not a sound packed
#: table of this layout (`lookup.layout.layout_error` is not 0).
ERR_LAYOUT = -1
#: The header file shipped with the package (same text as `C_HEADER`).
HEADER_PATH = Path(__file__).with_name("lookup.h")

_dp = types.CPointer(types.float64)
_u8p = types.voidptr  # unsigned char *: viewed as numba booleans (one byte, 0 or 1)
_OPTIONS = dict(cache=True, error_model="numpy")

_d, _i, _n = types.float64, types.intc, types.int64  # double, int, long long (words)
_SIG_CREEP = _i(_dp, _n, _d, _d, _d, _d, _dp)
_SIG_GEOMETRY = _i(_dp, _n, _d, _d, _d, _i, _i, _dp, _u8p)
_SIG_FORCES = _i(_dp, _n, _d, _d, _d, _dp, _dp, _dp, _dp, _d, _i, _i, _i, _dp, _u8p, _dp, _dp,
                 _u8p)


@numba.njit(cache=True, inline="always")
def _table(pk_ptr, words):
    """The ``words`` float64 words behind ``pk_ptr`` as an array (checked by the caller with
    `lookup.layout.creep_ok`, `pose_ok` or `table_ok` before anything else is read)."""
    return numba.carray(pk_ptr, max(words, 0))


def _compile(key: str):
    """Compile (or load from numba's cache) the three cfuncs. numba's cache notices a change
    of this file only, not of the kernels the cfuncs inline; ``key``
    (`lookup.numba_cache.source_key`), a closure constant of each cfunc and so part of numba's
    cache index key, makes a changed kernel recompile them."""

    @numba.cfunc(_SIG_CREEP, **_OPTIONS)
    def lookup_creep(pk_ptr, words, a_over_b, ux, uy, uphi, out_ptr):
        """`lookup.points.creep_point`: ``out3`` = (fx, fy, mz); returns 1 if a/b was
        clamped."""
        key  # noqa: B018 (the cache key)
        pk = _table(pk_ptr, words)
        if not creep_ok(pk, pk.shape[0]):
            return ERR_LAYOUT
        fx, fy, mz, outside = creep_point(pk, a_over_b, ux, uy, uphi)
        out = numba.carray(out_ptr, 3)
        out[0] = fx
        out[1] = fy
        out[2] = mz
        return 1 if outside else 0

    @numba.cfunc(_SIG_GEOMETRY, **_OPTIONS)
    def lookup_geometry(pk_ptr, words, ty, roll, yaw, right, nan_outside, out_ptr, valid_ptr):
        """`lookup.points.geometry_point`: ``out`` (nslot, NFIELD), ``valid`` (nslot); returns
        1 if the pose was clamped."""
        key  # noqa: B018 (the cache key)
        pk = _table(pk_ptr, words)
        if not pose_ok(pk, pk.shape[0]):
            return ERR_LAYOUT
        nslot = int(pk[H_NSLOT])
        out = numba.carray(out_ptr, (nslot, NFIELD))
        valid = numba.carray(valid_ptr, nslot, dtype=np.bool_)
        outside = geometry_point(pk, ty, roll, yaw, right != 0, nan_outside != 0, out, valid)
        return 1 if outside else 0

    @numba.cfunc(_SIG_FORCES, **_OPTIONS)
    def lookup_forces(pk_ptr, words, ty, roll, yaw, xi_ptr, eta_ptr, phi_ptr, mu_ptr, load,
                      load_is_approach, right, nan_outside, geo_ptr, valid_ptr, out_ptr, res_ptr,
                      creep_outside_ptr):
        """`lookup.points.forces_point`; returns 1 if the pose was clamped."""
        key  # noqa: B018 (the cache key)
        pk = _table(pk_ptr, words)
        if not table_ok(pk, pk.shape[0]):
            return ERR_LAYOUT
        nslot = int(pk[H_NSLOT])
        outside = forces_point(
            pk, ty, roll, yaw, numba.carray(xi_ptr, nslot), numba.carray(eta_ptr, nslot),
            numba.carray(phi_ptr, nslot), numba.carray(mu_ptr, nslot), load,
            load_is_approach != 0, right != 0, nan_outside != 0,
            numba.carray(geo_ptr, (nslot, NFIELD)), numba.carray(valid_ptr, nslot, dtype=np.bool_),
            numba.carray(out_ptr, (nslot, NFORCE)), numba.carray(res_ptr, NRESULTANT),
            numba.carray(creep_outside_ptr, nslot, dtype=np.bool_))
        return 1 if outside else 0

    return lookup_creep, lookup_geometry, lookup_forces


_NAMES = ("lookup_creep", "lookup_geometry", "lookup_forces")


@functools.cache
def functions() -> dict[str, numba.core.ccallback.CFunc]:
    """The cfuncs by name (numba ``CFunc``: ``.address``, ``.ctypes``; C types in `C_HEADER`),
    compiled or loaded from the cache on the first call, not at import."""
    return dict(zip(_NAMES, _compile(source_key()), strict=True))


def addresses() -> dict[str, int]:
    """Integer address of each C function (name -> address), for a host's function pointers
    (types ``lookup_creep_fn``, ``lookup_geometry_fn``, ``lookup_forces_fn`` of `C_HEADER`).
    The first call compiles (about half a minute, then cached on disk)."""
    return {name: f.address for name, f in functions().items()}


def __getattr__(name: str):
    """``lookup.cabi.lookup_creep`` etc.: the cfunc, compiled on first access."""
    if name in _NAMES:
        return functions()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _defines(prefix: str, names: tuple[str, ...]) -> list[str]:
    """``#define LOOKUP_<prefix>_<NAME> <column>`` lines (names upper-cased, checked unique)."""
    macros = [f"LOOKUP_{prefix}_{name.upper()}" for name in names]
    if len(set(macros)) != len(macros):
        raise ValueError(f"{prefix} column names collide once upper-cased: {names}")
    return [f"#define {m} {i}" for i, m in enumerate(macros)]


def _c_header() -> str:
    return "\n".join([
        "/* lookup.h: C ABI of the wheel-rail contact table runtime (numba cfuncs).",
        " * Generated from lookup/cabi.py (C_HEADER; `python -m lookup.cabi` rewrites this",
        " * file); tests/test_cabi.py checks that the two agree. Do not edit by hand.",
        " *",
        " * The functions are not linked: a host embedding Python takes their addresses from",
        " * lookup.cabi.addresses() and the table from Table.kernel_args().ctypes.data (a",
        " * read-only float64 block; keep the Python table and lookup.cabi alive while C uses",
        " * them). SI throughout (m, rad, N, 1/m). Frames, signs and the right-wheel mirror:",
        " * lookup/points.py and docs/CONVENTIONS.md. The functions are thread-safe, need no GIL",
        " * and do not validate input (finite pose and creepages, a_over_b > 0, mu >= 0, a total",
        " * load >= 0). words: the length of the block pk in doubles (Table.kernel_args().size):",
        " * every function checks the block against it first (counts, offsets, extents) and reads",
        " * nothing beyond it. Return: 0 in range, 1 outside (clamped), or LOOKUP_ERR_LAYOUT",
        " * (outputs untouched) when pk is not a sound packed table of this layout (truncated,",
        " * crafted or foreign). Booleans are unsigned char",
        " * 0/1; integer flags are 0 = false, nonzero = true. Arrays are C order.",
        " */",
        "#ifndef LOOKUP_H",
        "#define LOOKUP_H",
        "",
        "/* packed table (lookup.layout): header words, read with (long)pk[LOOKUP_H_...] */",
        f"#define LOOKUP_PACK_VERSION {PACK_VERSION}",
        f"#define LOOKUP_HEADER {HEADER}",
        f"#define LOOKUP_H_VERSION {H_VERSION}",
        f"#define LOOKUP_H_NSLOT {H_NSLOT}",
        f"#define LOOKUP_H_NFIELD {H_NFIELD}",
        f"#define LOOKUP_H_LENGTH {H_LENGTH}",
        f"#define LOOKUP_ERR_LAYOUT ({ERR_LAYOUT})",
        "",
        "/* columns: NFIELD pose fields (lookup.format.POSE_FIELD_NAMES), NFORCE per-contact",
        " * outputs (lookup.layout.FORCE_FIELDS), NRESULTANT per-pose outputs",
        " * (lookup.layout.RESULTANT_FIELDS) */",
        f"#define LOOKUP_NFIELD {NFIELD}",
        f"#define LOOKUP_NFORCE {NFORCE}",
        f"#define LOOKUP_NRESULTANT {NRESULTANT}",
        f"#define LOOKUP_FORCES_NFIELD {FORCES_NFIELD}  /* pose fields lookup_forces reads */",
        *_defines("FIELD", POSE_FIELD_NAMES),
        *_defines("FORCE", FORCE_FIELDS),
        *_defines("RES", RESULTANT_FIELDS),
        "",
        "/* number of contact slots of a packed table of `words` doubles (the length of the",
        " * per-slot arrays), or -1 if it is too short or not this layout */",
        "static inline long lookup_slot_count(const double *pk, long long words)",
        "{",
        "    if (words < LOOKUP_HEADER || pk[LOOKUP_H_VERSION] != LOOKUP_PACK_VERSION ||",
        f"        !(pk[LOOKUP_H_NSLOT] >= 1 && pk[LOOKUP_H_NSLOT] <= {MAX_SLOTS}))",
        "        return -1;",
        "    return (long)pk[LOOKUP_H_NSLOT];",
        "}",
        "",
        "/* Normalised FASTSIM forces from the creep table (lookup.points.creep_point).",
        " * a_over_b ellipse ratio (-); ux, uy, uphi reduced creepages (-, unbounded,",
        " * lookup/similarity.py). out3 = (fx, fy, mz): fx = Fx/(mu N), fy = Fy/(mu N),",
        " * mz = Mz/(mu N sqrt(ab)). Returns 1 when ln(a/b) left the table's range (clamped). */",
        "typedef int (*lookup_creep_fn)(const double *pk, long long words, double a_over_b,",
        "                               double ux, double uy, double uphi, double *out3);",
        "",
        "/* Per-slot pose fields at one pose (lookup.points.geometry_point). ty (m), roll, yaw",
        " * (rad): wheelset pose; right != 0: the right wheel (table read at -ty, -roll, -yaw,",
        " * y_contact returned in the track frame). out [nslot][LOOKUP_NFIELD] (NaN in invalid",
        " * slots), valid [nslot]. nan_outside != 0: a pose outside the table gives no valid slot.",
        " * Returns 1 when the pose left the table (clamped). */",
        "typedef int (*lookup_geometry_fn)(const double *pk, long long words, double ty,",
        "                                  double roll, double yaw, int right, int nan_outside,",
        "                                  double *out, unsigned char *valid);",
        "",
        "/* Contact forces of one wheel at one pose (lookup.points.forces_point). xi, eta (-),",
        " * phi (1/m), mu (-): [nslot] each, per contact in its contact frame. load: total normal",
        " * load (N, multi-Hertzian sharing) or, with load_is_approach != 0, the common approach",
        " * (m). geo [nslot][LOOKUP_NFIELD]: work (the first LOOKUP_FORCES_NFIELD columns of the",
        " * valid slots' rows return the pose's fields, and only those are written; c11, c22,",
        " * c23 come from the table's kalker/ group at the contact's a/b). Outputs: valid [nslot];",
        " * out [nslot][LOOKUP_NFORCE] (rail on wheel, contact frame; NaN in invalid slots, zeros",
        " * in a valid slot not in contact); res [LOOKUP_NRESULTANT] (track-frame resultant,",
        " * N_total, approach; NaN if no slot is valid); creep_outside [nslot]: a loaded contact's",
        " * a/b clamped to the creep table (unlike Table.forces(outside='nan'), its Fx, Fy, Mz",
        " * are not set to NaN). Returns 1 when the pose left the table (clamped). */",
        "typedef int (*lookup_forces_fn)(const double *pk, long long words, double ty,",
        "                                double roll, double yaw,",
        "                                const double *xi, const double *eta, const double *phi,",
        "                                const double *mu, double load, int load_is_approach,",
        "                                int right, int nan_outside, double *geo,",
        "                                unsigned char *valid, double *out, double *res,",
        "                                unsigned char *creep_outside);",
        "",
        "#endif /* LOOKUP_H */",
        "",
    ])


#: The C declarations of the ABI (the text of ``lookup/lookup.h``).
C_HEADER: str = _c_header()


def write_header(path: str | Path = HEADER_PATH) -> Path:
    """Write `C_HEADER` to ``path`` (default: the packaged ``lookup/lookup.h``); returns it."""
    path = Path(path)
    path.write_text(C_HEADER)
    return path


if __name__ == "__main__":
    print(write_header(*sys.argv[1:2]))
