"""Equivalent conicity from a rolling-radius-difference function (EN 15302, integration method).

The kinematic (creep-free) motion of a rigid wheelset on straight track obeys

    y'' = -Δr(y) / (2 e0 r0)                                   (' = d/dx, x along the track)

with Δr = r_left - r_right (m), e0 half the lateral distance between the contact points (m) and
r0 the nominal rolling radius (m).  Multiplying by y' and integrating once gives the energy
integral y'^2 = (E - V(y)) / (e0 r0) with the potential V(y) = ∫ Δr dy.  A motion of amplitude ŷ
oscillates between the turning points y1 < y2 with V(y1) = V(y2) = E and y2 - y1 = 2ŷ; it need
not be centred on y = 0 (an asymmetric Δr with Δr(0) ≠ 0, EN 15302 cases with unequal wheel
diameters).  Its wavelength is

    λ = 2 √(e0 r0) ∫_{y1}^{y2} dy / √(E - V(y))

and the equivalent conicity is the cone angle of the Klingel formula λ = 2π √(e0 r0 / tan γe)
with the same wavelength:  tan γe = e0 r0 (2π/λ)^2 = (π / ∫ dy/√(E - V))^2.  e0 and r0 cancel
exactly in tan γe (they set the length scale of the motion only); they matter for λ.

This is the standard's integration method (EN 15302 Annex B, the procedure that reproduces its
reference results).  Here Δr is interpolated linearly between the given points, V is integrated
exactly (piecewise quadratic), the turning points are found with brentq and the wavelength
integral is taken over y = m - ŷ cos θ, which removes the inverse-square-root end singularities.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.optimize import brentq

from tablegen.errors import TablegenError

__all__ = [
    "ConicityError",
    "conicity_from_delta_r",
    "conicity_simple",
    "kinematic_wavelength",
    "max_amplitude",
]

_N_QUAD = 2048  # Gauss-Legendre nodes in θ ∈ [0, π] for the wavelength integral
_X, _W = np.polynomial.legendre.leggauss(_N_QUAD)
# the nodes are symmetric about θ = π/2: keep the half near θ = 0 (accurate small angles)
# and use it from both turning points
_THETA = 0.5 * np.pi * (_X[: _N_QUAD // 2] + 1.0)
_WEIGHT = 0.5 * np.pi * _W[: _N_QUAD // 2]


class ConicityError(TablegenError, ValueError):
    """A Δr function or an amplitude for which the kinematic motion is not defined."""


class _Potential:
    """V(y) = ∫_{y[0]}^{y} Δr dy for Δr interpolated linearly between the nodes (exact)."""

    def __init__(self, y: np.ndarray, delta_r: np.ndarray) -> None:
        self.y = y
        self.dr = delta_r
        h = np.diff(y)
        self.nodes = np.concatenate(([0.0], np.cumsum(0.5 * h * (delta_r[1:] + delta_r[:-1]))))

    def delta_r(self, yq: np.ndarray | float) -> np.ndarray:
        return np.interp(yq, self.y, self.dr)

    def _segment(self, yq: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.y, yq, side="right") - 1, 0, self.y.size - 2)

    def __call__(self, yq: np.ndarray | float) -> np.ndarray:
        yq = np.asarray(yq, dtype=float)
        i = self._segment(yq)
        t = yq - self.y[i]
        slope = (self.dr[i + 1] - self.dr[i]) / (self.y[i + 1] - self.y[i])
        return self.nodes[i] + self.dr[i] * t + 0.5 * slope * t * t

    def rise(self, a: float, d: np.ndarray | float) -> np.ndarray:
        """V(a + d) - V(a) = ∫_a^{a+d} Δr dy, accurate for tiny offsets d (a scalar, d signed)."""
        d = np.asarray(d, dtype=float)
        b = a + d
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        ilo, ihi = self._segment(lo), self._segment(hi)
        da, db = self.delta_r(a), self.delta_r(b)
        dlo, dhi = np.where(d >= 0.0, da, db), np.where(d >= 0.0, db, da)
        # the last piece as |d| minus the rest: the pieces add up to |d| without roundoff
        apart = (
            0.5 * (self.y[ilo + 1] - lo) * (dlo + self.dr[ilo + 1])
            + (self.nodes[ihi] - self.nodes[np.minimum(ilo + 1, ihi)])
            + 0.5 * (np.abs(d) - (self.y[ihi] - lo)) * (self.dr[ihi] + dhi)
        )
        return np.where(ilo == ihi, 0.5 * d * (da + db), np.where(d >= 0.0, apart, -apart))


def _validate(y: npt.ArrayLike, delta_r: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    y = np.asarray(y, dtype=float)
    delta_r = np.asarray(delta_r, dtype=float)
    if y.ndim != 1 or delta_r.shape != y.shape:
        raise ConicityError(
            f"y and delta_r must be 1-D arrays of equal length, got shapes {y.shape} and "
            f"{delta_r.shape}"
        )
    if y.size < 3:
        raise ConicityError(f"need at least 3 points of the Δr function, got {y.size}")
    for name, arr in (("y", y), ("delta_r", delta_r)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise ConicityError(f"{name}[{bad[0]}] = {arr[bad[0]]} is not finite")
    steps = np.diff(y)
    if np.any(steps <= 0.0):
        k = int(np.flatnonzero(steps <= 0.0)[0])
        raise ConicityError(
            f"y must increase strictly: y[{k}] = {y[k]!r} m, y[{k + 1}] = {y[k + 1]!r} m"
        )
    return y, delta_r


def _validate_amplitudes(amplitudes: npt.ArrayLike) -> np.ndarray:
    a = np.asarray(amplitudes, dtype=float)
    bad = np.flatnonzero(~(np.isfinite(a) & (a > 0.0)).ravel())
    if bad.size:
        raise ConicityError(
            f"amplitudes must be finite and > 0 (m), got {a.ravel()[bad[0]]!r} at index {bad[0]}"
        )
    return a


def _equilibrium(pot: _Potential) -> float:
    """The centre of the motion: the zero of Δr where it turns from - to + (nearest y = 0)."""
    y, dr = pot.y, pot.dr
    exact = np.flatnonzero(dr == 0.0)
    rising = np.flatnonzero((dr[:-1] < 0.0) & (dr[1:] > 0.0))
    candidates = [float(y[k]) for k in exact]
    candidates += [float(y[k] - dr[k] * (y[k + 1] - y[k]) / (dr[k + 1] - dr[k])) for k in rising]
    if not candidates:
        raise ConicityError(
            f"Δr never changes sign from - to + on y = [{y[0]:.6g}, {y[-1]:.6g}] m "
            f"(Δr from {dr.min():.6g} to {dr.max():.6g} m): no centring kinematic motion"
        )
    return min(candidates, key=abs)


def _well_edges(pot: _Potential, y0: float) -> tuple[float, float, float]:
    """Largest energy of a motion around y0 that stays inside the y range; its turning points."""
    e_left, e_right = float(pot(pot.y[0])), float(pot(pot.y[-1]))
    if e_left <= e_right:
        y1 = float(pot.y[0])
        y2 = brentq(lambda s: float(pot(s)) - e_left, y0, float(pot.y[-1]), xtol=1e-15)
        return e_left, y1, y2
    y2 = float(pot.y[-1])
    y1 = brentq(lambda s: float(pot(s)) - e_right, float(pot.y[0]), y0, xtol=1e-15)
    return e_right, y1, y2


def max_amplitude(y: npt.ArrayLike, delta_r: npt.ArrayLike) -> float:
    """Largest amplitude ŷ (m) whose kinematic motion stays inside the given y range (m)."""
    y, delta_r = _validate(y, delta_r)
    pot = _Potential(y, delta_r)
    y0 = _equilibrium(pot)
    _, y1, y2 = _well_edges(pot, y0)
    return 0.5 * (y2 - y1)


def _turning_points(pot: _Potential, y0: float, amplitude: float) -> tuple[float, float]:
    """y1 < y0 < y2 with V(y1) = V(y2) and y2 - y1 = 2 ŷ (the difference is monotonic in y1)."""
    _, edge1, edge2 = _well_edges(pot, y0)
    a_max = 0.5 * (edge2 - edge1)
    if amplitude > a_max * (1.0 + 1e-9):
        raise ConicityError(
            f"amplitude {amplitude * 1e3:.4g} mm exceeds the largest motion the Δr function "
            f"covers ({a_max * 1e3:.4g} mm on y = [{pot.y[0] * 1e3:.4g}, {pot.y[-1] * 1e3:.4g}] mm)"
        )
    if amplitude >= a_max:
        return edge1, edge2
    span = 2.0 * amplitude

    def mismatch(y1: float) -> float:
        return float(pot.rise(y1, span))

    lo = max(edge1, y0 - span)
    hi = min(y0, edge2 - span)
    y1 = brentq(mismatch, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    return y1, y1 + span


def _period_integral(pot: _Potential, y1: float, y2: float, amplitude: float) -> float:
    """∫_{y1}^{y2} dy / √(E - V(y)) (√m), E = V(y1) = V(y2)."""
    inner = pot.y[(pot.y > y1) & (pot.y < y2)]
    if inner.size:
        e = max(float(pot(y1)), float(pot(y2)))
        v_inner = pot(inner)
        # a barrier, not the roundoff of a node that sits on a turning point
        if np.any(v_inner - e > 1e-9 * (e - v_inner.min())):
            k = int(np.argmax(v_inner))
            raise ConicityError(
                f"Δr changes sign more than once inside the motion of amplitude "
                f"{amplitude * 1e3:.4g} mm (potential barrier near y = {inner[k] * 1e3:.4g} mm): "
                "the kinematic motion is not a single oscillation"
            )
    # y = y1 + 2ŷ sin²(θ/2) from the left turning point, y = y2 - 2ŷ sin²(θ/2) from the right
    offset = 2.0 * amplitude * np.sin(0.5 * _THETA) ** 2
    tiny = np.finfo(float).tiny
    depth_left = np.maximum(-pot.rise(y1, offset), tiny)
    depth_right = np.maximum(-pot.rise(y2, -offset), tiny)
    jac = _WEIGHT * amplitude * np.sin(_THETA)
    return float(np.sum(jac / np.sqrt(depth_left)) + np.sum(jac / np.sqrt(depth_right)))


def kinematic_wavelength(
    y: npt.ArrayLike,
    delta_r: npt.ArrayLike,
    amplitudes: npt.ArrayLike,
    r0: float = 0.46,
    e0: float = 0.75,
) -> np.ndarray:
    """Wavelength λ (m) of the kinematic wheelset motion y'' = -Δr(y)/(2 e0 r0) of amplitude ŷ.

    y: lateral wheelset displacements (m, strictly increasing); delta_r: Δr = r_left - r_right
    at y (m); amplitudes: ŷ (m, > 0, half the distance between the turning points); r0: nominal
    rolling radius (m); e0: half the lateral distance between the contact points (m).
    Returns λ with the shape of `amplitudes`.  Raises ConicityError for bad input, an amplitude
    whose motion leaves the y range, or a Δr without a single centring zero inside the motion.
    """
    y, delta_r = _validate(y, delta_r)
    amps = _validate_amplitudes(amplitudes)
    if not (np.isfinite(r0) and r0 > 0.0 and np.isfinite(e0) and e0 > 0.0):
        raise ConicityError(f"r0 and e0 must be finite and > 0 (m), got r0={r0!r}, e0={e0!r}")
    pot = _Potential(y, delta_r)
    y0 = _equilibrium(pot)
    out = np.empty(amps.shape)
    for idx, amp in np.ndenumerate(amps):
        y1, y2 = _turning_points(pot, y0, float(amp))
        out[idx] = 2.0 * np.sqrt(e0 * r0) * _period_integral(pot, y1, y2, float(amp))
    return out


def conicity_from_delta_r(
    y: npt.ArrayLike,
    delta_r: npt.ArrayLike,
    amplitudes: npt.ArrayLike,
    r0: float = 0.46,
    e0: float = 0.75,
) -> np.ndarray:
    """Equivalent conicity tan γe (-) per EN 15302 from a Δr function, at the amplitudes ŷ.

    tan γe = e0 r0 (2π/λ)^2 with λ from `kinematic_wavelength` (same arguments, SI: m).  The
    result does not depend on e0 and r0 (they cancel); a conical wheel of slope γ on knife-edge
    rails, Δr = 2 y tan γ, gives tan γe = tan γ at every amplitude.  Returns an array with the
    shape of `amplitudes`.
    """
    lam = kinematic_wavelength(y, delta_r, amplitudes, r0=r0, e0=e0)
    return e0 * r0 * (2.0 * np.pi / lam) ** 2


def conicity_simple(
    y: npt.ArrayLike, delta_r: npt.ArrayLike, amplitudes: npt.ArrayLike
) -> np.ndarray:
    """The simple secant conicity (Δr(ŷ) - Δr(-ŷ)) / (4 ŷ) (-), i.e. Δr(ŷ)/(2ŷ) for an odd Δr.

    y and amplitudes in m, delta_r in m, Δr interpolated linearly; the amplitudes must lie in
    the y range on both sides of y = 0.
    """
    y, delta_r = _validate(y, delta_r)
    amps = _validate_amplitudes(amplitudes)
    reach = min(-y[0], y[-1])
    if np.any(amps > reach):
        raise ConicityError(
            f"amplitude {amps.max() * 1e3:.4g} mm outside the Δr range "
            f"[{y[0] * 1e3:.4g}, {y[-1] * 1e3:.4g}] mm"
        )
    return (np.interp(amps, y, delta_r) - np.interp(-amps, y, delta_r)) / (4.0 * amps)
