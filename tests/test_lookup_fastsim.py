"""The creep table's symmetry reconstruction equals direct FASTSIM on the mirrored inputs.

A tiny creep table (stored domain ux, uy >= 0) is built in the test with tablegen.mechanics.fastsim
(coarse nx, ny: the symmetries hold for every discretisation) and queried in all eight sign
octants at its nodes; Table.forces is also pinned to direct dimensional FASTSIM at a creep-table
node.
"""

from __future__ import annotations

import numpy as np
import pytest

from lookup import open_table
from lookup.similarity import creep_from_coordinates, flexibilities, reduced_creepages
from tablegen.mechanics.fastsim import fastsim, fastsim_normalised, fastsim_normalised_batch
from tests.test_lookup_table import (
    CREEP_SCALE,
    MAGNITUDE_EXPONENT,
    S_POWER,
    SPIN_EXPONENT,
    G,
    creep_atol,
    pose_field,
    write_synthetic,
)

NX, NY = 24, 12
LOG_AB = np.log([0.5, 1.0, 2.0])
CS = np.array([0.0, 0.3, 0.7, 1.0])
CT = np.array([0.0, 0.4, 1.0])
CSIGMA = np.array([-1.0, -0.6, -0.2, 0.0, 0.2, 0.6, 1.0])


def _unmap(s, t, sigma, ab):
    """Reduced creepages (ux, uy, uphi) at creep-table coordinates and a/b, broadcast."""
    cmap = (CREEP_SCALE, SPIN_EXPONENT, MAGNITUDE_EXPONENT, S_POWER, 0.0, 0.0)  # no split
    f = np.vectorize(lambda a, b, c, r: creep_from_coordinates(a, b, c, r, cmap))
    return f(s, t, sigma, ab)


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    L, S1, S2, S3 = np.meshgrid(LOG_AB, CS, CT, CSIGMA, indexing="ij")
    F = np.stack(fastsim_normalised_batch(*_unmap(S1, S2, S3, np.exp(L)), np.exp(L), nx=NX,
                                          ny=NY),
                 axis=-1)
    round_contact = {"a1": lambda s, T, R, Y: pose_field("b1", s, T, R, Y)}  # a/b = 1: a node
    path = write_synthetic(tmp_path_factory.mktemp("fs") / "fs.zarr",
                           creep=(LOG_AB, CS, CT, CSIGMA, F), pose_override=round_contact)
    return open_table(path)


@pytest.mark.parametrize("signs", [(1, 1, 1), (1, 1, -1), (1, -1, 1), (1, -1, -1), (-1, 1, 1),
                                   (-1, 1, -1), (-1, -1, 1), (-1, -1, -1)])
def test_reconstruction_equals_direct_fastsim_in_every_octant(table, signs):
    # atol: an s = 1 node holds m = SLIDING_MAGNITUDE, which maps back to s = 1 - O(1e-12);
    # and the int16 rounding of the stored node (creep_atol).
    for lab in LOG_AB:
        for s1 in CS:
            for s2 in CT:
                for s3 in CSIGMA:
                    u = tuple(float(sg * v) for sg, v in
                              zip(signs, _unmap(s1, s2, s3, np.exp(lab)), strict=True))
                    got = table.creep(np.exp(lab), *u)[:3]
                    want = fastsim_normalised(*u, np.exp(lab), nx=NX, ny=NY)
                    np.testing.assert_allclose(got, want, rtol=0, atol=creep_atol(table.F) + 1e-10,
                                               err_msg=f"s={s1, s2, s3} signs={signs}")


def test_forces_equal_dimensional_fastsim_at_a_creep_node(table):
    """At a pose node where a = b (a creep-table node in a/b) and creepages whose reduced
    values fall on (s, t, sigma) nodes, Table.forces must equal dimensional FASTSIM (both with
    the c_ij of the forces: the table's kalker/ at a/b = 1)."""
    geo = table.geometry(-0.004, 0.0, 0.0)
    N, mu = 8.0e4, 0.35
    a1, b1 = geo["a1"][0], geo["b1"][0]
    a, b = a1 * N ** (1 / 3), b1 * N ** (1 / 3)
    assert a == b
    kalker = table.kalker(1.0)
    c11, c22, c23 = (float(kalker[k]) for k in ("c11", "c22", "c23"))
    p0 = 1.5 * N / (np.pi * a * b)
    L1, L2, L3 = flexibilities(a, b, G, c11, c22, c23)
    scale = np.array(reduced_creepages(a, b, p0, mu, L1, L2, L3, 1.0, 1.0, 1.0))
    for node, signs in [((CS[1], CT[1], CSIGMA[4]), (1, -1, 1)),
                        ((CS[2], CT[1], CSIGMA[1]), (-1, 1, 1)),
                        ((CS[1], 0.0, CSIGMA[5]), (1, 1, -1))]:
        xi, eta, phi = np.array(_unmap(*node, a / b)) * np.array(signs) / scale
        res = table.forces(-0.004, 0.0, 0.0, xi, eta, phi, mu, N=N)
        direct = fastsim(a, b, xi, eta, phi, N, mu, G, c11, c22, c23, nx=NX, ny=NY)
        np.testing.assert_allclose([res["Fx"][0], res["Fy"][0], res["Mz"][0]], direct[:3],
                                   rtol=1e-9, atol=creep_atol(table.F) * mu * N)  # int16 nodes


def test_hertz_reduced_creepages_equal_the_flexibility_route():
    """The runtime's one-division form (hertz_weighted_creepages) equals reduced_creepages with
    the flexibilities and p0 = 3N/(2 pi a b), the spin weighted by sqrt(a/b), over slender and
    wide ellipses; hertz_reduced_creepages is the same with the spin unweighted."""
    from lookup.similarity import hertz_reduced_creepages, hertz_weighted_creepages

    rng = np.random.default_rng(3)
    for _ in range(200):
        a, b = rng.uniform(1e-3, 1e-2, 2) * np.array([1.0, rng.choice([0.05, 1.0, 20.0])])
        N, mu = rng.uniform(1e3, 2e5), rng.uniform(0.05, 0.6)
        c = rng.uniform(1.0, 10.0, 3)
        xi, eta, phi = rng.normal(0.0, 1e-3, 3)
        L = flexibilities(a, b, G, *c)
        want = reduced_creepages(a, b, 1.5 * N / (np.pi * a * b), mu, *L, xi, eta, phi)
        got = hertz_weighted_creepages(a, b, N, mu, G, *c, xi, eta, phi)
        np.testing.assert_allclose(got, [want[0], want[1], want[2] * np.sqrt(a / b)],
                                   rtol=1e-13)
        got = hertz_reduced_creepages(a, b, N, mu, G, *c, xi, eta, phi)
        np.testing.assert_allclose(got, want, rtol=1e-13)
