"""The direct contact model: contact search → Hertz → Kalker → FASTSIM, per contact.

This is the reference the tables are checked against, and the table builder calls the same
functions (:func:`pose_contacts` fills the pose table), so a table node equals a direct call.
Load sharing between simultaneous contacts uses the runtime's multi-Hertzian rule
(:func:`lookup.physics.share_load`), the one place it is written. SI units; signs as in
docs/CONVENTIONS.md (forces of the rail on the wheel, contact frame, left pair).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lookup.physics import share_load
from tablegen.contact.placement import Placement
from tablegen.contact.search import MIN_DEPTH, search_batch
from tablegen.mechanics.creep_model import CreepModel
from tablegen.mechanics.fastsim import TABLE_NX, TABLE_NY
from tablegen.mechanics.hertz import E_STEEL, NU_STEEL, SIGMA_MAX, hertz, hertz_constants
from tablegen.mechanics.kalker import creep_coefficients
from tablegen.profiles import Profile


@dataclass(frozen=True)
class Material:
    """Elastic constants of wheel and rail (both the same): E (Pa), nu (-)."""

    E: float = E_STEEL
    nu: float = NU_STEEL

    def __post_init__(self) -> None:
        if not (self.E > 0 and 0 <= self.nu < 0.5):
            raise ValueError(
                f"material: need E > 0 and 0 <= nu < 0.5, got E={self.E}, nu={self.nu}")

    @property
    def G(self) -> float:
        """Shear modulus E / (2 (1 + nu)), Pa."""
        return self.E / (2.0 * (1.0 + self.nu))


def contact_properties(A: np.ndarray, B: np.ndarray, hertz_ok: np.ndarray,
                       material: Material) -> dict[str, np.ndarray]:
    """Per-unit-load Hertz constants and Kalker coefficients of contacts with curvatures A, B.

    Returns arrays of the input shape: ``a1``, ``b1`` (m/N^(1/3)), ``k_hertz`` (N/m^1.5),
    ``a_over_b``, ``c11``, ``c22``, ``c23`` (-); NaN where there is no contact or no Hertzian
    centre (``hertz_ok`` False, or A/B beyond Hertz's supported range: a nearly conformal
    contact, as a gap minimum becomes just before it folds away). Ellipses beyond Kalker's
    table use his slender asymptotes.
    """
    ok = np.asarray(hertz_ok, dtype=bool) & np.isfinite(A) & np.isfinite(B) & (A > 0) & (B > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ok &= np.abs(np.log(A / B)) <= SIGMA_MAX  # beyond: nearly conformal, no Hertz ellipse
    out = {k: np.full(np.shape(A), np.nan) for k in
           ("a1", "b1", "k_hertz", "a_over_b", "c11", "c22", "c23")}
    if np.any(ok):
        h = hertz_constants(A[ok], B[ok], material.E, material.nu)
        c = creep_coefficients(h.a_over_b, material.nu)
        for name, v in (("a1", h.a1), ("b1", h.b1), ("k_hertz", h.k), ("a_over_b", h.a_over_b),
                        ("c11", c.c11), ("c22", c.c22), ("c23", c.c23)):
            out[name][ok] = v
    return out


_SEARCH_TO_TABLE = {"y": "y_contact", "z": "z_contact", "x": "x_contact"}
DEPTH_CAP = 1e-3
"""Depths (m) beyond this count as this in the fold margin: a lone contact has depth inf."""


def fold_margin(depth: np.ndarray) -> np.ndarray:
    """The pose table's ``margin`` (m^(2/3)) of contacts of depth ``depth`` (m, the search's
    depth below the barrier): min(depth, DEPTH_CAP)^(2/3) - MIN_DEPTH^(2/3). Where a gap
    minimum folds away its depth falls like (distance to the fold)^1.5, so the margin falls
    linearly, through zero where the search stops finding the contact."""
    return np.minimum(depth, DEPTH_CAP) ** (2.0 / 3.0) - MIN_DEPTH ** (2.0 / 3.0)


def pose_contacts(wheel: Profile, rail: Profile, ty: np.ndarray, roll: np.ndarray,
                  yaw: np.ndarray, placement: Placement, material: Material,
                  max_contacts: int = 4) -> dict[str, np.ndarray]:
    """Contact search plus Hertz and Kalker at many poses (the pose-table content).

    ``ty`` (m), ``roll``, ``yaw`` (rad): 1-D arrays of one length. Returns the pose-table fields
    (``lookup.format.POSE_FIELDS`` names) with shape (npose, max_contacts), candidates in wheel
    order, NaN-padded; contacts without a Hertzian centre are dropped (NaN) from every field;
    and ``dz`` (npose,), m. ``margin`` is `fold_margin` of the search's depth (m^(2/3)); the
    table builder follows it to each fold and stores the signed distance to the fold instead
    (`tablegen.table.slots.fold_distance`).
    """
    res = search_batch(wheel, rail, ty, roll, yaw, placement, max_contacts=max_contacts)
    out = {_SEARCH_TO_TABLE.get(k, k): np.asarray(res[k], dtype=float)
           for k in ("gap", "y_wheel", "y_rail", "y", "z", "x", "gamma", "r", "A", "B",
                     "R_wheel", "R_rail")}
    out["margin"] = fold_margin(np.asarray(res["depth"], dtype=float))
    ok = np.asarray(res["hertz_ok"], dtype=bool) & np.isfinite(out["gap"])
    out.update(contact_properties(out["A"], out["B"], ok, material))
    ok &= np.isfinite(out["k_hertz"])
    for v in out.values():
        v[~ok] = np.nan
    out["dz"] = np.asarray(res["dz"], dtype=float)
    return out


@dataclass(frozen=True)
class DirectForces:
    """Forces of the rail on the wheel per contact (arrays over the loaded candidates).

    Fx, Fy (N), Mz (N m) in each contact frame; N (N) normal load; a, b (m) semi-axes; p0 (Pa);
    gamma (rad); y_wheel, y_rail (m); gap (m); approach (m, common to all contacts).
    """

    Fx: np.ndarray
    Fy: np.ndarray
    Mz: np.ndarray
    N: np.ndarray
    a: np.ndarray
    b: np.ndarray
    p0: np.ndarray
    gamma: np.ndarray
    y_wheel: np.ndarray
    y_rail: np.ndarray
    gap: np.ndarray
    approach: float


def contact_forces(wheel: Profile, rail: Profile, ty: float, roll: float, yaw: float,
                   N: float, xi, eta, phi, mu: float, placement: Placement | None = None,
                   material: Material | None = None, nx: int = TABLE_NX, ny: int = TABLE_NY,
                   scheme: str = "midpoint", max_contacts: int = 4,
                   bound: str = "parabolic", creep: CreepModel | None = None) -> DirectForces:
    """Direct path at one pose: search, share the total normal load ``N`` (N) among the
    candidates (multi-Hertz: N_k = k_k (δ − gap_k)^1.5), Hertz at each N_k (exact solve, not the
    table's per-unit-load scaling), Kalker, FASTSIM (``nx`` × ``ny``, ``scheme``, traction
    ``bound`` as in `tablegen.mechanics.fastsim.fastsim`), or the tangential forces of
    ``creep`` (a `CreepModel`: FASTSIM with its settings, or the exact theory) instead.

    ``xi``, ``eta`` (-), ``phi`` (1/m): creepages of each contact in its contact frame (scalars
    apply to every contact, or arrays over the candidates in wheel order); ``mu`` friction.
    Only contacts with N_k > 0 are returned.
    """
    placement = placement or Placement()
    material = material or Material()
    p = pose_contacts(wheel, rail, np.array([ty]), np.array([roll]), np.array([yaw]), placement,
                      material, max_contacts)
    cand = np.isfinite(p["k_hertz"][0])
    gap = np.where(cand, p["gap"][0], np.inf)
    k = np.where(cand, p["k_hertz"][0], 0.0)
    delta = share_load(gap, k, cand, float(N))
    if not np.isfinite(delta):
        raise ValueError(f"no Hertzian contact at ty={ty}, roll={roll}, yaw={yaw}")
    Nk = np.where(cand & (delta > gap), k * np.clip(delta - gap, 0, None) ** 1.5, 0.0)
    xi, eta, phi = (np.broadcast_to(np.asarray(v, dtype=float), cand.shape) for v in (xi, eta, phi))
    on = Nk > 0
    h = hertz(p["A"][0][on], p["B"][0][on], Nk[on], material.E, material.nu)
    a, b = h.a, h.b
    creep = creep or CreepModel(scheme=scheme, bound=bound, nx=nx, ny=ny, nu=material.nu)
    Fx, Fy, Mz = creep.forces(a, b, xi[on], eta[on], phi[on], Nk[on], mu, material.G,
                              p["c11"][0][on], p["c22"][0][on], p["c23"][0][on])
    return DirectForces(Fx=Fx, Fy=Fy, Mz=Mz, N=Nk[on], a=a, b=b, p0=h.p0,
                        gamma=p["gamma"][0][on], y_wheel=p["y_wheel"][0][on],
                        y_rail=p["y_rail"][0][on], gap=p["gap"][0][on], approach=float(delta))
