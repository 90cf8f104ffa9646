"""Kalker's creepage coefficients c11, c22, c23, c33 of the linear theory (elliptic contact).

Source: ``tablegen/data/kalker_cij.csv`` (Kalker 1990, *Three-dimensional elastic bodies in
rolling contact*, Table E.3, at nu = 0, 1/4, 1/2 and a/b = 0.1 ... 10; provenance in the
file's header). ``a`` is the semi-axis in the rolling direction, ``b`` the lateral one.

Interpolation, as CONTACT does in nu and smoothly in the ellipse ratio:
- in Poisson's ratio: ``1/c`` is the quadratic in nu through the three table columns;
- in the ellipse ratio: monotone cubic (``scipy.interpolate.PchipInterpolator``) in
  ``ln(a/b)`` through the 19 nodes, which reproduces the table at the nodes.

Outside the table (``a/b < 0.1`` or ``a/b > 10``), policy ``outside``:
- ``"asymptotic"`` (default): Kalker's slender-ellipse asymptotes (as in CONTACT's
  ``m_hertz.f90``, subroutine ``linrol``), with ``g = min(a/b, b/a)``,

  a/b -> 0:  c11 = pi^2 / (4 (1 - nu)),  c22 = pi^2 / 4,
             c23 = pi sqrt(g) / (3 (1 - nu)) (1 + nu (ln(16/g) - 5)),
             c33 = pi^2 / (16 (1 - nu) g)                        (chapter Table 4.5, row 0)
  b/a -> 0:  with l = ln(16/g^2):
             c11 = 2 pi / ((l - 2 nu) g) (1 + (3 - ln 4) / (l - 2 nu)),
             c22 = 2 pi / g (1 + (1 - nu)(3 - ln 4) / ((1 - nu) l + 2 nu)) / ((1 - nu) l + 2 nu),
             c23 = 2 pi / (3 g^1.5 ((1 - nu) l - 2 + 4 nu)),
             c33: no asymptote available in our sources -> clamped at a/b = 10.

  The asymptotes differ from the table by a few per cent at g = 0.1, so each asymptote is
  multiplied by ``1 + (r - 1) g / 0.1``, ``r`` = table / asymptote at the end node: the
  coefficient is continuous at the table end and tends to Kalker's asymptote as g -> 0;
- ``"clamp"``: the value at the nearest table end;
- ``"raise"``: :class:`KalkerRangeError`.

Every result carries ``outside``, a boolean array flagging ellipses outside the table.
"""

from functools import cache
from importlib import resources
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import PchipInterpolator

from tablegen.errors import TablegenError

__all__ = [
    "KalkerRangeError",
    "CreepCoefficients",
    "AB_MIN",
    "AB_MAX",
    "NU_NODES",
    "kalker_table",
    "creep_coefficients",
    "KALKER_NODES",
    "coefficient_table",
]

AB_MIN = 0.1
"""smallest tabulated a/b"""
AB_MAX = 10.0
"""largest tabulated a/b"""
NU_NODES = (0.0, 0.25, 0.5)
"""Poisson ratios of the table columns"""
_NAMES = ("c11", "c22", "c23", "c33")
KALKER_NODES = 1025
"""nodes of the table's kalker/ group: linear interpolation on them errs ~6e-6 relative over
ln(a/b) in [-3.4, 3.4] (the error falls as the square of the step)"""


class KalkerRangeError(TablegenError, ValueError):
    """Ellipse ratio or Poisson's ratio outside what the coefficient table supports."""


class CreepCoefficients(NamedTuple):
    """Kalker's coefficients (-), arrays of the input shape."""

    c11: NDArray[np.float64]
    c22: NDArray[np.float64]
    c23: NDArray[np.float64]
    c33: NDArray[np.float64]
    outside: NDArray[np.bool_]
    """True where a/b is outside [AB_MIN, AB_MAX] (asymptote or clamp used)"""


@cache
def kalker_table() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The table as ``(a_over_b[19], c[4, 19, 3])``: coefficient (c11, c22, c23, c33), node
    in increasing a/b, Poisson ratio column (:data:`NU_NODES`)."""
    path = resources.files("tablegen") / "data" / "kalker_cij.csv"
    lines = [ln for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]
    header = lines[0].split(",")
    rows: dict[float, NDArray[np.float64]] = {}
    for lineno, line in enumerate(lines[1:], start=2):
        f = line.split(",")
        if len(f) != len(header) or f[0] not in ("a_lt_b", "a_gt_b"):
            raise KalkerRangeError(f"{path}: malformed data row {lineno}: {line!r}")
        g = float(f[1])
        ab = g if f[0] == "a_lt_b" else 1.0 / g
        vals = np.array([float(v) for v in f[2:]]).reshape(4, 3)
        key = round(ab, 12)
        if key in rows and not np.array_equal(rows[key], vals):
            raise KalkerRangeError(f"{path}: rows for a/b = {ab} disagree (row {lineno})")
        rows[key] = vals
    ab = np.array(sorted(rows))
    c = np.stack([rows[k] for k in ab], axis=1)
    return ab, c


def _nu_weights(nu: float) -> NDArray[np.float64]:
    """Lagrange weights of the quadratic in nu through NU_NODES."""
    n0, n1, n2 = NU_NODES
    return np.array(
        [
            (nu - n1) * (nu - n2) / ((n0 - n1) * (n0 - n2)),
            (nu - n0) * (nu - n2) / ((n1 - n0) * (n1 - n2)),
            (nu - n0) * (nu - n1) / ((n2 - n0) * (n2 - n1)),
        ]
    )


@cache
def _interpolants(nu: float) -> tuple[PchipInterpolator, ...]:
    ab, c = kalker_table()
    cn = 1.0 / (np.reciprocal(c) @ _nu_weights(nu))  # (4, 19)
    x = np.log(ab)
    return tuple(PchipInterpolator(x, cn[i]) for i in range(4))


def _asymptotes(ab: NDArray[np.float64], nu: float) -> NDArray[np.float64]:
    """Kalker's slender-ellipse asymptotes, shape (4, n); NaN for c33 when b/a -> 0."""
    out = np.empty((4, ab.size))
    lo = ab < 1.0
    g = np.where(lo, ab, 1.0 / ab)
    gl = g[lo]
    out[0, lo] = np.pi**2 / (4.0 * (1.0 - nu))
    out[1, lo] = np.pi**2 / 4.0
    out[2, lo] = np.pi * np.sqrt(gl) / (3.0 * (1.0 - nu)) * (1.0 + nu * (np.log(16.0 / gl) - 5.0))
    out[3, lo] = np.pi**2 / (16.0 * (1.0 - nu) * gl)
    gh = g[~lo]
    al = np.log(16.0 / gh**2)
    ln4 = np.log(4.0)
    d = (1.0 - nu) * al + 2.0 * nu
    out[0, ~lo] = 2.0 * np.pi / ((al - 2.0 * nu) * gh) * (1.0 + (3.0 - ln4) / (al - 2.0 * nu))
    out[1, ~lo] = 2.0 * np.pi / gh * (1.0 + (1.0 - nu) * (3.0 - ln4) / d) / d
    out[2, ~lo] = 2.0 * np.pi / (3.0 * gh**1.5 * ((1.0 - nu) * al - 2.0 + 4.0 * nu))
    out[3, ~lo] = np.nan
    return out


def _coefficients(ab: NDArray[np.float64], nu: float, outside: str) -> NDArray[np.float64]:
    f = _interpolants(nu)
    x = np.log(np.clip(ab, AB_MIN, AB_MAX))
    c = np.stack([fi(x) for fi in f])
    out = (ab < AB_MIN) | (ab > AB_MAX)
    if outside == "asymptotic" and np.any(out):
        abo = ab[out]
        ends = np.where(abo < 1.0, AB_MIN, AB_MAX)
        asym = _asymptotes(abo, nu)
        ratio = c[:, out] / _asymptotes(ends, nu)  # table / asymptote at the end node
        g = np.minimum(abo, 1.0 / abo)
        blended = asym * (1.0 + (ratio - 1.0) * g / AB_MIN)
        keep = np.isnan(blended)  # c33 for b/a -> 0: clamp
        c[:, out] = np.where(keep, c[:, out], blended)
    return c


def creep_coefficients(
    a_over_b: ArrayLike,
    nu: ArrayLike = 0.28,
    outside: Literal["asymptotic", "clamp", "raise"] = "asymptotic",
) -> CreepCoefficients:
    """Kalker's c11, c22, c23, c33 (-) for ellipse ratio ``a_over_b`` (a: rolling direction,
    b: lateral; > 0) and Poisson's ratio ``nu`` (0 <= nu <= 0.5). Arrays broadcast.

    ``outside`` is the policy for ``a/b`` outside [0.1, 10] (module docstring); the result's
    ``outside`` flag marks those entries.
    """
    ab, nu = np.broadcast_arrays(
        np.asarray(a_over_b, dtype=np.float64), np.asarray(nu, dtype=np.float64)
    )
    if outside not in ("asymptotic", "clamp", "raise"):
        raise KalkerRangeError(f"outside must be 'asymptotic', 'clamp' or 'raise'; got {outside!r}")
    bad = ~(np.isfinite(ab) & (ab > 0.0))
    if np.any(bad):
        raise KalkerRangeError(
            f"a/b must be finite and > 0; got a/b = {float(ab[bad].ravel()[0])!r}"
        )
    bad = ~((nu >= 0.0) & (nu <= 0.5))
    if np.any(bad):
        raise KalkerRangeError(
            f"Poisson's ratio must be in [0, 0.5]; got nu = {float(nu[bad].ravel()[0])!r}"
        )
    out = (ab < AB_MIN) | (ab > AB_MAX)
    if outside == "raise" and np.any(out):
        raise KalkerRangeError(
            f"a/b = {float(ab[out].ravel()[0])!r} is outside Kalker's table [{AB_MIN}, {AB_MAX}] "
            "(use outside='asymptotic' or 'clamp')"
        )
    c = np.empty((4,) + ab.shape)
    flat_ab, flat_nu = ab.ravel(), nu.ravel()
    cf = c.reshape(4, -1)
    for v in np.unique(flat_nu):
        sel = flat_nu == v
        cf[:, sel] = _coefficients(flat_ab[sel], float(v), outside)
    return CreepCoefficients(*(c[i] for i in range(4)), outside=out)


def coefficient_table(lo: float, hi: float, nu: float,
                      n: int = KALKER_NODES) -> tuple[NDArray[np.float64], dict[str, NDArray]]:
    """The table's ``kalker/`` group: ``n`` nodes uniform in ln(a/b) over [lo, hi] and
    c11, c22, c23 there (`creep_coefficients`, asymptotic outside Kalker's table); a range of
    one ratio is widened by 0.01 each way (the axis needs two distinct nodes)."""
    if not hi > lo:
        lo, hi = lo - 0.01, hi + 0.01
    x = np.linspace(lo, hi, n)
    c = creep_coefficients(np.exp(x), nu)
    return x, {"c11": c.c11, "c22": c.c22, "c23": c.c23}
