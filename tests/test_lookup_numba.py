"""examples/numba_loop.py: a user's @njit loop calling the kernels runs, and its per-step forces
equal the Python API (geometry -> creepages -> forces) on the same state."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from lookup import creepages, open_table
from lookup.kernels import NFIELD, NFORCE, NRESULTANT
from tests.test_lookup_table import write_synthetic

EXAMPLE = Path(__file__).parent.parent / "examples" / "numba_loop.py"


@pytest.fixture(scope="module")
def example():
    # a regular import (not spec_from_file_location): numba's cache must find the module again
    sys.path.insert(0, str(EXAMPLE.parent))
    try:
        return importlib.import_module("numba_loop")
    finally:
        sys.path.remove(str(EXAMPLE.parent))


def _as_the_loop_calls_it(wheel_forces):
    """``call(right, *args)``: `wheel_forces` as `simulate` calls it, with the side a constant
    (numba compiles a separate specialisation for a literal ``False``/``True``; calling it
    from Python with a run-time bool would compile a third, minutes of work on a cold cache,
    and not the code the loop runs)."""

    @numba.njit
    def left(args, y, psi, ydot, psidot, V, r0, mu, load, geo, valid, out, res, cflags, xi,
             eta, phi, mus):
        return wheel_forces(args, y, psi, ydot, psidot, V, r0, mu, load, False, geo, valid,
                            out, res, cflags, xi, eta, phi, mus)

    @numba.njit
    def right(args, y, psi, ydot, psidot, V, r0, mu, load, geo, valid, out, res, cflags, xi,
              eta, phi, mus):
        return wheel_forces(args, y, psi, ydot, psidot, V, r0, mu, load, True, geo, valid,
                            out, res, cflags, xi, eta, phi, mus)

    return lambda side_right, *args, **work: (right if side_right else left)(*args, **work)


@pytest.fixture(scope="module")
def path(tmp_path_factory):
    return write_synthetic(tmp_path_factory.mktemp("nb") / "n.zarr")


def test_example_loop_runs(example, path):
    h = example.run(str(path), y0=1e-3, nsteps=200)
    assert h.shape == (200, 4) and np.isfinite(h).all()
    assert np.all(np.diff(h[:, 0]) > 0)


@pytest.mark.parametrize("right", [False, True])
def test_loop_forces_equal_the_python_api(example, path, right):
    table = open_table(path)
    args = table.kernel_args()
    nslot = table.nslot
    y, psi, ydot, psidot, V, r0, mu, load = 0.006, 0.002, 0.05, 0.1, 30.0, 0.46, 0.3, 8e4
    work = dict(geo=np.empty((nslot, NFIELD)), valid=np.empty(nslot, bool),
                out=np.empty((nslot, NFORCE)), res=np.empty(NRESULTANT),
                cflags=np.empty(nslot, bool), xi=np.empty(nslot), eta=np.empty(nslot),
                phi=np.empty(nslot), mus=np.empty(nslot))
    call = _as_the_loop_calls_it(example.wheel_forces)
    fy, _ = call(right, args, y, psi, ydot, psidot, V, r0, mu, load, **work)
    side = "right" if right else "left"
    geo = table.geometry(y, 0.0, psi, side=side)
    ok = geo["valid"]
    xi, eta, phi = creepages(V, ydot, psi, psidot, V / r0, geo["r"][ok], geo["gamma"][ok],
                             geo["x_contact"][ok], geo["y_contact"][ok] - y, side=side)
    full = [np.zeros(nslot) for _ in range(3)]
    for f, v in zip(full, (xi, eta, phi), strict=True):
        f[ok] = v
    res = table.forces(y, 0.0, psi, *full, mu, N=load, side=side)
    assert fy == pytest.approx(float(res["Fy_track"]), rel=1e-13)
