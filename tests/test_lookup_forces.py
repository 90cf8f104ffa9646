"""Table.forces: multi-Hertzian load sharing, the single-contact Hertz result, Kalker's linear
limit through the similarity scaling, the left/right mirror and the track-frame resultant."""

from __future__ import annotations

import numpy as np
import pytest

from lookup import OutsideTableError, open_table
from tablegen.mechanics.hertz import hertz, hertz_constants
from tests.test_lookup_table import (
    BASE,
    CREEP_K,
    CS,
    NSLOT,
    ROLL,
    TY,
    TY_FLANGE,
    YAW,
    G,
    pose_field,
    random_poses,
    write_synthetic,
)

E, NU = 2.1e11, 0.28


def _hertz_field(which):
    """Slot fields from the exact Hertz constants of the table's own (A, B)."""

    def fn(s, T, R, Y):
        c = hertz_constants(pose_field("A", s, T, R, Y), pose_field("B", s, T, R, Y), E, NU)
        return getattr(c, which)

    return fn


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    over = {"a1": _hertz_field("a1"), "b1": _hertz_field("b1"), "k_hertz": _hertz_field("k"),
            "a_over_b": _hertz_field("a_over_b")}
    return open_table(write_synthetic(tmp_path_factory.mktemp("f") / "h.zarr",
                                      pose_override=over))


def test_single_contact_gives_the_hertz_result(table):
    """At a node with one contact the whole load goes to it and a, b, delta, p0 are Hertz's."""
    T, R, Y = np.meshgrid(TY[TY < 0], ROLL, YAW, indexing="ij")
    N = 9.0e4
    res = table.forces(T, R, Y, 0.0, 0.0, 0.0, mu=0.3, N=N)
    h = hertz(pose_field("A", 0, T, R, Y), pose_field("B", 0, T, R, Y), N, E, NU)
    np.testing.assert_allclose(res["N"][..., 0], N, rtol=1e-12)
    np.testing.assert_allclose(res["a"][..., 0], h.a, rtol=1e-9)
    np.testing.assert_allclose(res["b"][..., 0], h.b, rtol=1e-9)
    np.testing.assert_allclose(res["p0"][..., 0], h.p0, rtol=1e-9)
    np.testing.assert_allclose(res["approach"], h.delta, rtol=1e-9)
    assert not res["valid"][..., 1].any() and np.isnan(res["N"][..., 1]).all()


def test_load_sharing_conserves_the_total_and_obeys_hertz_per_contact(table):
    rng = np.random.default_rng(5)
    t, r, y = random_poses(rng, 300, 0.006, TY[-1])
    N = rng.uniform(1e3, 2e5, t.size)
    res = table.forces(t, r, y, 0.0, 0.0, 0.0, mu=0.3, N=N)
    geo = table.geometry(t, r, y)
    assert res["valid"].all()
    np.testing.assert_allclose(res["N"].sum(axis=-1), N, rtol=1e-12)
    np.testing.assert_allclose(res["N_total"], N, rtol=1e-12)
    pen = res["approach"][:, None] - geo["gap"]
    want = geo["k_hertz"] * np.clip(pen, 0, None) ** 1.5
    np.testing.assert_allclose(res["N"], want, rtol=1e-12, atol=1e-9)
    both = (res["N"] > 0).all(axis=1)
    assert both.any() and (~both).any()  # light loads stay on the tread alone
    alone = ~both
    np.testing.assert_allclose(res["approach"][alone],
                               (N[alone] / geo["k_hertz"][alone, 0]) ** (2 / 3), rtol=1e-12)


def test_share_load_closed_forms_and_residual():
    """share_load against its closed forms: equal gaps act as one contact of stiffness sum k;
    a candidate whose gap lies above the single-contact approach carries nothing; any set of
    gaps conserves the load to rounding."""
    from lookup.kernels import share_load

    k = np.array([6e10, 2.5e10, 8e10])
    on = np.array([True, True, True])
    N = 7.5e4
    gap = np.full(3, 3e-5)
    np.testing.assert_allclose(share_load(gap, k, on, N), 3e-5 + (N / k.sum()) ** (2 / 3),
                               rtol=1e-14)
    alone = (N / k[0]) ** (2 / 3)
    gap = np.array([0.0, 1.5 * alone, 2.0 * alone])
    np.testing.assert_allclose(share_load(gap, k, on, N), alone, rtol=1e-14)
    rng = np.random.default_rng(11)
    for _ in range(2000):
        gap = np.concatenate([[0.0], rng.uniform(0.0, 2e-4, 2)])
        load = rng.uniform(1e3, 2e5)
        d = share_load(gap, k, on, load)
        np.testing.assert_allclose((k * np.clip(d - gap, 0.0, None) ** 1.5).sum(), load,
                                   rtol=1e-14)


def test_given_approach_round_trips_with_given_load(table):
    rng = np.random.default_rng(6)
    t, r, y = random_poses(rng, 100)
    delta = rng.uniform(0.0, 2e-4, t.size)
    a = table.forces(t, r, y, 1e-3, -2e-3, 0.1, mu=0.25, approach=delta)
    b = table.forces(t, r, y, 1e-3, -2e-3, 0.1, mu=0.25, N=a["N_total"])
    np.testing.assert_allclose(b["approach"], delta, rtol=1e-10)
    for name in ("Fx", "Fy", "Mz", "N"):
        np.testing.assert_allclose(b[name], a[name], rtol=1e-9, atol=1e-9, err_msg=name)


def test_zero_load_gives_zero_forces(table):
    res = table.forces(0.008, 0.0, 0.0, 0.01, 0.01, 1.0, mu=0.3, N=0.0)
    for name in ("Fx", "Fy", "Mz", "N", "a", "p0"):
        np.testing.assert_array_equal(res[name], 0.0)


@pytest.mark.parametrize("which", ["xi", "eta"])
def test_kalker_linear_limit_through_the_similarity_scaling(table, which):
    """The synthetic creep table's slope is FASTSIM's no-slip -(4/pi) u, so at tiny creepage
    forces() must give Kalker's Fx = -G a b c11 xi, Fy = -G a b c22 eta (checks a, b, p0, the
    flexibilities and mu N scaling together; independent of mu)."""
    rng = np.random.default_rng(7)
    t, r, y = random_poses(rng, 50, TY[0], -0.001)
    creep = 1e-9  # reduced creepage ~1e-6: s = 1 - (c/(M+c))^(1/p) is linear in M to 1e-6
    # the slope at s = 0 is the one-sided quadratic (4 f1 - f2 - 3 f0)/(2 h) of the int16 nodes
    # (Catmull-Rom with the ghost node): each rounded by creep_resolution, so off by at most
    # 8 r/(2 h) of the synthetic slope CREEP_K
    h = CS[1] - CS[0]
    rtol = 4.0 * table.creep_resolution[:2].max() / (h * CREEP_K) + 1e-6
    kw = {"xi": 0.0, "eta": 0.0, "phi": 0.0, which: creep}
    for mu in (0.1, 0.4):
        res = table.forces(t, r, y, mu=mu, N=7e4, **kw)
        a, b = res["a"][:, 0], res["b"][:, 0]
        c = table.kalker(a / b)  # the forces' c_ij: kalker/ at the contact's a/b
        if which == "xi":
            got, want = res["Fx"][:, 0], -G * a * b * c["c11"] * creep
        else:
            got, want = res["Fy"][:, 0], -G * a * b * c["c22"] * creep
        np.testing.assert_allclose(got, want, rtol=rtol)


def test_right_wheel_is_the_mirror_of_the_left(table):
    rng = np.random.default_rng(8)
    t, r, y = random_poses(rng, 80)
    xi, eta, phi = 2e-3, -1.5e-3, 0.4
    R = table.forces(t, r, y, xi, eta, phi, mu=0.3, N=6e4, side="right")
    L = table.forces(-t, -r, -y, xi, -eta, -phi, mu=0.3, N=6e4)
    for name, sign in (("Fx", 1), ("Fy", -1), ("Mz", -1), ("N", 1), ("a", 1), ("gamma", 1),
                       ("y_contact", -1), ("Fx_track", 1), ("Fy_track", -1), ("Fz_track", 1)):
        np.testing.assert_allclose(R[name], sign * L[name], rtol=1e-13, atol=1e-12,
                                   err_msg=name)


def test_frictionless_flange_pushes_the_left_wheel_right(table):
    """mu = 0: only normal forces; the resultant is N (-sin g, cos g) per contact (left) and
    N (+sin g, cos g) (right): a flange contact pushes the wheel towards the track centre."""
    res = table.forces(0.009, 0.0, 0.0, 1e-3, 1e-3, 0.5, mu=0.0, N=1e5)
    assert res["N"][1] > 0 and res["gamma"][1] > 1.0
    np.testing.assert_array_equal(res["Fx"], 0.0)
    want_y = -(res["N"] * np.sin(res["gamma"])).sum()
    want_z = (res["N"] * np.cos(res["gamma"])).sum()
    assert res["Fy_track"] == pytest.approx(want_y, rel=1e-13) and want_y < -0.3e5
    assert res["Fz_track"] == pytest.approx(want_z, rel=1e-13)
    right = table.forces(-0.009, 0.0, 0.0, 1e-3, 1e-3, 0.5, mu=0.0, N=1e5, side="right")
    assert right["Fy_track"] == pytest.approx(-want_y, rel=1e-13)


def test_forces_outside_policies(table):
    args = (0.0, 0.0, 0.0, 0.3)  # xi, eta, phi, mu
    with pytest.raises(OutsideTableError, match="roll"):
        table.forces(0.0, 0.01, 0.0, *args, N=5e4)
    with pytest.raises(OutsideTableError, match="right wheel"):
        table.forces(0.0, 0.0, 0.02, *args, N=5e4, side="right")
    c = table.forces([0.0, 0.0], [0.01, ROLL[-1]], 0.0, *args, N=5e4, outside="clamp")
    np.testing.assert_array_equal(c["outside"], [True, False])
    np.testing.assert_array_equal(c["Fy_track"][0], c["Fy_track"][1])
    n = table.forces([0.0, 0.0], [0.01, 0.0], 0.0, *args, N=5e4, outside="nan")
    assert np.isnan(n["Fy_track"][0]) and np.isfinite(n["Fy_track"][1])
    with pytest.raises(ValueError, match="exactly one of N"):
        table.forces(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3)
    with pytest.raises(ValueError, match="mu must be >= 0"):
        table.forces(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -0.3, N=1.0)


def test_creep_table_ellipse_range_is_flagged(tmp_path):
    """A contact whose a/b lies beyond the creep table is refused, clamped with a flag, or NaN."""
    slender = {"a1": lambda s, T, R, Y: pose_field("b1", s, T, R, Y) * (6.0 if s else 1.0)}
    table = open_table(write_synthetic(tmp_path / "s.zarr", pose_override=slender))
    pose = (0.009, 0.0, 0.0, 1e-3, 0.0, 0.0, 0.3)
    with pytest.raises(OutsideTableError, match="a/b = 6"):
        table.forces(*pose, N=1e5)
    c = table.forces(*pose, N=1e5, outside="clamp")
    np.testing.assert_array_equal(c["creep_outside"], [False, True])
    assert np.isfinite(c["Fx"]).all()
    n = table.forces(*pose, N=1e5, outside="nan")
    assert np.isnan(n["Fx"][1]) and np.isfinite(n["Fx"][0]) and np.isnan(n["Fx_track"])
    assert NSLOT == 2 and TY_FLANGE < 0.009 and BASE["a1"][0][1] > 0
