"""The fast path against independent references, without a C compiler.

1. The batch kernels of `lookup.pipelines` (software-pipelined) equal, bit for bit, an njit
   loop over the per-point kernels of `lookup.points`, poses and creepages random, inside and
   outside the table, both wheels, both out-of-range policies.
2. Both agree to 1e-12 (relative to the scale of each sum) with a plain numpy reference
   written here from the rules of `lookup.table` / `lookup.interp`: trilinear pose
   interpolation over the valid corners (a slot is valid where their weight is >= 1/2, else
   the slot of largest weight), quadrilinear creep interpolation after the fold and mirror
   symmetries, the multi-Hertzian load sharing (solved by bisection here, Newton in the
   kernels), Hertz scaling with np.cbrt, Kalker's c_ij linear in ln(a/b), the track-frame
   resultant with np.sin/np.cos.
3. One spin convention: the reduced creepages of `lookup.similarity.hertz_reduced_creepages`
   fed into ``Table.creep`` (and into the direct FASTSIM) give the forces kernel's forces.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from lookup import layout, open_table, pipelines, points
from lookup.format import POSE_FIELD_INDEX
from lookup.similarity import hertz_reduced_creepages

REL = 1e-12
_FORCES_FIELDS = ("gap", "gamma", "y_contact", "z_contact", "x_contact", "a1", "b1", "k_hertz")


@pytest.fixture(scope="module")
def table(quick_table):
    return open_table(quick_table)


# -- per-point loops (njit) -------------------------------------------------------------------
@numba.njit(cache=True)
def _creep_loop(pk, ab, ux, uy, uphi, out, outside):
    for k in range(ab.shape[0]):
        out[k, 0], out[k, 1], out[k, 2], outside[k] = points.creep_point(pk, ab[k], ux[k], uy[k],
                                                                         uphi[k])


@numba.njit(cache=True)
def _geometry_loop(pk, ty, roll, yaw, right, nan_outside, out, valid, outside):
    for k in range(ty.shape[0]):
        outside[k] = points.geometry_point(pk, ty[k], roll[k], yaw[k], right, nan_outside,
                                           out[k], valid[k])


@numba.njit(cache=True)
def _forces_loop(pk, ty, roll, yaw, xi, eta, phi, mu, load, load_is_approach, right,
                 nan_outside, out, res, valid, outside, creep_outside):
    geo = np.empty((layout.slot_count(pk), layout.NFIELD))
    for k in range(ty.shape[0]):
        outside[k] = points.forces_point(pk, ty[k], roll[k], yaw[k], xi[k], eta[k], phi[k],
                                         mu[k], load[k], load_is_approach, right, nan_outside,
                                         geo, valid[k], out[k], res[k], creep_outside[k])


def _creep_queries(table, rng, n):
    lab = rng.uniform(table.log_ab[0] - 0.5, table.log_ab[-1] + 0.5, n)  # some outside
    u = [np.tan(rng.uniform(-1.5, 1.5, n)) for _ in range(3)]  # every regime, both signs
    u[1][::7] = 0.0
    u[2][::5] = 0.0
    return np.exp(lab), u[0], u[1], u[2]


def _poses(table, rng, n):
    def axis(a):
        span = a[-1] - a[0]
        return rng.uniform(a[0] - 0.2 * span, a[-1] + 0.2 * span, n)  # some outside

    return axis(np.array(table.ty_range)), axis(table.roll), axis(table.yaw)


def _forces_inputs(table, rng, n):
    shape = (n, table.nslot)
    xi = 2e-3 * rng.uniform(-1, 1, shape)
    eta = 2e-3 * rng.uniform(-1, 1, shape)
    phi = 0.5 * rng.uniform(-1, 1, shape)
    mu = rng.choice([0.0, 0.3, 0.5], shape, p=[0.1, 0.6, 0.3])
    load = rng.uniform(20e3, 150e3, n)
    load[::11] = 0.0
    return xi, eta, phi, mu, load


def _pk(fn, table):
    """The packed table for ``fn``: the batch kernels get ``kernel_args()`` (read-only, as from
    `lookup.table`); the per-point loops a writable copy of it, the buffer type a C host passes
    (`lookup.cabi`), so the per-point kernels compile once for this file, tests/test_cabi.py
    and tests/test_layout_check.py (the same values: the comparison is bit for bit)."""
    pk = table.kernel_args()
    return pk if fn in (pipelines.creep_kernel, pipelines.geometry_kernel,
                        pipelines.forces_kernel) else pk.copy()


def _run_forces(fn, table, poses, inputs, load_is_approach, right, nan_outside):
    n, ns = poses[0].size, table.nslot
    out = np.full((n, ns, layout.NFORCE), -7.0)
    res = np.full((n, layout.NRESULTANT), -7.0)
    valid = np.zeros((n, ns), dtype=np.bool_)
    outside = np.zeros(n, dtype=np.bool_)
    cflags = np.zeros((n, ns), dtype=np.bool_)
    fn(_pk(fn, table), *poses, *inputs, load_is_approach, right, nan_outside, out, res,
       valid, outside, cflags)
    return out, res, valid, outside, cflags


def _run_geometry(fn, table, poses, right, nan_outside):
    n = poses[0].size
    out = np.full((n, table.nslot, layout.NFIELD), -7.0)
    valid = np.zeros((n, table.nslot), dtype=np.bool_)
    outside = np.zeros(n, dtype=np.bool_)
    fn(_pk(fn, table), *poses, right, nan_outside, out, valid, outside)
    return out, valid, outside


def _run_creep(fn, table, queries):
    n = queries[0].size
    out = np.full((n, 3), -7.0)
    outside = np.zeros(n, dtype=np.bool_)
    fn(_pk(fn, table), *queries, out, outside)
    return out, outside


def _assert_bits(a, b):
    for x, y in zip(a, b, strict=True):
        assert x.dtype == y.dtype and x.shape == y.shape
        np.testing.assert_array_equal(x.view(np.uint8), y.view(np.uint8))  # NaN payloads too


# -- 1. batch == per-point loop, bit for bit ---------------------------------------------------
def test_creep_kernel_is_a_loop_over_creep_point_bit_for_bit(table):
    q = _creep_queries(table, np.random.default_rng(1), 3000)
    q[1][:3] = (np.inf, -np.inf, 0.0)  # full sliding and the origin
    _assert_bits(_run_creep(pipelines.creep_kernel, table, q), _run_creep(_creep_loop, table, q))


@pytest.mark.parametrize("right", [False, True])
@pytest.mark.parametrize("nan_outside", [False, True])
def test_geometry_kernel_is_a_loop_over_geometry_point_bit_for_bit(table, right, nan_outside):
    poses = _poses(table, np.random.default_rng(2), 2000)
    _assert_bits(_run_geometry(pipelines.geometry_kernel, table, poses, right, nan_outside),
                 _run_geometry(_geometry_loop, table, poses, right, nan_outside))


@pytest.mark.parametrize("right", [False, True])
@pytest.mark.parametrize("nan_outside", [False, True])
@pytest.mark.parametrize("load_is_approach", [False, True])
def test_forces_kernel_is_a_loop_over_forces_point_bit_for_bit(table, right, nan_outside,
                                                              load_is_approach):
    rng = np.random.default_rng(3)
    poses = _poses(table, rng, 2000)
    inputs = list(_forces_inputs(table, rng, 2000))
    if load_is_approach:
        inputs[4] = rng.uniform(-1e-4, 3e-4, 2000)  # approach (m), some above every gap
    a = _run_forces(pipelines.forces_kernel, table, poses, inputs, load_is_approach, right,
                    nan_outside)
    b = _run_forces(_forces_loop, table, poses, inputs, load_is_approach, right, nan_outside)
    _assert_bits(a[:2], b[:2])
    _assert_bits(a[2:], b[2:])
    if not load_is_approach:
        assert np.count_nonzero(a[0][:, :, layout.O_N] > 0) > 500  # loaded contacts tested


# -- 2. a numpy reference ---------------------------------------------------------------------
def _cell(axis, x):
    """(i, t, outside) of x on an increasing axis: clamped; i the largest i <= n-2 with
    axis[i] <= x (0 for a one-node axis, t = 0 then)."""
    out = (x < axis[0]) | (x > axis[-1])
    x = np.clip(x, axis[0], axis[-1])
    if axis.size == 1:
        return np.zeros(x.shape, dtype=int), np.zeros(x.shape), out
    i = np.clip(np.searchsorted(axis, x, side="right") - 1, 0, axis.size - 2)
    return i, (x - axis[i]) / (axis[i + 1] - axis[i]), out


def _ref_geometry(table, ty, roll, yaw, right, nan_outside):
    """Per-pose fields (n, nslot, NFIELD), their scale (the blend of |value|), valid, outside."""
    if right:
        ty, roll, yaw = -ty, -roll, -yaw
    lo, hi = table.ty_range  # the box's ty, then ty_eff = ty + shear roll at the clamped pose
    out_ty = ~((ty >= lo) & (ty <= hi))
    u = np.clip(ty, lo, hi) + table.shear * np.clip(roll, table.roll[0], table.roll[-1])
    axes = (table.ty_eff, table.roll, table.yaw)
    cells = [_cell(a, x) for a, x in zip(axes, (u, roll, yaw), strict=True)]
    outside = out_ty | cells[0][2] | cells[1][2] | cells[2][2]
    with np.errstate(invalid="ignore"):  # an infinite field (a straight rail's radius) * 0
        return _blend_corners(table, axes, cells, ty.size, right, nan_outside, outside)


def _yaw_parabola(field, axes, cells, n):
    """-t2 (1 - t2)/2 times the second difference along yaw of ``field`` (nty, nroll, nyaw,
    nslot) at the yaw nodes (i2 - 1, i2, i2 + 1), or (0, 1, 2) in the first cell, blended
    bilinearly over the (ty_eff, roll) corners; 0 where one of the three is NaN, and on a
    non-uniform or short yaw axis: (n, nslot)."""
    yaw = axes[2]
    bend = np.zeros((n, field.shape[-1]))
    if yaw.size < 3 or layout.inv_step(yaw) == 0.0:
        return bend
    i2, t2 = cells[2][0], cells[2][1]
    first = np.where(i2 >= 1, i2 - 1, 0)
    for c in np.ndindex(2, 2):
        idx, w = [], np.ones(n)
        for d in range(2):
            i, t, _ = cells[d]
            step = min(c[d], axes[d].size - 1)
            idx.append(i + step)
            w = w * (t if c[d] else 1.0 - t)
        rows = [field[idx[0], idx[1], first + m] for m in range(3)]
        d2 = rows[0] - 2.0 * rows[1] + rows[2]
        bend += w[:, None] * np.where(np.isnan(d2), 0.0, d2)
    return -0.5 * (t2 * (1.0 - t2))[:, None] * bend


def _blend_corners(table, axes, cells, n, right, nan_outside, outside):
    """Trilinear over the 8 corners (a slot's continued values included); a slot with a
    contact at some corners is valid where its interpolated fold margin is >= 0, one with a
    contact at every corner always; where none is, the slot of largest margin."""
    vals = table.pose_values
    pv = table.pose_valid
    held = vals[..., POSE_FIELD_INDEX["k_hertz"]] != 0.0
    corners, weights, ons, bits = [], [], [], []
    for c in np.ndindex(2, 2, 2):
        idx, w = [], np.ones(n)
        for d, (i, t, _) in enumerate(cells):
            step = min(c[d], axes[d].size - 1)
            idx.append(i + step)
            w = w * (t if c[d] else 1.0 - t)
        ons.append(pv[idx[0], idx[1], idx[2]])  # (n, nslot): a contact at this corner
        corners.append(np.where(held[idx[0], idx[1], idx[2]][..., None],
                                vals[idx[0], idx[1], idx[2]], 0.0))
        weights.append(w)
        bits.append(c)
    V, W, ON = np.array(corners), np.array(weights), np.array(ons)  # (8, n, ...)
    some, every = ON.any(axis=0), ON.all(axis=0)
    acc = np.einsum("cn,cnsf->nsf", W, V)
    mag = np.einsum("cn,cnsf->nsf", W, np.abs(V))
    # the fold weights: in cells where a slot reads its margin (not a contact at every corner,
    # or within FOLD_NEAR of its fold at one), w + (rho_q - sum w rho) r / |r|^2 with rho =
    # sqrt(max(mu, 0)) and r its residual from the least-squares plane over the 8 corners
    mu = V[..., POSE_FIELD_INDEX["margin"]]
    fold = some & (~every | (np.abs(mu) < layout.FOLD_NEAR).any(axis=0))
    # where a slot reads its margin, the margin's parabola along yaw is added to it
    mg = POSE_FIELD_INDEX["margin"]
    capped = np.where(np.abs(vals[..., mg]) < layout.MARGIN_CAP, vals[..., mg], np.nan)
    mu_q = np.einsum("cn,cns->ns", W, mu) + np.where(fold, _yaw_parabola(capped, axes, cells, n),
                                                     0.0)
    rho = np.sqrt(np.clip(mu, 0.0, None))
    D = np.column_stack([np.ones(8), np.array(bits, dtype=float)])
    r = rho - np.einsum("ij,jns->ins", D @ np.linalg.pinv(D), rho)
    rr = (r * r).sum(axis=0)
    use = fold & (rr >= layout.FOLD_RESIDUAL)
    k = np.where(use, (np.sqrt(np.clip(mu_q, 0.0, None))
                       - np.einsum("cn,cns->ns", W, rho)) / np.where(use, rr, 1.0), 0.0)
    Wf = W[:, :, None] + k[None] * r  # (8, n, nslot)
    folded = np.einsum("cns,cnsf->nsf", Wf, V)
    folded_mag = np.einsum("cns,cnsf->nsf", np.abs(Wf), np.abs(V))  # its rounding's scale
    for f in range(layout.NFIELD):
        if f not in (POSE_FIELD_INDEX["gap"], POSE_FIELD_INDEX["margin"]):
            acc[..., f] = np.where(use, folded[..., f], acc[..., f])
            mag[..., f] = np.where(use, folded_mag[..., f], mag[..., f])
    acc[..., mg] = np.where(fold, mu_q, acc[..., mg])
    margin = np.where(some, acc[..., mg], -np.inf)
    valid = some & (every | (margin >= 0.0))
    none = ~valid.any(axis=1) & some.any(axis=1)
    valid[none, np.argmax(margin[none], axis=1)] = True
    if nan_outside:
        valid[outside] = False
    fields = acc.copy()
    fields[~valid] = np.nan
    g = POSE_FIELD_INDEX["gap"]
    fields[..., g] += _yaw_parabola(vals[..., g], axes, cells, n)  # the clearance's
    # the nodes hold clearances: gaps above the lowest valid slot
    with np.errstate(invalid="ignore"):
        fields[..., g] -= np.nanmin(np.where(valid, fields[..., g], np.inf), axis=1)[:, None]
    if right:
        fields[..., POSE_FIELD_INDEX["y_contact"]] *= -1.0
    return fields, mag, valid, outside


def _catmull_rom(axis, x, lo, hi):
    """Node indices (n, 4) and weights (n, 4) of Catmull-Rom at x on the uniform nodes
    axis[lo..hi] (per query), a missing end node replaced by the quadratic through the 3 nodes
    next to it (the line through 2 if the segment has 2)."""
    i = np.clip(np.searchsorted(axis, x, side="right") - 1, lo, hi - 1)
    f = (x - axis[i]) / (axis[i + 1] - axis[i])
    w = np.stack([0.5 * (2 * f**2 - f - f**3), 1.5 * f**3 - 2.5 * f**2 + 1,
                  0.5 * (f + 4 * f**2 - 3 * f**3), 0.5 * (f**3 - f**2)], axis=1)
    idx = i[:, None] + np.arange(-1, 3)
    n = hi - lo + 1
    for end, ghost, inner in ((0, idx[:, 0] < lo, (1, 2, 3)), (3, idx[:, 3] > hi, (2, 1, 0))):
        g = w[:, end] * ghost
        w[:, end] -= g
        if np.any(ghost & (n >= 3)):  # 3 f_near - 3 f_next + f_far
            q = ghost & (n >= 3)
            w[q, inner[0]] += 3 * g[q]
            w[q, inner[1]] -= 3 * g[q]
            w[q, inner[2]] += g[q]
        q = ghost & (n < 3)  # 2 f_near - f_next
        w[q, inner[0]] += 2 * g[q]
        w[q, inner[1]] -= g[q]
    return np.clip(idx, 0, axis.size - 1), w


def _ref_creep(table, ab, ux, uy, uphi):
    """(fx, fy, mz) (n, 3), their scale, outside: fold, mirror, warp s about its split, then
    linear in ln(a/b) and t, Catmull-Rom in the s part (split at node table.creep_s_split) and
    in the sigma half holding the query, on table.F, |(fx, fy)| bounded by the nodes' largest."""
    lab = np.log(ab)
    outside = (lab < table.log_ab[0]) | (lab > table.log_ab[-1])
    lab = np.clip(lab, table.log_ab[0], table.log_ab[-1])
    # the spin weighted at the (clamped) ratio: (a/b)^q above 1, (a/b)^(1 - q) below
    # (lookup.similarity)
    q = table.creep_spin_exponent
    w = uphi * np.exp(np.where(lab > 0, q, 1.0 - q) * lab)
    inf = np.isinf(ux) | np.isinf(uy) | np.isinf(w)
    ux, uy, w = (np.where(inf, np.where(np.isinf(v), np.sign(v), 0.0), v) for v in (ux, uy, w))
    sx = np.where(ux < 0, -1.0, 1.0)
    ux, uy, w = ux * sx, uy * sx, w * sx
    fl = np.where(uy < 0, -1.0, 1.0)
    uy, w = uy * fl, w * fl
    sy = sx * fl
    lin = ux + uy
    m = lin + np.abs(w)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(lin > 0, uy / lin, 0.0)
        sigma = np.where(m > 0, w / m, 0.0)
        # the magnitude weighs the spin by (a/b)^qm above 1, sqrt(a/b) below; s = 1 - (c/(M +
        # c))^(1/p)
        M = lin + np.abs(w) * np.exp(lab * np.where(lab > 0, table.creep_magnitude_exponent - q,
                                                    q - 0.5))
        c = table.creep_scale
        s = np.where(inf, 1.0, 1.0 - (c / (M + c)) ** (1.0 / table.creep_s_power))
        if table.creep_s_warp > 0:  # warped about the split: a bump less its chords
            sk, wd = table.s[table.creep_s_split], 0.1
            bump = lambda x: x / (1.0 + (x / wd) ** 2)  # noqa: E731
            chord = np.where(s < sk, bump(-sk) * (sk - s) / sk,
                             bump(1.0 - sk) * (s - sk) / (1.0 - sk))
            s = s + table.creep_s_warp * (bump(s - sk) - chord)
    F = table.F.astype(np.float64)
    n = ab.size
    linear = [_cell(a, x)[:2] for a, x in ((table.log_ab, lab), (table.t, t))]
    zero = (table.sigma.size - 1) // 2
    upper = sigma >= 0.0
    j = table.creep_s_split
    top_part = (s >= table.s[j]) if j > 0 else np.zeros(n, bool)
    si, sw = _catmull_rom(table.s, s, np.where(top_part, j, 0),
                          np.where(top_part | (j == 0), table.s.size - 1, j))
    gi, gw = _catmull_rom(table.sigma, sigma, np.where(upper, zero, 0),
                          np.where(upper, table.sigma.size - 1, zero))
    acc = np.zeros((n, 3))
    mag = np.zeros((n, 3))
    for c0, c2 in np.ndindex(2, 2):
        (i0, f0), (i2, f2) = linear
        j0 = i0 + min(c0, table.log_ab.size - 1)
        wt = (f0 if c0 else 1.0 - f0) * (f2 if c2 else 1.0 - f2)
        for a in range(4):
            for b in range(4):
                v = F[j0, si[:, a], i2 + c2, gi[:, b]]
                term = (wt * sw[:, a] * gw[:, b])[:, None] * v
                acc += term
                mag += np.abs(term)
    top = np.hypot(F[..., 0], F[..., 1]).max()  # the bound: the nodes' largest |(fx, fy)|
    over = np.hypot(acc[:, 0], acc[:, 1]) > top
    acc[over, :2] *= (top / np.hypot(acc[over, 0], acc[over, 1]))[:, None]
    acc *= np.stack([sx, sy, sy], axis=1)
    return acc, mag, outside


def _share(gap, k, N):
    """Common approach with sum k max(d - gap, 0)^1.5 = N, by bisection to the last bit."""
    lo = gap.min()
    hi = lo + (N / k[np.argmin(gap)]) ** (2.0 / 3.0)  # the lowest contact alone: above the root
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if (k * np.clip(mid - gap, 0.0, None) ** 1.5).sum() > N:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _ref_forces(table, ty, roll, yaw, xi, eta, phi, mu, load, right):
    """Per-contact (n, nslot, NFORCE) and per-pose (n, NRESULTANT) outputs, clamped poses."""
    geo, _, valid, outside = _ref_geometry(table, ty, roll, yaw, right, False)
    F = {name: geo[..., POSE_FIELD_INDEX[name]] for name in _FORCES_FIELDS}
    side = -1.0 if right else 1.0
    n, ns = ty.size, table.nslot
    out = np.full((n, ns, layout.NFORCE), np.nan)
    res = np.full((n, layout.NRESULTANT), np.nan)
    for p in range(n):
        v = valid[p]
        if not v.any():
            continue  # no contact: NaN rows and resultant (the approach too)
        gap, k = F["gap"][p][v], F["k_hertz"][p][v]
        delta = _share(gap, k, load[p]) if load[p] > 0 else gap.min()
        pen = delta - gap
        N = np.where(pen > 0, k * np.clip(pen, 0, None) ** 1.5, 0.0)
        c = np.cbrt(N)
        a, b = F["a1"][p][v] * c, F["b1"][p][v] * c
        with np.errstate(invalid="ignore", divide="ignore"):
            p0 = np.where(N > 0, 1.5 * N / (np.pi * a * b), 0.0)
            ab = a / b
        rows = np.zeros((v.sum(), layout.NFORCE))
        rows[:, [layout.O_N, layout.O_A, layout.O_B, layout.O_P0, layout.O_PEN]] = \
            np.stack([N, a, b, p0, pen], axis=1)
        for name, col in (("gamma", layout.O_GAMMA), ("x_contact", layout.O_XC),
                          ("y_contact", layout.O_YC), ("z_contact", layout.O_ZC)):
            rows[:, col] = F[name][p][v]
        m = mu[p][v]
        on = (N > 0) & (m > 0)
        if on.any():
            lab = np.log(ab[on])
            cij = [np.interp(lab, table.kalker_log_ab, table.kalker_c[:, j]) for j in range(3)]
            aa, bb, NN, mm = a[on], b[on], N[on], m[on]
            G = table.G
            ux = np.pi * G * aa * bb * cij[0] * xi[p][v][on] / (4 * mm * NN)
            uy = np.pi * G * aa * bb * cij[1] * side * eta[p][v][on] / (4 * mm * NN)
            uphi = (8 * G * aa * bb**2 * cij[2] * side * phi[p][v][on]
                    / (3 * mm * NN * np.sqrt(aa / bb)))
            f, _, _ = _ref_creep(table, aa / bb, ux, uy, uphi)
            muN = mm * NN
            rows[on, layout.O_FX] = muN * f[:, 0]
            rows[on, layout.O_FY] = side * muN * f[:, 1]
            rows[on, layout.O_MZ] = side * muN * np.sqrt(aa * bb) * f[:, 2]
        out[p][v] = rows
        g = rows[:, layout.O_GAMMA]
        Fy, Nk = rows[:, layout.O_FY], rows[:, layout.O_N]
        res[p] = (rows[:, layout.O_FX].sum(), (Fy * np.cos(g) - side * Nk * np.sin(g)).sum(),
                  (side * Fy * np.sin(g) + Nk * np.cos(g)).sum(), Nk.sum(), delta)
    return out, res, valid, outside


def _close(got, want, scale):
    with np.errstate(invalid="ignore"):
        bad = ~(np.abs(got - want) <= REL * scale) & ~(np.isnan(got) & np.isnan(want))
    bad &= got != want  # infinite fields (a straight rail's radius) equal
    assert not bad.any(), (np.argwhere(bad)[:5], got[bad][:5], want[bad][:5])


def test_creep_kernel_agrees_with_a_numpy_reference(table):
    q = _creep_queries(table, np.random.default_rng(4), 4000)
    want, scale, outside = _ref_creep(table, *q)
    got, flags = _run_creep(pipelines.creep_kernel, table, q)
    np.testing.assert_array_equal(flags, outside)
    _close(got, want, scale + 1e-300)
    assert outside.any() and not outside.all()


@pytest.mark.parametrize("right", [False, True])
@pytest.mark.parametrize("nan_outside", [False, True])
def test_geometry_kernel_agrees_with_a_numpy_reference(table, right, nan_outside):
    poses = _poses(table, np.random.default_rng(5), 3000)
    want, scale, valid, outside = _ref_geometry(table, *poses, right, nan_outside)
    got, gvalid, goutside = _run_geometry(pipelines.geometry_kernel, table, poses, right,
                                          nan_outside)
    np.testing.assert_array_equal(goutside, outside)
    np.testing.assert_array_equal(gvalid, valid)
    # an infinite field (R_rail of a straight rail) is not finite either way (the kernel reads
    # a corner without the slot at a valid node, with weight 0: inf * 0 = NaN)
    fin = np.isfinite(want[valid])
    assert not np.isfinite(got[valid][~fin]).any()
    _close(got[valid][fin], want[valid][fin], scale[valid][fin])
    assert np.isnan(got[~valid]).all()
    assert outside.any() and valid.sum(axis=1).max() > 1  # two-contact poses seen


@pytest.mark.parametrize("right", [False, True])
def test_forces_kernel_agrees_with_a_numpy_reference(table, right):
    rng = np.random.default_rng(6)
    n = 600
    poses = _poses(table, rng, n)
    xi, eta, phi, mu, load = _forces_inputs(table, rng, n)
    want, wres, valid, outside = _ref_forces(table, *poses, xi, eta, phi, mu, load, right)
    out, res, gvalid, goutside, _ = _run_forces(pipelines.forces_kernel, table, poses,
                                                (xi, eta, phi, mu, load), False, right, False)
    np.testing.assert_array_equal(gvalid, valid)
    np.testing.assert_array_equal(goutside, outside)
    # scales: a pose's total load for N, forces (mu <= 1) and the resultant, its largest a, b,
    # p0, |penetration|, the field's own magnitude for positions and angles
    Ntot = np.maximum(load, 1e-300)
    per = {layout.O_FX: Ntot, layout.O_FY: Ntot, layout.O_N: Ntot}
    for col in (layout.O_A, layout.O_B, layout.O_P0, layout.O_PEN):
        per[col] = np.nanmax(np.abs(want[:, :, col]), axis=1) + 1e-300
    a_max = np.nanmax(want[:, :, layout.O_A], axis=1) + 1e-300
    per[layout.O_MZ] = Ntot * a_max
    # next to a fold the fold weights (some negative) scale the rounding by sum |w| >= 1:
    # positions and angles by the blend of their |value|, the rest by that of |k_hertz|
    # (positive at every corner) over k_hertz itself
    geo, gmag, _, _ = _ref_geometry(table, *poses, right, False)
    for col, name in ((layout.O_GAMMA, "gamma"), (layout.O_XC, "x_contact"),
                      (layout.O_YC, "y_contact"), (layout.O_ZC, "z_contact")):
        per[col] = np.maximum(np.abs(want[:, :, col]), gmag[..., POSE_FIELD_INDEX[name]]) + 1e-300
    k = POSE_FIELD_INDEX["k_hertz"]
    with np.errstate(invalid="ignore", divide="ignore"):
        amp = np.where(valid, np.maximum(gmag[..., k] / np.abs(geo[..., k]), 1.0), 1.0)
    for col, scale in per.items():
        sc = scale if scale.ndim == 2 else np.broadcast_to(scale[:, None], valid.shape)
        _close(out[:, :, col][valid], want[:, :, col][valid], (sc * amp)[valid])
    assert np.isnan(out[~valid]).all()
    rscale = np.stack([Ntot] * 4 + [np.abs(wres[:, layout.R_APPROACH]) + 1e-300], axis=1)
    _close(res, wres, rscale)
    assert np.count_nonzero(out[:, :, layout.O_N] > 0) > 300
    assert (np.count_nonzero(out[:, :, layout.O_N] > 0, axis=1) > 1).any()  # load shared


# -- 3. one spin convention --------------------------------------------------------------------
@pytest.mark.parametrize("right", [False, True])
def test_hertz_reduced_creepages_fed_to_table_creep_give_the_forces(table, right):
    """hertz_reduced_creepages -> Table.creep reproduces the forces kernel's Fx, Fy, Mz (which
    take the weighted shortcut internally) to rounding. With the spin weighted at the public
    boundary, as before, this was off by 8-18 % of mu N on spinning contacts."""
    rng = np.random.default_rng(7)
    n = 400
    ty = rng.uniform(*table.ty_range, n)
    zero = np.zeros(n)
    xi, eta, phi, mu, load = _forces_inputs(table, rng, n)
    mu = np.full_like(mu, 0.3)
    r = table.forces(ty, zero, zero, xi, eta, phi, mu, N=load + 1e3,
                     side="right" if right else "left", outside="clamp")
    on = r["valid"] & (r["N"] > 0)
    a, b, N = r["a"][on], r["b"][on], r["N"][on]
    c = table.kalker(a / b)
    side = -1.0 if right else 1.0
    u = np.array([hertz_reduced_creepages(a[i], b[i], N[i], 0.3, table.G, c["c11"][i],
                                          c["c22"][i], c["c23"][i], xi[on][i],
                                          side * eta[on][i], side * phi[on][i])
                  for i in range(a.size)])
    f = table.creep(a / b, u[:, 0], u[:, 1], u[:, 2], outside="clamp")
    muN = 0.3 * N
    np.testing.assert_allclose(r["Fx"][on], muN * f.fx, rtol=0, atol=1e-10 * muN.max())
    np.testing.assert_allclose(r["Fy"][on], side * muN * f.fy, rtol=0, atol=1e-10 * muN.max())
    np.testing.assert_allclose(r["Mz"][on], side * muN * np.sqrt(a * b) * f.mz, rtol=0,
                               atol=1e-10 * (muN * np.sqrt(a * b)).max())
    spin = np.abs(u[:, 2]) * np.sqrt(a / b) > 0.1 * (np.abs(u[:, 0]) + np.abs(u[:, 1]))
    assert spin.sum() > 20  # contacts where the spin matters were tested
    # the weighted spin would not do: it moves the forces far beyond the tolerance
    wrong = table.creep(a / b, u[:, 0], u[:, 1], u[:, 2] * np.sqrt(a / b), outside="clamp")
    assert np.max(np.abs(wrong.fy - f.fy)[spin]) > 1e-3


def test_the_direct_fastsim_takes_the_same_reduced_creepages():
    """tablegen.mechanics.fastsim.fastsim (the direct path) equals fastsim_normalised at the reduced
    creepages of hertz_reduced_creepages: one map, the spin unweighted, on both paths."""
    from tablegen.mechanics import fastsim as fs

    rng = np.random.default_rng(8)
    G = 8e10
    for _ in range(20):
        a, b = rng.uniform(2e-3, 8e-3), rng.uniform(2e-3, 8e-3)
        N, mu = rng.uniform(1e4, 1e5), 0.3
        c11, c22, c23 = rng.uniform(2, 6, 3)
        xi, eta, phi = rng.normal(0, 1e-3), rng.normal(0, 1e-3), rng.normal(0, 0.5)
        Fx, Fy, Mz = fs.fastsim(a, b, xi, eta, phi, N, mu, G, c11, c22, c23)
        u = hertz_reduced_creepages(a, b, N, mu, G, c11, c22, c23, xi, eta, phi)
        fx, fy, mz = fs.fastsim_normalised(*u, a / b)
        np.testing.assert_allclose([float(Fx), float(Fy), float(Mz)],
                                   [mu * N * fx, mu * N * fy, mu * N * math.sqrt(a * b) * mz],
                                   rtol=1e-12, atol=1e-12 * mu * N)
