"""Kalker's exact steady-rolling theory (tablegen.mechanics.exact): influence coefficients,
linear limit against Kalker's c_ij, grid convergence, full sliding, symmetries, Coulomb's law
on the solved fields, and the circular case against CONTACT's results.

Coarse grids throughout (the module runs in seconds after compilation).
"""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import dblquad

from lookup.similarity import hertz_reduced_creepages
from tablegen.mechanics.exact import (
    DEFAULT_N,
    MAX_SWEEPS,
    ExactInputError,
    _rect,
    contact_rows,
    exact,
    exact_normalised,
    exact_normalised_batch,
    matched_box,
)
from tablegen.mechanics.fastsim import fastsim_normalised
from tablegen.mechanics.kalker import creep_coefficients

CONTACT_CSV = Path("/work/shared/reference-data/contact_creep/circular_contact_creep_curves.csv")
# the file's material and load (its header)
E_MOD, NU, N_LOAD, MU = 2.1e11, 0.28, 80e3, 0.3
G_MOD = E_MOD / (2.0 * (1.0 + NU))
A_CIRC = 6.233817e-3
TINY = 1e-6  # reduced creepage far inside the no-slip range


# ------------------------------------------------------------------ influence coefficients


def _cerruti(x: float, y: float, nu: float) -> tuple[float, float, float]:
    """pi G times the combined (two equal bodies) tangential surface displacement at (x, y)
    of a unit tangential point force at the origin: 2 x one body's Cerruti solution."""
    r = math.hypot(x, y)
    return ((1.0 - nu) / r + nu * x * x / r**3, nu * x * y / r**3,
            (1.0 - nu) / r + nu * y * y / r**3)


@pytest.mark.parametrize("x, y", [(1.7, 0.4), (-2.3, 1.1), (0.0, 3.0), (4.0, -0.6)])
def test_rectangle_closed_form_is_the_integrated_point_force(x: float, y: float) -> None:
    hx, hy, nu = 1.0, 0.6, 0.28
    got = _rect(x, y, hx, hy, nu)
    for c in range(3):
        want, _ = dblquad(lambda yy, xx, c=c: _cerruti(x - xx, y - yy, nu)[c],
                          -hx / 2, hx / 2, -hy / 2, hy / 2, epsabs=1e-12, epsrel=1e-10)
        assert got[c] == pytest.approx(want, rel=1e-7, abs=1e-10)


def test_rectangle_self_influence_is_the_integrable_singularity() -> None:
    # at the centre of its own element the 1/r singularity is integrable; for a unit square
    # the integrals are known in closed form
    hx = hy = 1.0
    nu = 0.3
    kxx, kxy, kyy = _rect(0.0, 0.0, hx, hy, nu)
    # integral of 1/r over the unit square about its centre: 4 ln(1 + sqrt 2);
    # of x^2/r^3: half of that by the x <-> y symmetry
    i1 = 4.0 * math.log(1.0 + math.sqrt(2.0))
    assert kxx == pytest.approx((1.0 - nu) * i1 + nu * i1 / 2.0, rel=1e-12)
    assert kyy == pytest.approx(kxx, rel=1e-12)
    assert kxy == pytest.approx(0.0, abs=1e-14)


def test_matched_box_gives_the_ellipse_area() -> None:
    for n in (16, 24, 40):
        box = matched_box(n, n)
        assert 1.0 <= box < 1.1
        xi = box * (-1.0 + (np.arange(n) + 0.5) * 2.0 / n)
        inside = (xi[:, None] ** 2 + xi[None, :] ** 2) < 1.0
        area = inside.sum() * (2.0 * box / n) ** 2
        assert area == pytest.approx(math.pi, rel=1e-12)


# ------------------------------------------------------------------ linear limit


def _linear_ratios(r: float, n: int, extrapolate: bool) -> np.ndarray:
    """(c11, c22, c23) of the exact solver at grid n over Kalker's table at a/b = r.

    With the reduced creepages of FASTSIM's flexibilities, Kalker's linear theory is
    fx = -(4/pi) ux, fy = -(4/pi) uy and, for spin, fy = -(3/8)(a/b) uphi.
    """
    fx, fy, fs = exact_normalised_batch([TINY, 0.0, 0.0], [0.0, TINY, 0.0], [0.0, 0.0, TINY],
                                        r, NU, nx=n, ny=n, extrapolate=extrapolate)
    return np.array([fx[0] / (-4.0 / math.pi * TINY), fy[1] / (-4.0 / math.pi * TINY),
                     fy[2] / (-3.0 / 8.0 * r * TINY)])


@pytest.mark.parametrize("r", [0.5, 1.0, 2.0])
def test_linear_limit_reproduces_kalker_coefficients(r: float) -> None:
    """Small creepage: c11, c22, c23 with the solver's Richardson extrapolation (first order,
    grids 32 and 16) within 1 % of Kalker's table, with the signs of Fx = -G ab c11 xi etc."""
    np.testing.assert_allclose(_linear_ratios(r, 32, True), 1.0, atol=0.01)
    coarse, fine = _linear_ratios(r, 16, False), _linear_ratios(r, 32, False)
    # the plain grids are within a few per cent and approach the table as the grid refines
    np.testing.assert_allclose(fine, 1.0, atol=0.03)
    assert np.all(np.abs(fine - 1.0) < np.abs(coarse - 1.0))


def test_linear_limit_dimensional_signs() -> None:
    a, b = 6e-3, 4e-3
    c = creep_coefficients(a / b, NU)
    xi = 1e-7
    Fx, Fy, _ = exact(a, b, xi, 0.0, 0.0, N_LOAD, MU, G_MOD, NU, nx=24, ny=24)
    assert Fx < 0.0 and abs(Fy) < 1e-4 * abs(Fx)  # zero by symmetry, up to the GS stop
    assert -Fx / (G_MOD * a * b * xi) == pytest.approx(float(c.c11), rel=0.03)
    phi = 1e-5
    _, Fy, _ = exact(a, b, 0.0, 0.0, phi, N_LOAD, MU, G_MOD, NU, nx=24, ny=24)
    assert -Fy / (G_MOD * (a * b) ** 1.5 * phi) == pytest.approx(float(c.c23), rel=0.05)


@pytest.mark.parametrize("r", [0.5, 1.0, 2.0])
def test_linear_spin_moment_is_kalkers(r: float) -> None:
    """Linear limit of the moment (default grid): Mz = G (ab)^1.5 c23 eta - G (ab)^2 c33 phi.
    The eta term is the reciprocity of Kalker's matrix (the c23 of Fy under spin), within 1 %;
    c33 (from the chapter's table) within 5 %: the r^2-weighted moment converges slowest."""
    a, b = A_CIRC * math.sqrt(r), A_CIRC / math.sqrt(r)
    c = creep_coefficients(r, NU)
    _, _, mz_eta = exact(a, b, 0.0, 1e-7, 0.0, N_LOAD, MU, G_MOD, NU)
    _, _, mz_phi = exact(a, b, 0.0, 0.0, 1e-5, N_LOAD, MU, G_MOD, NU)
    assert mz_eta / (G_MOD * (a * b) ** 1.5 * 1e-7) == pytest.approx(float(c.c23), rel=0.01)
    assert -mz_phi / (G_MOD * (a * b) ** 2 * 1e-5) == pytest.approx(float(c.c33), rel=0.05)


# ------------------------------------------------------------------ grid refinement


@pytest.mark.parametrize("u", [(0.8, 0.0, 0.0), (0.0, 0.4, 0.6), (0.0, 0.0, 3.0)])
def test_grid_refinement_converges(u: tuple[float, float, float]) -> None:
    """Partial slip (pure creepage; lateral creep with spin; pure spin): the change of the
    force under grid doubling shrinks, with an observed order of at least one half, and from
    24 to 48 elements it is below 1 % of mu N."""
    f = np.array([exact_normalised(*u, 1.0, NU, nx=n, ny=n, extrapolate=False)
                  for n in (12, 24, 48)])
    c = 0 if u[0] else 1
    d = np.abs(np.diff(f[:, c]))
    assert math.log2(d[0] / d[1]) > 0.5
    assert d[1] < 0.01


# ------------------------------------------------------------------ full sliding


@pytest.mark.parametrize("r", [0.5, 1.0, 2.0])
def test_full_sliding_is_mu_n_against_the_rigid_slip(r: float) -> None:
    fx, fy, mz = exact_normalised(math.inf, 0.0, 0.0, r, NU, nx=20, ny=20)
    assert (fx, fy) == (pytest.approx(-1.0, abs=1e-12), pytest.approx(0.0, abs=1e-12))
    fx, fy, mz = exact_normalised(0.0, -math.inf, 0.0, r, NU, nx=20, ny=20)
    assert (fx, fy) == (pytest.approx(0.0, abs=1e-12), pytest.approx(1.0, abs=1e-12))
    # two infinite reduced creepages diverging at equal rates: the rigid slip is
    # (xi, eta) G/(mu p0) = (8/3)(ux/c11, uy/c22), and the force opposes it
    c = creep_coefficients(r, NU)
    d = np.array([1.0 / float(c.c11), 1.0 / float(c.c22)])
    d /= np.hypot(*d)
    fx, fy, _ = exact_normalised(math.inf, math.inf, 0.0, r, NU, nx=20, ny=20)
    np.testing.assert_allclose([fx, fy], -d, atol=1e-12)
    # a large finite creepage approaches the limit (Gauss-Seidel path, not the closed form)
    fx, fy, _ = exact_normalised(300.0, 0.0, 0.0, r, NU, nx=20, ny=20)
    assert abs(fx + 1.0) < 5e-3 and fx >= -1.0 - 1e-12 and abs(fy) < 1e-6
    # the creep table's s = 1 nodes (m = 1e12): closed form with their finite ratios, and
    # continuous with the infinite limit
    fx, fy, _ = exact_normalised(1e12, 1e12, 0.0, r, NU, nx=20, ny=20)
    np.testing.assert_allclose([fx, fy], -d, atol=1e-9)
    fx, fy, _ = exact_normalised(0.6e12, 0.8e12, 0.0, r, NU, nx=20, ny=20)
    d = np.array([0.6 / float(c.c11), 0.8 / float(c.c22)])
    np.testing.assert_allclose([fx, fy], -d / np.hypot(*d), atol=1e-9)


def test_extrapolation_stays_inside_coulombs_bound() -> None:
    """Near saturation under spin on a slender ellipse (a/b about 25, where the extrapolated
    forces of the two grids reached 1.029 mu N before the projection) |F| <= mu N; the plain
    40 x 40 grid is below it too (3-4 % under, the 20 x 20 9 %: the grids converge from below)
    and the extrapolation lies between it and the bound."""
    ab = np.array([23.5, 24.5, 25.0, 25.5, 26.5])
    u = np.array([0.09392, 0.01914, 0.11])
    args = [np.full(ab.size, v) for v in u] + [ab]
    fx, fy, _ = exact_normalised_batch(*args, NU, threads=1)
    plain = np.hypot(*exact_normalised_batch(*args, NU, extrapolate=False, threads=1)[:2])
    f = np.hypot(fx, fy)
    assert f.max() <= 1.0 + 1e-12 and plain.max() <= 1.0 + 1e-12
    assert np.any(f > 0.999)  # the bound is reached here: the projection acts
    assert np.all(f >= plain)


def test_pure_spin_full_sliding_has_no_net_force_on_a_circle() -> None:
    fx, fy, mz = exact_normalised(0.0, 0.0, math.inf, 1.0, NU, nx=20, ny=20)
    assert abs(fx) < 1e-12 and abs(fy) < 1e-12
    # every element slides against w = phi (-y, x): the moment opposes the spin
    assert mz < 0.0
    # the continuous value: -(3/(2 pi)) * integral of r sqrt(1 - r^2) over the disc = -3 pi/16
    assert mz == pytest.approx(-3.0 * math.pi / 16.0, rel=0.03)


@pytest.mark.parametrize("r", [0.4, 2.5])
def test_full_sliding_spin_moment_matches_fastsim_quadrature(r: float) -> None:
    """Sliding under pure spin, traction = Hertz bound against w = phi (-y, x): the same
    integral as FASTSIM's sliding limit with the elliptic bound (an independent quadrature and
    normalisation of Mz/(mu N sqrt(ab)))."""
    got = exact_normalised(0.0, 0.0, math.inf, r, NU, nx=40, ny=40, extrapolate=False)
    want = fastsim_normalised(0.0, 0.0, math.inf, r, bound="elliptic")
    assert got[2] < 0.0
    assert got[2] == pytest.approx(want[2], rel=0.01)
    assert got[1] == pytest.approx(want[1], abs=0.01)


# ------------------------------------------------------------------ symmetries


def test_symmetries() -> None:
    n = 24
    u = (0.35, 0.25, 0.5)
    f = np.array(exact_normalised(*u, 1.5, NU, nx=n, ny=n))
    f_x = np.array(exact_normalised(-u[0], u[1], u[2], 1.5, NU, nx=n, ny=n))
    f_yz = np.array(exact_normalised(u[0], -u[1], -u[2], 1.5, NU, nx=n, ny=n))
    f_all = np.array(exact_normalised(-u[0], -u[1], -u[2], 1.5, NU, nx=n, ny=n))
    np.testing.assert_allclose(f_all, -f, atol=1e-12)  # odd symmetry: exact to rounding
    # mirror y -> -y (then odd): exact up to the Gauss-Seidel stop (rows in one order)
    np.testing.assert_allclose(f_x, f * [-1, 1, 1], atol=1e-4)
    np.testing.assert_allclose(f_yz, f * [1, -1, -1], atol=1e-4)
    # pure longitudinal creepage: no lateral force, no moment
    fx, fy, mz = exact_normalised(0.7, 0.0, 0.0, 0.5, NU, nx=n, ny=n)
    assert fx < 0.0 and abs(fy) < 1e-6 and abs(mz) < 1e-6


def test_a_spin_pole_limit_cycle_converges_damped() -> None:
    """Strong spin on a slender ellipse (a node of the exact table's map: a/b 0.0525, s 0.8,
    t 0.3, sigma -0.9): the plain Gauss-Seidel sweep cycles near the spin pole of the centre
    row and did not converge in 2000 sweeps; damped (RELAX_EVERY) it converges, to a solution
    of the discrete problem: traction on the bound against the slip, adhesion without slip."""
    r = 30.0 ** (-13.0 / 15.0)
    a, b = A_CIRC * math.sqrt(r), A_CIRC / math.sqrt(r)
    # the node's creepages in the exact-theory groups xi G/(mu p0), eta G/(mu p0), phi a G/(mu p0)
    q = MU * 3.0 * N_LOAD / (2.0 * math.pi * a * b) / G_MOD
    res = exact(a, b, 1.1435086 * q, 0.6744455 * q, -1.8938614 * q / a, N_LOAD, MU, G_MOD, NU,
                fields=True)
    assert res.sweeps < MAX_SWEEPS
    inside = res.state > 0
    bound = MU * res.pn
    pt = np.hypot(res.px, res.py)
    st = np.hypot(res.sx, res.sy)
    slip = res.state == 2
    adh = res.state == 1
    assert slip.sum() > 1000 and adh.any()
    np.testing.assert_allclose(pt[slip], bound[slip], rtol=1e-6)
    assert np.all(pt[inside] <= bound[inside] * (1 + 1e-12))
    clear = slip & (st > 1e-2 * st.max())
    cos = (res.px * res.sx + res.py * res.sy)[clear] / (pt * st)[clear]
    np.testing.assert_allclose(cos, -1.0, atol=1e-4)
    assert np.max(st[adh]) < 1e-5 * st.max()


# ------------------------------------------------------------------ the solved fields


def test_fields_satisfy_coulomb_and_carter_pattern() -> None:
    a = b = A_CIRC
    res = exact(a, b, 1.5e-3, 0.0, 0.0, N_LOAD, MU, G_MOD, NU, nx=24, ny=24, extrapolate=False,
                fields=True)
    inside = res.state > 0
    bound = MU * res.pn
    pt = np.hypot(res.px, res.py)
    assert np.all(pt[inside] <= bound[inside] * (1 + 1e-12))
    assert np.all(pt[~inside] == 0.0)
    slip = res.state == 2
    adh = res.state == 1
    assert slip.any() and adh.any()
    # slip: traction on the bound, opposite to the slip
    st = np.hypot(res.sx, res.sy)
    np.testing.assert_allclose(pt[slip], bound[slip], rtol=1e-9)
    clear = slip & (st > 1e-2 * st.max())  # away from the stick/slip boundary, s -> 0
    cos = (res.px * res.sx + res.py * res.sy)[clear] / (pt * st)[clear]
    np.testing.assert_allclose(cos, -1.0, atol=1e-4)
    # adhesion: no slip (relative to the creepage)
    assert np.max(st[adh]) < 1e-3 * 1.5e-3
    # Carter: adhesion at the leading edge (x > 0 side of each row), slip at the trailing edge
    j = res.y.size // 2
    row = res.state[:, j]
    idx = np.flatnonzero(row > 0)
    assert row[idx[-1]] == 1 and row[idx[0]] == 2
    # forces are the sums of the tractions
    dA = (res.x[1] - res.x[0]) * (res.y[1] - res.y[0])
    assert res.Fx == pytest.approx(res.px.sum() * dA, rel=1e-12)
    assert res.pn.sum() * dA == pytest.approx(N_LOAD, rel=1e-12)


@pytest.mark.parametrize("r", [0.5, 2.0])
def test_forces_and_moment_are_the_traction_integrals(r: float) -> None:
    a, b = A_CIRC * math.sqrt(r), A_CIRC / math.sqrt(r)
    res = exact(a, b, 3e-4, 8e-4, 0.9, N_LOAD, MU, G_MOD, NU, nx=20, ny=20, extrapolate=False,
                fields=True)
    dA = (res.x[1] - res.x[0]) * (res.y[1] - res.y[0])
    X, Y = np.meshgrid(res.x, res.y, indexing="ij")
    assert res.Fx == pytest.approx(res.px.sum() * dA, rel=1e-10)
    assert res.Fy == pytest.approx(res.py.sum() * dA, rel=1e-10)
    assert res.Mz == pytest.approx(((X * res.py - Y * res.px).sum()) * dA, rel=1e-10)


# ------------------------------------------------------------------ normalised API


def test_normalised_is_the_dimensional_solver() -> None:
    a, b, N, mu, G = 5e-3, 7.5e-3, 60e3, 0.25, 8e10
    c = creep_coefficients(a / b, NU)
    xi, eta, phi = 4e-4, -6e-4, 0.8
    F = exact(a, b, xi, eta, phi, N, mu, G, NU, nx=20, ny=20)
    u = hertz_reduced_creepages(a, b, N, mu, G, float(c.c11), float(c.c22), float(c.c23),
                                xi, eta, phi)
    f = exact_normalised(*u, a / b, NU, nx=20, ny=20)
    scale = np.array([mu * N, mu * N, mu * N * math.sqrt(a * b)])
    np.testing.assert_allclose(np.array(F), np.array(f) * scale, rtol=1e-8, atol=1e-9)
    # the batch is the single call, element by element
    fb = exact_normalised_batch([u[0], 0.1], [u[1], 0.2], [u[2], -0.3], [a / b, 1.0], NU,
                                nx=20, ny=20)
    np.testing.assert_allclose([v[0] for v in fb], f, rtol=0, atol=1e-14)
    np.testing.assert_allclose([v[1] for v in fb],
                               exact_normalised(0.1, 0.2, -0.3, 1.0, NU, nx=20, ny=20),
                               rtol=0, atol=1e-14)


def test_bad_input_is_refused() -> None:
    with pytest.raises(ExactInputError, match="NaN"):
        exact_normalised(math.nan, 0.0, 0.0, 1.0)
    with pytest.raises(ExactInputError, match="a_over_b"):
        exact_normalised(0.1, 0.0, 0.0, 0.0)
    with pytest.raises(ExactInputError, match="nu"):
        exact_normalised(0.1, 0.0, 0.0, 1.0, nu=0.7)
    with pytest.raises(ExactInputError, match="nx"):
        exact_normalised(0.1, 0.0, 0.0, 1.0, nx=1)
    with pytest.raises(ExactInputError, match="N must be"):
        exact(5e-3, 5e-3, 1e-3, 0.0, 0.0, -1.0, MU, G_MOD, NU)


# ------------------------------------------------------------------ CONTACT's circular case


def _contact_rows() -> list[dict[str, float]]:
    return contact_rows(str(CONTACT_CSV))


def _sweep_max_mz(rows, pick) -> float:
    return max(abs(r["Mz"]) for r in rows if pick(r))


def test_circular_case_agrees_with_contact() -> None:
    """A handful of CONTACT's exact-theory rows (60 x 60 SteadyGS) at the default grid: Fx, Fy
    within 1 % of mu N, Mz within 5 % of the sweep's largest |Mz|."""
    rows = _contact_rows()
    sweeps = {  # (xi, eta, phi) of the chosen rows, and the sweep each belongs to
        "eta=1e-3 with phi": (lambda r: r["xi"] == 0 and r["eta"] == 1e-3,
                              [(0.0, 1e-3, 0.4), (0.0, 1e-3, 1.4)]),
        "eta": (lambda r: r["xi"] == 0 and r["phi"] == 0 and r["eta"] >= 5e-4,
                [(0.0, 1.5e-3, 0.0), (0.0, 3.5e-3, 0.0)]),
        "phi": (lambda r: r["xi"] == 0 and r["eta"] == 0 and r["phi"] >= 0.2,
                [(0.0, 0.0, 0.6), (0.0, 0.0, 2.0)]),
        "xi": (lambda r: r["eta"] == 0 and r["phi"] == 0 and r["xi"] >= 5e-4,
               [(1e-3, 0.0, 0.0), (3e-3, 0.0, 0.0)]),
    }
    mun = MU * N_LOAD
    for pick, picks in sweeps.values():
        mzmax = _sweep_max_mz(rows, pick)
        for xi, eta, phi in picks:
            (ref,) = [r for r in rows if (r["xi"], r["eta"], r["phi"]) == (xi, eta, phi)]
            Fx, Fy, Mz = exact(ref["a"], ref["b"], xi, eta, phi, N_LOAD, MU, G_MOD, NU,
                               nx=DEFAULT_N, ny=DEFAULT_N)
            assert abs(Fx - ref["Fx"]) <= 0.01 * mun
            assert abs(Fy - ref["Fy"]) <= 0.01 * mun
            if mzmax > 0.0:
                assert abs(Mz - ref["Mz"]) <= 0.05 * mzmax
            else:
                assert abs(Mz) <= 1e-6 * mun * ref["a"]
