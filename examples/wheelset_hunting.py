"""A wheelset hunting on the contact tables: a numba time loop over the `lookup` kernels.

The model (SI units; track frame of docs/CONVENTIONS.md: x forward, y left, z up):

* One rigid wheelset (mass ``m``, yaw inertia ``I``) with two degrees of freedom, the lateral
  shift ``y`` and the yaw ``psi``, tied by the primary suspension to a body that runs at
  constant speed ``V`` along the straight track centre line (the body neither moves laterally
  nor yaws): lateral stiffness ``k_y`` (both axleboxes together) and longitudinal springs
  ``k_x`` at each axlebox, ``b_x`` either side of the centre, hence the yaw stiffness
  ``k_psi = 2 k_x b_x^2``; optional viscous dampers ``c_y``, ``c_psi`` (0 by default).
* Roll and vertical position are rigid-contact constraints: ``roll(y)`` and ``z(y)`` from the
  table's ``wheelset/`` functions (both wheels on their rails at yaw 0); their rates
  ``roll'(y) ydot``, ``z'(y) ydot`` enter the creepages.
* Each wheel carries the vertical load ``Q = axle_load / 2``: its total normal load ``N`` is
  solved every evaluation so that the vertical resultant of its contacts (normal forces and the
  vertical component of the creep forces, shared between tread and flange by the
  multi-Hertzian rule of `lookup.kernels.share_load`) equals ``Q``. The lateral components of
  the normal forces, ``-N sin(gamma)`` on the left wheel and ``+N sin(gamma)`` on the right, are
  therefore the gravitational stiffness, and on the flange (gamma ~ 1.2 rad) they bound the
  motion. The load transfer between the wheels by the roll moment of the lateral forces is
  neglected.
* The wheelset spin ``omega`` is a degree of freedom (``I_spin omega' = -sum_contacts (r F_x +
  x_c F_z,track + M_spin n_y)``, no traction or braking torque), started at ``V / r_c`` with
  ``r_c`` the rolling radius of the centred wheelset. With the spin held fixed instead, the
  mean rolling radius that grows with the shift (strongly on S1002/UIC60: the left contact
  climbs towards the flange root while the right one stays put) would drive a net
  longitudinal creep shared unequally by the two wheels and bend the yaw kinematics (about
  +7 % on the wavelength, measured).

Every evaluation of the right-hand side, for each wheel (no Python in between):
pose (y, roll(y), psi) -> `lookup.kernels.geometry_point` (contacts, r, gamma, x_c, y_c)
-> `lookup.kinematics.creepages_point` (eq. 4.17 from the wheelset velocities)
-> `lookup.kernels.forces_point` (load sharing, Hertz, FASTSIM table; iterated on N)
-> lateral force (`RESULTANT_FIELDS` Fy_track) and yaw moment about the wheelset centre,
``M_z = sum_contacts (x_c - sin(psi) cos(roll) y_a) F_y,track - y_a F_x + M_spin cos(gamma)``
(``y_a = y_c - y`` the contact's position along the axle, ``x_c`` the track-x offset from the
centre of its rolling circle, docs/FORMAT.md), with the per-contact track-frame lateral force
``F_y cos(gamma) -+ N sin(gamma)`` (left/right).
The equations ``m y'' = F_y - k_y y - c_y y'``, ``I psi'' = M_z - k_psi psi - c_psi psi'`` and the
spin equation are integrated by the classical fixed-step RK4. The step is ``min(1 ms,
1 / rate)``, ``rate`` the fastest creep relaxation ``2 f / V max(1/m, e^2/I, r_c^2/I_spin)`` with
``f`` the larger of the centred wheel's creep coefficients f11 = -dFx/dxi, f22 = -dFy/deta
(measured on the table): a margin of 2.8 to RK4's real-axis stability limit.

A pose outside the table's grid stops the run with `lookup.OutsideTableError`, a pose at which
the table gives a wheel no contact at all with `NoContactError`; a contact whose
a/b leaves the creep table is clamped by the kernel and counted (``creep_outside_steps``).

Klingel (chapter Appendix 4.1): lambda = 2 pi sqrt(r_c e / gamma_e), with gamma_e the table's
equivalent conicity at the motion's amplitude and e half the lateral distance of the contact
points of the centred wheelset (both from the same table).

    python examples/wheelset_hunting.py tables/S1002_UIC60.zarr --plot hunting.png
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import click
import numba
import numpy as np

import lookup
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
from lookup.physics import track_forces

__all__ = [
    "NoContactError",
    "SimulationResult",
    "WheelsetModel",
    "bifurcation",
    "classify",
    "critical_speed",
    "cycles",
    "flange_contact",
    "klingel",
    "plot_hunting",
    "require_flange_roll",
    "simulate",
    "speed_sweep",
]

_R = POSE_FIELD_INDEX["r"]
_GAMMA = POSE_FIELD_INDEX["gamma"]
_XC = POSE_FIELD_INDEX["x_contact"]
_YC = POSE_FIELD_INDEX["y_contact"]
_GAP = POSE_FIELD_INDEX["gap"]
_FX, _FY, _MZ, _N, _G, _XO, _YO = (
    FORCE_FIELDS.index(k) for k in ("Fx", "Fy", "Mz", "N", "gamma", "x_contact", "y_contact")
)
_RES_FY, _RES_FZ = 1, 2  # RESULTANT_FIELDS: Fy_track, Fz_track

DT_MAX = 1e-3  # s, largest time step (resolves the hunting period, >= 0.1 s, by >= 100 steps)
LOAD_TOL = 1e-9  # relative tolerance of the vertical wheel-load equilibrium
LOAD_MAXITER = 30
#: status bits returned by the loop
POSE_OUTSIDE, NO_CONTACT, LOAD_FAILED = 1, 2, 4
#: columns of the recorded history
HISTORY = ("t", "y", "psi", "ydot", "psidot", "omega", "Fy_left", "Fy_right", "N_left", "N_right",
           "gamma_left", "gamma_right")  # fmt: skip


class NoContactError(RuntimeError):
    """The table holds no valid contact for a wheel at a pose inside its grid."""


@dataclass(frozen=True)
class WheelsetModel:
    """Wheelset and primary suspension (SI). Defaults: a passenger-coach wheelset.

    mass (kg), yaw_inertia (kg m^2) about the vertical axis, spin_inertia (kg m^2) about the
    axle (wheels, axle and brake discs), axle_load (N) the vertical load of
    both wheels on the rails (Q = axle_load / 2 per wheel), k_y (N/m) lateral primary stiffness
    of both axleboxes together, k_x (N/m) longitudinal stiffness of one axlebox, b_x (m) its
    lateral distance from the wheelset centre (k_psi = 2 k_x b_x^2, N m/rad), c_y (N s/m) and
    c_psi (N m s/rad) viscous primary dampers, mu (-) wheel-rail friction.
    """

    mass: float = 1500.0
    yaw_inertia: float = 800.0
    spin_inertia: float = 120.0
    axle_load: float = 110e3
    k_y: float = 2.0e6
    k_x: float = 1.0e6
    b_x: float = 1.0
    c_y: float = 0.0
    c_psi: float = 0.0
    mu: float = 0.3

    def __post_init__(self) -> None:
        for name in ("mass", "yaw_inertia", "spin_inertia", "axle_load", "b_x", "mu"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r} must be finite and > 0")
        for name in ("k_y", "k_x", "c_y", "c_psi"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} = {v!r} must be finite and >= 0")

    @property
    def k_psi(self) -> float:
        """Yaw stiffness 2 k_x b_x^2 (N m/rad)."""
        return 2.0 * self.k_x * self.b_x**2


@dataclass
class SimulationResult:
    """History of one run (recorded every ``record_every`` steps), SI.

    x (m) distance run, t (s), y (m), psi (rad), ydot (m/s), psidot (rad/s), omega (rad/s,
    wheelset spin); Fy_left, Fy_right
    (N) lateral contact force on each wheel (track frame); N_left, N_right (N) total normal
    load; gamma_left, gamma_right (rad) largest contact angle of a loaded contact (> ~1 rad:
    flange contact). dt (s), steps, wall time of the compiled loop (s), steps_per_second,
    lookup_calls (forces_point calls; each also reads the geometry once more),
    creep_outside_steps (steps with an a/b clamped to the creep table).
    """

    V: float
    model: WheelsetModel
    x: np.ndarray
    t: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    ydot: np.ndarray
    psidot: np.ndarray
    omega: np.ndarray
    Fy_left: np.ndarray
    Fy_right: np.ndarray
    N_left: np.ndarray
    N_right: np.ndarray
    gamma_left: np.ndarray
    gamma_right: np.ndarray
    dt: float
    steps: int
    wall_seconds: float
    lookup_calls: int
    creep_outside_steps: int

    @property
    def steps_per_second(self) -> float:
        """RK4 steps (4 evaluations, 2 wheels each) per second of wall time."""
        return self.steps / self.wall_seconds if self.wall_seconds > 0 else math.inf


# --------------------------------------------------------------------------- numba kernels


@numba.njit(cache=True)
def _wheel(args, right, y, roll, psi, ydot, zdot, psidot, roll_rate, V, omega, Q, mu, N0,
           geo, valid, xi, eta, phi, mus, out, res, cflags):
    """One wheel: (Fy_track (N), M_z about the wheelset centre (N m), torque about the axle
    (N m), N (N), largest loaded contact angle (rad), status bits, creep_outside, forces_point
    calls). ``N0`` warm-starts the load iteration."""
    nslot = geo.shape[0]
    outside = geometry_point(args, y, roll, psi, right, False, geo, valid)
    status = POSE_OUTSIDE if outside else 0
    any_valid = False
    for s in range(nslot):
        mus[s] = mu
        if valid[s]:
            any_valid = True
            xi[s], eta[s], phi[s] = creepages_point(
                V, ydot, zdot, psi, psidot, roll, roll_rate, omega, geo[s, _R], geo[s, _GAMMA],
                geo[s, _XC], geo[s, _YC] - y, right)
        else:
            xi[s] = 0.0
            eta[s] = 0.0
            phi[s] = 0.0
    if not any_valid:
        return 0.0, 0.0, 0.0, N0, 0.0, status | NO_CONTACT, False, 0
    N = N0
    calls = 0
    converged = False
    for _ in range(LOAD_MAXITER):
        forces_point(args, y, roll, psi, xi, eta, phi, mus, N, False, right, False, geo, valid,
                     out, res, cflags)
        calls += 1
        Fz = res[_RES_FZ]
        if not Fz > 0.0:
            break
        if abs(Fz - Q) <= LOAD_TOL * Q:
            converged = True
            break
        N *= Q / Fz
    if not converged:
        status |= LOAD_FAILED
    side = -1.0 if right else 1.0
    axle_x = math.sin(psi) * math.cos(roll)  # -track-x component of the axle direction
    mz = 0.0
    torque = 0.0
    gmax = 0.0
    creep_out = False
    for s in range(nslot):
        if valid[s] and out[s, _N] > 0.0:
            g = out[s, _G]
            cg = math.cos(g)
            sg = math.sin(g)
            fx = out[s, _FX]
            fy_track, fz_track = track_forces(out[s, _FY], out[s, _N], g, right)
            y_axle = out[s, _YO] - y
            x_arm = out[s, _XO] - axle_x * y_axle  # track-x of the contact from the centre
            mz += x_arm * fy_track - y_axle * fx + out[s, _MZ] * cg
            torque -= geo[s, _R] * fx + out[s, _XO] * fz_track + side * out[s, _MZ] * sg
            gmax = max(gmax, g)
            creep_out = creep_out or cflags[s]
    return res[_RES_FY], mz, torque, N, gmax, status, creep_out, calls


@numba.njit(cache=True)
def _rhs(args, prm, ws_y, ws_roll, ws_droll, ws_dz, state, Nw, info, work):
    """Derivative of the state (y, psi, ydot, psidot, omega); fills ``info`` (Fy_l, Fy_r, N_l,
    N_r, g_l, g_r), updates the warm starts ``Nw``; returns (derivative, status, creep_out,
    forces_point calls)."""
    V, Q, mu, m, inertia, spin_inertia, k_y, k_psi, c_y, c_psi = (
        prm[0], prm[1], prm[2], prm[3], prm[4], prm[5], prm[6], prm[7], prm[8], prm[9])
    y, psi, ydot, psidot, omega = state[0], state[1], state[2], state[3], state[4]
    roll = np.interp(y, ws_y, ws_roll)
    roll_rate = np.interp(y, ws_y, ws_droll) * ydot
    zdot = np.interp(y, ws_y, ws_dz) * ydot
    geo, valid, xi, eta, phi, mus, out, res, cflags = work
    fl, ml, tl, nl, gl, sl, cl, kl = _wheel(args, False, y, roll, psi, ydot, zdot, psidot,
                                            roll_rate, V, omega, Q, mu, Nw[0], geo, valid, xi,
                                            eta, phi, mus, out, res, cflags)
    fr, mr, tr, nr, gr, sr, cr, kr = _wheel(args, True, y, roll, psi, ydot, zdot, psidot,
                                            roll_rate, V, omega, Q, mu, Nw[1], geo, valid, xi,
                                            eta, phi, mus, out, res, cflags)
    Nw[0] = nl
    Nw[1] = nr
    info[0] = fl
    info[1] = fr
    info[2] = nl
    info[3] = nr
    info[4] = gl
    info[5] = gr
    ydd = (fl + fr - k_y * y - c_y * ydot) / m
    psidd = (ml + mr - k_psi * psi - c_psi * psidot) / inertia
    omd = (tl + tr) / spin_inertia
    return (ydot, psidot, ydd, psidd, omd), sl | sr, cl or cr, kl + kr


@numba.njit(cache=True)
def _work(nslot):
    return (np.empty((nslot, NFIELD)), np.empty(nslot, dtype=np.bool_), np.empty(nslot),
            np.empty(nslot), np.empty(nslot), np.empty(nslot), np.empty((nslot, NFORCE)),
            np.empty(NRESULTANT), np.empty(nslot, dtype=np.bool_))


@numba.njit(cache=True)
def _run(args, prm, ws_y, ws_roll, ws_droll, ws_dz, state0, dt, nsteps, record_every, hist):
    """Fixed-step RK4 over ``nsteps``; records HISTORY rows into ``hist`` every
    ``record_every`` steps (at the step's start). Returns (steps done, status, creep_outside
    steps, forces_point calls, rows recorded). Stops at the first nonzero status."""
    work = _work(slot_count(args))
    ns = state0.shape[0]
    s = state0.copy()
    tmp = np.empty(ns)
    info = np.empty(6)
    scratch = np.empty(6)
    Nw = np.full(2, prm[1])
    calls = 0
    creep_steps = 0
    row = 0
    n = 0
    while n < nsteps:
        k1, st1, c1, n1 = _rhs(args, prm, ws_y, ws_roll, ws_droll, ws_dz, s, Nw, info, work)
        calls += n1
        if n % record_every == 0 and row < hist.shape[0]:
            hist[row, 0] = n * dt
            for j in range(ns):
                hist[row, 1 + j] = s[j]
            for j in range(6):
                hist[row, 1 + ns + j] = info[j]
            row += 1
        if st1 != 0:
            return n, st1, creep_steps, calls, row
        for j in range(ns):
            tmp[j] = s[j] + 0.5 * dt * k1[j]
        k2, st2, c2, n2 = _rhs(args, prm, ws_y, ws_roll, ws_droll, ws_dz, tmp, Nw, scratch, work)
        for j in range(ns):
            tmp[j] = s[j] + 0.5 * dt * k2[j]
        k3, st3, c3, n3 = _rhs(args, prm, ws_y, ws_roll, ws_droll, ws_dz, tmp, Nw, scratch, work)
        for j in range(ns):
            tmp[j] = s[j] + dt * k3[j]
        k4, st4, c4, n4 = _rhs(args, prm, ws_y, ws_roll, ws_droll, ws_dz, tmp, Nw, scratch, work)
        calls += n2 + n3 + n4
        status = st2 | st3 | st4
        if status != 0:
            return n, status, creep_steps, calls, row
        if c1 or c2 or c3 or c4:
            creep_steps += 1
        for j in range(ns):
            s[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        n += 1
    return n, 0, creep_steps, calls, row


@numba.njit(cache=True)
def _replay(args, prm, ws_y, ws_roll, ws_droll, ws_dz, states, repeat):
    """The right-hand side at each recorded state, ``repeat`` times (timing of the contact
    evaluation alone); returns the forces_point calls."""
    work = _work(slot_count(args))
    info = np.empty(6)
    Nw = np.full(2, prm[1])
    calls = 0
    for _ in range(repeat):
        for i in range(states.shape[0]):
            _, _, _, k = _rhs(args, prm, ws_y, ws_roll, ws_droll, ws_dz, states[i], Nw, info,
                              work)
            calls += k
    return calls


# --------------------------------------------------------------------------- Python API


def _open(table: lookup.Table | str) -> lookup.Table:
    return table if isinstance(table, lookup.Table) else lookup.open_table(table)


def _wheelset_functions(table: lookup.Table) -> tuple[np.ndarray, ...]:
    ws = table.wheelset()
    if not {"y", "roll", "z"} <= set(ws):
        raise lookup.TableError(f"{table.path}: no wheelset/ group (y, roll, z) in the table")
    y = np.ascontiguousarray(ws["y"], dtype=np.float64)
    roll = np.ascontiguousarray(ws["roll"], dtype=np.float64)
    return (y, roll, np.gradient(roll, y), np.gradient(np.asarray(ws["z"], dtype=np.float64), y))


def centred_contact(table: lookup.Table) -> tuple[float, float]:
    """(e, r_c): lateral position (m) and rolling radius (m) of the left wheel's loaded contact
    (the lowest, gap 0) of the centred wheelset; e is half the contact distance."""
    g = table.geometry(0.0, 0.0, 0.0)
    gap = np.where(g["valid"], g["gap"], np.inf)
    s = int(np.argmin(gap))
    return float(g["y_contact"][s]), float(g["r"][s])


def creep_coefficients(table: lookup.Table, Q: float, mu: float) -> tuple[float, float]:
    """(f11, f22) (N) of the centred left wheel under the vertical load Q (N), from the table:
    -Fx/xi and -Fy/eta at a creepage of 1e-7 (the linear, Kalker limit)."""
    eps = 1e-7
    N = Q / math.cos(_centred_gamma(table))
    fx = table.forces(0.0, 0.0, 0.0, eps, 0.0, 0.0, mu, N=N)
    fy = table.forces(0.0, 0.0, 0.0, 0.0, eps, 0.0, mu, N=N)
    return -float(fx["Fx_track"]) / eps, -float(np.nansum(fy["Fy"])) / eps


def _centred_gamma(table: lookup.Table) -> float:
    g = table.geometry(0.0, 0.0, 0.0)
    gap = np.where(g["valid"], g["gap"], np.inf)
    return float(g["gamma"][int(np.argmin(gap))])


def default_dt(table: lookup.Table, V: float, model: WheelsetModel) -> float:
    """The documented step (s): min(DT_MAX, 1 / rate),
    rate = 2 f / V max(1/m, e^2/I, r_c^2/I_spin)."""
    e, _ = centred_contact(table)
    f = max(creep_coefficients(table, model.axle_load / 2, model.mu))
    _, r_c = centred_contact(table)
    rate = 2.0 * f / V * max(1.0 / model.mass, e * e / model.yaw_inertia,
                             r_c * r_c / model.spin_inertia)
    return min(DT_MAX, 1.0 / rate)


def _params(table: lookup.Table, V: float, model: WheelsetModel) -> np.ndarray:
    return np.array([V, model.axle_load / 2, model.mu, model.mass, model.yaw_inertia,
                     model.spin_inertia, model.k_y, model.k_psi, model.c_y, model.c_psi],
                    dtype=np.float64)


def simulate(
    table: lookup.Table | str,
    V: float,
    y0: float,
    distance: float,
    model: WheelsetModel | None = None,
    psi0: float = 0.0,
    dt: float | None = None,
    record_every: int | None = None,
) -> SimulationResult:
    """Run the wheelset at speed ``V`` (m/s) over ``distance`` (m) from the lateral offset ``y0``
    (m) and yaw ``psi0`` (rad), at rest laterally. ``dt`` (s): RK4 step (default
    `default_dt`); ``record_every``: steps between recorded rows (default: every ~5 cm).

    Raises `lookup.OutsideTableError` when the pose leaves the table's grid (the message gives
    where), RuntimeError when the vertical load equilibrium of a wheel cannot be solved.
    """
    table = _open(table)
    model = model or WheelsetModel()
    if not (math.isfinite(V) and V > 0):
        raise ValueError(f"V = {V!r} m/s must be finite and > 0")
    if not (math.isfinite(distance) and distance > 0):
        raise ValueError(f"distance = {distance!r} m must be finite and > 0")
    if not (math.isfinite(y0) and math.isfinite(psi0)):
        raise ValueError("y0 and psi0 must be finite")
    dt = default_dt(table, V, model) if dt is None else float(dt)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r} s must be finite and > 0")
    nsteps = int(math.ceil(distance / (V * dt)))
    if record_every is None:
        record_every = max(1, int(round(0.05 / (V * dt))))
    if record_every < 1:
        raise ValueError(f"record_every = {record_every!r} must be >= 1")
    ws = _wheelset_functions(table)
    prm = _params(table, V, model)
    hist = np.empty((nsteps // record_every + 1, len(HISTORY)))
    state0 = np.array([y0, psi0, 0.0, 0.0, V / centred_contact(table)[1]])
    args = table.kernel_args()
    t0 = time.perf_counter()
    steps, status, creep_steps, calls, rows = _run(args, prm, *ws, state0, dt, nsteps,
                                                   record_every, hist)
    wall = time.perf_counter() - t0
    h = hist[:rows]
    if status & POSE_OUTSIDE:
        last = h[-1]
        raise lookup.OutsideTableError(
            f"V = {V} m/s: the wheelset left the table's pose grid after {steps * dt * V:.2f} m "
            f"(y = {1e3 * last[1]:.3f} mm, psi = {1e3 * last[2]:.3f} mrad, roll = "
            f"{1e3 * np.interp(last[1], ws[0], ws[1]):.3f} mrad; grid ty "
            f"[{1e3 * table.ty_range[0]:.1f}, {1e3 * table.ty_range[1]:.1f}] mm, roll "
            f"[{1e3 * table.roll[0]:.1f}, {1e3 * table.roll[-1]:.1f}] mrad, yaw "
            f"[{1e3 * table.yaw[0]:.1f}, {1e3 * table.yaw[-1]:.1f}] mrad)")
    if status & NO_CONTACT:
        last = h[-1]
        raise NoContactError(
            f"V = {V} m/s: the table gives a wheel no contact at y = {1e3 * last[1]:.4f} mm, "
            f"psi = {1e3 * last[2]:.4f} mrad, roll = {1e3 * np.interp(last[1], ws[0], ws[1]):.4f}"
            f" mrad after {steps * dt * V:.2f} m (inside the grid: no slot is valid there; the "
            "right wheel reads the table at -y, -roll, -psi)")
    if status & LOAD_FAILED:
        raise RuntimeError(f"V = {V} m/s: the vertical load equilibrium of a wheel failed after "
                           f"{steps * dt * V:.2f} m (a wheel unloaded or climbing?)")
    cols = {name: h[:, i].copy() for i, name in enumerate(HISTORY)}
    return SimulationResult(V=V, model=model, x=V * cols["t"], dt=dt, steps=steps,
                            wall_seconds=wall, lookup_calls=calls,
                            creep_outside_steps=creep_steps, **cols)


def contact_time_share(table: lookup.Table | str, result: SimulationResult) -> float:
    """Share of the loop's wall time spent in the contact evaluation (geometry, creepages,
    forces with the load iteration, for both wheels): the recorded states are replayed through
    the same right-hand side and the time per forces_point call is scaled to the loop's calls."""
    table = _open(table)
    states = np.ascontiguousarray(np.stack([result.y, result.psi, result.ydot, result.psidot,
                                            result.omega], axis=1))
    args = table.kernel_args()
    ws = _wheelset_functions(table)
    prm = _params(table, result.V, result.model)
    _replay(args, prm, *ws, states[:2], 1)  # compiled already by simulate(); warm the caches
    repeat = max(1, int(4 * result.steps / max(len(states), 1)))
    t0 = time.perf_counter()
    calls = _replay(args, prm, *ws, states, repeat)
    t = time.perf_counter() - t0
    return (t / calls) * result.lookup_calls / result.wall_seconds


# --------------------------------------------------------------------------- analysis


def cycles(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Full cycles of y(x) between consecutive upward zero crossings (linear interpolation).

    Returns (x_start (m), wavelength (m), amplitude (m): half the peak-to-peak of the cycle).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    i = np.flatnonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))
    xc = x[i] - y[i] * (x[i + 1] - x[i]) / (y[i + 1] - y[i])
    amp = np.array([0.5 * (y[a:b + 1].max() - y[a:b + 1].min()) for a, b in zip(i[:-1], i[1:],
                                                                              strict=True)])
    return xc[:-1], np.diff(xc), amp


def klingel(table: lookup.Table | str, amplitude: float) -> tuple[float, float, float, float]:
    """Klingel's wavelength at ``amplitude`` (m): (lambda (m), gamma_e (-), e (m), r_c (m)),
    gamma_e interpolated in the table's equivalent conicity, e and r_c from `centred_contact`."""
    table = _open(table)
    ws = table.wheelset()
    amp, con = ws["amplitude"], ws["conicity"]
    if not amp[0] <= amplitude <= amp[-1]:
        raise ValueError(f"amplitude {1e3 * amplitude:.3f} mm outside the table's conicity range "
                         f"[{1e3 * amp[0]:.2f}, {1e3 * amp[-1]:.2f}] mm")
    gamma_e = float(np.interp(amplitude, amp, con))
    e, r_c = centred_contact(table)
    return 2.0 * math.pi * math.sqrt(r_c * e / gamma_e), gamma_e, e, r_c


DECAYED = 0.05e-3  # m: a final amplitude below this is "decayed"
STEADY = 0.02  # relative amplitude change per wavelength below which a cycle is "steady"
FLANGE_GAMMA = 1.0  # rad: a loaded contact steeper than this is on the flange


@dataclass
class SweepPoint:
    """One run of a sweep: V (m/s), y0 (m); growth (1/m): d ln(amplitude)/dx over the last
    five cycles; amplitude (m) and wavelength (m) of the last cycle; flange: a contact steeper
    than FLANGE_GAMMA in the last cycle; outcome: "decays", "grows", "limit cycle" (steady
    within STEADY per wavelength, tread only) or "flange limit cycle", or why the run stopped."""

    V: float
    y0: float
    growth: float
    amplitude: float
    wavelength: float
    flange: bool
    outcome: str

    @property
    def sustained(self) -> bool:
        """The motion does not die out (grows or settles on a limit cycle)."""
        return self.outcome != "decays"


def classify(r: SimulationResult, y0: float) -> SweepPoint:
    """Summarise a run's last cycles (see `SweepPoint`)."""
    xs, lam, amp = cycles(r.x, r.y)
    if amp.size < 2:
        a = float(np.max(np.abs(r.y[r.x >= r.x[-1] / 2])))
        return SweepPoint(r.V, y0, math.nan, a, math.nan, False,
                          "decays" if a < DECAYED else "no oscillation")
    k = max(0, amp.size - 6)
    growth = math.log(amp[-1] / amp[k]) / (xs[-1] - xs[k])
    last = r.x >= xs[-1]
    flange = bool(max(r.gamma_left[last].max(), r.gamma_right[last].max()) > FLANGE_GAMMA)
    if amp[-1] < DECAYED or (growth * lam[-1] < -STEADY and not flange):
        outcome = "decays"
    elif abs(growth) * lam[-1] <= STEADY:
        outcome = "flange limit cycle" if flange else "limit cycle"
    else:
        outcome = "grows" if growth > 0 else "decays"
    return SweepPoint(r.V, y0, growth, float(amp[-1]), float(lam[-1]), flange, outcome)


def _run_point(table, V, y0, distance, model) -> SweepPoint:
    try:
        return classify(simulate(table, V, y0, distance, model), y0)
    except (lookup.OutsideTableError, NoContactError) as exc:
        return SweepPoint(V, y0, math.nan, math.nan, math.nan, True, f"stopped: {exc}")


def speed_sweep(table: lookup.Table | str, speeds, y0: float, distance: float,
                model: WheelsetModel | None = None) -> list[SweepPoint]:
    """Simulate each speed (m/s) from ``y0`` (m) over ``distance`` (m) and classify the motion."""
    table = _open(table)
    return [_run_point(table, float(V), y0, distance, model) for V in speeds]


def critical_speed(table: lookup.Table | str, points: list[SweepPoint], distance: float,
                   model: WheelsetModel | None = None, tol: float = 0.5) -> float:
    """Lowest speed (m/s) of sustained motion from the sweep's ``y0``: bisection to ``tol``
    (m/s) between the last decaying and the first sustained speed of ``points`` (sorted by
    speed); NaN if the sweep never changes from decaying to sustained."""
    table = _open(table)
    for a, b in zip(points[:-1], points[1:], strict=True):
        if not a.sustained and b.sustained:
            lo, hi = a.V, b.V
            while hi - lo > tol:
                mid = 0.5 * (lo + hi)
                if _run_point(table, mid, a.y0, distance, model).sustained:
                    hi = mid
                else:
                    lo = mid
            return 0.5 * (lo + hi)
    return math.nan


def flange_contact(table: lookup.Table | str) -> float:
    """Shift y (m) of the left wheel's flange contact: the first y >= 0 of the table's
    ``wheelset/`` functions where its contact angle exceeds FLANGE_GAMMA (NaN if none)."""
    ws = _open(table).wheelset()
    k = np.flatnonzero((ws["y"] >= 0.0) & (ws["gamma_left"] > FLANGE_GAMMA))
    return float(ws["y"][k[0]]) if k.size else math.nan


def require_flange_roll(table: lookup.Table | str, y0: float) -> None:
    """Refuse (ValueError) a table whose roll range does not cover the rigid roll of the
    wheelset for |y| up to the flange contact and the start ``y0`` (m) of a flange sweep: the
    runs would leave the pose grid (every point of the sweep NaN)."""
    table = _open(table)
    ws = table.wheelset()
    yf = flange_contact(table)
    reach = max(abs(y0), yf if math.isfinite(yf) else 0.0)
    span = np.abs(ws["y"]) <= reach + 1e-12
    roll = ws["roll"][span]
    lo, hi = float(table.roll[0]), float(table.roll[-1])
    if lo <= roll.min() and roll.max() <= hi:
        return
    k = int(np.argmax(np.maximum(roll - hi, lo - roll)))
    roll_f = float(np.interp(yf, ws["y"], ws["roll"])) if math.isfinite(yf) else math.nan
    raise ValueError(
        f"{table.path}: its roll range [{1e3 * lo:+.1f}, {1e3 * hi:+.1f}] mrad does not cover "
        f"the rigid roll of the flange sweep: {1e3 * float(roll[k]):+.2f} mrad at y = "
        f"{1e3 * float(ws['y'][span][k]):+.2f} mm (flange contact at {1e3 * yf:.2f} mm, rigid "
        f"roll {1e3 * roll_f:+.2f} mrad there; sweep start y0 = {1e3 * y0:.2f} mm): the runs "
        "would leave the pose grid (every point of the sweep NaN). Use a table whose roll range "
        "covers it (the default table: +-10 mrad) or skip the flange sweep with --flange-y0 0")


def bifurcation(table: lookup.Table | str, speeds, y0s, distance: float,
                model: WheelsetModel | None = None) -> dict[float, list[SweepPoint]]:
    """Bifurcation diagram data: a `speed_sweep` from each start offset of ``y0s`` (m), e.g. a
    small one (the centred branch and the tread limit cycle above the critical speed) and one
    at the flange (the flange limit cycle). {y0: [SweepPoint per speed]}."""
    table = _open(table)
    return {float(y0): speed_sweep(table, speeds, float(y0), distance, model) for y0 in y0s}


_MARKERS = {"decays": ("o", "none"), "limit cycle": ("o", None), "flange limit cycle": ("s", None),
            "grows": ("^", None)}


def plot_hunting(path: str | Path, branches: dict[float, list[SweepPoint]],
                 runs: list[tuple[str, SimulationResult]], critical: dict[float, float],
                 flange_y: float = math.nan):
    """The figure of the example: the bifurcation diagram (last-cycle amplitude of the lateral
    displacement (mm) against the speed, one branch per start offset, the bisected critical
    speeds, the flange contact), then per run the lateral displacement y (mm) and the yaw psi
    (mrad) over the distance (m). Returns the saved matplotlib figure."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12.0, 3.6 + 2.4 * len(runs)), layout="constrained")
    grid = fig.add_gridspec(1 + len(runs), 2, height_ratios=[1.6] + [1.0] * len(runs))
    ax = fig.add_subplot(grid[0, :])
    for k, (y0, pts) in enumerate(branches.items()):
        color = f"C{3 * k}"
        v = np.array([q.V for q in pts])
        a = np.array([1e3 * q.amplitude for q in pts])
        ax.plot(v, a, "-", color=color, lw=1.0, alpha=0.6, gid=f"branch_{k}",
                label=f"from y0 = {1e3 * y0:.1f} mm")
        for q in pts:
            mk, face = _MARKERS.get(q.outcome, ("x", None))
            y = 1e3 * q.amplitude if math.isfinite(q.amplitude) else 0.0
            ax.plot(q.V, y, mk, color=color, mfc=face, ms=9 - 3 * min(k, 1), ls="none")
        vc = critical.get(y0, math.nan)
        if math.isfinite(vc):
            ax.axvline(vc, color=color, ls="--", lw=0.9,
                       label=f"critical speed from {1e3 * y0:.1f} mm: {vc:.1f} m/s "
                       f"({3.6 * vc:.0f} km/h)")
    if math.isfinite(flange_y):
        ax.axhline(1e3 * flange_y, color="0.4", ls=":", lw=1.0,
                   label=f"flange contact y = {1e3 * flange_y:.2f} mm")
    for outcome, (mk, face) in _MARKERS.items():
        ax.plot([], [], mk, color="0.3", mfc=face, ls="none", label=outcome)
    ax.set_xlabel("speed V (m/s)")
    ax.set_ylabel("amplitude of the last cycle of y (mm)")
    ax.set_ylim(bottom=0.0)
    kmh = ax.secondary_xaxis("top", functions=(lambda v: 3.6 * v, lambda v: v / 3.6))
    kmh.set_xlabel("speed (km/h)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", ncol=2)
    ax.set_title("bifurcation diagram: limit-cycle amplitude of the lateral displacement "
                 "(open: decays, ^: still growing at the end of the run; the first branch's "
                 "markers larger)", fontsize=9)
    for i, (label, r) in enumerate(runs, start=1):
        ay, ap = fig.add_subplot(grid[i, 0]), fig.add_subplot(grid[i, 1])
        ay.plot(r.x, 1e3 * r.y, lw=1.0, color="C0", gid="y")
        ap.plot(r.x, 1e3 * r.psi, lw=1.0, color="C2", gid="psi")
        ay.set_ylabel("lateral y (mm)")
        ap.set_ylabel("yaw ψ (mrad)")
        ay.set_title(label, fontsize=8, loc="left")
        for a in (ay, ap):
            a.grid(alpha=0.3)
            a.set_xlabel("distance x (m)" if i == len(runs) else "")
    fig.savefig(path, dpi=110)
    return fig


# --------------------------------------------------------------------------- CLI


def _parse_range(text: str) -> np.ndarray:
    lo, hi, step = (float(v) for v in text.split(":"))
    return np.arange(lo, hi + 0.5 * step, step)


@click.command(help=__doc__.split("\n")[0]
               + "\n\nTABLE: contact table (zarr directory or HDF5 file).")
@click.argument("table_path", metavar="TABLE", type=click.Path(exists=True, path_type=Path))
@click.option("--low-speed", type=float, default=5.0, show_default=True,
              help="kinematic run speed [m/s]")
@click.option("--y0", "y0_mm", type=float, default=4.0, show_default=True,
              help="initial lateral offset of the kinematic run [mm]")
@click.option("--y0-small", type=float, default=1.0, show_default=True,
              help="small initial offset of the first sweep [mm]")
@click.option("--flange-y0", type=float, default=6.5, show_default=True,
              help="initial offset of the second sweep, at the flange [mm]; 0: no flange sweep")
@click.option("--sweep", default="20:90:5", show_default=True,
              help="speed sweep MIN:MAX:STEP [m/s]")
@click.option("--distance", type=float, default=250.0, show_default=True,
              help="sweep run length [m]")
@click.option("--plot", "plot_path", default="hunting.png", show_default=True,
              help="PNG: bifurcation diagram, lateral shift and yaw over the distance")
def main(table_path: Path, low_speed: float, y0_mm: float, y0_small: float, flange_y0: float,
         sweep: str, distance: float, plot_path: str) -> None:
    table = lookup.open_table(table_path)
    if flange_y0:
        try:
            require_flange_roll(table, 1e-3 * flange_y0)
        except ValueError as exc:
            raise click.ClickException(str(exc)) from None
    model = WheelsetModel()
    print(f"table {table.path}; model {model} (k_psi = {model.k_psi:.3g} N m/rad)")
    f11, f22 = creep_coefficients(table, model.axle_load / 2, model.mu)
    print(f"creep coefficients of the centred wheel: f11 = {f11 / 1e6:.2f} MN, "
          f"f22 = {f22 / 1e6:.2f} MN")

    soft = WheelsetModel(k_y=0.0, k_x=0.0)
    simulate(table, low_speed, 1e-3 * y0_mm, 0.5, soft)  # load the compiled loop (not timed)
    r0 = simulate(table, low_speed, 1e-3 * y0_mm, 80.0, soft, record_every=1)
    xs, lam, amp = cycles(r0.x, r0.y)
    print(f"\nkinematic run: free wheelset (k_y = k_x = 0) at V = {low_speed} m/s, "
          f"y0 = {y0_mm} mm, dt = {1e3 * r0.dt:.3f} ms")
    print("  cycle  x0 (m)  amplitude (mm)  wavelength (m)  Klingel (m)  gamma_e   error")
    for k, (x_, l_, a_) in enumerate(zip(xs, lam, amp, strict=True)):
        lk, ge, e, rc = klingel(table, a_)
        print(f"  {k:5d} {x_:7.2f} {1e3 * a_:13.3f} {l_:15.3f} {lk:12.3f} {ge:9.4f} "
              f"{100 * (l_ / lk - 1):+6.2f} %")
    print(f"  (e = {e:.4f} m, r_c = {rc:.5f} m)")
    share = contact_time_share(table, r0)
    print(f"\nloop speed: {r0.steps} RK4 steps in {r0.wall_seconds:.3f} s = "
          f"{r0.steps_per_second:,.0f} steps/s ({r0.lookup_calls / r0.steps:.2f} forces_point "
          f"calls per step, 8 evaluations of a wheel); contact evaluation: "
          f"{100 * share:.0f} % of the loop time")

    speeds = _parse_range(sweep)
    print(f"\nspeed sweep over {distance} m, default model (k_psi = {model.k_psi:.3g} N m/rad):")
    vcs = {}
    flange_speed = math.inf
    branches = bifurcation(table, speeds, [1e-3 * y0_small] + ([1e-3 * flange_y0] if flange_y0
                                                               else []), distance, model)
    for y0, pts in branches.items():
        print(f"  from y0 = {1e3 * y0:.1f} mm:")
        for q in pts:
            print(f"    V = {q.V:6.1f} m/s ({3.6 * q.V:4.0f} km/h): {q.outcome:<18s} growth "
                  f"{q.growth:+.2e} 1/m, last cycle: amplitude {1e3 * q.amplitude:5.2f} mm, "
                  f"wavelength {q.wavelength:6.2f} m")
        vcs[y0] = critical_speed(table, pts, distance, model)
        flange_speed = min([q.V for q in pts if q.outcome == "flange limit cycle"] + [flange_speed])
        print(f"  critical speed (lowest sustained) from y0 = {1e3 * y0:.1f} mm: "
              f"{vcs[y0]:.1f} m/s ({3.6 * vcs[y0]:.0f} km/h)")
    runs = [(f"free wheelset (k_y = k_x = 0), V = {low_speed} m/s, y0 = {y0_mm} mm: "
             f"kinematic motion, Klingel lambda = {klingel(table, amp[0])[0]:.2f} m at "
             f"{1e3 * amp[0]:.2f} mm, simulated {lam[0]:.2f} m", r0)]
    y_run = max(branches)  # the runs plotted start from the largest offset (the flange)
    vc = vcs[y_run]
    for V in [*((0.9 * vc, 1.1 * vc) if math.isfinite(vc) else ()),
              *((flange_speed,) if math.isfinite(flange_speed) else ())]:
        try:
            r = simulate(table, V, y_run, distance, model)
        except (lookup.OutsideTableError, NoContactError) as exc:
            print(f"  not plotted: {exc}")
            continue
        q = classify(r, y_run)
        runs.append((f"suspended wheelset, V = {V:.1f} m/s ({3.6 * V:.0f} km/h), y0 = "
                     f"{1e3 * y_run:.1f} mm: {q.outcome}", r))
    plot_hunting(plot_path, branches, runs, vcs, flange_contact(table))
    print(f"\nplot: {plot_path}")


if __name__ == "__main__":
    main()
