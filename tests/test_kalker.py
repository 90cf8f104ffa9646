"""Kalker's creepage coefficients (tablegen.mechanics.kalker).

Table values: Kalker 1990, Table E.3, via tablegen/data/kalker_cij.csv (source in its header;
c11, c22, c23 as transcribed in CONTACT's m_hertz.f90, github.com/eve70a/CONTACT, Apache-2.0).
"""

import numpy as np
import pytest

from tablegen.mechanics.kalker import (
    AB_MAX,
    AB_MIN,
    NU_NODES,
    KalkerRangeError,
    creep_coefficients,
    kalker_table,
)

NAMES = ("c11", "c22", "c23", "c33")


@pytest.mark.parametrize("inu", range(3))
def test_table_nodes_are_reproduced(inu: int) -> None:
    ab, c = kalker_table()
    r = creep_coefficients(ab, NU_NODES[inu])
    for i, name in enumerate(NAMES):
        np.testing.assert_allclose(getattr(r, name), c[i, :, inu], rtol=1e-13)
    assert not r.outside.any()


def test_known_values_and_corrected_misprint() -> None:
    # Kalker's c11 at b/a = 0.4, nu = 1/2 is 6.57 (the chapter's Table 4.5 prints 5.57);
    # c23 at a/b = 0.8, nu = 1/4 is 1.25 (CONTACT's usetab_table.f90 has 1.15).
    assert creep_coefficients(2.5, 0.5).c11 == pytest.approx(6.57, rel=1e-12)
    assert creep_coefficients(0.8, 0.25).c23 == pytest.approx(1.25, rel=1e-12)
    # circle, nu = 1/4: 4.12, 3.67, 1.47, 1.19
    r = creep_coefficients(1.0, 0.25)
    np.testing.assert_allclose([r.c11, r.c22, r.c23, r.c33], [4.12, 3.67, 1.47, 1.19])


def test_nu_interpolation_is_quadratic_in_the_reciprocal() -> None:
    # 1/c at fixed a/b is a quadratic in nu: its third finite difference vanishes.
    nu = np.array([0.05, 0.15, 0.25, 0.35])
    for ab in (0.2, 1.0, 2.5):  # table nodes (between them pchip mixes the nodes)
        c = np.array([creep_coefficients(ab, v).c22 for v in nu])
        assert abs(np.diff(1.0 / c, 3)[0]) < 1e-14
    # the nu = 0 column has c11 = c22 (Kalker)
    ab = np.geomspace(AB_MIN, AB_MAX, 50)
    r = creep_coefficients(ab, 0.0)
    np.testing.assert_allclose(r.c11, r.c22, rtol=1e-13)


def test_monotone_in_ellipse_ratio_where_the_table_is() -> None:
    ab = np.geomspace(AB_MIN, AB_MAX, 400)
    r = creep_coefficients(ab, 0.28)
    # c22 and c23 increase with a/b, c33 decreases (Kalker's table is monotone in them)
    assert np.all(np.diff(r.c22) > 0)
    assert np.all(np.diff(r.c23) > 0)
    assert np.all(np.diff(r.c33) < 0)


@pytest.mark.parametrize("nu", [0.0, 0.28, 0.5])
def test_asymptotes_outside_the_table(nu: float) -> None:
    # a/b -> 0: c11 -> pi^2/(4(1-nu)), c22 -> pi^2/4, c33 (a/b) -> pi^2/(16(1-nu))
    r = creep_coefficients(np.array([1e-6]), nu)
    assert r.outside.all()
    assert r.c11[0] == pytest.approx(np.pi**2 / (4 * (1 - nu)), rel=1e-4)
    assert r.c22[0] == pytest.approx(np.pi**2 / 4, rel=1e-4)
    assert r.c33[0] * 1e-6 == pytest.approx(np.pi**2 / (16 * (1 - nu)), rel=1e-4)
    # continuity at both table ends
    for end, step in ((AB_MIN, -1e-9), (AB_MAX, 1e-9)):
        inside = creep_coefficients(end, nu)
        out = creep_coefficients(end * (1 + step), nu)
        assert bool(out.outside) and not bool(inside.outside)
        for name in NAMES:
            assert getattr(out, name) == pytest.approx(getattr(inside, name), rel=1e-6)


def test_slender_ellipse_b_over_a_asymptote() -> None:
    # b/a -> 0 (CONTACT linrol): c11 g -> 2 pi / (ln(16/g^2) - 2 nu) (leading order)
    g = 1e-5
    nu = 0.28
    r = creep_coefficients(1.0 / g, nu)
    al = np.log(16 / g**2)
    lead = 2 * np.pi / (al - 2 * nu) / g
    assert r.c11 == pytest.approx(lead * (1 + (3 - np.log(4)) / (al - 2 * nu)), rel=1e-4)
    # c33: no asymptote in the sources, clamped at a/b = 10
    assert r.c33 == pytest.approx(creep_coefficients(AB_MAX, nu).c33, rel=1e-14)


def test_policies() -> None:
    ab = np.array([0.01, 0.5, 50.0])
    clamp = creep_coefficients(ab, 0.28, outside="clamp")
    ends = creep_coefficients(np.array([AB_MIN, 0.5, AB_MAX]), 0.28)
    np.testing.assert_allclose(clamp.c23, ends.c23, rtol=1e-14)
    np.testing.assert_array_equal(clamp.outside, [True, False, True])
    with pytest.raises(KalkerRangeError, match="a/b = 0.01"):
        creep_coefficients(ab, 0.28, outside="raise")
    with pytest.raises(KalkerRangeError, match="nu = 0.6"):
        creep_coefficients(1.0, 0.6)
    with pytest.raises(KalkerRangeError, match="a/b must be finite"):
        creep_coefficients(np.nan, 0.28)


def test_broadcast_over_nu() -> None:
    ab = np.array([[0.3], [3.0]])
    nu = np.array([0.0, 0.25, 0.5])
    r = creep_coefficients(ab, nu)
    assert r.c11.shape == (2, 3)
    assert r.c11[1, 2] == pytest.approx(creep_coefficients(3.0, 0.5).c11, rel=1e-14)
