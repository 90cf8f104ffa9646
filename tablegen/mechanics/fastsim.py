"""FASTSIM: Kalker's algorithm for the simplified theory of rolling contact (chapter 4.27-4.33).

Sign convention (docs/CONVENTIONS.md): creepages ``xi, eta`` (-) and spin ``phi`` (1/m) are the
rigid slip of the wheel relative to the rail divided by the rolling speed; ``Fx, Fy`` (N) and
``Mz`` (N m) are exerted **by the rail on the wheel** in the contact frame. No-slip limit:
``Fx = -G a b c11 xi``, ``Fy = -G a b c22 eta - G (ab)^1.5 c23 phi``, and FASTSIM's own
``Mz = (3 pi / 32) G a^2 b c22 eta - (32 / (15 pi)) G a^0.5 b^3.5 c23 phi`` (the simplified
theory with three flexibilities does not reproduce Kalker's c32, c33).

Algorithm (normalised form, :mod:`lookup.similarity`): the unit disc ``X^2 + Y^2 <= 1``
(``X = x/a``, ``Y = y/b``) is cut into ``ny`` strips of equal width ``2/ny`` (strip centre
``Y_j``, half length ``X_j = sqrt(1 - Y_j^2)``), each into ``nx`` elements of equal length
``2 X_j / nx``. Along a strip the traction ``tau = p / (mu p0)`` starts at zero at the leading
edge ``X = +X_j`` and is marched downstream with the adhesion increment
``d tau = -(ux - uphi Y, uy + (a/b) uphi X) dX``; whenever ``|tau|`` exceeds the traction
bound of the element it is scaled back onto the bound (element-wise saturation).

Traction bound (``bound``): ``"parabolic"`` (default; Kalker's FASTSIM and CONTACT's B=3:
``mu p_par`` with ``p_par = 2N/(pi a b) (1 - X^2 - Y^2)``, i.e. ``(4/3)(1 - X^2 - Y^2)`` in units
of ``mu p0``), or ``"elliptic"`` (the Hertz pressure, ``sqrt(1 - X^2 - Y^2)``). Both carry the
load ``N``.

Schemes (``scheme``):
- ``"midpoint"`` (default): tractions live at element centres; the first step is a half
  step, every later step goes from centre to centre with the increment at the element
  boundary between them, which is exact for the linear increment; when the trial traction
  exceeds the bound, the slip direction is that of the trial with the creep evaluated at the
  element centre (so the full-sliding limit is exact). No-slip forces are exact
  along x; the only error is the midpoint rule across strips, ``Fx = Fx_lin (1 + 1/(2 ny^2))``
  (the same for ``eta``; the spin force carries the per-strip factor ``1 + 1/(2 nx^2)``).
- ``"kalker"`` (Kalker 1982): a full step from the leading edge to the first element, the
  traction then sits one half element too far downstream: ``Fx = Fx_lin (1 + 1/nx)(1 +
  1/(2 ny^2))`` at no slip, first order (2.5 % at nx = 40).

Full sliding: reduced creepages may be ``+-inf`` (the creep table's ``s = +-1``). Then every
element slides, ``tau = -bound * d / |d|`` with ``d`` the increment direction of the scheme at
that element, evaluated with the infinite components replaced by their sign and the finite
ones by zero: the limit along ``u_i = c s_i / (1 - |s_i|)``, ``s_i -> +-1`` at equal rates
for all infinite components (one common creep scale ``c``). A single infinite component
gives ``(fx, fy) = -sign(u) e`` (``|f| = 1``).

Measured (``NUMBA_CACHE_DIR=.numba_cache python -m tablegen.mechanics.fastsim``, 2-core
machine): max error over (fx, fy, mz) in units of mu N (mz: mu N sqrt(ab)) against 8192 x 512,
nx = ny:

    case (ux, uy, uphi, a/b)       16       32       64       128      256
    midpoint (2, 0, 0, 1)          2.2e-3   5.2e-4   1.2e-4   3.0e-5   7.2e-6   order 2
    midpoint (0, 0, 1.5, 1)        8.0e-4   7.5e-4   5.4e-4   3.0e-4   1.6e-4   order 1
    midpoint (0.3, -0.5, 0.8, 5)   1.4e-2   7.1e-3   3.5e-3   1.8e-3   8.7e-4   order 1
    midpoint (3, 0, 3, 1)          1.5e-2   7.1e-3   3.4e-3   1.7e-3   8.0e-4   order 1
    kalker   (2, 0, 0, 1)          7.9e-3   3.7e-3   1.8e-3   8.9e-4   4.4e-4   order 1
    kalker   (0.3, -0.5, 0.8, 5)   9.6e-2   4.5e-2   2.2e-2   1.1e-2   5.3e-3   order 1

The midpoint scheme is second order at no slip and for pure creepages (fixed slip
direction); where spin turns the slip direction inside the slip zone the projection step is
first order in nx for both schemes (midpoint constants 1-10x smaller than Kalker's). Across
strips the error is of order 2.5 (ny = 64 contributes ~1e-5). Worst case over nine cases
(pure, combined, spin up to uphi = 20, a/b = 0.2 ... 5): 128 x 32: 1.8e-3, 256 x 48: 8.8e-4,
400 x 48: 5.5e-4, 512 x 64: 4.3e-4 -> ``TABLE_NX, TABLE_NY = 512, 64`` (<= 0.05 % of mu N).

Slender ellipses across the rolling direction need more strips: spin's x traction -uphi Y
varies across them. On 600 creep-table samples (a/b 1/30 ... 30, no slip to full sliding,
any spin share) against 1024 x 512, 512 x 64 errs p99 0.16 %, max 0.55 % of mu N (p99 0.41 %
at a/b < 0.2; 0.75 % at a/b 0.033 near full sliding, where its forces jitter along the spin
share); 128 x 256 there 0.06 %. ``grid="adaptive"`` (:func:`element_grid`) trades elements per
strip for strips by the ellipse's shape at the same count nx ny: p99 0.040 %, max 0.060 %
(measured 2026-12-25). Tables since then use it (their ``fastsim.grid``); the functions'
default stays the fixed grid.
Cost after compilation: 11 us per ``fastsim_normalised`` call at 20 x 20, 0.78 ms at
512 x 64; ``fastsim_normalised_batch`` at 512 x 64 on 2 threads: 2.7e3 contacts/s.
"""

import math
from typing import Literal

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lookup.similarity import hertz_reduced_creepages
from tablegen.errors import TablegenError

__all__ = [
    "FastsimInputError",
    "GRIDS",
    "TABLE_NX",
    "TABLE_NY",
    "element_grid",
    "fastsim",
    "fastsim_normalised",
    "fastsim_normalised_batch",
]

TABLE_NX = 512
"""elements per strip of the table builder's FASTSIM (midpoint scheme)"""
TABLE_NY = 64
"""strips of the table builder's FASTSIM"""

Scheme = Literal["midpoint", "kalker"]
Bound = Literal["parabolic", "elliptic"]
Grid = Literal["fixed", "adaptive"]
GRIDS = ("fixed", "adaptive")


class FastsimInputError(TablegenError, ValueError):
    """Invalid FASTSIM input (NaN creepage, non-positive load/size/friction, bad option)."""


@numba.njit(cache=True)
def _kernel(
    ux: float,
    uy: float,
    uphi: float,
    r: float,
    nx: int,
    ny: int,
    kalker: bool,
    parabolic: bool,
    sliding: bool,
) -> tuple[float, float, float]:
    """Normalised FASTSIM on the unit disc; returns (Fx, Fy)/(mu N) and Mz/(mu N sqrt(ab)).

    ``r = a/b``. With ``sliding`` the creepages are a direction and every element slides.
    """
    sr = math.sqrt(r)
    dy = 2.0 / ny
    fx = 0.0
    fy = 0.0
    mz = 0.0
    for j in range(ny):
        y = -1.0 + (j + 0.5) * dy
        xi2 = 1.0 - y * y
        xlead = math.sqrt(xi2)
        dx = 2.0 * xlead / nx
        gx = ux - uphi * y
        gk = r * uphi
        tx = 0.0
        ty = 0.0
        sx = 0.0
        sy = 0.0
        sm = 0.0
        for k in range(nx):
            xc = xlead - (k + 0.5) * dx
            if kalker:
                xe = xc
                h = dx
            elif k == 0:
                xe = xlead - 0.25 * dx
                h = 0.5 * dx
            else:
                xe = xc + 0.5 * dx
                h = dx
            q = xi2 - xc * xc
            bound = (4.0 / 3.0) * q if parabolic else math.sqrt(q)
            if sliding:
                gy = uy + gk * xc
                n = math.sqrt(gx * gx + gy * gy)
                if n > 0.0:
                    tx = -bound * gx / n
                    ty = -bound * gy / n
                else:
                    tx = 0.0
                    ty = 0.0
            else:
                px = tx - h * gx
                py = ty - h * (uy + gk * xe)
                t = math.sqrt(px * px + py * py)
                if t > bound:
                    # slip: direction of the trial traction with the creep at the centre
                    py = ty - h * (uy + gk * xc)
                    t = math.sqrt(px * px + py * py)
                    s = bound / t if t > 0.0 else 0.0
                    px *= s
                    py *= s
                tx = px
                ty = py
            sx += tx
            sy += ty
            sm += sr * xc * ty - y * tx / sr
        w = dx * dy
        fx += sx * w
        fy += sy * w
        mz += sm * w
    c = 3.0 / (2.0 * math.pi)
    return c * fx, c * fy, c * mz


@numba.njit(cache=True)
def _sliding_direction(u: float) -> float:
    return math.copysign(1.0, u) if math.isinf(u) else 0.0


@numba.njit(cache=True)
def element_grid(a_over_b: float, nx: int, ny: int) -> tuple[int, int]:
    """The adaptive element grid of an ellipse (module docstring): ``(nx / f, ny f)`` with f
    the power of 2 nearest sqrt(b/a) on a log scale, clipped to [1/2, 4] (f = 1 for a/b in
    [1/2, 2]): of 512 x 64, a/b 0.2 gets 256 x 128, a/b 0.125 and below 128 x 256, a/b above 2
    1024 x 32. At least one element."""
    e = min(max(round(-0.5 * math.log2(a_over_b)), -1), 2)
    if e >= 0:
        return max(nx >> e, 1), ny << e
    return nx << 1, max(ny >> 1, 1)


@numba.njit(cache=True)
def _point(
    ux: float, uy: float, uphi: float, r: float, nx: int, ny: int, kalker: bool, parabolic: bool,
    adaptive: bool = False,
) -> tuple[float, float, float]:
    """One contact; infinite creepages give the full-sliding limit (module docstring);
    ``adaptive``: on `element_grid` (r, nx, ny)."""
    if adaptive:
        nx, ny = element_grid(r, nx, ny)
    if math.isinf(ux) or math.isinf(uy) or math.isinf(uphi):
        return _kernel(
            _sliding_direction(ux),
            _sliding_direction(uy),
            _sliding_direction(uphi),
            r,
            nx,
            ny,
            kalker,
            parabolic,
            True,
        )
    return _kernel(ux, uy, uphi, r, nx, ny, kalker, parabolic, False)


@numba.njit(cache=True, parallel=True)
def _batch(
    ux: NDArray[np.float64],
    uy: NDArray[np.float64],
    uphi: NDArray[np.float64],
    r: NDArray[np.float64],
    nx: int,
    ny: int,
    kalker: bool,
    parabolic: bool,
    adaptive: bool,
    out: NDArray[np.float64],
) -> None:
    for i in numba.prange(ux.size):
        fx, fy, mz = _point(ux[i], uy[i], uphi[i], r[i], nx, ny, kalker, parabolic, adaptive)
        out[i, 0] = fx
        out[i, 1] = fy
        out[i, 2] = mz


def _options(nx: int, ny: int, scheme: str, bound: str,
             grid: str = "fixed") -> tuple[int, int, bool, bool]:
    if grid not in GRIDS:
        raise FastsimInputError(f"grid must be 'fixed' or 'adaptive'; got {grid!r}")
    if scheme not in ("midpoint", "kalker"):
        raise FastsimInputError(f"scheme must be 'midpoint' or 'kalker'; got {scheme!r}")
    if bound not in ("parabolic", "elliptic"):
        raise FastsimInputError(f"bound must be 'parabolic' or 'elliptic'; got {bound!r}")
    for name, n in (("nx", nx), ("ny", ny)):
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise FastsimInputError(f"{name} must be a positive integer; got {name} = {n!r}")
    return int(nx), int(ny), scheme == "kalker", bound == "parabolic"


def _no_nan(**arrays: NDArray[np.float64]) -> None:
    for name, x in arrays.items():
        if np.any(np.isnan(x)):
            i = int(np.flatnonzero(np.isnan(x).ravel())[0])
            raise FastsimInputError(f"{name} is NaN (flat index {i})")


def _finite(**arrays: NDArray[np.float64]) -> None:
    for name, x in arrays.items():
        bad = ~np.isfinite(x)
        if np.any(bad):
            i = int(np.flatnonzero(bad.ravel())[0])
            raise FastsimInputError(
                f"{name} must be finite; got {name} = {float(x.ravel()[i])!r} (flat index {i})"
            )


def _positive(**arrays: NDArray[np.float64]) -> None:
    for name, x in arrays.items():
        bad = ~(np.isfinite(x) & (x > 0.0))
        if np.any(bad):
            i = int(np.flatnonzero(bad.ravel())[0])
            raise FastsimInputError(
                f"{name} must be finite and > 0; got {name} = {float(x.ravel()[i])!r} "
                f"(flat index {i})"
            )


def fastsim_normalised_batch(
    ux: ArrayLike,
    uy: ArrayLike,
    uphi: ArrayLike,
    a_over_b: ArrayLike,
    nx: int = TABLE_NX,
    ny: int = TABLE_NY,
    scheme: Scheme = "midpoint",
    bound: Bound = "parabolic",
    grid: Grid = "fixed",
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Normalised FASTSIM for many contacts, in parallel (numba ``prange``).

    ``ux, uy, uphi`` reduced creepages (-, :func:`lookup.similarity.reduced_creepages`; may be
    ``+-inf``), ``a_over_b`` (-, > 0); arrays broadcast. Returns three arrays of the
    broadcast shape: ``(Fx/(mu N), Fy/(mu N), Mz/(mu N sqrt(ab)))``. ``grid``: "fixed" (nx x
    ny) or "adaptive" (:func:`element_grid` of each contact's a/b).
    """
    nx, ny, kalker, parabolic = _options(nx, ny, scheme, bound, grid)
    arrs = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (ux, uy, uphi, a_over_b)))
    shape = arrs[0].shape
    ux, uy, uphi, r = (np.ascontiguousarray(v).ravel() for v in arrs)
    _no_nan(ux=ux, uy=uy, uphi=uphi)
    _positive(a_over_b=r)
    out = np.empty((ux.size, 3))
    _batch(ux, uy, uphi, r, nx, ny, kalker, parabolic, grid == "adaptive", out)
    return out[:, 0].reshape(shape), out[:, 1].reshape(shape), out[:, 2].reshape(shape)


def fastsim_normalised(
    ux: float,
    uy: float,
    uphi: float,
    a_over_b: float,
    nx: int = TABLE_NX,
    ny: int = TABLE_NY,
    scheme: Scheme = "midpoint",
    bound: Bound = "parabolic",
    grid: Grid = "fixed",
) -> tuple[float, float, float]:
    """Normalised FASTSIM for one contact: ``(Fx/(mu N), Fy/(mu N), Mz/(mu N sqrt(ab)))``.

    ``ux, uy, uphi``: reduced creepages (-, may be ``+-inf``: full sliding, module docstring);
    ``a_over_b`` (-): semi-axis ratio; ``grid`` as :func:`fastsim_normalised_batch`.
    """
    nx, ny, kalker, parabolic = _options(nx, ny, scheme, bound, grid)
    ux, uy, uphi, r = float(ux), float(uy), float(uphi), float(a_over_b)
    for name, v in (("ux", ux), ("uy", uy), ("uphi", uphi)):
        if math.isnan(v):
            raise FastsimInputError(f"{name} is NaN")
    if not (math.isfinite(r) and r > 0.0):
        raise FastsimInputError(f"a_over_b must be finite and > 0; got a_over_b = {r!r}")
    return _point(ux, uy, uphi, r, nx, ny, kalker, parabolic, grid == "adaptive")


def fastsim(
    a: ArrayLike,
    b: ArrayLike,
    xi: ArrayLike,
    eta: ArrayLike,
    phi: ArrayLike,
    N: ArrayLike,
    mu: ArrayLike,
    G: ArrayLike,
    c11: ArrayLike,
    c22: ArrayLike,
    c23: ArrayLike,
    nx: int = TABLE_NX,
    ny: int = TABLE_NY,
    scheme: Scheme = "midpoint",
    bound: Bound = "parabolic",
    grid: Grid = "fixed",
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """FASTSIM creep forces ``(Fx, Fy, Mz)`` (N, N, N m) of the rail on the wheel.

    ``a, b``: Hertz semi-axes (m; a along the rolling direction); ``xi, eta`` creepages (-),
    ``phi`` spin creepage (1/m); ``N`` normal load (N), ``mu`` friction coefficient (-),
    ``G`` shear modulus (Pa), ``c11, c22, c23`` Kalker's coefficients (-). Arrays broadcast.
    ``grid`` as :func:`fastsim_normalised_batch`.
    """
    arrs = np.broadcast_arrays(
        *(np.asarray(v, dtype=np.float64) for v in (a, b, xi, eta, phi, N, mu, G, c11, c22, c23))
    )
    a, b, xi, eta, phi, N, mu, G, c11, c22, c23 = (v.ravel() for v in arrs)
    _positive(a=a, b=b, N=N, mu=mu, G=G, c11=c11, c22=c22, c23=c23)
    _finite(xi=xi, eta=eta, phi=phi)
    u = np.empty((3, a.size))
    for i in range(a.size):  # the runtime's map
        u[:, i] = hertz_reduced_creepages(a[i], b[i], N[i], mu[i], G[i], c11[i], c22[i],
                                          c23[i], xi[i], eta[i], phi[i])
    fx, fy, mz = fastsim_normalised_batch(u[0], u[1], u[2], a / b, nx, ny, scheme, bound, grid)
    mun = mu * N
    shape = arrs[0].shape
    return (
        (fx * mun).reshape(shape),
        (fy * mun).reshape(shape),
        (mz * mun * np.sqrt(a * b)).reshape(shape),
    )


def _measure() -> None:
    """Convergence of both schemes against a fine reference, timings, batch throughput."""
    import time

    cases = [
        (0.5, 0.0, 0.0, 1.0),
        (2.0, 0.0, 0.0, 1.0),
        (0.0, 1.0, 0.0, 0.2),
        (0.0, 0.0, 1.5, 1.0),
        (0.0, 0.0, 20.0, 1.0),
        (0.3, 0.5, 0.8, 1.0),
        (0.3, 0.5, 0.8, 0.2),
        (0.3, -0.5, 0.8, 5.0),
        (3.0, 0.0, 3.0, 1.0),
    ]
    ref = {c: np.array(fastsim_normalised(*c, nx=8192, ny=512)) for c in cases}
    print("max |error| over (fx, fy, mz), units of mu N (mz: mu N sqrt(ab)); reference 8192 x 512")
    print("case (ux, uy, uphi, a/b)      nx=ny: 16, 32, 64, 128, 256")
    for scheme in ("midpoint", "kalker"):
        for c in cases:
            err = [
                np.max(np.abs(np.array(fastsim_normalised(*c, nx=n, ny=n, scheme=scheme)) - ref[c]))
                for n in (16, 32, 64, 128, 256)
            ]
            print(f"{scheme:8s} {str(c):26s} " + " ".join(f"{e:.1e}" for e in err))
    print("midpoint, (nx, ny) candidates: worst case error")
    for nx, ny in ((128, 32), (256, 48), (400, 48), (512, 64), (TABLE_NX, TABLE_NY)):
        worst = max(
            np.max(np.abs(np.array(fastsim_normalised(*c, nx=nx, ny=ny)) - ref[c])) for c in cases
        )
        print(f"  {nx:4d} x {ny:3d}: {worst:.2e}")
    for nx, ny in ((20, 20), (TABLE_NX, TABLE_NY)):
        fastsim_normalised(0.3, 0.5, 0.8, 1.0, nx=nx, ny=ny)
        n = 2000 if nx * ny < 1000 else 50
        t0 = time.perf_counter()
        for _ in range(n):
            fastsim_normalised(0.3, 0.5, 0.8, 1.0, nx=nx, ny=ny)
        dt = (time.perf_counter() - t0) / n
        print(f"time per fastsim_normalised call at {nx} x {ny}: {dt * 1e6:.1f} us")
    rng = np.random.default_rng(0)
    m = 20000
    u = rng.normal(size=(3, m))
    r = np.exp(rng.uniform(-2.0, 2.0, m))
    fastsim_normalised_batch(u[0][:2], u[1][:2], u[2][:2], r[:2])
    t0 = time.perf_counter()
    fastsim_normalised_batch(u[0], u[1], u[2], r)
    dt = time.perf_counter() - t0
    print(
        f"batch at {TABLE_NX} x {TABLE_NY}, {m} contacts, {numba.get_num_threads()} threads: "
        f"{m / dt:.0f} contacts/s"
    )


if __name__ == "__main__":
    _measure()
