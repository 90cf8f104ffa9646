"""Grid specification of a table: pose axes (ty, roll, yaw) and creep axes.

SI inside (m, rad). The CLI gives ranges as ``MIN:MAX:STEP`` in mm (ty) and mrad (roll, yaw);
:func:`parse_range` converts them.

Default pose grid (left wheel on the left rail; the right wheel reads the same table mirrored):

- the box: ``ty`` from −12 to +12 mm (the S1002/UIC60 flange contact sits at about ±6.5 mm,
  and flange climbing starts well before 12 mm; the negative side serves the right wheel
  (mirror) and the field-side running of the left one), ``roll`` from −10 to +10 mrad (the
  rigid wheelset rolls by up to about ±8 mrad in flange contact (Δr/2e), plus track
  cross-level irregularities of a few mrad), ``yaw`` from −20 to +20 mrad (angles of attack in
  curves reach about 10–15 mrad; yaw moves the contact point off the axle plane smoothly,
  x_c ∝ ψ) by 5 mrad.
- sheared: the nodes lie on ty_eff = ty + r0 roll (``shear`` = r0 = 0.46 m/rad). Roll is about
  the wheelset centre, so rolling by φ moves the wheel over its rail by ≈ r0 φ: the contact
  jumps and the flange root, where the fields change fastest, lie along lines of constant
  ty + r0 roll. On a plain (ty, roll) grid they cross the cells diagonally and refining either
  axis alone did not help (0.2 mm × 0.5 mrad: γ p99 2.1 mrad, b1 p99 5 %); on the sheared
  grid the variation is nearly one-dimensional, the roll step can be 1 mrad and the ty_eff
  step sets the accuracy: 0.075 mm gives γ p99 0.34 mrad, b1 p99 0.73 % (`tablegen check`,
  2026-12-18) at 1.9× the nodes (ty_eff spans ±16.6 mm to hold the box at every roll).

Default creep grid (normalised, profile independent): ln(a/b) over a/b ∈ [1/30, 30] (Kalker's
table covers [0.1, 10], his slender-ellipse asymptotes the rest; S1002/UIC60 tread contacts
reach a/b ≈ 0.07 near the centred position, the flange root a/b > 10); the creep coordinates of
:func:`lookup.similarity.creep_coordinates` on uniform axes: magnitude s ∈ [0, 1], lateral share
t ∈ [0, 1], spin share sigma ∈ [−1, 1].
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from lookup.format import S_POWER_MAX, S_WARP_MAX, SPIN_EXPONENT_RANGE, warp_ok
from tablegen.errors import TablegenError
from tablegen.units import MM, MRAD


class GridError(TablegenError, ValueError):
    """A grid specification that cannot be built (empty, inverted, too large)."""


MAX_AXIS_NODES = 1_000_000
"""Nodes an axis may have (the default pose grid has 121, 41 and 9): a step typed in the wrong
unit is refused before anything is allocated."""


@dataclass(frozen=True)
class Axis:
    """A uniform axis from ``start`` to ``stop`` (inclusive) with ``step``, in SI units."""

    name: str
    start: float
    stop: float
    step: float

    def __post_init__(self) -> None:
        if not all(np.isfinite([self.start, self.stop, self.step])):
            raise GridError(f"axis {self.name}: non-finite value in {self}")
        if self.stop < self.start:
            raise GridError(f"axis {self.name}: inverted range {self.start} > {self.stop}")
        if self.step <= 0 and self.stop > self.start:
            raise GridError(f"axis {self.name}: step must be > 0, got {self.step}")
        if self.stop > self.start and (self.stop - self.start) / self.step > MAX_AXIS_NODES:
            raise GridError(f"axis {self.name}: {(self.stop - self.start) / self.step:.3g} steps "
                            f"of {self.step:g} (SI) exceed {MAX_AXIS_NODES} nodes per axis: use "
                            "a larger step")

    def values(self) -> np.ndarray:
        """Node coordinates; the end point is included (rounded onto the step)."""
        if self.stop == self.start:
            return np.array([self.start])
        n = int(np.floor((self.stop - self.start) / self.step + 1e-9)) + 1
        if n < 2:
            raise GridError(f"axis {self.name}: range shorter than one step")
        return self.start + self.step * np.arange(n)


def parse_range(text: str, name: str, scale: float) -> Axis:
    """Parse ``MIN:MAX:STEP`` (user units) into an :class:`Axis` in SI (multiplied by ``scale``).

    A single value ``X`` gives a one-node axis.
    """
    parts = text.split(":")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise GridError(
            f"--{name}: expected MIN:MAX:STEP or a single value, got {text!r}") from None
    if len(vals) == 1:
        return Axis(name, vals[0] * scale, vals[0] * scale, 1.0)
    if len(vals) != 3:
        raise GridError(f"--{name}: expected MIN:MAX:STEP, got {text!r}")
    lo, hi, step = vals
    if hi < lo:
        raise GridError(f"--{name}: inverted range {lo} > {hi} in {text!r}")
    if hi > lo and step <= 0:
        raise GridError(f"--{name}: step must be positive, got {step} in {text!r}")
    try:
        return Axis(name, lo * scale, hi * scale, step * scale)
    except GridError as exc:
        raise GridError(f"--{name} {text!r}: {exc}") from None


@dataclass(frozen=True)
class PoseGrid:
    """Pose box and grid: lateral shift ty (m), roll (rad), yaw (rad), shear (m/rad).

    The nodes lie on the sheared axis ty_eff = ty + shear roll (`lookup.format.POSE_SHEAR_ATTR`)
    with ty's step, at ty.start + i step for whole i (so that the centred pose is a node when
    ty's nodes hold it), over the range that holds the box [ty's first, last node] x roll x
    yaw at every roll node: `ty_eff`. ``shear`` 0 is a plain ty axis.
    """

    ty: Axis
    roll: Axis
    yaw: Axis
    shear: float = 0.0

    def __post_init__(self) -> None:
        if not np.isfinite(self.shear):
            raise GridError(f"pose shear {self.shear!r} m/rad is not finite")
        if self.shear != 0.0 and self.ty.stop == self.ty.start and self.roll.stop > self.roll.start:
            raise GridError("a single ty with a roll range: the sheared grid needs a ty step "
                            "(give --ty MIN:MAX:STEP, or --shear 0 for a plain ty axis)")

    def ty_eff(self) -> np.ndarray:
        """The first axis of the table, ty_eff = ty + shear roll (m), covering the box: ty's
        nodes ty[0] + i step, extended by whole steps (the same nodes, bit for bit)."""
        ty, roll = self.ty.values(), self.roll.values()
        if self.shear == 0.0 or ty.size == 1:
            return ty
        lo_k, hi_k = sorted((self.shear * roll[0], self.shear * roll[-1]))
        step = self.ty.step
        i0 = int(np.floor(lo_k / step + 1e-9))
        i1 = ty.size - 1 + int(np.ceil(hi_k / step - 1e-9))
        return ty[0] + step * np.arange(i0, i1 + 1)

    def ty_nodes(self, roll: float) -> np.ndarray:
        """The ty (m) of the nodes of the roll line ``roll``: ty_eff - shear roll."""
        return self.ty_eff() - self.shear * roll

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.ty_eff().size, len(self.roll.values()), len(self.yaw.values()))

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))


FASTSIM_SPIN_KINK = 8.0 / 3.0
"""The magnitude M = (a/b) uphi (qm = 1) at which FASTSIM's strips saturate at once under pure
spin: its lateral traction (a/b) uphi (X^2 - X0^2)/2 has the shape of the parabolic bound
(4/3)(X0^2 - X^2) (the parabolic pressure of the same load over the Hertz peak), so the whole
strip slides from (a/b) uphi = 8/3 on, and for a slender ellipse every strip at once: the slope
of Fy jumps there, by 0.19 at a/b = 10 and 0.35 at 30 (the direct FASTSIM 512 x 64 has the kink at
2.666 at a/b 3, 10 and 30). With lateral creep the kink moves to smaller M and fades (a slope
change of 0.01 at a tenth of M lateral)."""


EXACT_SPIN_TURN = 2.72
"""The magnitude M = (a/b) uphi (qm = 1) at which the exact theory's pure-spin curve turns for
slender ellipses: the peak of |Fy| at (a/b) uphi = 2.73 at a/b = 10, 2.69-2.72 at 30 (2.60 at
3, 2.38 at 1; the default 40 x 40 solver, steps of 0.01, measured 2026-12-18), where the slope
goes from -0.35 to +0.07 within 0.05 at a/b = 10."""


def kink_scale(kink: float, s_split: float, s_power: float) -> float:
    """The scale c that puts the magnitude ``kink`` at s = ``s_split`` on the axis of power
    ``s_power`` (`lookup.similarity.magnitude_axis`); 3 (the scale before the split) for 0."""
    if s_split <= 0:
        return 3.0
    return kink / float(np.expm1(-s_power * np.log1p(-s_split)))


def with_kink_scale(grid: CreepGrid, kink: float) -> CreepGrid:
    """``grid`` with the scale that puts the magnitude ``kink`` (`FASTSIM_SPIN_KINK`,
    `EXACT_SPIN_TURN`) at its split node (`kink_scale`; 3 without a split)."""
    return dataclasses.replace(grid, scale=kink_scale(kink, grid.split_s, grid.s_power))


def fastsim_scale(s_split: float, s_power: float) -> float:
    """`kink_scale` of `FASTSIM_SPIN_KINK`: 2.732 at s = 0.4, p = 4/3."""
    return kink_scale(FASTSIM_SPIN_KINK, s_split, s_power)


@dataclass(frozen=True)
class CreepGrid:
    """Creep axes: ln(a/b) nodes and the node counts of the creep coordinates s, t, sigma, and
    the creep map (:mod:`lookup.similarity`).

    ``scale`` is c of the magnitude axis s = 1 - (c/(M + c))^(1/p), ``s_power`` its p,
    ``spin_exponent`` q of the spin weight (a/b)^q above a/b = 1, ``magnitude_exponent`` qm of
    the magnitude's (None: q); ``s_split`` the s value at which the creep block splits its s
    axis (0: none; none either below 5 s nodes), held at the nearest node, and ``s_warp`` the
    strength of the s axis's warp about it (`lookup.similarity.split_warp`; 0 without a
    split). The defaults are FASTSIM's: qm = 1 puts FASTSIM's pure-spin kink at M =
    `FASTSIM_SPIN_KINK` for every a/b >= 1, ``scale`` 0 stands for the c that puts it at the
    split node (`fastsim_scale`; 2.732 at s = 0.4), and the warp 2 makes the nodes three times
    denser there, where the curves bend sharply just below the kink at a/b = 3 to 10.
    """

    ab_min: float = 1.0 / 30.0
    ab_max: float = 30.0
    n_ab: int = 31
    n_s: int = 41
    n_t: int = 21
    n_sigma: int = 41
    scale: float = 0.0
    spin_exponent: float = 0.75
    magnitude_exponent: float | None = 1.0
    s_power: float = 4.0 / 3.0
    s_split: float = 0.4
    s_warp: float = 2.0

    def __post_init__(self) -> None:
        if not (0 < self.ab_min < self.ab_max):
            raise GridError(
                f"creep grid: need 0 < ab_min < ab_max, got {self.ab_min}, {self.ab_max}")
        if min(self.n_ab, self.n_s, self.n_t, self.n_sigma) < 2:
            raise GridError("creep grid: every axis needs at least 2 nodes")
        if self.n_sigma % 2 == 0:
            raise GridError("creep grid: n_sigma must be odd so that spin 0 is a node")
        if not 0.0 <= self.s_split < 1.0:
            raise GridError(f"creep grid: s_split must be in [0, 1), got {self.s_split}")
        if self.s_split > 0 and self.n_s < 5:  # no room for two parts of 3 nodes: no split
            object.__setattr__(self, "s_split", 0.0)
        if self.s_split == 0.0:  # the warp is about the split
            object.__setattr__(self, "s_warp", 0.0)
        if self.scale == 0.0:  # the default: FASTSIM's kink at the split node
            object.__setattr__(self, "scale", fastsim_scale(
                self.split_node / (self.n_s - 1) if self.n_s > 1 else 0.0, self.s_power))
        if not self.scale > 0:
            raise GridError(f"creep grid: scale must be > 0, got {self.scale}")
        if self.magnitude_exponent is None:
            object.__setattr__(self, "magnitude_exponent", self.spin_exponent)
        lo, hi = SPIN_EXPONENT_RANGE
        for name in ("spin_exponent", "magnitude_exponent"):
            if not lo <= getattr(self, name) <= hi:
                raise GridError(f"creep grid: {name} must be in [{lo:g}, {hi:g}], got "
                                f"{getattr(self, name)}")
        if not 1.0 <= self.s_power <= S_POWER_MAX:
            raise GridError(f"creep grid: s_power must be in [1, {S_POWER_MAX:g}], got "
                            f"{self.s_power}")
        j = self.split_node
        if self.s_split > 0 and not 2 <= j <= self.n_s - 3:
            raise GridError(f"creep grid: the s split {self.s_split:g} falls at node {j} of "
                            f"{self.n_s}: each part needs 3 nodes")
        if not warp_ok(self.split_s, float(self.s_warp)):
            raise GridError(f"creep grid: s_warp {self.s_warp!r} about the split at s = "
                            f"{self.split_s:g} is not a monotone coordinate (at most "
                            f"{S_WARP_MAX:g}, less for a split near 0 or 1)")

    @property
    def split_node(self) -> int:
        """The s node at which the creep block splits its s axis (0: none)."""
        return int(round(self.s_split * (self.n_s - 1))) if self.s_split > 0 else 0

    @property
    def split_s(self) -> float:
        """The s value of the split node (0: none)."""
        return self.split_node / (self.n_s - 1) if self.split_node else 0.0

    @property
    def creep_map(self) -> tuple[float, float, float, float, float, float]:
        """(c, q, qm, p, sk, beta): the creep map of `lookup.similarity.creep_coordinates`."""
        return (float(self.scale), float(self.spin_exponent), float(self.magnitude_exponent),
                float(self.s_power), self.split_s, float(self.s_warp))

    def axes(self) -> dict[str, np.ndarray]:
        """The four axes: ``log_ab``, ``s``, ``t`` (0..1) and ``sigma`` (−1..1)."""
        return {
            "log_ab": np.linspace(np.log(self.ab_min), np.log(self.ab_max), self.n_ab),
            "s": np.linspace(0.0, 1.0, self.n_s),
            "t": np.linspace(0.0, 1.0, self.n_t),
            "sigma": np.linspace(-1.0, 1.0, self.n_sigma),
        }

    @property
    def size(self) -> int:
        return self.n_ab * self.n_s * self.n_t * self.n_sigma


DEFAULT_SHEAR = 0.46
"""m/rad (= mm/mrad): the pose grid's default shear, the nominal rolling radius r0 of the
default placement (`tablegen.contact.placement.Placement`; the CLI takes the placement's r0;
a number here so that the CLI parses grids without importing scipy; tests/test_build.py holds
it to Placement().r0)."""
DEFAULT_POSE = PoseGrid(
    ty=Axis("ty", -12 * MM, 12 * MM, 0.075 * MM),
    roll=Axis("roll", -10 * MRAD, 10 * MRAD, 1.0 * MRAD),
    yaw=Axis("yaw", -20 * MRAD, 20 * MRAD, 5 * MRAD),
    shear=DEFAULT_SHEAR,
)
QUICK_POSE = PoseGrid(
    ty=Axis("ty", -9 * MM, 9 * MM, 1.0 * MM),
    roll=Axis("roll", -4 * MRAD, 4 * MRAD, 4 * MRAD),
    yaw=Axis("yaw", -10 * MRAD, 10 * MRAD, 10 * MRAD),
    shear=DEFAULT_SHEAR,
)
DEFAULT_CREEP = CreepGrid()
QUICK_CREEP = CreepGrid(n_ab=5, n_s=9, n_t=5, n_sigma=9, s_warp=0.0)
"""The creep grid of ``--quick`` tables: without the s warp, which on 9 s nodes moved the first
nodes apart (s = 0.18 for the warped 0.125) and made pure xi err 3.6 % of mu N instead of 0.7."""
EXACT_CREEP = CreepGrid(n_ab=31, n_s=21, n_t=11, n_sigma=21,
                        scale=kink_scale(EXACT_SPIN_TURN, 0.4, 4.0 / 3.0), spin_exponent=0.5,
                        magnitude_exponent=1.0, s_power=4.0 / 3.0, s_split=0.4, s_warp=0.0)
"""Default creep grid of an exact-theory table: the grid of the shipped exact creep table
(`tablegen.table.shipped_creep`), half the FASTSIM default's nodes along s, t and sigma (an
exact creep point costs about 36 ms and core, 5000 times a FASTSIM one). Its map is FASTSIM's
(the magnitude weighted by a/b above 1, s power 4/3, the s axis split at s = 0.4) with the
exact theory's spin turn `EXACT_SPIN_TURN` at the split (c = 2.787), the spin share's weight
sqrt(a/b) on both sides of a/b = 1, and no warp (the shipped table was computed before it)."""
