"""Pair contact search: every local minimum of the undeformed gap of one wheel on its rail.

One wheel on its rail (the left pair, docs/CONVENTIONS.md) at a pose (ty, roll, yaw). The wheel
is a surface of revolution, the rail is prismatic along x; contact can only occur on the wheel's
contact locus (:mod:`tablegen.contact.locus`), along which the vertical gap
g(s) = Z_wheel(s) − Z_rail(Y_wheel(s)) is a function of the wheel profile station s. The
candidates are the local minima of g(s) over the part of the wheel that lies above the rail.

Method (same code path for one pose and for a batch):

1. Once per pair: sample the wheel profile at ``sample_step`` (and at every breakpoint), and the
   rail profile likewise in the track frame, keeping the part of the rail visible from above
   (up to where its track-frame tangent turns vertical).
2. Per pose (numba kernel): the locus point of every wheel sample, the rail height under it
   (cubic Hermite with the analytic rail slopes), the sampled gap, and its local minima.
   A run of equal sampled gaps (a flat contact, e.g. a cone on a rail of the same inclination)
   counts as one minimum. Minima at an end of the overlap (the edge of a profile) are not
   contacts; if one of them is the lowest point the pose is reported as ``"edge"``.
3. Refinement to machine precision on the exact profiles (vectorised over all candidates of all
   poses): the root of γ_wheel(s) − γ_rail(Y(s)) (equal slopes ⇔ stationary gap) in the bracket
   of the neighbouring samples, with Chandrupatla's method (``scipy.optimize.elementwise``);
   where the bracket shows no sign change (a minimum on a kink), a bracketed minimisation of
   the exact gap. Candidates that refine to within one sampling step of each other are one.
   Dips shallower than ``MIN_DEPTH`` (prominence of the sampled minimum) are not contacts.

Statuses (``STATUS_CODES``): 0 ``"ok"``; 1 ``"no_overlap"`` (no wheel locus point lies above
the rail profile); 2 ``"edge"`` (the lowest point of the wheel over the rail is at the end of a
profile or of the contact locus: the pose is outside what the profiles describe). For a status
other than ok there are no contacts and ``dz`` is NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy.optimize import elementwise

from tablegen.contact.locus import locus_gamma, locus_point
from tablegen.contact.placement import PlacedPair, Placement, place, rail_to_track
from tablegen.errors import TablegenError

__all__ = ["Contacts", "PairGeometry", "ContactSearchError", "search", "search_batch",
           "STATUS_CODES", "MAX_ROLL", "MAX_YAW", "SAMPLE_STEP", "MIN_DEPTH"]

STATUS_CODES = {0: "ok", 1: "no_overlap", 2: "edge"}
"""Integer status of a pose (``search_batch``) → name (``Contacts.status``)."""
_OK, _NO_OVERLAP, _EDGE = 0, 1, 2

MAX_ROLL = 0.1
"""Largest |roll| accepted (rad): a wheelset on its track rolls by a few mrad."""
MAX_YAW = 0.1
"""Largest |yaw| accepted (rad): beyond ~0.1 rad the neglected rotation of the wheel's
principal curvature directions (order ψ) stops being small."""
SAMPLE_STEP = 5e-5
"""Default sampling step of the profiles for the coarse search (m). Minima closer than about
one step are not resolved."""

MIN_DEPTH = 1e-7
"""Smallest depth (m) of a gap minimum below the lower of its two barriers (its prominence)
for it to count as a contact of its own; shallower dips merge into the lower neighbour. 0.1 µm
is far below any contact's elastic approach and below the joint steps of the published S1002
coefficients (up to 0.12 µm at S = -35 and 0.04 µm at S = -26 mm), which otherwise make
spurious minima at the joints."""

_DEFAULT_PLACEMENT = Placement()  # frozen: safe as a default argument
_PLATEAU_TOL = 1e-13  # m: sampled gaps this close are one flat run (rounding is ~1e-16 m)
_FOLD_SLOPE = 1e3  # the rail is cut where |dZ/dY| exceeds this in the track frame


class ContactSearchError(TablegenError, ValueError):
    """A contact search was asked with invalid input (the message names the value)."""


@dataclass(frozen=True)
class Contacts:
    """Candidate contacts of one wheel on its rail at one pose, sorted by wheel position.

    Arrays are 1-D over the candidates (length ``count``, at most ``max_contacts``, the lowest
    ones). Frames and signs: docs/CONVENTIONS.md (left pair, track frame).

    gap: m, undeformed vertical separation above the lowest candidate (≥ 0; 0 for the lowest).
    y_wheel: m, wheel profile coordinate of the contact (S from the taping line).
    y_rail: m, rail profile coordinate (from the head centre line, uninclined rail frame).
    y, z: m, track-frame position of the contact point on the rail.
    x: m, longitudinal offset of the contact from the centre of its rolling circle along track
        x (contact locus; x = −r (dz_w/ds) sin ψ, ≈ r tan γ ψ, > 0: ahead of the axle).
    gamma: rad, contact angle (tangent-plane inclination in the track y-z plane).
    r: m, rolling radius (distance of the contact from the axle axis).
    R_wheel, R_rail: m, transverse radii of curvature of the profiles at the contact, positive
        convex, ±inf on straight segments (the wheel's yaw-rotation of its principal directions,
        of order ψ, is neglected).
    A: 1/m, longitudinal relative curvature ½ cos γ_w / r (4.10), γ_w the wheel's cone angle at
        the contact (its normal's inclination to the axle; = γ at zero roll): the exact normal
        curvature of the rolling circle by Meusnier's theorem.
    B: 1/m, transverse relative curvature ½ (1/R_wheel + 1/R_rail).
    depth: m, depth of the minimum below its barrier, the lower of the gap maxima between it
        and its neighbour candidates (exact like the minimum; inf for a lone candidate). It
        goes to zero where the minimum folds away (merges with that maximum: a contact jump),
        like (distance to the fold)^1.5, and is continuous where the lowest candidate changes.
    hertz_ok: 1/R_wheel + 1/R_rail > 0 (a Hertzian contact centre is possible, Fig. 4.6).
    dz: m, vertical shift of the wheelset centre from its nominal height (axle at r0 above the
        wheel's taping-line circle at the centred pose) at which the wheel first touches the
        rail; smooth in ty and roll except where the lowest candidate changes (contact jumps).
    status: "ok", "no_overlap" or "edge" (module docstring); ``message`` says why.
    """

    gap: np.ndarray
    y_wheel: np.ndarray
    y_rail: np.ndarray
    y: np.ndarray
    z: np.ndarray
    x: np.ndarray
    gamma: np.ndarray
    r: np.ndarray
    R_wheel: np.ndarray
    R_rail: np.ndarray
    A: np.ndarray
    B: np.ndarray
    depth: np.ndarray
    hertz_ok: np.ndarray
    dz: float
    status: str
    message: str = ""

    @property
    def count(self) -> int:
        """Number of candidate contacts."""
        return int(self.gap.size)


_FIELDS = ("gap", "y_wheel", "y_rail", "y", "z", "x", "gamma", "r", "R_wheel", "R_rail",
           "A", "B", "depth")


# ---------------------------------------------------------------------------------------------
# numba kernel: sampled gap along the locus and its local minima
# ---------------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _rail_height(Y, j, rY, rZ, rS):
    """Cubic Hermite rail height at track Y in the knot interval j (rY[j] <= Y <= rY[j+1])."""
    h = rY[j + 1] - rY[j]
    t = (Y - rY[j]) / h
    t2 = t * t
    t3 = t2 * t
    return ((2 * t3 - 3 * t2 + 1) * rZ[j] + (t3 - 2 * t2 + t) * h * rS[j]
            + (-2 * t3 + 3 * t2) * rZ[j + 1] + (t3 - t2) * h * rS[j + 1])


@numba.njit(cache=True)
def _insert(gap, lo, hi, flat, bar, nc, g, a, b, f, m):
    """Keep the len(gap) lowest candidates, sorted by gap; returns the new count."""
    cap = gap.size
    if nc == cap and g >= gap[cap - 1]:
        return nc
    pos = nc if nc < cap else cap - 1
    while pos > 0 and gap[pos - 1] > g:
        if pos < cap:
            gap[pos] = gap[pos - 1]
            lo[pos] = lo[pos - 1]
            hi[pos] = hi[pos - 1]
            flat[pos] = flat[pos - 1]
            bar[pos] = bar[pos - 1]
        pos -= 1
    gap[pos] = g
    lo[pos] = a
    hi[pos] = b
    flat[pos] = f
    bar[pos] = m
    return min(nc + 1, cap)


@numba.njit(cache=True)
def _prominence(g, p, q, a, b):
    """Depth of the minimum g[p..q] in the run a..b: the lower of the two barriers (highest g
    on the way) to reach a strictly lower sample on either side; inf if there is none."""
    best = np.inf
    col = g[p]
    for i in range(p - 1, a - 1, -1):
        if g[i] < g[p]:
            best = col - g[p]
            break
        col = max(col, g[i])
    col = g[q]
    for i in range(q + 1, b + 1):
        if g[i] < g[p]:
            best = min(best, col - g[p])
            break
        col = max(col, g[i])
    return best


@numba.njit(cache=True)
def _barrier(g, lo, hi):
    """Index of the highest sample of g[lo..hi]."""
    at = lo
    for i in range(lo + 1, hi + 1):
        if g[i] > g[at]:
            at = i
    return at


@numba.njit(cache=True)
def _coarse_minima(s, rho, drho, wheel_y0, r0, rY, rZ, rS, ty, roll, yaw, tol, min_depth,
                   cand_gap, cand_lo, cand_hi, cand_flat, cand_bar, count, status):
    """Sampled gap minima for every pose.

    Outputs per pose k: the ``cand_gap.shape[1]`` lowest interior minima of prominence
    ``min_depth`` or more (sampled gap, bracket sample indices lo < hi, flat-run flag, sample
    index of the barrier towards the neighbour contacts or -1), their count and the pose
    status (module docstring).
    """
    n = s.size
    m = rY.size
    g = np.empty(n)
    mp = np.empty(n, dtype=np.int64)
    mq = np.empty(n, dtype=np.int64)
    ma = np.empty(n, dtype=np.int64)
    mb = np.empty(n, dtype=np.int64)
    keep = np.empty(n, dtype=np.bool_)
    for k in range(ty.size):
        cr, sr = np.cos(roll[k]), np.sin(roll[k])
        cy, sy = np.cos(yaw[k]), np.sin(yaw[k])
        j = 0
        for i in range(n):
            _, Y, Z = locus_point(s[i], rho[i], drho[i], ty[k], cr, sr, cy, sy, wheel_y0, r0)
            if not (Y >= rY[0] and Y <= rY[m - 1]):  # also false for NaN (no locus point)
                g[i] = np.nan
                continue
            while j < m - 2 and Y > rY[j + 1]:
                j += 1
            while j > 0 and Y < rY[j]:
                j -= 1
            g[i] = Z - _rail_height(Y, j, rY, rZ, rS)
        nm = 0  # interior minima of this pose: flat run p..q in the valid run a..b
        best_interior = np.inf
        best_edge = np.inf
        any_valid = False
        i = 0
        while i < n:
            if np.isnan(g[i]):
                i += 1
                continue
            any_valid = True
            a = i  # start of a run of valid samples
            while i + 1 < n and not np.isnan(g[i + 1]):
                i += 1
            b = i  # end of the run
            p = a
            while p <= b:
                q = p
                while q + 1 <= b and abs(g[q + 1] - g[p]) <= tol:
                    q += 1
                left_up = p > a and g[p - 1] > g[p]
                right_up = q < b and g[q + 1] > g[q]
                if left_up and right_up:
                    best_interior = min(best_interior, g[p])
                    mp[nm], mq[nm], ma[nm], mb[nm] = p, q, a, b
                    nm += 1
                elif (p == a or left_up) and (q == b or right_up):
                    best_edge = min(best_edge, g[p])
                p = q + 1
            i = b + 1
        for m_ in range(nm):
            keep[m_] = _prominence(g, mp[m_], mq[m_], ma[m_], mb[m_]) >= min_depth
        nc = 0
        for m_ in range(nm):
            if not keep[m_]:
                continue
            p, q = mp[m_], mq[m_]
            # the barrier: the lower of the gap maxima between this contact and its neighbour
            # contacts in the run (its depth is continuous when the lowest contact changes)
            at = -1
            j = m_ - 1
            while j >= 0 and not keep[j]:
                j -= 1
            if j >= 0 and ma[j] == ma[m_]:
                at = _barrier(g, mq[j], p)
            j = m_ + 1
            while j < nm and not keep[j]:
                j += 1
            if j < nm and ma[j] == ma[m_]:
                r = _barrier(g, q, mp[j])
                at = r if at < 0 or g[r] < g[at] else at
            nc = _insert(cand_gap[k], cand_lo[k], cand_hi[k], cand_flat[k], cand_bar[k], nc,
                         g[p], p - 1, q + 1, q - p >= 2, at)
        count[k] = nc
        if not any_valid:
            status[k] = 1
        elif nc == 0 or best_edge < best_interior - tol:
            status[k] = 2
            count[k] = 0
        else:
            status[k] = 0


# ---------------------------------------------------------------------------------------------
# the pair
# ---------------------------------------------------------------------------------------------

def _sample_grid(profile, step: float) -> np.ndarray:
    n = max(int(np.ceil((profile.y_max - profile.y_min) / step)), 2)
    y = np.linspace(profile.y_min, profile.y_max, n + 1)
    bp = np.asarray(profile.breakpoints, dtype=float)
    bp = bp[(bp > profile.y_min) & (bp < profile.y_max)]
    return np.unique(np.concatenate([y, bp]))


class PairGeometry:
    """A wheel on its rail, placed and sampled once, ready for many contact searches.

    ``placement`` is a :class:`tablegen.contact.placement.Placement` (the pair is placed with
    :func:`tablegen.contact.placement.place`) or an already placed :class:`PlacedPair`.
    ``sample_step`` (m) is the profile sampling step of the coarse search; ``min_depth`` (m)
    the smallest depth (prominence) of a minimum that counts as a contact of its own.
    """

    def __init__(self, wheel, rail, placement: Placement | PlacedPair = _DEFAULT_PLACEMENT,
                 sample_step: float = SAMPLE_STEP, min_depth: float = MIN_DEPTH):
        if getattr(wheel, "kind", None) != "wheel":
            raise ContactSearchError(f"wheel profile {getattr(wheel, 'name', wheel)!r} has kind "
                                     f"{getattr(wheel, 'kind', None)!r}, expected 'wheel'")
        if getattr(rail, "kind", None) != "rail":
            raise ContactSearchError(f"rail profile {getattr(rail, 'name', rail)!r} has kind "
                                     f"{getattr(rail, 'kind', None)!r}, expected 'rail'")
        if not (np.isfinite(sample_step) and 1e-6 <= sample_step <= 1e-3):
            raise ContactSearchError(f"sample_step = {sample_step!r} m: expected 1e-6 .. 1e-3 m")
        self.wheel, self.rail = wheel, rail
        self.placed = placement if isinstance(placement, PlacedPair) else place(wheel, rail,
                                                                                placement)
        if not (np.isfinite(min_depth) and 0.0 <= min_depth <= 1e-4):
            raise ContactSearchError(f"min_depth = {min_depth!r} m: expected 0 .. 1e-4 m")
        self.sample_step = float(sample_step)
        self.min_depth = float(min_depth)
        pp = self.placed
        self.wheel_y0, self.r0 = float(pp.wheel_y0), float(pp.r0)
        # rail frame -> track frame as an affine map (Y, Z) = o + M (y, z)
        o = np.array(rail_to_track(pp, 0.0, 0.0), dtype=float)
        self._o = o
        self._M = np.column_stack([np.array(rail_to_track(pp, 1.0, 0.0), dtype=float) - o,
                                   np.array(rail_to_track(pp, 0.0, 1.0), dtype=float) - o])
        # wheel samples
        self._s = _sample_grid(wheel, sample_step)
        self._rho = self.r0 + np.asarray(wheel.z(self._s), dtype=float)
        self._drho = np.asarray(wheel.slope(self._s), dtype=float)
        # rail samples in the track frame, the part seen from above
        yr = _sample_grid(rail, sample_step)
        zr, zpr = np.asarray(rail.z(yr), dtype=float), np.asarray(rail.slope(yr), dtype=float)
        M = self._M
        Y = o[0] + M[0, 0] * yr + M[0, 1] * zr
        Z = o[1] + M[1, 0] * yr + M[1, 1] * zr
        dY = M[0, 0] + M[0, 1] * zpr
        dZ = M[1, 0] + M[1, 1] * zpr
        ok = dY * _FOLD_SLOPE > np.abs(dZ)
        top = int(np.argmax(np.where(ok, Z, -np.inf)))
        if not ok[top]:
            raise ContactSearchError(f"rail profile {rail.name!r}: no part of it faces upwards "
                                     "in the track frame")
        lo = top
        while lo > 0 and ok[lo - 1]:
            lo -= 1
        hi = top
        while hi < ok.size - 1 and ok[hi + 1]:
            hi += 1
        sl = slice(lo, hi + 1)
        self._ry, self._rY, self._rZ, self._rS = yr[sl], Y[sl], Z[sl], (dZ / dY)[sl]

    # -- exact evaluation -------------------------------------------------------------------

    def _rail_at(self, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rail profile coordinate y_r under track Y (safeguarded Newton): (y_r, z_r, z_r')."""
        o, M, ry, rY = self._o, self._M, self._ry, self._rY
        j = np.clip(np.searchsorted(rY, Y) - 1, 0, rY.size - 2)
        a, b = ry[j], ry[j + 1]
        y = a + (b - a) * np.clip((Y - rY[j]) / (rY[j + 1] - rY[j]), 0.0, 1.0)
        for _ in range(30):
            z, zp = self.rail.z(y), self.rail.slope(y)
            F = o[0] + M[0, 0] * y + M[0, 1] * z - Y
            a = np.where(F < 0, y, a)
            b = np.where(F > 0, y, b)
            with np.errstate(divide="ignore", invalid="ignore"):
                yn = y - F / (M[0, 0] + M[0, 1] * zp)
            yn = np.where((yn > a) & (yn < b), yn, 0.5 * (a + b))
            done = np.abs(yn - y) <= 4e-16 * (1.0 + np.abs(y))
            y = yn
            if done.all():
                break
        return y, np.asarray(self.rail.z(y)), np.asarray(self.rail.slope(y))

    def _slope_mismatch(self, s, ty, cr, sr, cy, sy):
        """γ_wheel(s) − γ_rail(Y(s)) (rad): zero where the gap along the locus is stationary."""
        rho, drho = self.r0 + self.wheel.z(s), self.wheel.slope(s)
        _, Y, _ = locus_point(s, rho, drho, ty, cr, sr, cy, sy, self.wheel_y0, self.r0)
        _, _, zp = self._rail_at(Y)
        M = self._M
        g_rail = np.arctan2(M[1, 0] + M[1, 1] * zp, M[0, 0] + M[0, 1] * zp)
        return locus_gamma(drho, cr, sr, cy, sy) - g_rail

    def _gap(self, s, ty, cr, sr, cy, sy):
        """Exact vertical gap (m) at station s at nominal wheelset height."""
        rho, drho = self.r0 + self.wheel.z(s), self.wheel.slope(s)
        _, Y, Z = locus_point(s, rho, drho, ty, cr, sr, cy, sy, self.wheel_y0, self.r0)
        yr, zr, _ = self._rail_at(Y)
        return Z - (self._o[1] + self._M[1, 0] * yr + self._M[1, 1] * zr)

    def _refine(self, s_lo, s_hi, s_mid, flat, ty, cr, sr, cy, sy):
        """Refined stations of candidates bracketed by [s_lo, s_hi] (all arrays, same shape)."""
        args = (ty, cr, sr, cy, sy)
        s = s_mid.copy()
        h_lo = self._slope_mismatch(s_lo, *args)
        h_hi = self._slope_mismatch(s_hi, *args)
        root = ~flat & (np.sign(h_lo) * np.sign(h_hi) < 0)
        if root.any():
            res = elementwise.find_root(self._slope_mismatch, (s_lo[root], s_hi[root]),
                                        args=tuple(a[root] for a in args), maxiter=100)
            s[root] = np.where(res.success, res.x, s_mid[root])
        kink = ~flat & ~root
        if kink.any():
            res = elementwise.find_minimum(self._gap, (s_lo[kink], s_mid[kink], s_hi[kink]),
                                           args=tuple(a[kink] for a in args), maxiter=200)
            s[kink] = np.where(res.success, res.x, s_mid[kink])
        return s

    def _depth(self, bar, gap, ty, cr, sr, cy, sy) -> np.ndarray:
        """Exact depth (m) of minima of exact gap ``gap`` below their barrier, the maximum of
        the gap at sample ``bar`` refined like the minima (inf where ``bar`` < 0)."""
        out = np.full(bar.shape, np.inf)
        on = bar >= 0
        if not on.any():
            return out
        s = self._s
        b = bar[on]
        args = tuple(a[on] for a in (ty, cr, sr, cy, sy))
        lo, hi = s[np.maximum(b - 1, 0)], s[np.minimum(b + 1, s.size - 1)]
        x = s[b].copy()
        h_lo = self._slope_mismatch(lo, *args)
        h_hi = self._slope_mismatch(hi, *args)
        root = np.sign(h_lo) * np.sign(h_hi) < 0
        if root.any():
            res = elementwise.find_root(self._slope_mismatch, (lo[root], hi[root]),
                                        args=tuple(a[root] for a in args), maxiter=100)
            x[root] = np.where(res.success, res.x, x[root])
        out[on] = np.maximum(self._gap(x, *args) - gap[on], 0.0)
        return out

    def _evaluate(self, s, ty, cr, sr, cy, sy) -> dict[str, np.ndarray]:
        """All contact quantities at refined stations s (nominal height; raw gap)."""
        w = self.wheel
        z_w, drho = np.asarray(w.z(s)), np.asarray(w.slope(s))
        rho = self.r0 + z_w
        x, Y, Z = locus_point(s, rho, drho, ty, cr, sr, cy, sy, self.wheel_y0, self.r0)
        yr, zr, _ = self._rail_at(Y)
        Zr = self._o[1] + self._M[1, 0] * yr + self._M[1, 1] * zr
        with np.errstate(divide="ignore"):
            inv_rw = 0.0 - np.asarray(w.curvature(s))  # convex (seen from the rail): z_w'' < 0
            inv_rr = 0.0 - np.asarray(self.rail.curvature(yr))  # convex crown: κ < 0
            out = {
                "gap": Z - Zr, "y_wheel": s, "y_rail": yr, "y": Y, "z": Zr, "x": x,
                "gamma": locus_gamma(drho, cr, sr, cy, sy), "r": rho,
                "R_wheel": 1.0 / inv_rw, "R_rail": 1.0 / inv_rr,
                "A": 0.5 / (rho * np.sqrt(1.0 + drho * drho)),
                "B": 0.5 * (inv_rw + inv_rr),
            }
        out["hertz_ok"] = (inv_rw + inv_rr) > 0
        return out

    # -- public -----------------------------------------------------------------------------

    def search_batch(self, ty, roll, yaw, max_contacts: int = 4) -> dict[str, np.ndarray]:
        """Contact search over many poses; see :func:`search_batch`."""
        ty, roll, yaw = _check_poses(ty, roll, yaw)
        mc = _check_max_contacts(max_contacts)
        npose = ty.size
        cap = mc + 2
        cand_gap = np.full((npose, cap), np.inf)
        cand_lo = np.zeros((npose, cap), dtype=np.int64)
        cand_hi = np.zeros((npose, cap), dtype=np.int64)
        cand_flat = np.zeros((npose, cap), dtype=np.bool_)
        cand_bar = np.full((npose, cap), -1, dtype=np.int64)
        count = np.zeros(npose, dtype=np.int64)
        status = np.zeros(npose, dtype=np.int64)
        _coarse_minima(self._s, self._rho, self._drho, self.wheel_y0, self.r0, self._rY,
                       self._rZ, self._rS, ty, roll, yaw, _PLATEAU_TOL, self.min_depth,
                       cand_gap, cand_lo, cand_hi, cand_flat, cand_bar, count, status)
        has = np.arange(cap)[None, :] < count[:, None]
        kk, cc = np.nonzero(has)
        s = self._s
        lo, hi, flat = cand_lo[kk, cc], cand_hi[kk, cc], cand_flat[kk, cc]
        # the sampled minimum: middle of the flat run (bracket lo+1 .. hi-1)
        s_mid = np.where(flat, 0.5 * (s[lo + 1] + s[hi - 1]), s[(lo + hi) // 2])
        cr, sr = np.cos(roll[kk]), np.sin(roll[kk])
        cy, sy = np.cos(yaw[kk]), np.sin(yaw[kk])
        s_ref = self._refine(s[lo], s[hi], s_mid, flat, ty[kk], cr, sr, cy, sy)
        vals = self._evaluate(s_ref, ty[kk], cr, sr, cy, sy)
        vals["depth"] = self._depth(cand_bar[kk, cc], vals["gap"], ty[kk], cr, sr, cy, sy)
        return _assemble(vals, kk, cc, npose, cap, mc, status, self.sample_step)

    def search(self, ty: float, roll: float = 0.0, yaw: float = 0.0,
               max_contacts: int = 4) -> Contacts:
        """Contact search at one pose; see :func:`search`."""
        for name, v in (("ty", ty), ("roll", roll), ("yaw", yaw)):
            if np.ndim(v) != 0:
                raise ContactSearchError(f"{name} must be a scalar for search(), got shape "
                                         f"{np.shape(v)}; use search_batch for arrays")
        res = self.search_batch(ty, roll, yaw, max_contacts)
        n = int(res["count"][0])
        st = int(res["status"][0])
        fields = {f: res[f][0, :n].copy() for f in _FIELDS}
        return Contacts(**fields, hertz_ok=res["hertz_ok"][0, :n].copy(),
                        dz=float(res["dz"][0]), status=STATUS_CODES[st],
                        message=self._message(st, float(ty), float(roll), float(yaw)))

    def _message(self, st: int, ty: float, roll: float, yaw: float) -> str:
        pose = f"ty = {ty:.6g} m, roll = {roll:.6g} rad, yaw = {yaw:.6g} rad"
        if st == _NO_OVERLAP:
            return (f"{self.wheel.name} does not lie above any part of {self.rail.name} at "
                    f"{pose} (rail spans track y {self._rY[0]:.6g} .. {self._rY[-1]:.6g} m)")
        if st == _EDGE:
            return (f"the lowest point of {self.wheel.name} over {self.rail.name} is at the end "
                    f"of a profile at {pose}: the pose is outside the profiles' range")
        return ""


def _assemble(vals, kk, cc, npose, cap, mc, status, step) -> dict[str, np.ndarray]:
    """Per-pose dedupe, keep the mc lowest, sort by wheel position, NaN-pad."""
    full = {f: np.full((npose, cap), np.nan) for f in _FIELDS}
    for f in _FIELDS:
        full[f][kk, cc] = vals[f]
    hok = np.zeros((npose, cap), dtype=bool)
    hok[kk, cc] = vals["hertz_ok"]
    raw = full["gap"]
    # sort by wheel station; a candidate within one sampling step of its left neighbour is the
    # same minimum reached from two brackets: keep the lower one
    order = np.argsort(np.where(np.isnan(raw), np.inf, full["y_wheel"]), axis=1)
    sw = np.take_along_axis(full["y_wheel"], order, 1)
    gw = np.take_along_axis(raw, order, 1)
    close = np.abs(np.diff(sw, axis=1)) < step  # False where either is NaN
    for c in range(1, cap):  # a short loop over slots, vectorised over poses
        same = close[:, c - 1] & ~np.isnan(gw[:, c - 1]) & ~np.isnan(gw[:, c])
        prev_worse = same & (gw[:, c - 1] > gw[:, c])
        gw[prev_worse, c - 1] = np.nan
        gw[same & ~prev_worse, c] = np.nan
    # keep the mc lowest, then order them by wheel station
    keep = np.argsort(np.where(np.isnan(gw), np.inf, gw), axis=1)[:, :mc]
    sel = np.take_along_axis(order, keep, 1)
    sel_g = np.take_along_axis(gw, keep, 1)
    by_s = np.argsort(np.where(np.isnan(sel_g), np.inf,
                               np.take_along_axis(full["y_wheel"], sel, 1)), axis=1)
    sel = np.take_along_axis(sel, by_s, 1)
    valid = ~np.isnan(np.take_along_axis(sel_g, by_s, 1))
    out = {}
    for f in _FIELDS:
        out[f] = np.where(valid, np.take_along_axis(full[f], sel, 1), np.nan)
    out["hertz_ok"] = valid & np.take_along_axis(hok, sel, 1)
    count = valid.sum(axis=1)
    with np.errstate(all="ignore"):
        gmin = np.where(count > 0, np.nanmin(np.where(valid, out["gap"], np.inf), axis=1),
                        np.nan)
    out["gap"] = out["gap"] - gmin[:, None]
    out["dz"] = -gmin
    out["count"] = count
    out["status"] = status.copy()
    return out


def _check_poses(ty, roll, yaw) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    arrs = []
    for name, v in (("ty", ty), ("roll", roll), ("yaw", yaw)):
        a = np.asarray(v, dtype=float)
        if a.ndim > 1:
            raise ContactSearchError(f"{name} must be a scalar or 1-D, got shape {a.shape}")
        bad = ~np.isfinite(a)
        if bad.any():
            raise ContactSearchError(f"{name} has a non-finite value {a[bad].flat[0]!r}")
        arrs.append(a)
    try:
        ty, roll, yaw = np.broadcast_arrays(*(np.atleast_1d(a) for a in arrs))
    except ValueError:
        raise ContactSearchError(f"ty, roll, yaw have shapes {[a.shape for a in arrs]} that do "
                                 "not broadcast to one 1-D pose list") from None
    for name, a, lim in (("roll", roll, MAX_ROLL), ("yaw", yaw, MAX_YAW)):
        big = np.abs(a) > lim
        if big.any():
            raise ContactSearchError(f"|{name}| = {abs(a[big][0]):.6g} rad is outside the "
                                     f"physical range (at most {lim} rad)")
    return (np.ascontiguousarray(ty), np.ascontiguousarray(roll), np.ascontiguousarray(yaw))


def _check_max_contacts(max_contacts) -> int:
    if isinstance(max_contacts, bool) or not isinstance(max_contacts, int | np.integer) \
            or max_contacts < 1:
        raise ContactSearchError(f"max_contacts must be an integer >= 1, got {max_contacts!r}")
    return int(max_contacts)


def search(wheel, rail, ty: float, roll: float = 0.0, yaw: float = 0.0,
           placement: Placement | PlacedPair = _DEFAULT_PLACEMENT, max_contacts: int = 4,
           sample_step: float = SAMPLE_STEP) -> Contacts:
    """All candidate contacts of ``wheel`` on ``rail`` at one pose (left pair).

    ty (m): lateral shift of the wheelset (> 0 to the left, towards the left flange contact);
    roll (rad): rotation about +x through the wheelset centre (> 0 lifts the left wheel);
    yaw (rad): rotation about +z (> 0 turns the wheelset's heading to the left); the wheelset
    is yawed first, then rolled (:mod:`tablegen.contact.locus`). |roll|, |yaw| ≤ 0.1 rad.
    ``placement``: a Placement or an already placed PlacedPair. Keeps the ``max_contacts``
    lowest local minima of the gap. Returns :class:`Contacts`; a pose without contact gives a
    status other than "ok" and a message, invalid input raises :class:`ContactSearchError`.
    For many poses build one :class:`PairGeometry` or call :func:`search_batch`.
    """
    return PairGeometry(wheel, rail, placement, sample_step).search(ty, roll, yaw, max_contacts)


def search_batch(wheel, rail, ty, roll, yaw, placement: Placement | PlacedPair = _DEFAULT_PLACEMENT,
                 max_contacts: int = 4, sample_step: float = SAMPLE_STEP
                 ) -> dict[str, np.ndarray]:
    """Contact search over many poses (ty, roll, yaw broadcast to one 1-D list, SI as in
    :func:`search`).

    Returns a dict: every :class:`Contacts` array field with shape (npose, max_contacts), each
    row sorted by wheel position and NaN-padded (``hertz_ok`` False-padded); ``count`` (npose,)
    int, ``dz`` (npose,) m (NaN unless ok), ``status`` (npose,) int (``STATUS_CODES``).
    """
    return PairGeometry(wheel, rail, placement, sample_step).search_batch(ty, roll, yaw,
                                                                          max_contacts)
