"""Hostile buffers for the numba kernels (issue 20, item 6): a truncated, crafted or foreign
array is refused by `lookup.layout.layout_error` before any read, with a ValueError from every
njit entry point; nothing is read out of bounds (a wrong check here would crash the worker)."""

import numpy as np
import pytest

from lookup import layout, open_table
from lookup.kernels import (
    creep_kernel,
    creep_point,
    forces_point,
    geometry_point,
    kalker_coefficients,
    shear_modulus,
    slot_count,
)
from tests.guard import guarded


@pytest.fixture(scope="module")
def pk(quick_table):
    """The packed quick table as a writable array, like the buffer a C host passes
    (`lookup.cabi` wraps its pointer as one): the kernels' numba specialisation tests/test_cabi.py
    and tests/test_equivalence.py's per-point loops use too (a read-only ``kernel_args()``
    here would compile every entry point a second time, minutes on a cold cache)."""
    return open_table(quick_table).kernel_args().copy()


def _entry_points(buf):
    """(part it reads, call) of every njit entry point on ``buf`` (work arrays for 4 slots)."""
    nslot = 4
    geo = np.empty((nslot, layout.NFIELD))
    valid = np.zeros(nslot, dtype=np.bool_)
    c = np.zeros(nslot)
    calls = [
        ("creep", lambda: creep_point(buf, 1.0, 0.1, 0.1, 0.1)),
        ("pose", lambda: geometry_point(buf, 0.0, 0.0, 0.0, False, False, geo, valid)),
        ("all", lambda: forces_point(buf, 0.0, 0.0, 0.0, c, c, c, c + 0.3, 1e4, False, False,
                                     False, geo, valid, np.empty((nslot, layout.NFORCE)),
                                     np.empty(layout.NRESULTANT),
                                     np.zeros(nslot, dtype=np.bool_))),
        ("all", lambda: kalker_coefficients(buf, 0.0)),
        ("all", lambda: slot_count(buf)),
        ("all", lambda: shear_modulus(buf)),
        ("creep", lambda: creep_kernel(buf, np.ones(3), np.ones(3), np.ones(3), np.ones(3),
                                       np.empty((3, 3)), np.zeros(3, dtype=np.bool_))),
    ]
    return calls


#: The codes each kind of entry point refuses (it reads only its part of the block).
_REFUSES = {"creep": {layout.LAYOUT_SHORT, layout.LAYOUT_VERSION, layout.LAYOUT_CREEP},
            "pose": {layout.LAYOUT_SHORT, layout.LAYOUT_VERSION, layout.LAYOUT_POSE},
            "all": set(range(1, len(layout.LAYOUT_MESSAGES)))}
#: Defects of the values only (a fractional count, an axis end or step): `layout_error`
#: reports them; the entry points check counts and extents only (a few ns per call) and clamp
#: every index, so they serve garbage from inside the block (or refuse it, where an extent
#: check is conservative), never a read outside it.
_VALUES_ONLY = {"ns fractional", "1/step inf", "1/step negative", "kalker 1/step NaN",
                "kalker offset fractional", "ty axis reversed", "s axis NaN end"}


def _crafted(pk):
    """(name, buffer, expected code) of truncated, foreign and crafted buffers."""
    cases = [("empty", np.zeros(0), layout.LAYOUT_SHORT),
             ("shorter than the header", pk[:layout.HEADER - 1].copy(), layout.LAYOUT_SHORT),
             ("header only", pk[:layout.HEADER].copy(), layout.LAYOUT_SHORT),
             ("half a table", pk[:pk.size // 2].copy(), layout.LAYOUT_SHORT),
             ("zeros", np.zeros(pk.size), layout.LAYOUT_VERSION),
             ("random", np.random.default_rng(0).normal(size=pk.size), layout.LAYOUT_VERSION),
             ("arange", np.arange(1000.0), layout.LAYOUT_VERSION)]
    edits = [("nslot 0", layout.H_NSLOT, 0.0, layout.LAYOUT_POSE),
             ("nslot 53", layout.H_NSLOT, 53.0, layout.LAYOUT_POSE),
             ("nty 1e300", layout.H_NTY, 1e300, layout.LAYOUT_POSE),
             ("ns fractional", layout.H_NS, 2.5, layout.LAYOUT_CREEP),
             ("nsigma NaN", layout.H_NSIGMA, np.nan, layout.LAYOUT_CREEP),
             ("nt 1", layout.H_NT, 1.0, layout.LAYOUT_CREEP),
             ("nab x100", layout.H_NAB, None, layout.LAYOUT_CREEP),
             ("F offset past the end", layout.H_F, None, layout.LAYOUT_CREEP),
             ("records offset negative", layout.H_A, -8.0, layout.LAYOUT_POSE),
             ("kalker offset fractional", layout.H_KC, None, layout.LAYOUT_KALKER),
             ("length beyond the buffer", layout.H_LENGTH, None, layout.LAYOUT_SHORT),
             ("1/step inf", layout.H_INVH_TY, np.inf, layout.LAYOUT_POSE),
             ("1/step negative", layout.H_INVH_S, -1.0, layout.LAYOUT_CREEP),
             ("kalker 1/step NaN", layout.H_KINVH, np.nan, layout.LAYOUT_KALKER),
             ("s warp NaN", layout.H_SWARP, np.nan, layout.LAYOUT_CREEP),
             ("s warp above its bound", layout.H_SWARP, 4.5, layout.LAYOUT_CREEP)]
    for name, word, value, code in edits:
        b = pk.copy()
        if value is None:
            value = {"nab x100": 100 * b[word], "F offset past the end": b[layout.H_LENGTH],
                     "kalker offset fractional": b[word] + 0.5,
                     "length beyond the buffer": b.size + 1.0}[name]
        b[word] = value
        cases.append((name, b, code))
    for name, h in (("ty axis reversed", layout.H_TY), ("s axis NaN end", layout.H_S)):
        b = pk.copy()
        o, n = int(b[h]), {layout.H_TY: int(b[layout.H_NTY]), layout.H_S: int(b[layout.H_NS])}[h]
        b[o] = b[o + n - 1] + 1.0 if h == layout.H_TY else np.nan
        cases.append((name, b, layout.LAYOUT_POSE if h == layout.H_TY else layout.LAYOUT_CREEP))
    return cases


def test_a_sound_table_passes(pk):
    assert layout.layout_error(pk, pk.size) == layout.LAYOUT_OK
    # the declared length may be shorter than the buffer (a host's larger allocation)
    assert layout.layout_error(np.concatenate([pk, np.zeros(8)]), pk.size + 8) == 0
    assert layout.layout_error(pk, pk.size - 1) == layout.LAYOUT_SHORT


def test_every_hostile_buffer_gets_its_code_and_every_entry_point_refuses_it(pk):
    """`layout_error` names every defect; each entry point refuses a defect of the counts or
    extents of the part it reads; the others run without a read outside the buffer (each
    ends at a PROT_NONE page), and a creep query on a table whose other parts are broken gives
    the clean table's bits."""
    cases = _crafted(pk)
    assert len(cases) == 25
    clean = creep_point(pk, 1.0, 0.1, 0.1, 0.1)
    for name, buf, code in cases:
        buf = guarded(buf)  # a read past the end is a segfault
        assert layout.layout_error(buf, buf.size) == code, name
        for part, call in _entry_points(buf):
            if code in _REFUSES[part] and name not in _VALUES_ONLY:
                with pytest.raises(ValueError, match="not a packed table"):
                    call()
            elif name in _VALUES_ONLY:  # refused or served from inside the guarded buffer
                try:
                    call()
                except ValueError as exc:
                    assert "not a packed table" in str(exc)
            else:  # the damaged part is not this entry point's: it runs as on the sound table
                got = call()
                if part == "creep" and got is not None:
                    assert got == clean, name


def test_mask_bits_beyond_the_slots_are_ignored(pk):
    """A cell mask naming slots the table does not have cannot send a kernel past them: the
    result is that of the clean table, bit for bit."""
    u = layout.unpack(pk)
    bad = pk.copy()
    o = int(pk[layout.H_CELLS])
    extra = float(1 << int(pk[layout.H_NSLOT]) + 3)
    bad[o:o + u["cells"].size] += extra
    nslot = int(pk[layout.H_NSLOT])
    rng = np.random.default_rng(3)
    for _ in range(50):
        pose = (rng.uniform(u["ty"][0], u["ty"][-1]), rng.uniform(u["roll"][0], u["roll"][-1]),
                rng.uniform(u["yaw"][0], u["yaw"][-1]))
        outs = []
        for b in (pk, bad):
            geo = np.empty((nslot, layout.NFIELD))
            valid = np.zeros(nslot, dtype=np.bool_)
            geometry_point(b, *pose, False, False, geo, valid)
            outs.append((geo.copy(), valid.copy()))
        np.testing.assert_array_equal(outs[0][1], outs[1][1])
        assert (outs[0][0].view(np.uint64) == outs[1][0].view(np.uint64)).all()
