"""A user's own @njit time-stepping loop calling the lookup kernels with no Python in between.

A single wheelset, guided by lateral and yaw springs to a bogie frame running straight at speed
V, starts with a lateral offset. Every time step, for each wheel: table geometry -> kinematic
creepages (lookup.kinematics.creepages_point) -> contact forces with the multi-Hertzian load
sharing (lookup.kernels.forces_point); then the lateral and yaw equations are advanced by
semi-implicit Euler. Roll and the vertical motion are not modelled (roll = 0, a fixed wheel
load), the wheelset spin is V / r0: a minimal model to show the calling pattern.

    python examples/numba_loop.py tables/S1002_UIC60.zarr
"""

from __future__ import annotations

import sys

import numba
import numpy as np

from lookup import open_table
from lookup.format import POSE_FIELD_INDEX
from lookup.kernels import (
    FORCE_FIELDS,
    NFIELD,
    NFORCE,
    NRESULTANT,
    forces_point,
    geometry_point,
    slot_count,
)
from lookup.kinematics import creepages_point

_R = POSE_FIELD_INDEX["r"]
_G = POSE_FIELD_INDEX["gamma"]
_XC = POSE_FIELD_INDEX["x_contact"]
_YC = POSE_FIELD_INDEX["y_contact"]
_FX = FORCE_FIELDS.index("Fx")
_YOUT = FORCE_FIELDS.index("y_contact")


@numba.njit(cache=True)
def wheel_forces(args, y, psi, ydot, psidot, V, r0, mu, load, right, geo, valid, out, res,
                 cflags, xi, eta, phi, mus):
    """Forces of one wheel: (lateral force in the track frame, yaw moment about z), N and N m."""
    nslot = geo.shape[0]
    geometry_point(args, y, 0.0, psi, right, False, geo, valid)
    for s in range(nslot):
        mus[s] = mu
        if valid[s]:
            xi[s], eta[s], phi[s] = creepages_point(
                V, ydot, 0.0, psi, psidot, 0.0, 0.0, V / r0, geo[s, _R], geo[s, _G],
                geo[s, _XC], geo[s, _YC] - y, right)
        else:
            xi[s] = eta[s] = phi[s] = 0.0
    forces_point(args, y, 0.0, psi, xi, eta, phi, mus, load, False, right, False, geo, valid,
                 out, res, cflags)
    mz = 0.0
    for s in range(nslot):
        if valid[s]:
            mz -= (out[s, _YOUT] - y) * out[s, _FX]  # (0, l, 0) x (Fx, 0, 0) = -l Fx e_z
    return res[1], mz


@numba.njit(cache=True)
def simulate(args, y0, V, r0, mu, load, mass, inertia, k_y, k_psi, dt, nsteps, history):
    """Advance (y, psi) for ``nsteps`` of ``dt`` s; ``history`` (nsteps, 4): t, y, psi, Fy."""
    nslot = slot_count(args)
    geo = np.empty((nslot, NFIELD))
    valid = np.empty(nslot, dtype=np.bool_)
    out = np.empty((nslot, NFORCE))
    res = np.empty(NRESULTANT)
    cflags = np.empty(nslot, dtype=np.bool_)
    xi = np.empty(nslot)
    eta = np.empty(nslot)
    phi = np.empty(nslot)
    mus = np.empty(nslot)
    y, psi, ydot, psidot = y0, 0.0, 0.0, 0.0
    for n in range(nsteps):
        fl, ml = wheel_forces(args, y, psi, ydot, psidot, V, r0, mu, load, False, geo, valid,
                              out, res, cflags, xi, eta, phi, mus)
        fr, mr = wheel_forces(args, y, psi, ydot, psidot, V, r0, mu, load, True, geo, valid,
                              out, res, cflags, xi, eta, phi, mus)
        fy = fl + fr - k_y * y
        mz = ml + mr - k_psi * psi
        ydot += dt * fy / mass
        psidot += dt * mz / inertia
        y += dt * ydot
        psi += dt * psidot
        history[n, 0] = (n + 1) * dt
        history[n, 1] = y
        history[n, 2] = psi
        history[n, 3] = fl + fr
    return history


def run(path: str, y0: float = 2e-3, V: float = 30.0, nsteps: int = 2000,
        dt: float = 2e-5) -> np.ndarray:
    """Open the table and run the loop (SI inputs); returns the history array."""
    table = open_table(path)
    r0 = float(table.attrs["placement"]["r0"])
    history = np.empty((nsteps, 4))
    return simulate(table.kernel_args(), y0, V, r0, 0.3, 80e3, 1500.0, 1000.0, 5e6, 5e6, dt,
                    nsteps, history)


if __name__ == "__main__":
    h = run(sys.argv[1] if len(sys.argv) > 1 else "tables/S1002_UIC60.zarr")
    for row in h[:: max(1, len(h) // 10)]:
        print(f"t={row[0]:.4f} s  y={row[1] * 1e3:+.3f} mm  psi={row[2] * 1e3:+.3f} mrad  "
              f"Fy(wheels)={row[3] / 1e3:+.2f} kN")
