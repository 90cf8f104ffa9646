"""Kalker's exact theory of steady rolling on a Hertzian ellipse (elastic half-space,
quasi-identical bodies): the tangential problem, discretised as CONTACT does.

Sign convention (docs/CONVENTIONS.md, as :mod:`tablegen.mechanics.fastsim`): creepages
``xi, eta`` (-) and spin ``phi`` (1/m) are the rigid slip of the wheel relative to the rail
over the rolling speed, ``w_x = xi - phi y``, ``w_y = eta + phi x``; tractions ``p`` and the
forces ``Fx, Fy`` (N), ``Mz`` (N m, about the contact centre) are those **of the rail on the
wheel**. No-slip limit: ``Fx = -G a b c11 xi``, ``Fy = -G a b c22 eta - G (ab)^1.5 c23 phi``.

Problem. Contact area: the Hertz ellipse ``x^2/a^2 + y^2/b^2 <= 1`` (a along the rolling
direction x), normal pressure ``p_n = p0 sqrt(1 - x^2/a^2 - y^2/b^2)``, ``p0 = 3N/(2 pi a b)``
(quasi-identical bodies: the tangential tractions do not change it). The contact moves in +x
over both surfaces; a surface particle enters at the leading edge ``x = +a`` and leaves at
``x = -a``, so the steady-state slip of the wheel relative to the rail over the speed V is

    s = w - du/dx,    u = u_wheel - u_rail,

with ``u`` the tangential displacement difference. Coulomb's law, with ``g = mu p_n``:
``|p| <= g``; adhesion ``s = 0``; slip ``p = -g s/|s|``.

Half-space. A point force ``Q`` on the surface of a half-space (shear modulus G, Poisson nu)
displaces the surface tangentially by (Cerruti; Johnson, Contact Mechanics, 3.86)
``u_x = Q_x/(2 pi G) ((1-nu)/r + nu X^2/r^3) + Q_y/(2 pi G) nu X Y/r^3`` (and x <-> y). The
rail carries ``-p`` and its tangential response is the same function, so for equal materials
``u = u_wheel - u_rail`` is twice one body's: the kernel is ``1/(pi G)`` times the bracket.
Integrated in closed form over a rectangle of uniform traction (Love; Kalker 1990, App. B),
with ``X, Y`` the offsets from the rectangle's corners, the primitives of ``1/r``, ``X^2/r^3``,
``Y^2/r^3`` and ``X Y/r^3`` are ``X ln(Y+r) + Y ln(X+r)``, ``Y ln(X+r)``, ``X ln(Y+r)`` and
``-r``, so the combined influence coefficients are the corner sums of

    Kxx = (1-nu) X ln(Y+r) + Y ln(X+r),   Kyy = X ln(Y+r) + (1-nu) Y ln(X+r),   Kxy = -nu r,

times ``1/(pi G)`` (``Kxy = Kyx``; ``ln(X+r)`` for ``X < 0`` is evaluated as
``ln(Y^2/(r-X))`` to avoid the cancellation).

Discretisation (CONTACT's for steady rolling). ``nx x ny`` equal rectangles tile the box
``[-box a, box a] x [-box b, box b]``; an element is in contact when its centre is inside the
ellipse, and carries the Hertz pressure at its centre, scaled so that the discrete load is
exactly ``N`` (full sliding then gives ``|F| = mu N`` on every grid). The default box,
:func:`matched_box` (1.0005 ... 1.03), makes the discrete contact area exactly ``pi a b``:
with the box edges at ``+-a`` the staircase area errs by up to +-3 % on coarse grids, erratically
in ``n``, and the forces follow it (measured: the force sequences in ``n`` become monotone).
Traction is uniform per element, displacements are taken at element centres, and the
derivative is the one-element backward difference along the particles' path: the particle at
``x_I`` was at ``x_I + dx`` one element earlier, so ``s_I = w_I + (u(x_I) - u(x_I + dx))/dx``.
Since the influence matrix ``A`` is Toeplitz in the element offsets,
``u(x_I) - u(x_I + dx) = sum_J A(I - J) dp_J`` with the traction increments along the path
``dp_J = p_J - p_(J + dx)`` (non-zero on the contact elements and on the first exterior element
behind each row's trailing edge), so ``s = w + K * dp`` with ``K = A/dx``, built once per
contact (ellipse ratio, nu and grid: ``(2nx + 1) x (2ny - 1)`` offsets, three components).

Solver: a Gauss-Seidel sweep over the elements in the unknowns ``dp``, Vollebregt's SteadyGS
(CONTACT's user guide and ``m_solvpt``; algorithm only): rows in turn, each from its trailing
to its leading edge. A change ``d`` of the traction of element ``I`` carries the adhesion run
downstream of it along (their increments are kept), so ``dp`` changes by ``+d`` at ``I`` and
``-d`` at the first slip or exterior element ``J`` downstream; element ``I``'s own coefficient
is then ``D = K(0) - K(I - J)`` (diagonal: ``Kxy`` vanishes along a row). Element ``I`` solves
its 2 x 2 problem exactly, ``s_I = r_I + D p_I``: adhesion ``p_I = -r_I/D`` if
``|p_I| <= g_I``, else slip ``p_I = -g_I e`` with ``e = (lambda + g_I D)^-1 r_I`` a unit vector,
``lambda = |s_I| > 0`` the unique root of a monotone scalar equation (bracketed Newton);
adhesion elements carried beyond their bound are put back onto it. The plain element-wise
Gauss-Seidel in ``p`` (with ``B = (A(k+1) - A(k))/dx``) diverges: the upstream neighbour's
coefficient equals the element's own. Each element's slip is summed afresh over all ``dp``
(``O(n_contact)``, no drift), a sweep costs ``O(n_contact^2)``; sweeps stop when the largest
traction change is below ``tol`` times the largest traction (20-70 sweeps). A solve that has
not converged after ``RELAX_EVERY`` sweeps is damped: each element then moves by ``omega``
times its Gauss-Seidel step, ``omega`` halving every ``RELAX_EVERY`` sweeps down to
``RELAX_MIN``, and the test is on the undamped step (change / omega). Measured: at strong spin
on a slender ellipse (a/b 0.0525, reduced creepages (1.47, 0.63, -82.7), the exact table's
node s 0.8, t 0.3, sigma -0.9) the plain sweep cycles on the centre row near the spin pole
(traction steps of 2e-3 after 1600 sweeps, 3614 to 9461 sweeps or none within 20000 as the node
moves by 1e-3); damped it converges in 107 sweeps, forces within 1e-6 mu N of the slow plain
solution's.

Grid extrapolation (default ``extrapolate=True``): the forces of the ``nx x ny`` grid and of
the halved grid give ``F = 2 F(n) - F(n/2)`` (first-order Richardson; observed orders 1 to 1.4
in partial slip); the traction fields are those of the ``nx x ny`` grid. Where the
extrapolated (Fx, Fy) leaves Coulomb's bound |F| <= mu N (near saturation, where the order
drops: measured up to 1.029 mu N at a/b = 25 under spin), it is scaled back onto it, Mz
unchanged: each grid's forces obey the bound, the exact theory's do, and the projection onto
the disc can only bring an estimate closer to any value inside it.

Normalised form (as :mod:`lookup.similarity`): lengths in units of ``a``, tractions in units
of ``mu p0``, slips in units of ``mu p0/G``. The solution depends only on ``a/b``, ``nu`` and
the groups ``xi G/(mu p0)``, ``eta G/(mu p0)``, ``phi a G/(mu p0)``. :func:`exact_normalised`
takes FASTSIM's reduced creepages (``ux = xi a/(L1 mu p0)``, ... with FASTSIM's flexibilities
from Kalker's ``c11, c22, c23`` at ``a/b, nu``) and converts them back exactly:
``xi G/(mu p0) = 8 ux/(3 c11)``, ``eta G/(mu p0) = 8 uy/(3 c22)``,
``phi a G/(mu p0) = pi (a/b)^1.5 uphi/(4 c23)``; it returns ``Fx/(mu N)``, ``Fy/(mu N)``,
``Mz/(mu N sqrt(ab))``, so it plugs in where :func:`fastsim_normalised` does.

Full sliding: reduced creepages may be ``+-inf`` (as FASTSIM's): the limit along
``u_i = c s_i/(1 - |s_i|)``, ``s_i -> +-1`` at equal rates for the infinite components, the
finite ones dropped. In the exact-theory groups that is the rigid-slip direction
``(sign(ux) 8/(3 c11), sign(uy) 8/(3 c22), sign(uphi) pi (a/b)^1.5/(4 c23))`` (infinite
components only), and every element slides against the rigid slip, ``p = -g w/|w|``
(``p = 0`` where ``w = 0``); a single infinite component gives ``|F| = mu N`` opposite to
it, as FASTSIM. Finite creepages so large that the elastic part of the slip is negligible
(``max |w| > SLIDING_RIGID`` in units of ``mu p0/G``, e.g. the creep table's ``s = 1`` nodes at
``m = 1e12``) take the same closed form with their own ratios, continuous with the infinite
limit. :func:`exact` takes infinite creepages too, the equal rates then being those of the
groups ``xi G/(mu p0)``, ``eta G/(mu p0)``, ``phi a G/(mu p0)``.

Accuracy and cost (measured with ``python -m tablegen.mechanics.exact contact|refine|fastsim``,
2-core machine shared with other jobs, one thread):

- Linear limit (reduced creepage 1e-6) against Kalker's table: at the default grid (40 x 40
  extrapolated with 20 x 20) c11, c22, c23 agree within 0.4 % (a/b = 0.5 ... 2), 0.6 %
  (0.1 ... 5) and 1.2 % (c22 at a/b = 10); plain 40 x 40 is 0.5-1.7 % off (a/b = 0.5 ... 2;
  c23 low, c11 and c22 high). The moment: ``Mz = G (ab)^1.5 c23 eta`` (reciprocity) within
  0.3 % (a/b = 0.2 ... 5); ``-G (ab)^2 c33 phi`` within 3.3 % of the chapter's c33 (the
  r^2-weighted spin moment converges slowest: plain 64 x 64 is 8 % high at a/b = 2).
- Grid refinement, a/b = 1, partial slip (``refine``): plain grids converge at order ~1-1.4
  (16 ... 96 elements), the plain 96 x 96 still up to 0.4 % of mu N from the extrapolated pairs;
  the extrapolated pairs R(40,20), R(48,24), R(64,32), R(96,48) agree within 0.3 % of mu N.
- CONTACT's circular case (60 x 60 SteadyGS, whose own grid error its header puts at up to
  0.6 %), all 44 exact rows: default grid max |dFx|, |dFy| 0.75 % of mu N, Mz within 2.7 % of
  the sweep's largest |Mz|; 64 x 64 extrapolated 0.90 % and 3.3 %; plain 40 x 40 0.84 %, 1.7 %;
  plain 96 x 96 0.37 %, 1.1 %. The extrapolated values move away from CONTACT's 60 x 60 as
  they converge (32: 0.63 %, 40: 0.75 %, 48: 0.89 %, 64: 0.90 %): the remaining difference is
  mostly CONTACT's own grid error, in the direction of the plain grids' error.
- A faster grid: ``nx = ny = 32`` (extrapolated with 16) is 0.04 s per contact, within 0.35 %
  of mu N of the 96/48 extrapolation (40: 0.21 %) and 0.8 % of Kalker's c_ij (40: 0.4 %).
- Time per contact at the default grid: 0.06-0.09 s on average over those 44 rows (machine
  load average ~6 on its 2 cores during the runs; 20-40 sweeps on ~1260 + ~310 elements, the
  halved grid's tractions starting the fine grid; full sliding: microseconds), i.e. 10-15
  contacts/s per core; 64 x 64 extrapolated: 0.45 s. ``exact_normalised_batch`` runs
  contacts on threads (the kernel releases the GIL).
- FASTSIM against this solver (``fastsim``; issue 19 part 4): the parabolic bound is closer
  in the forces (worst 4.0 % of mu N in pure creepage, 8.6 % with spin; elliptic 5.7 % and
  14 %), the elliptic one in the spin moment.
"""

import functools
import math
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from tablegen.errors import TablegenError
from tablegen.mechanics.kalker import creep_coefficients

__all__ = [
    "CONTACT_CASE",
    "DEFAULT_N",
    "ExactInputError",
    "ExactResult",
    "contact_rows",
    "exact",
    "exact_normalised",
    "exact_normalised_batch",
    "influence_kernels",
    "matched_box",
]

DEFAULT_N = 40
"""elements across each axis of the box (``nx = ny``) of the exact solver's default grid; with
the default extrapolation the 20 x 20 grid is solved too (module docstring: accuracy)"""
DEFAULT_TOL = 1e-4
"""Gauss-Seidel stop: largest traction change in a sweep relative to the largest traction"""
MAX_SWEEPS = 2000
SLIDING_RIGID = 1e9
RELAX_EVERY = 100
RELAX_MIN = 0.125
"""rigid slip (units of mu p0/G) beyond which the full-sliding closed form is used"""

ADHESION = 1
SLIP = 2


class ExactInputError(TablegenError, ValueError):
    """Invalid input to the exact solver (NaN creepage, non-positive size/load, bad grid)."""


class ExactResult(NamedTuple):
    """Result of :func:`exact` with ``fields=True``. Grid arrays are ``(nx, ny)``, index
    ``[i, j]`` at ``x[i], y[j]`` (x increasing: ``i = nx - 1`` is the leading edge)."""

    Fx: float
    """longitudinal force of the rail on the wheel (N)"""
    Fy: float
    """lateral force (N)"""
    Mz: float
    """spin moment about the contact centre (N m)"""
    x: NDArray[np.float64]
    """element centres along the rolling direction (m)"""
    y: NDArray[np.float64]
    """element centres, lateral (m)"""
    px: NDArray[np.float64]
    """tangential traction of the rail on the wheel, x (Pa)"""
    py: NDArray[np.float64]
    """tangential traction, y (Pa)"""
    pn: NDArray[np.float64]
    """normal pressure used (Pa; discrete Hertz, load exactly N)"""
    sx: NDArray[np.float64]
    """slip of the wheel relative to the rail over the rolling speed, x (-)"""
    sy: NDArray[np.float64]
    """slip, y (-)"""
    state: NDArray[np.int8]
    """0 outside the contact, 1 adhesion, 2 slip"""
    sweeps: int
    """Gauss-Seidel sweeps used (0 for the full-sliding closed form)"""


# ---------------------------------------------------------------- influence coefficients


@numba.njit(cache=True)
def _mlog(m: float, t: float, s: float, r: float) -> float:
    """``m * ln(t + r)``, ``r = hypot(t, s)``, without cancellation; 0 when ``m == 0``."""
    if m == 0.0:
        return 0.0
    if t >= 0.0:
        return m * math.log(t + r)
    return m * math.log(s * s / (r - t))


@numba.njit(cache=True)
def _primitives(t: float, s: float) -> tuple[float, float, float, float]:
    """(t ln(s+r), s ln(t+r), r) at one corner, with ``r = hypot(t, s)``."""
    r = math.hypot(t, s)
    if r == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    return _mlog(t, s, t, r), _mlog(s, t, s, r), r, 0.0


@numba.njit(cache=True)
def _rect(x: float, y: float, hx: float, hy: float, nu: float) -> tuple[float, float, float]:
    """Combined (two bodies) displacement at ``(x, y)`` from unit uniform traction on the
    rectangle ``|x'| <= hx/2, |y'| <= hy/2``, times ``pi G``: ``(Kxx, Kxy, Kyy)``."""
    kxx = 0.0
    kxy = 0.0
    kyy = 0.0
    for cx in range(2):
        t = x + hx / 2.0 if cx == 0 else x - hx / 2.0
        for cy in range(2):
            s = y + hy / 2.0 if cy == 0 else y - hy / 2.0
            sign = 1.0 if cx == cy else -1.0
            tl, sl, r, _ = _primitives(t, s)
            kxx += sign * ((1.0 - nu) * tl + sl)
            kyy += sign * (tl + (1.0 - nu) * sl)
            kxy += sign * (-nu * r)
    return kxx, kxy, kyy


@numba.njit(cache=True)
def _kernels(nx: int, ny: int, hx: float, hy: float, nu: float) -> NDArray[np.float64]:
    """Influence kernel over the element length, ``K[ky + ny - 1, kx + nx, c] = A_c(kx, ky)/hx``,
    ``c = xx, xy, yy``, offsets (target minus source, elements) ``|kx| <= nx``,
    ``|ky| <= ny - 1``: the combined displacement per unit traction (units: ``mu p0/G`` of
    displacement over ``hx`` per ``mu p0``; homogeneous of degree 0 in the lengths)."""
    out = np.empty((2 * ny - 1, 2 * nx + 1, 3))
    for j in range(2 * ny - 1):
        ky = j - (ny - 1)
        for i in range(2 * nx + 1):
            kx = i - nx
            kxx, kxy, kyy = _rect(kx * hx, ky * hy, hx, hy, nu)
            out[j, i, 0] = kxx / (math.pi * hx)
            out[j, i, 1] = kxy / (math.pi * hx)
            out[j, i, 2] = kyy / (math.pi * hx)
    return out


def influence_kernels(nx: int, ny: int, a_over_b: float, nu: float,
                      box: float | None = None) -> NDArray[np.float64]:
    """The influence kernel of a ``nx x ny`` grid on the box ``[-box a, box a] x
    [-box b, box b]`` (module docstring; ``box=None``: :func:`matched_box`):
    ``K[ky + ny - 1, kx + nx, c]``, ``c = 0, 1, 2`` for xx, xy, yy, ``kx, ky`` the offsets
    target minus source in elements; the displacement difference per unit uniform traction on
    one element, divided by the element length ``dx`` (dimensionless: traction in units of
    ``mu p0``, displacement/dx in units of ``mu p0/G``)."""
    nx, ny = _grid(nx, ny)
    box = _box(box, nx, ny)
    return _kernels(nx, ny, 2.0 * box / nx, 2.0 * box / (a_over_b * ny), float(nu))


# ---------------------------------------------------------------- solver


@numba.njit(cache=True)
def _local(rx: float, ry: float, dxx: float, dyy: float, g: float):
    """Element problem ``s = r + D p``, ``D = diag(dxx, dyy) > 0``, ``|p| <= g``, Coulomb.
    Returns ``(px, py, slipping)``."""
    px = -rx / dxx
    py = -ry / dyy
    if px * px + py * py <= g * g:
        return px, py, False
    if g <= 0.0:
        return 0.0, 0.0, True
    gx = g * dxx
    gy = g * dyy
    # slip: p = -g e, s = r - g D e = lam e, lam = |s| > 0  =>  e = r / (lam + g D), |e| = 1
    rn = math.hypot(rx, ry)
    lo = max(0.0, rn - max(gx, gy))
    hi = max(lo, rn - min(gx, gy))
    lam = 0.5 * (lo + hi)
    for _ in range(100):
        ex = rx / (lam + gx)
        ey = ry / (lam + gy)
        f = ex * ex + ey * ey - 1.0
        if f > 0.0:
            lo = lam
        else:
            hi = lam
        df = -2.0 * (ex * ex / (lam + gx) + ey * ey / (lam + gy))
        step = lam - f / df if df < 0.0 else 0.5 * (lo + hi)
        if not (lo <= step <= hi):
            step = 0.5 * (lo + hi)
        done = abs(step - lam) <= 1e-14 * (rn + gx + gy)
        lam = step
        if done or hi - lo <= 1e-15 * (rn + gx + gy):
            break
    ex = rx / (lam + gx)
    ey = ry / (lam + gy)
    en = math.hypot(ex, ey)
    if en > 0.0:
        ex /= en
        ey /= en
    return -g * ex, -g * ey, True


@numba.njit(cache=True)
def _setup(nx: int, ny: int, r: float, box: float):
    """Element centres (units of a), each row's contact range ``i0[j] .. i1[j]`` (empty:
    ``i1 < i0``) and the discrete Hertz bound ``g[i, j]`` (units of mu p0, load exactly N)."""
    hx = 2.0 * box / nx
    hy = 2.0 * box / (r * ny)
    xs = np.empty(nx)
    ys = np.empty(ny)
    for i in range(nx):
        xs[i] = -box + (i + 0.5) * hx
    for j in range(ny):
        ys[j] = -box / r + (j + 0.5) * hy
    g = np.zeros((nx, ny))
    i0 = np.zeros(ny, dtype=np.int64)
    i1 = np.full(ny, -1, dtype=np.int64)
    total = 0.0
    for j in range(ny):
        yy = ys[j] * r
        first = True
        for i in range(nx):
            q = 1.0 - xs[i] * xs[i] - yy * yy
            if q > 0.0:
                g[i, j] = math.sqrt(q)
                total += g[i, j]
                if first:
                    i0[j] = i
                    first = False
                i1[j] = i
    # discrete load = N: sum g hx hy = (2 pi / 3)(b/a)
    if total > 0.0:
        g *= (2.0 * math.pi / 3.0) / r / (total * hx * hy)
    return xs, ys, hx, hy, i0, i1, g


@numba.njit(cache=True, fastmath=True)
def _slip_at(i, j, wx, wy, Kv, dpx, dpy, i0, i1, nx, ny):
    """Slip at element (i, j): ``s = w + sum_J K(I - J) dp_J`` over the rows' support
    ``i0 - 1 .. i1`` (``dp[j, i + 1]``: rows contiguous, a +1 offset in x). ``Kv`` is the
    kernel by component with x reversed, ``Kv[c, ky + ny - 1, nx - kx]``, so that every row's
    sum runs over contiguous memory."""
    sx = wx
    sy = wy
    for jj in range(ny):
        if i1[jj] < i0[jj]:
            continue
        ky = j - jj + ny - 1
        lo = i0[jj] - 1
        cnt = i1[jj] - lo + 1
        m0 = lo - i + nx  # nx - kx at ii = lo, increasing with ii
        kxx = Kv[0, ky, m0:m0 + cnt]
        kxy = Kv[1, ky, m0:m0 + cnt]
        kyy = Kv[2, ky, m0:m0 + cnt]
        dxr = dpx[jj, lo + 1:lo + 1 + cnt]
        dyr = dpy[jj, lo + 1:lo + 1 + cnt]
        ax = 0.0
        ay = 0.0
        for t in range(cnt):
            ax += kxx[t] * dxr[t] + kxy[t] * dyr[t]
            ay += kxy[t] * dxr[t] + kyy[t] * dyr[t]
        sx += ax
        sy += ay
    return sx, sy


@numba.njit(cache=True)
def _solve(
    xi: float,
    eta: float,
    phi: float,
    r: float,
    nx: int,
    ny: int,
    box: float,
    K: NDArray[np.float64],
    tol: float,
    max_sweeps: int,
    sliding: bool,
    start_x: NDArray[np.float64],
    start_y: NDArray[np.float64],
):
    """Tangential problem in normalised form (lengths / a, traction / (mu p0), slip /
    (mu p0/G)); ``xi, eta, phi`` are ``xi G/(mu p0)``, ``eta G/(mu p0)``, ``phi a G/(mu p0)``.
    With ``sliding`` they are a direction and every element slides against the rigid slip.

    Unknowns, as in Vollebregt's SteadyGS: the traction increments along the particles'
    path, ``dp_I = p_I - p_(I + dx)``, on which the slip is ``s = w + K * dp`` (the
    displacement difference ``u(x) - u(x + dx)`` over ``dx`` is the plain influence kernel
    acting on ``dp``). A change ``d`` of the traction of element ``I`` moves the whole
    adhesion run downstream of it with it, i.e. ``dp`` changes by ``+d`` at ``I`` and ``-d``
    at the first slip or exterior element ``J`` downstream, so element ``I``'s own
    coefficient is ``D = K(0) - K(I - J)`` (diagonal: ``Kxy`` vanishes on a row); adhesion
    elements carried beyond their bound are put back onto it.

    ``start_x, start_y`` (``(nx, ny)``, or empty): initial tractions (clipped to the bound;
    on the bound: slip). Returns the grid fields (px, py, sx, sy, state), the forces
    ``(Fx, Fy)/(mu N)``, ``Mz/(mu N sqrt(ab))`` and the sweeps used (-1: not converged).
    """
    xs, ys, hx, hy, i0, i1, g = _setup(nx, ny, r, box)
    Kv = np.empty((3, 2 * ny - 1, 2 * nx + 1))
    for c in range(3):
        for ky in range(2 * ny - 1):
            for m in range(2 * nx + 1):
                Kv[c, ky, m] = K[ky, 2 * nx - m, c]
    px = np.zeros((ny, nx + 2))  # [j, i + 1]; columns 0 and nx + 1 stay zero (exterior)
    py = np.zeros((ny, nx + 2))
    dpx = np.zeros((ny, nx + 2))
    dpy = np.zeros((ny, nx + 2))
    sx = np.zeros((nx, ny))
    sy = np.zeros((nx, ny))
    state = np.zeros((nx, ny), dtype=np.int8)
    warm = start_x.size == nx * ny
    for j in range(ny):
        for i in range(i0[j], i1[j] + 1):
            state[i, j] = ADHESION
            if warm and not sliding:
                tx = start_x[i, j]
                ty = start_y[i, j]
                t = math.hypot(tx, ty)
                if t >= g[i, j]:
                    if t > 0.0:
                        tx *= g[i, j] / t
                        ty *= g[i, j] / t
                    state[i, j] = SLIP
                px[j, i + 1] = tx
                py[j, i + 1] = ty
        for i in range(i0[j] - 1, i1[j] + 1):
            dpx[j, i + 1] = px[j, i + 1] - px[j, i + 2]
            dpy[j, i + 1] = py[j, i + 1] - py[j, i + 2]
    wmax = 0.0
    for j in range(ny):
        for i in range(i0[j], i1[j] + 1):
            wmax = max(wmax, math.hypot(xi - phi * ys[j], eta + phi * xs[i]))
    sweeps = 0
    if sliding or wmax > SLIDING_RIGID:
        for j in range(ny):
            for i in range(i0[j], i1[j] + 1):
                wx = xi - phi * ys[j]
                wy = eta + phi * xs[i]
                w = math.hypot(wx, wy)
                state[i, j] = SLIP
                sx[i, j] = wx
                sy[i, j] = wy
                if w > 0.0:
                    px[j, i + 1] = -g[i, j] * wx / w
                    py[j, i + 1] = -g[i, j] * wy / w
    else:
        k0 = nx
        l0 = ny - 1
        converged = False
        omega = 1.0
        for sweep in range(max_sweeps):
            if sweep > 0 and sweep % RELAX_EVERY == 0 and omega > RELAX_MIN:
                omega *= 0.5  # a stalled sweep (a limit cycle at a spin pole): damp it
            change = 0.0
            for j in range(ny):
                # each row from the trailing edge to the leading edge (as SteadyGS)
                for i in range(i0[j], i1[j] + 1):
                    wx = xi - phi * ys[j]
                    wy = eta + phi * xs[i]
                    s_x, s_y = _slip_at(i, j, wx, wy, Kv, dpx, dpy, i0, i1, nx, ny)
                    # first non-adhesion element downstream (slip, or the exterior i0 - 1)
                    jx = i - 1
                    while jx >= i0[j] and state[jx, j] == ADHESION:
                        jx -= 1
                    dxx = K[l0, k0, 0] - K[l0, k0 + i - jx, 0]
                    dyy = K[l0, k0, 2] - K[l0, k0 + i - jx, 2]
                    ox = px[j, i + 1]
                    oy = py[j, i + 1]
                    qx, qy, slipping = _local(s_x - dxx * ox, s_y - dyy * oy, dxx, dyy, g[i, j])
                    if omega < 1.0:  # inside the bound: the old and new tractions are
                        qx = ox + omega * (qx - ox)
                        qy = oy + omega * (qy - oy)
                    state[i, j] = SLIP if slipping else ADHESION
                    sx[i, j] = s_x + dxx * (qx - ox)
                    sy[i, j] = s_y + dyy * (qy - oy)
                    ddx = qx - ox
                    ddy = qy - oy
                    if ddx == 0.0 and ddy == 0.0:
                        continue
                    change = max(change, math.hypot(ddx, ddy))
                    px[j, i + 1] = qx
                    py[j, i + 1] = qy
                    # the adhesion run downstream moves with it, within its bounds
                    for m in range(i - 1, jx, -1):
                        tx = px[j, m + 1] + ddx
                        ty = py[j, m + 1] + ddy
                        t = math.hypot(tx, ty)
                        if t > g[m, j]:
                            tx *= g[m, j] / t
                            ty *= g[m, j] / t
                        change = max(change, math.hypot(tx - px[j, m + 1], ty - py[j, m + 1]))
                        px[j, m + 1] = tx
                        py[j, m + 1] = ty
                    for m in range(jx, i + 1):
                        dpx[j, m + 1] = px[j, m + 1] - px[j, m + 2]
                        dpy[j, m + 1] = py[j, m + 1] - py[j, m + 2]
            sweeps = sweep + 1
            pmax = 0.0
            for j in range(ny):
                for i in range(i0[j], i1[j] + 1):
                    pmax = max(pmax, math.hypot(px[j, i + 1], py[j, i + 1]))
            if change <= tol * pmax * omega:  # the undamped step below tol
                converged = True
                break
        if not converged:
            sweeps = -1
        for j in range(ny):
            for i in range(i0[j], i1[j] + 1):
                wx = xi - phi * ys[j]
                wy = eta + phi * xs[i]
                sx[i, j], sy[i, j] = _slip_at(i, j, wx, wy, Kv, dpx, dpy, i0, i1, nx, ny)
    fx = 0.0
    fy = 0.0
    mz = 0.0
    for j in range(ny):
        for i in range(i0[j], i1[j] + 1):
            fx += px[j, i + 1]
            fy += py[j, i + 1]
            mz += xs[i] * py[j, i + 1] - ys[j] * px[j, i + 1]
    area = hx * hy / ((2.0 * math.pi / 3.0) / r)
    return (px[:, 1:nx + 1].T.copy(), py[:, 1:nx + 1].T.copy(), sx, sy, state, g, fx * area,
            fy * area,
            mz * area * math.sqrt(r), sweeps)


@numba.njit(cache=True)
def _direction(u: float) -> float:
    return math.copysign(1.0, u) if math.isinf(u) else 0.0


@numba.njit(cache=True, nogil=True)
def _point(xi, eta, phi, r, nx, ny, box, K, tol, max_sweeps, start_x, start_y):
    """:func:`_solve` for one contact; infinite groups slide (their signs, the finite ones 0)."""
    sliding = math.isinf(xi) or math.isinf(eta) or math.isinf(phi)
    if sliding:
        xi, eta, phi = _direction(xi), _direction(eta), _direction(phi)
    return _solve(xi, eta, phi, r, nx, ny, box, K, tol, max_sweeps, sliding, start_x, start_y)


@numba.njit(cache=True, nogil=True)
def _prolong(cx, cy, boxc, nx, ny, box):
    """Bilinear interpolation of a coarse grid's tractions (``(nxc, nyc)``, box ``boxc``, zero
    outside its contact) at the centres of the ``nx x ny`` grid of box ``box`` (unit-disc
    coordinates: the same for x and y/ (b/a)): the fine grid's starting tractions."""
    nxc, nyc = cx.shape
    fx = np.zeros((nx, ny))
    fy = np.zeros((nx, ny))
    for j in range(ny):
        t = ((-box + (j + 0.5) * 2.0 * box / ny) + boxc) / (2.0 * boxc / nyc) - 0.5
        jl = min(max(int(math.floor(t)), 0), nyc - 2)
        wj = min(max(t - jl, 0.0), 1.0)
        for i in range(nx):
            t = ((-box + (i + 0.5) * 2.0 * box / nx) + boxc) / (2.0 * boxc / nxc) - 0.5
            il = min(max(int(math.floor(t)), 0), nxc - 2)
            wi = min(max(t - il, 0.0), 1.0)
            for c in range(2):
                a = cx if c == 0 else cy
                v = ((1.0 - wi) * (1.0 - wj) * a[il, jl] + wi * (1.0 - wj) * a[il + 1, jl]
                     + (1.0 - wi) * wj * a[il, jl + 1] + wi * wj * a[il + 1, jl + 1])
                if c == 0:
                    fx[i, j] = v
                else:
                    fy[i, j] = v
    return fx, fy


@numba.njit(cache=True, nogil=True)
def _forces(xi, eta, phi, r, nu, nx, ny, box, nx2, ny2, box2, extrapolate, tol, max_sweeps):
    """One contact on the ``nx x ny`` grid and, with ``extrapolate``, on ``nx2 x ny2`` too:
    ``2 F(nx) - F(nx2)`` (first-order Richardson for the halved grid). Returns
    ``(fx, fy, mz, sweeps)``; releases the GIL (the batch runs it on threads)."""
    none = np.empty((0, 0))
    start_x, start_y = none, none
    fx2, fy2, mz2, sw2 = 0.0, 0.0, 0.0, 0
    if extrapolate:
        # the halved grid first: its tractions start the fine grid's iteration
        K2 = _kernels(nx2, ny2, 2.0 * box2 / nx2, 2.0 * box2 / (r * ny2), nu)
        res2 = _point(xi, eta, phi, r, nx2, ny2, box2, K2, tol, max_sweeps, none, none)
        fx2, fy2, mz2, sw2 = res2[6], res2[7], res2[8], res2[9]
        start_x, start_y = _prolong(res2[0], res2[1], box2, nx, ny, box)
    K = _kernels(nx, ny, 2.0 * box / nx, 2.0 * box / (r * ny), nu)
    res = _point(xi, eta, phi, r, nx, ny, box, K, tol, max_sweeps, start_x, start_y)
    fx, fy, mz, sw = res[6], res[7], res[8], res[9]
    if extrapolate:
        fx, fy, mz = _richardson(fx, fy, mz, fx2, fy2, mz2)
        if sw2 < 0:
            sw = sw2
    return fx, fy, mz, sw


@numba.njit(cache=True)
def _richardson(fx, fy, mz, fx2, fy2, mz2):
    """``2 F(n) - F(n/2)`` of the normalised forces (units of mu N, mu N sqrt(ab)), (Fx, Fy)
    scaled back onto Coulomb's bound |F| <= 1 where they leave it (module docstring)."""
    fx, fy, mz = 2.0 * fx - fx2, 2.0 * fy - fy2, 2.0 * mz - mz2
    f = math.hypot(fx, fy)
    if f > 1.0:
        fx /= f
        fy /= f
    return fx, fy, mz


def _batch(xi, eta, phi, r, nu, args, out, threads: int) -> None:
    """:func:`_forces` for every contact, on ``threads`` threads (the kernel releases the
    GIL; a process pool would pay the compilation again in every worker)."""

    def run(idx: range) -> None:
        for p in idx:
            out[p] = _forces(xi[p], eta[p], phi[p], r[p], nu[p], *args)

    n = xi.size
    threads = max(1, min(threads, n))
    if threads == 1:
        run(range(n))
        return
    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(run, [range(k, n, threads) for k in range(threads)]))


# ---------------------------------------------------------------- public API


def _grid(nx, ny) -> tuple[int, int]:
    for name, v in (("nx", nx), ("ny", ny)):
        if not isinstance(v, (int, np.integer)) or v < 2:
            raise ExactInputError(f"{name} must be an integer >= 2; got {name} = {v!r}")
    return int(nx), int(ny)


@functools.cache
def matched_box(nx: int, ny: int) -> float:
    """The smallest box half-size ``>= 1`` (in semi-axes) at which the ``nx x ny`` grid's
    contact elements (centre inside the ellipse) cover exactly the ellipse's area ``pi a b``.

    In the unit-disc coordinates the element centres are ``box * (xi_i, eta_j)``, so element
    ``(i, j)`` is inside for ``box < beta_ij = 1/hypot(xi_i, eta_j)``; with ``k`` elements
    inside, the discrete area is ``k (2 box)^2 / (nx ny)`` (units of ``ab``), which equals
    ``pi`` at ``box = sqrt(pi nx ny / (4 k))``, taken where that value falls in the range of
    ``box`` with exactly ``k`` elements inside. Independent of ``a/b``.
    """
    nx, ny = _grid(nx, ny)
    xi = -1.0 + (np.arange(nx) + 0.5) * 2.0 / nx
    eta = -1.0 + (np.arange(ny) + 0.5) * 2.0 / ny
    beta = np.sort(1.0 / np.hypot(xi[:, None], eta[None, :]).ravel())[::-1]
    best = None
    for k in range(beta.size, 0, -1):  # most elements first: the smallest box
        box = math.sqrt(math.pi * nx * ny / (4.0 * k))
        lower = beta[k] if k < beta.size else 0.0
        if box >= 1.0 and lower <= box < beta[k - 1]:
            best = box
            break
    if best is None:  # pragma: no cover - a sawtooth always crosses for nx, ny >= 2
        raise ExactInputError(f"no area-matched box for a {nx} x {ny} grid")
    return float(best)


def _box(box, nx: int, ny: int) -> float:
    if box is None:
        return matched_box(nx, ny)
    box = float(box)
    if not (math.isfinite(box) and 1.0 <= box <= 2.0):
        raise ExactInputError(f"box must be in [1, 2] (semi-axes); got box = {box!r}")
    return box


def _coarse(nx: int, ny: int, box, extrapolate: bool):
    """The halved grid of the extrapolation and the boxes of both grids."""
    box1 = _box(box, nx, ny)
    if not extrapolate:
        return (nx, ny), box1, box1
    if nx % 2 or ny % 2 or nx < 4 or ny < 4:
        raise ExactInputError(
            f"extrapolation halves the grid: nx, ny must be even and >= 4; got {nx} x {ny}")
    n2 = (nx // 2, ny // 2)
    return n2, box1, _box(box, *n2)


def _check_nu(nu: NDArray[np.float64]) -> None:
    bad = ~((nu >= 0.0) & (nu <= 0.5))
    if np.any(bad):
        raise ExactInputError(f"nu must be in [0, 0.5]; got nu = {float(nu[bad].ravel()[0])!r}")


_SLIDING_GROUP = 1e30
"""finite stand-in for an infinite group: far beyond SLIDING_RIGID (closed-form sliding)"""


def _groups(ux, uy, uphi, r, nu):
    """FASTSIM's reduced creepages -> exact-theory groups (module docstring). Where a reduced
    creepage is infinite, the groups of that contact are its limit along equal rates of the
    reduced creepages: ``sign(u_i) k_i`` times a huge scale for the infinite ones, 0 for the
    finite ones (``k_i`` the conversion factors)."""
    c = creep_coefficients(r, nu)
    k = (8.0 / (3.0 * c.c11), 8.0 / (3.0 * c.c22), np.pi * r**1.5 / (4.0 * c.c23))
    u = (ux, uy, uphi)
    sliding = np.isinf(ux) | np.isinf(uy) | np.isinf(uphi)
    out = []
    for ui, ki in zip(u, k, strict=True):
        with np.errstate(invalid="ignore"):
            lim = np.where(np.isinf(ui), np.sign(ui) * ki * _SLIDING_GROUP, 0.0)
        out.append(np.where(sliding, lim, ki * np.where(sliding, 0.0, ui)))
    return tuple(out)


def _not_converged(sweeps: NDArray[np.float64]) -> None:
    if np.any(sweeps < 0):
        i = int(np.flatnonzero(sweeps < 0)[0])
        raise TablegenError(
            f"exact solver did not converge in the allowed sweeps (flat index {i}); raise "
            "max_sweeps or tol"
        )


def exact_normalised_batch(
    ux: ArrayLike,
    uy: ArrayLike,
    uphi: ArrayLike,
    a_over_b: ArrayLike,
    nu: ArrayLike = 0.28,
    nx: int = DEFAULT_N,
    ny: int = DEFAULT_N,
    box: float | None = None,
    extrapolate: bool = True,
    tol: float = DEFAULT_TOL,
    max_sweeps: int = MAX_SWEEPS,
    threads: int | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Exact theory for many contacts, in parallel (numba ``prange`` over contacts).

    ``ux, uy, uphi``: FASTSIM's reduced creepages (-, :func:`lookup.similarity.
    hertz_reduced_creepages`; may be ``+-inf``: full sliding), ``a_over_b`` (-, > 0), ``nu``
    Poisson's ratio (-, in [0, 0.5]); arrays broadcast. Returns
    ``(Fx/(mu N), Fy/(mu N), Mz/(mu N sqrt(ab)))`` of the broadcast shape. ``threads``:
    number of threads (default: numba's thread count).
    """
    nx, ny = _grid(nx, ny)
    arrs = np.broadcast_arrays(
        *(np.asarray(v, dtype=np.float64) for v in (ux, uy, uphi, a_over_b, nu)))
    shape = arrs[0].shape
    ux, uy, uphi, r, nu = (np.ascontiguousarray(v).ravel() for v in arrs)
    for name, v in (("ux", ux), ("uy", uy), ("uphi", uphi)):
        if np.any(np.isnan(v)):
            i = int(np.flatnonzero(np.isnan(v))[0])
            raise ExactInputError(f"{name} is NaN (flat index {i})")
    bad = ~(np.isfinite(r) & (r > 0.0))
    if np.any(bad):
        raise ExactInputError(f"a_over_b must be finite and > 0; got {float(r[bad][0])!r}")
    _check_nu(nu)
    xi, eta, phi = _groups(ux, uy, uphi, r, nu)
    out = np.empty((ux.size, 4))
    (nx2, ny2), box1, box2 = _coarse(nx, ny, box, extrapolate)
    args = (nx, ny, box1, nx2, ny2, box2, bool(extrapolate), float(tol), int(max_sweeps))
    _batch(xi, eta, phi, r, nu, args, out, numba.get_num_threads() if threads is None
           else int(threads))
    _not_converged(out[:, 3])
    return tuple(out[:, c].reshape(shape) for c in range(3))


def exact_normalised(
    ux: float,
    uy: float,
    uphi: float,
    a_over_b: float,
    nu: float = 0.28,
    nx: int = DEFAULT_N,
    ny: int = DEFAULT_N,
    box: float | None = None,
    extrapolate: bool = True,
    tol: float = DEFAULT_TOL,
    max_sweeps: int = MAX_SWEEPS,
) -> tuple[float, float, float]:
    """Exact theory for one contact: ``(Fx/(mu N), Fy/(mu N), Mz/(mu N sqrt(ab)))``.

    Same inputs as :func:`tablegen.mechanics.fastsim.fastsim_normalised` (reduced creepages,
    may be ``+-inf``; ``a_over_b``) plus Poisson's ratio ``nu`` (the exact theory depends on it
    beyond the c_ij) and the grid ``nx x ny`` on the box ``[-a, a] x [-b, b]``.
    """
    fx, fy, mz = exact_normalised_batch(ux, uy, uphi, a_over_b, nu, nx, ny, box, extrapolate,
                                        tol, max_sweeps, threads=1)
    return float(fx), float(fy), float(mz)


def exact(
    a: float,
    b: float,
    xi: float,
    eta: float,
    phi: float,
    N: float,
    mu: float,
    G: float,
    nu: float = 0.28,
    nx: int = DEFAULT_N,
    ny: int = DEFAULT_N,
    box: float | None = None,
    extrapolate: bool = True,
    tol: float = DEFAULT_TOL,
    max_sweeps: int = MAX_SWEEPS,
    fields: bool = False,
):
    """Creep forces of the exact theory, ``(Fx, Fy, Mz)`` (N, N, N m) of the rail on the wheel.

    ``a, b``: Hertz semi-axes (m, a along the rolling direction); ``xi, eta`` (-), ``phi``
    (1/m) creepages (``+-inf``: full sliding in that direction); ``N`` load (N), ``mu`` (-),
    ``G`` combined shear modulus (Pa), ``nu`` Poisson's ratio (-). With ``fields`` returns an
    :class:`ExactResult` (forces, tractions, slip, adhesion/slip state on the grid).
    """
    nx, ny = _grid(nx, ny)
    box_arg = box
    _coarse(nx, ny, box, extrapolate)  # validates the grids
    box = _box(box, nx, ny)
    vals = dict(a=a, b=b, N=N, mu=mu, G=G)
    for name, v in vals.items():
        if not (math.isfinite(v) and v > 0.0):
            raise ExactInputError(f"{name} must be finite and > 0; got {name} = {v!r}")
    for name, v in (("xi", xi), ("eta", eta), ("phi", phi)):
        if math.isnan(v):
            raise ExactInputError(f"{name} is NaN")
    _check_nu(np.asarray(nu, dtype=np.float64))
    p0 = 3.0 * N / (2.0 * math.pi * a * b)
    k = G / (mu * p0)
    r = a / b
    gx, gy, gp = xi * k, eta * k, phi * a * k
    none = np.empty((0, 0))
    start = (none, none)
    if extrapolate:  # the halved grid first: its tractions start the fine grid's iteration
        (nx2, ny2), _, box2 = _coarse(nx, ny, box_arg, True)
        K2 = _kernels(nx2, ny2, 2.0 * box2 / nx2, 2.0 * box2 / (r * ny2), float(nu))
        res2 = _point(gx, gy, gp, r, nx2, ny2, box2, K2, float(tol), int(max_sweeps), none,
                      none)
        if res2[-1] < 0:
            raise TablegenError("exact solver did not converge in the allowed sweeps")
        start = _prolong(res2[0], res2[1], box2, nx, ny, box)
    K = _kernels(nx, ny, 2.0 * box / nx, 2.0 * box / (r * ny), float(nu))
    px, py, sx, sy, st, g, fx, fy, mz, sweeps = _point(
        gx, gy, gp, r, nx, ny, box, K, float(tol), int(max_sweeps), *start)
    if sweeps < 0:
        raise TablegenError("exact solver did not converge in the allowed sweeps")
    if extrapolate:
        fx, fy, mz = _richardson(fx, fy, mz, res2[6], res2[7], res2[8])
    mun = mu * N
    Fx, Fy, Mz = fx * mun, fy * mun, mz * mun * math.sqrt(a * b)
    if not fields:
        return Fx, Fy, Mz
    xs = (-1.0 + (np.arange(nx) + 0.5) * 2.0 / nx) * box * a
    ys = (-1.0 + (np.arange(ny) + 0.5) * 2.0 / ny) * box * b
    inside = st > 0
    slip_unit = mu * p0 / G
    return ExactResult(Fx, Fy, Mz, xs, ys, px * mu * p0, py * mu * p0, g * p0,
                       np.where(inside, sx * slip_unit, 0.0), np.where(inside, sy * slip_unit, 0.0),
                       st, max(int(sweeps), 0))


# ---------------------------------------------------------------- measurements


_CONTACT_CSV = "/work/shared/reference-data/contact_creep/circular_contact_creep_curves.csv"
#: The material and load of that file (its header): E (Pa), nu (-), N (N), mu (-), both bodies.
CONTACT_CASE = {"E": 2.1e11, "nu": 0.28, "N": 80e3, "mu": 0.3}


def contact_rows(path: str = _CONTACT_CSV, theory: str = "exact") -> list[dict[str, float]]:
    """The rows of CONTACT's circular-case file computed with ``theory`` ("exact" or
    "fastsim_kalker3flx"): a, b (m), xi, eta (-), phi (1/m), Fx, Fy (N), Mz (N m) of the rail on
    the wheel (`CONTACT_CASE` gives the material and load)."""
    import csv

    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return [{k: float(v) for k, v in r.items() if k != "theory"}
            for r in rows if r["theory"] == theory]


def _contact_sweeps(path: str) -> dict[str, list[dict[str, float]]]:
    """CONTACT's exact-theory rows of the circular-case file, grouped by sweep."""
    rows = contact_rows(path)
    sweeps: dict[str, list[dict[str, float]]] = {
        "eta=1e-3 + phi": [], "eta": [], "phi": [], "xi": [], "linear (1e-5)": []}
    for r in rows:
        if max(abs(r["xi"]), abs(r["eta"]), abs(r["phi"]) * r["a"]) < 1e-4:
            sweeps["linear (1e-5)"].append(r)
        elif r["xi"] == 0.0 and r["eta"] == 1e-3:
            sweeps["eta=1e-3 + phi"].append(r)
        elif r["xi"] == 0.0 and r["phi"] == 0.0:
            sweeps["eta"].append(r)
        elif r["xi"] == 0.0 and r["eta"] == 0.0:
            sweeps["phi"].append(r)
        else:
            sweeps["xi"].append(r)
    return sweeps


def _measure_contact(n: int, extrapolate: bool, path: str = _CONTACT_CSV) -> None:
    """Per sweep of CONTACT's file: max |dFx|, |dFy| (% of mu N) and max |dMz| (% of the
    sweep's largest |Mz|; absolute where the sweep has no moment)."""
    import time

    E, nu, N, mu = (CONTACT_CASE[k] for k in ("E", "nu", "N", "mu"))
    G = E / (2.0 * (1.0 + nu))
    mun = mu * N
    label = f"n={n}" + (f" extrapolated with n={n // 2}" if extrapolate else " plain")
    exact(6e-3, 6e-3, 1e-3, 0.0, 0.0, N, mu, G, nu, nx=8, ny=8)  # compile before timing
    t_total, count = 0.0, 0
    worst = [0.0, 0.0, 0.0]
    for name, rows in _contact_sweeps(path).items():
        dfx, dfy, dmz = [], [], []
        mzmax = max(abs(r["Mz"]) for r in rows)
        for r in rows:
            t0 = time.perf_counter()
            Fx, Fy, Mz = exact(r["a"], r["b"], r["xi"], r["eta"], r["phi"], N, mu, G, nu,
                               nx=n, ny=n, extrapolate=extrapolate)
            t_total += time.perf_counter() - t0
            count += 1
            dfx.append(abs(Fx - r["Fx"]) / mun * 100.0)
            dfy.append(abs(Fy - r["Fy"]) / mun * 100.0)
            dmz.append(abs(Mz - r["Mz"]))
        if name.startswith("linear"):
            mz_txt = "Mz: " + ", ".join(f"{(m / abs(r['Mz']) * 100.0 if r['Mz'] else 0.0):.2f} %"
                                        for m, r in zip(dmz, rows, strict=True)) + " (per row)"
        elif mzmax > 0.0:
            mz_txt = f"max|dMz| = {max(dmz) / mzmax * 100.0:5.2f} % of max|Mz|"
            worst[2] = max(worst[2], max(dmz) / mzmax * 100.0)
        else:
            mz_txt = f"max|Mz| = {max(dmz):.1e} N m (CONTACT: 0)"
        worst[0] = max(worst[0], max(dfx))
        worst[1] = max(worst[1], max(dfy))
        print(f"  {label:28s} {name:15s} ({len(rows):2d} rows): max|dFx| = {max(dfx):5.3f} %, "
              f"max|dFy| = {max(dfy):5.3f} % of mu N, {mz_txt}", flush=True)
    print(f"  {label:28s} worst: dFx {worst[0]:.3f} %, dFy {worst[1]:.3f} % of mu N, "
          f"dMz {worst[2]:.2f} % of the sweep's max|Mz|; {t_total / count:.3f} s per contact "
          "(one thread)", flush=True)


def _part4_sweeps(r: float) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Issue 19 part 4: physical sweeps (N = 80 kN, mu = 0.3, nu = 0.28, E = 210 GPa) on an
    ellipse of ratio r with the circle's area (ab = 6.2338 mm squared), from small creepage to
    full sliding (the last point of each sweep is infinite)."""
    lin = np.linspace(0.0, 5e-3, 11)[1:]
    spin = np.linspace(0.0, 2.0, 11)[1:]
    z = np.zeros(11)
    inf = np.inf
    return {
        "pure xi": (np.append(lin, inf), z, z),
        "pure eta": (z, np.append(lin, inf), z),
        "pure phi": (z, z, np.append(spin, inf)),
        "eta=1e-3 + phi": (z, np.full(11, 1e-3), np.append(spin, inf)),
        "eta + phi (1/m per 2.5e-3)": (z, np.append(lin, inf), np.append(lin / 2.5e-3, inf)),
    }


def _measure_fastsim(n: int = DEFAULT_N) -> None:
    """Issue 19 part 4: the project's FASTSIM (defaults, parabolic and elliptic bound)
    against the exact theory, over the sweeps of :func:`_part4_sweeps` at a/b = 0.5, 1, 2."""
    from lookup.similarity import hertz_reduced_creepages
    from tablegen.mechanics.fastsim import fastsim_normalised_batch

    E, nu, N, mu = (CONTACT_CASE[k] for k in ("E", "nu", "N", "mu"))
    G = E / (2.0 * (1.0 + nu))
    a0 = 6.233817e-3
    print("max deviation of FASTSIM from the exact theory (exact: n = "
          f"{n} extrapolated): Fx, Fy in % of mu N; Mz in % of the sweep's max |Mz|")
    print(f"  {'a/b':>4s} {'sweep':27s} {'parabolic dFx dFy dMz':>24s} "
          f"{'elliptic dFx dFy dMz':>24s}")
    summary = {"parabolic": [], "elliptic": []}
    for r in (0.5, 1.0, 2.0):
        a, b = a0 * math.sqrt(r), a0 / math.sqrt(r)
        c = creep_coefficients(r, nu)
        for name, (xi, eta, phi) in _part4_sweeps(r).items():
            u = np.array([hertz_reduced_creepages(a, b, N, mu, G, float(c.c11), float(c.c22),
                                                  float(c.c23), x, e, p)
                          for x, e, p in zip(xi, eta, phi, strict=True)])
            fe = np.array(exact_normalised_batch(u[:, 0], u[:, 1], u[:, 2], r, nu, nx=n, ny=n,
                                                 threads=1))
            mzmax = np.max(np.abs(fe[2]))
            cells = []
            for bound in ("parabolic", "elliptic"):
                ff = np.array(fastsim_normalised_batch(u[:, 0], u[:, 1], u[:, 2], r,
                                                       bound=bound))
                d = np.abs(ff - fe)
                dev = (np.max(d[0]) * 100, np.max(d[1]) * 100,
                       np.max(d[2]) / mzmax * 100 if mzmax > 1e-4 else float("nan"))
                summary[bound].append(dev)
                cells.append(" ".join(f"{v:7.2f}" for v in dev))
            print(f"  {r:4.1f} {name:27s} {cells[0]:>24s} {cells[1]:>24s}", flush=True)
    for bound, devs in summary.items():
        d = np.array(devs)
        print(f"  {bound:9s}: worst dFx {np.nanmax(d[:, 0]):.2f} %, dFy {np.nanmax(d[:, 1]):.2f} "
              f"% of mu N, dMz {np.nanmax(d[:, 2]):.1f} % of max|Mz|; mean over sweeps of "
              f"max(dFx, dFy) {np.mean(np.max(d[:, :2], axis=1)):.2f} %")


def _measure_refinement() -> None:
    """Grid refinement: plain grids and the extrapolated pairs, a/b = 1, reduced creepages."""
    import time

    cases = [(0.8, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.4, 0.6), (0.0, 0.0, 3.0)]
    print("plain grid n: (fx or fy, mz) per case " + str(cases))
    plain = {}
    for n in (16, 20, 24, 32, 40, 48, 64, 96):
        t0 = time.perf_counter()
        plain[n] = [exact_normalised(*u, 1.0, 0.28, nx=n, ny=n, extrapolate=False)
                    for u in cases]
        dt = (time.perf_counter() - t0) / len(cases)
        print(f"  {n:3d}: " + "  ".join(f"({f[0] if u[0] else f[1]:.5f}, {f[2]:.5f})"
                                        for f, u in zip(plain[n], cases, strict=True))
              + f"   {dt:.2f} s/contact", flush=True)
    for n in (32, 40, 48, 64, 96):
        ext = [2.0 * np.array(f) - np.array(g)
               for f, g in zip(plain[n], plain[n // 2], strict=True)]
        print(f"  R({n},{n // 2}): " + "  ".join(f"({f[0] if u[0] else f[1]:.5f}, {f[2]:.5f})"
                                                 for f, u in zip(ext, cases, strict=True)))


if __name__ == "__main__":
    import sys

    what = sys.argv[1] if len(sys.argv) > 1 else "contact"
    if what == "contact":
        n = int(sys.argv[2]) if len(sys.argv) > 2 else DEFAULT_N
        ext = (sys.argv[3] != "plain") if len(sys.argv) > 3 else True
        _measure_contact(n, ext)
    elif what == "fastsim":
        _measure_fastsim()
    elif what == "refine":
        _measure_refinement()
