"""The creep interpolant of the runtime (`lookup.interp.creep_interp`): Catmull-Rom along s and
sigma, linear along ln(a/b) and t, on the int16 block of `lookup.layout` — its exactness at
the nodes, the functions it reproduces, continuity across sigma = 0 and across the s split."""

import numba
import numpy as np

from lookup import layout
from lookup.points import creep_point
from lookup.similarity import creep_from_coordinates
from tests.test_lookup_pack import _parts
from tests.test_lookup_table import creep_atol

C = 0.8
Q = 0.75  # the spin exponent: (a/b)^0.75 above a/b = 1 (LOG_AB spans both sides)
CMAP = (C, Q, 1.0, 4.0 / 3.0, 0.0, 0.0)  # FASTSIM's map (a/b-weighted magnitude, s power 4/3)
WARP = 2.0  # the s warp of `test_creep_interpolant_with_a_warped_split_...`
LOG_AB = np.log(np.array([0.25, 1.0, 4.0]))
S = np.linspace(0.0, 1.0, 6)
T = np.linspace(0.0, 1.0, 4)
SIGMA = np.linspace(-1.0, 1.0, 7)


def _table(F, split=0, warp=0.0):
    p = _parts(np.random.default_rng(0))
    p.update(log_ab=LOG_AB, s=S, t=T, sigma=SIGMA, F=F)
    return layout.pack(**p, creep_scale=C, G=8e10, spin_exponent=Q, magnitude_exponent=1.0,
                       s_power=4.0 / 3.0, s_split=split, s_warp=warp)


def _sampled(f):
    g = np.meshgrid(LOG_AB, S, T, SIGMA, indexing="ij")
    return np.stack(f(*g), axis=-1)


def _at(pk, lab, s, t, sigma, cmap=CMAP):
    """The interpolant at table coordinates (ux, uy >= 0: no fold) of the map ``cmap``."""
    return _at_map(pk, lab, s, t, sigma, cmap)


@numba.njit
def _at_map(pk, lab, s, t, sigma, cmap):
    out = np.empty((lab.size, 3))
    for k in range(lab.size):
        ab = np.exp(lab[k])
        ux, uy, uphi = creep_from_coordinates(s[k], t[k], sigma[k], ab, cmap)
        fx, fy, mz, _ = creep_point(pk, ab, ux, uy, uphi)
        out[k, 0], out[k, 1], out[k, 2] = fx, fy, mz
    return out


def _random_coordinates(rng, n):
    return (rng.uniform(LOG_AB[0], LOG_AB[-1], n), rng.uniform(0.0, 0.999, n),
            rng.uniform(0.0, 1.0, n), rng.uniform(-1.0, 1.0, n))


def _quadratic(lab, s, t, sigma):
    """Quadratic in s, quadratic in sigma on each side of 0 (a kink at 0), bilinear in
    (ln(a/b), t), with products of them: what the scheme must reproduce."""
    side = np.where(sigma < 0.0, 1.5 * sigma**2 - 0.4 * sigma, -0.8 * sigma**2 + 0.9 * sigma)
    ab_t = (1.0 + 0.2 * lab) * (1.0 - 0.3 * t) + 0.1 * lab * t
    fx = ab_t * (0.2 + s - 1.4 * s**2) + side * (0.5 - s**2)
    fy = (s - 0.5 * s**2) * side * (1.0 + t) - 0.3 * lab * s
    mz = side * ab_t + 0.7 * s**2 * t
    return fx, fy, mz


def test_creep_interpolant_is_exact_at_the_nodes():
    """Random node values come back at every node to half a quantum of the int16 block (the
    nodes whose creepages stand for their coordinates: 0 < s < 1, |sigma| < 1; at s = 0 all
    creepages vanish, at |sigma| = 1 the share t is undefined)."""
    F = np.random.default_rng(1).uniform(-1.0, 1.0, (3, 6, 4, 7, 3))
    pk = _table(F)
    g = [a.ravel() for a in np.meshgrid(LOG_AB, S[1:-1], T, SIGMA[1:-1], indexing="ij")]
    got = _at(pk, *g)
    want = F[:, 1:-1, :, 1:-1].reshape(-1, 3)
    assert np.abs(got - want).max() <= creep_atol(F)


def test_creep_interpolant_reproduces_quadratics_in_s_and_each_sigma_half():
    F = _sampled(_quadratic)
    pk = _table(F)
    q = _random_coordinates(np.random.default_rng(2), 3000)
    got = _at(pk, *q)
    assert np.abs(got - np.stack(_quadratic(*q), axis=-1)).max() <= creep_atol(F)


def _kinked(lab, s, t, sigma):
    """`_quadratic` plus a kink in s at the split node S[2] = 0.4 (quadratic on each side)."""
    fx, fy, mz = _quadratic(lab, s, t, sigma)
    k = np.abs(s - S[2])
    return fx + 0.9 * k * (1.0 + 0.3 * t), fy - 0.5 * k * sigma, mz + 0.4 * k**2 * np.sign(s - S[2])


def test_creep_interpolant_with_an_s_split_reproduces_a_kink_at_its_node():
    """With the s axis split at node j (FASTSIM's spin kink, `lookup.layout.creep_extended`)
    each part has its own ghosts: functions quadratic in s on each side of S[j], with a kink
    there, come back exactly (to the int16 rounding), and the two parts meet continuously at
    S[j]; without the split the same nodes give errors well above it."""
    F = _sampled(_kinked)
    q = _random_coordinates(np.random.default_rng(7), 3000)
    want = np.stack(_kinked(*q), axis=-1)
    split = _table(F, split=2)
    assert np.abs(_at(split, *q) - want).max() <= creep_atol(F)
    assert np.abs(_at(_table(F), *q) - want).max() > 10 * creep_atol(F)
    lab, _, t, sigma = q
    lo = _at(split, lab, np.full(lab.size, S[2] - 1e-12), t, sigma)
    hi = _at(split, lab, np.full(lab.size, S[2] + 1e-12), t, sigma)
    assert np.abs(lo - hi).max() < 1e-9
    np.testing.assert_array_equal(layout.unpack(split)["F"], layout.unpack(_table(F))["F"])


def test_creep_interpolant_with_a_warped_split_is_that_of_the_warped_coordinate():
    """With the s axis warped about its split (`lookup.similarity.split_warp`, header
    H_SWARP) the block holds node values at the uniform warped coordinate: creepages mapped
    from it (the inverse warp) come back to the same interpolant, kink at the split included,
    and a table read without its warp (the header word cleared) puts them elsewhere."""
    F = _sampled(_kinked)
    q = _random_coordinates(np.random.default_rng(8), 3000)
    want = np.stack(_kinked(*q), axis=-1)
    warped = _table(F, split=2, warp=WARP)
    cmap = CMAP[:4] + (S[2], WARP)
    assert np.abs(_at(warped, *q, cmap=cmap) - want).max() <= creep_atol(F)
    plain = np.array(warped)
    plain[layout.H_SWARP] = 0.0
    assert np.abs(_at(plain, *q, cmap=cmap) - want).max() > 10 * creep_atol(F)


def test_creep_interpolant_is_cubic_not_higher():
    """A cubic in s (or in sigma) is not reproduced: the interpolant is the one claimed, and
    the previous test can fail."""
    for f in (lambda lab, s, t, g: (s**3, 0 * s, 0 * s), lambda lab, s, t, g: (0 * g, g**3, 0 * g)):
        F = _sampled(f)
        q = _random_coordinates(np.random.default_rng(3), 2000)
        err = np.abs(_at(_table(F), *q) - np.stack(f(*q), axis=-1)).max()
        assert err > 10 * creep_atol(F)


def test_creep_interpolant_is_continuous_across_sigma_zero():
    """The two sigma halves (each with its own ghost nodes) meet at sigma = 0: +-1e-12 give the
    same values to 1e-9, on random node data with a kink there."""
    F = np.random.default_rng(4).uniform(-1.0, 1.0, (3, 6, 4, 7, 3))
    pk = _table(F)
    lab, s, t, _ = _random_coordinates(np.random.default_rng(5), 500)
    lo = _at(pk, lab, s, t, np.full(500, -1e-12))
    hi = _at(pk, lab, s, t, np.full(500, 1e-12))
    assert np.abs(lo - hi).max() < 1e-9
    at0 = _at(pk, lab, s, t, np.zeros(500))
    assert np.abs(at0 - hi).max() < 1e-9


def test_creep_interpolant_never_exceeds_the_largest_node_force():
    """Saturation bends the forces sharply (here fx = -min(1, 3 s): full sliding from
    s = 1/3), where a cubic overshoots: raw Catmull-Rom between the nodes s = 0.4 and 0.6 (values
    0.6, 1, 1, 1 around it) gives 1.025 at s = 0.5. The interpolant is scaled back to the
    nodes' largest |(fx, fy)| (Coulomb: |F| <= mu N), and is untouched below it."""
    def f(lab, s, t, g):
        return -np.minimum(1.0, 3.0 * s), 0 * s, 0 * s
    S5 = np.linspace(0.0, 1.0, 6)  # nodes 0, 0.2, ..., 1: the kink inside the cell 0.2-0.4
    assert np.allclose(S5, S)
    F = _sampled(f)
    pk = _table(F)
    n = 400
    lab, _, t, sigma = _random_coordinates(np.random.default_rng(6), n)
    s = np.full(n, 0.5)
    got = _at(pk, lab, s, np.zeros(n), np.zeros(n))  # pure longitudinal creep: fx only
    raw = -(-0.0625 * 0.6 + 0.5625 + 0.5625 - 0.0625)  # the cubic between 0.4 and 0.6
    assert raw < -1.02
    top = np.abs(layout.unpack(pk)["F"][..., 0]).max()
    np.testing.assert_allclose(got[:, 0], -top, rtol=1e-12)
    low = _at(pk, lab, np.full(n, 0.1), t, sigma)  # below the bound: the plain interpolant,
    # the cubic through the ghost 3 f(0) - 3 f(0.2) + f(0.4) and the nodes 0, 0.6, 1
    np.testing.assert_allclose(low[:, 0], -(0.75 * 0.6 - 0.125 * 1.0), rtol=0, atol=creep_atol(F))
    assert np.all(np.abs(low[:, 1]) <= creep_atol(F))
