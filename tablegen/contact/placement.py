"""Placement of the LEFT wheel and rail profiles in the track (pair) frame, wheelset centred.

Track frame (docs/CONVENTIONS.md): x running direction, y to the left, z up; the left wheel and
rail at y > 0. At ty = 0, roll = 0, yaw = 0:

- Rail: the upright rail profile (y from its head centre line, gauge side y < 0, z up) is
  inclined by ``rail_angle`` = atan(inclination) about +x, which tilts the head towards the
  track centre, and translated:  (Y, Z) = (rail_y0, rail_z0) + Rot(rail_angle) (y, z) with
  Rot(a) (y, z) = (y cos a - z sin a, y sin a + z cos a). The translation puts the highest point
  of the inclined rail at Z = 0 and its gauge point (the gauge-side point ``gauge_depth`` below
  that top; the one nearest the crown if the face crosses that depth more than once) at
  Y = gauge / 2.
- Wheel: the wheel profile (y = S from the taping line, flange at y < 0, z = radius increase)
  is placed with its flange back (profile y = ``Profile.y_flange_back``) at Y = flange_back / 2:
  Y = wheel_y0 + y_w. The wheel surface line in the axle plane (x = 0) is Z = -z_w: the bottom
  of the wheel, with the taping-line circle touching Z = 0 when the axle is at height r0. The
  contact search adds the wheelset's lateral shift, roll, yaw and vertical position.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq, minimize_scalar

from tablegen.errors import TablegenError
from tablegen.profiles import Profile

__all__ = ["Placement", "PlacedPair", "PlacementError", "place", "rail_to_track",
           "track_to_rail", "wheel_to_track"]


class PlacementError(TablegenError, ValueError):
    """Placement parameters or profiles that cannot be placed as asked."""


@dataclass(frozen=True)
class Placement:
    """Track and wheelset geometry, SI.

    gauge: track gauge between the gauge points (m, 1.435); flange_back: wheelset flange-back
    (back-to-back) distance (m, 1.360); inclination: rail cant as a tangent (1/40; 1/20, 1/30
    are usual, 0 upright); r0: nominal rolling radius at the taping line (m, 0.46);
    gauge_depth: depth of the gauge point below the top of the inclined rail (m, 0.014).
    """

    gauge: float = 1.435
    flange_back: float = 1.360
    inclination: float = 1 / 40
    r0: float = 0.46
    gauge_depth: float = 0.014

    def __post_init__(self) -> None:
        checks = (("gauge", 0.5 < self.gauge < 2.5, "a track gauge in m (0.5 .. 2.5)"),
                  ("flange_back", 0.4 < self.flange_back < self.gauge,
                   "a flange-back distance in m, smaller than the gauge"),
                  ("inclination", 0.0 <= self.inclination <= 0.2,
                   "a cant tangent in 0 .. 0.2 (e.g. 1/40)"),
                  ("r0", 0.1 < self.r0 < 1.0, "a wheel radius in m (0.1 .. 1.0)"),
                  ("gauge_depth", 0.0 < self.gauge_depth < 0.05, "a depth in m (0 .. 0.05)"))
        for name, ok, what in checks:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and ok):
                raise PlacementError(f"placement {name} = {value!r}: expected {what}")


@dataclass(frozen=True)
class PlacedPair:
    """The left wheel/rail pair in the track frame at ty = 0, roll = 0, yaw = 0 (SI).

    wheel_y0: track Y of the wheel profile origin (taping line); rail_y0, rail_z0, rail_angle:
    (Y, Z) = (rail_y0, rail_z0) + Rot(rail_angle) (y, z) for rail profile points; r0: nominal
    rolling radius (m).
    """

    wheel_y0: float
    rail_y0: float
    rail_z0: float
    rail_angle: float
    r0: float


def _rotate(y: np.ndarray, z: np.ndarray, a: float) -> tuple[np.ndarray, np.ndarray]:
    c, s = math.cos(a), math.sin(a)
    return y * c - z * s, y * s + z * c


def rail_to_track(pp: PlacedPair, y: ArrayLike, z: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Rail profile (y, z) (m) -> track (Y, Z) (m)."""
    Y, Z = _rotate(np.asarray(y, float), np.asarray(z, float), pp.rail_angle)
    return pp.rail_y0 + Y, pp.rail_z0 + Z


def track_to_rail(pp: PlacedPair, Y: ArrayLike, Z: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Track (Y, Z) (m) -> rail profile (y, z) (m); inverse of :func:`rail_to_track`."""
    return _rotate(np.asarray(Y, float) - pp.rail_y0, np.asarray(Z, float) - pp.rail_z0,
                   -pp.rail_angle)


def wheel_to_track(pp: PlacedPair, y_w: ArrayLike, z_w: ArrayLike
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Wheel profile (y_w, z_w) (m) -> track (Y, Z) of the wheel's surface line in the axle
    plane at ty = 0: Y = wheel_y0 + y_w, Z = -z_w (z_w = radius increase; Z relative to the
    bottom of the taping-line circle, axle at height r0)."""
    return pp.wheel_y0 + np.asarray(y_w, float), -np.asarray(z_w, float)


def _rail_top(rail: Profile, angle: float) -> tuple[float, float]:
    """Profile y of the highest point of the inclined rail, and its height (m)."""
    s, c = math.sin(angle), math.cos(angle)
    y, z = rail.sample(2e-4)
    h = y * s + z * c
    i = int(np.argmax(h))
    lo, hi = y[max(i - 1, 0)], y[min(i + 1, len(y) - 1)]
    res = minimize_scalar(lambda t: -(t * s + float(rail.z(t)) * c), bounds=(lo, hi),
                          method="bounded", options={"xatol": 1e-10})
    y_top = float(res.x) if -res.fun >= h[i] else float(y[i])
    return y_top, y_top * s + float(rail.z(y_top)) * c


def _gauge_point(rail: Profile, angle: float, y_top: float, h_top: float, depth: float) -> float:
    """Profile y of the gauge point: first crossing of Z = top - depth going from the top
    towards the gauge side (y decreasing)."""
    s, c = math.sin(angle), math.cos(angle)
    y = np.linspace(y_top, rail.y_min, max(2, math.ceil((y_top - rail.y_min) / 5e-5)))
    g = y * s + rail.z(y) * c - (h_top - depth)
    below = np.flatnonzero(g < 0)
    if below.size == 0:
        raise PlacementError(
            f"rail {rail.name}: the gauge side ends {1e3 * (h_top - g[-1] - (h_top - depth)):.2f}"
            f" mm below the top of the inclined rail, above the gauge depth {1e3 * depth:.2f} mm;"
            " the profile must reach the gauge point")
    j = int(below[0])
    return brentq(lambda t: t * s + float(rail.z(t)) * c - (h_top - depth), y[j], y[j - 1],
                  xtol=1e-12)


def place(wheel: Profile, rail: Profile, placement: Placement = Placement()) -> PlacedPair:
    """Place the left wheel and rail profiles in the track frame, wheelset centred (module doc).

    Raises :class:`PlacementError` if the profiles are of the wrong kind, the wheel has no
    flange-back reference, or the rail does not reach the gauge depth.
    """
    if wheel.kind != "wheel":
        raise PlacementError(f"{wheel.name} is a {wheel.kind} profile, a wheel was expected")
    if rail.kind != "rail":
        raise PlacementError(f"{rail.name} is a {rail.kind} profile, a rail was expected")
    if wheel.y_flange_back is None:
        raise PlacementError(f"wheel {wheel.name} has no flange-back reference (y_flange_back)")
    angle = math.atan(placement.inclination)
    y_top, h_top = _rail_top(rail, angle)
    y_g = _gauge_point(rail, angle, y_top, h_top, placement.gauge_depth)
    z_g = float(rail.z(y_g))
    return PlacedPair(wheel_y0=placement.flange_back / 2 - wheel.y_flange_back,
                      rail_y0=placement.gauge / 2 - (y_g * math.cos(angle) - z_g * math.sin(angle)),
                      rail_z0=-h_top, rail_angle=angle, r0=placement.r0)
