"""Profiles: S1002 / 60E1 key dimensions, C1 joints, derivatives, smoothing, readers, bad input.

Third-party files used (copied verbatim into profiles/, licences there):
- MBench_S1002_v3.prw, MBench_UIC60_v3.prr: Manchester contact benchmark profiles, from
  github.com/eve70a/CONTACT examples/ (Apache-2.0).
- RUIC519A.dat, SUIC519A.dat: EN 15302 reference wheel A and rail A, transcribed in
  github.com/criogenox/B_ECC-Equivalent-Conicity-Calculation (MIT).
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.optimize import brentq

from tablegen import profiles as P
from tablegen.cli import main
from tablegen.profiles.io import ProfileFileError

MM = 1e-3
LIB = P.LIBRARY_DIR


@pytest.fixture(scope="module")
def s1002():
    return P.load("S1002")


@pytest.fixture(scope="module")
def uic60():
    return P.load("UIC60")


def _root(f, a, b):
    return brentq(lambda y: float(f(y)), a, b, xtol=1e-13)


# --------------------------------------------------------------------------- S1002 dimensions

def test_s1002_key_dimensions(s1002):
    assert s1002.kind == "wheel" and s1002.y_flange_back == pytest.approx(-0.070)
    assert abs(float(s1002.z(0.0))) < 1e-12                       # taping line: F(0) = 0
    y_tip = _root(s1002.slope, -0.060, -0.050)                    # flange tip: z' = 0
    assert y_tip == pytest.approx(-0.055, abs=1e-9)
    assert float(s1002.z(y_tip)) == pytest.approx(0.028, abs=1e-9)  # flange height Sh 28 mm
    y10 = _root(lambda y: s1002.z(y) - 0.010, -0.045, -0.036)       # flank 10 mm above tread
    assert y10 - (-0.070) == pytest.approx(0.0325, abs=1e-6)       # flange thickness Sd
    y26 = _root(lambda y: s1002.z(y) - 0.026, -0.054, -0.045)       # 2 mm below the tip
    assert y10 - y26 == pytest.approx(0.0108, abs=1e-5)            # qR 10.8 (10.794)
    assert math.degrees(math.atan(-float(s1002.slope(-0.039)))) == pytest.approx(70.0, abs=1e-6)
    assert float(s1002.slope(0.0)) == pytest.approx(-0.03358537058)  # tread slope at S = 0


def test_s1002_circular_sections_have_their_radius(s1002):
    # flange tip R12 (convex), flange root R13 (concave), flange back R20.5, section F R20
    for y, kappa in ((-0.055, -1 / 0.012), (-0.0365, 1 / 0.013), (-0.066, -1 / 0.0205),
                     (-0.045, -1 / 0.020)):
        assert float(s1002.curvature(y)) == pytest.approx(kappa, rel=1e-9)


# --------------------------------------------------------------------------- 60E1 dimensions

def test_uic60_key_dimensions(uic60):
    assert uic60.kind == "rail" and uic60.y_flange_back is None
    assert P.load("60e1").sha256 == uic60.sha256
    assert float(uic60.z(0.0)) == 0.0 and float(uic60.slope(0.0)) == 0.0
    y = np.linspace(uic60.y_min, uic60.y_max, 2001)
    np.testing.assert_allclose(uic60.z(y), uic60.z(-y), atol=1e-15)   # symmetric head
    assert uic60.z(y).max() == 0.0                                   # crown is the top
    # head width 72 mm at 14.3 mm below the crown, 71.963 mm at the gauge depth 14 mm
    w143 = 2 * _root(lambda t: uic60.z(t) + 0.0143, 0.030, uic60.y_max)
    w14 = 2 * _root(lambda t: uic60.z(t) + 0.014, 0.030, uic60.y_max)
    assert w143 == pytest.approx(0.0720, abs=2e-6)
    assert w14 == pytest.approx(2 * 0.0359813, abs=2e-7)
    assert float(uic60.z(uic60.y_min)) == pytest.approx(-0.030)    # 30 mm of gauge face
    assert float(uic60.slope(-0.0365)) == pytest.approx(20.0)      # 1:20 side face
    # radii of the crown, the R80 and the gauge corner
    for yy, r in ((0.005, 0.300), (-0.018, 0.080), (-0.030, 0.013)):
        assert float(uic60.curvature(yy)) == pytest.approx(-1 / r, rel=1e-9)


def test_uic60_matches_published_heights(uic60):
    # z at y from shared/reference/uic60_definition.json (computed there from EN 13674-1 radii)
    table = {5: -0.04167, 10: -0.16671, 15: -0.48018, 20: -1.11041, 25: -2.0653,
             30: -3.98447, 32: -5.55296, 34: -7.99556, 35: -9.91085, 36: -14.30374}
    for y_mm, z_mm in table.items():
        assert float(uic60.z(-y_mm * MM)) / MM == pytest.approx(z_mm, abs=1e-4)


# ------------------------------------------------------------------------- joints, derivatives

@pytest.mark.parametrize("name", ["S1002", "UIC60"])
def test_analytic_joints_are_c1(name):
    """Value and slope continuous at every joint. One-sided limits from y -+ e with a Taylor
    correction. S1002's rounded published coefficients leave jumps at D|C (S = -35: 1.2e-4 mm
    in z, 7.7e-6 in slope) and C|B (S = -26: 3.7e-5 mm, 3.2e-6): the tolerance says so."""
    p = P.load(name)
    e = 1e-9
    for b in p.breakpoints[1:-1]:
        z_l = p.z(b - e) + e * p.slope(b - e)
        z_r = p.z(b + e) - e * p.slope(b + e)
        s_l = p.slope(b - e) + e * p.d2z(b - e)
        s_r = p.slope(b + e) - e * p.d2z(b + e)
        rounded = name == "S1002" and min(abs(b + 0.035), abs(b + 0.026)) < 1e-9
        assert abs(z_r - z_l) < (2e-7 if rounded else 1e-10), (name, b)
        assert abs(s_r - s_l) < (1e-5 if rounded else 1e-7), (name, b)


@pytest.mark.parametrize("name", ["S1002", "UIC60"])
def test_derivatives_match_finite_differences(name):
    """Analytic slope, z'' and curvature vs 4th-order central differences of z, at points more
    than 2 steps from a joint and with |z'| < 5 (near a vertical tangent the difference
    quotient itself is inaccurate). Steps: 2 um for z', 30 um for z'' (S1002's section C loses
    4 digits to cancellation, so smaller steps amplify rounding)."""
    p = P.load(name)

    def fd(y, h, order):
        f = {k: p.z(y + k * h) for k in (-2, -1, 0, 1, 2)}
        if order == 1:
            return (f[-2] - 8 * f[-1] + 8 * f[1] - f[2]) / (12 * h)
        return (-f[-2] + 16 * f[-1] - 30 * f[0] + 16 * f[1] - f[2]) / (12 * h**2)

    h1, h2 = 2e-6, 3e-5
    y = np.linspace(p.y_min + 3 * h2, p.y_max - 3 * h2, 3001)
    y = y[np.min(np.abs(y[:, None] - p.breakpoints[None, :]), axis=1) > 2.5 * h2]
    y = y[np.abs(p.slope(y)) < 5.0]
    fd1, fd2 = fd(y, h1, 1), fd(y, h2, 2)
    np.testing.assert_allclose(p.slope(y), fd1, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(p.d2z(y), fd2, rtol=1e-4, atol=1e-3)
    np.testing.assert_allclose(p.curvature(y), fd2 / (1 + fd1**2) ** 1.5, rtol=1e-4, atol=1e-3)


def test_sample_contains_breakpoints_and_respects_spacing(s1002):
    y, z = s1002.sample(dy=5e-4)
    assert y[0] == s1002.y_min and y[-1] == s1002.y_max
    assert np.all(np.diff(y) > 0) and np.diff(y).max() <= 5e-4 + 1e-15
    inner = s1002.breakpoints[(s1002.breakpoints > s1002.y_min) & (s1002.breakpoints < s1002.y_max)]
    assert np.all(np.isin(inner, y))
    np.testing.assert_array_equal(z, s1002.z(y))


def test_profile_is_immutable_and_range_checked(s1002):
    with pytest.raises(dataclasses.FrozenInstanceError):
        s1002.y_min = 0.0
    with pytest.raises(ValueError):
        s1002.breakpoints[0] = 1.0
    with pytest.raises(P.ProfileRangeError, match=r"outside its valid range"):
        s1002.z([0.0, 0.061])
    with pytest.raises(P.ProfileRangeError, match="non-finite"):
        s1002.slope(np.nan)
    assert s1002.z(np.zeros((2, 3))).shape == (2, 3)


# ------------------------------------------------------------------ smoothing of point files

def _normal_dev(p, ref, y):
    """Distance between two profiles along the normal of ``ref`` (m)."""
    return np.abs(p.z(y) - ref.z(y)) / np.sqrt(1 + ref.slope(y) ** 2)


def _write(path: Path, y_mm, z_mm, sep=" ", header="# y z (mm)\n") -> Path:
    rows = (f"{a:.6f}{sep}{b:.6f}\n" for a, b in zip(y_mm, z_mm, strict=True))
    path.write_text(header + "".join(rows))
    return path


def test_spline_recovers_noisy_s1002(tmp_path, s1002):
    """S1002 sampled every 0.2 mm with 0.01 mm noise normal to the surface, smoothed with
    sigma = 0.01 mm. Measured: max normal deviation 0.026 mm, curvature error median 0.4 1/m,
    95th percentile 5.0 1/m 2 mm or more from the joints (R13 flange root: 77 1/m; R300: 3.3)."""
    rng = np.random.default_rng(7)
    y = np.arange(-69.8, 60.0, 0.2) * MM
    s = s1002.slope(y)
    n = rng.normal(0.0, 0.01 * MM, y.size) / np.sqrt(1 + s**2)
    prof = P.load(_write(tmp_path / "noisy.txt", (y - n * s) / MM, (s1002.z(y) + n) / MM),
                  kind="wheel", sigma=0.01)
    assert prof.fit_residual == pytest.approx(0.01 * MM, rel=0.2)
    yy = np.linspace(-0.0685, 0.0585, 4000)
    assert _normal_dev(prof, s1002, yy).max() < 0.03 * MM
    err = np.abs(prof.curvature(yy) - s1002.curvature(yy))
    far = np.min(np.abs(yy[:, None] - s1002.breakpoints[None, :]), axis=1) > 2 * MM
    assert np.median(err) < 1.0
    assert np.percentile(err[far], 95) < 7.0


def test_plain_text_separators_and_comments(tmp_path, s1002):
    y = np.arange(-60.0, 60.0, 0.5)
    z = s1002.z(y * MM) / MM
    a = P.load(_write(tmp_path / "a.txt", y, z, sep=" "), kind="wheel")
    b = P.load(_write(tmp_path / "b.csv", y, z, sep=", ", header="# comment\n\n"), kind="wheel")
    c = P.load(_write(tmp_path / "c.txt", y, z, sep="\t"), kind="wheel")
    yy = np.linspace(-0.059, 0.059, 101)
    np.testing.assert_array_equal(a.z(yy), b.z(yy))
    np.testing.assert_array_equal(a.z(yy), c.z(yy))
    # default sigma 0.005 mm on exact points every 0.5 mm: max normal deviation 0.03 mm, at
    # the flange-root curvature jumps
    assert _normal_dev(a, s1002, yy).max() < 0.05 * MM


# ---------------------------------------------------------- measured files vs analytic profiles

def test_manchester_wheel_matches_analytic_s1002(s1002):
    """MBench_S1002_v3.prw (stored y = -S, inversion = 1) vs the analytic S1002: measured
    max normal deviation 7e-4 mm (the file's 1e-5 mm rounding, the spline's 1e-4 mm sigma)."""
    mb = P.load("mbench_s1002", kind="wheel")
    assert mb.y_min == pytest.approx(-0.069612628, abs=1e-12) and mb.y_max == pytest.approx(0.060)
    yy = np.linspace(-0.069, 0.0599, 5000)
    assert _normal_dev(mb, s1002, yy).max() < 1e-3 * MM
    far = np.min(np.abs(yy[:, None] - s1002.breakpoints[None, :]), axis=1) > 1 * MM
    assert np.percentile(np.abs(mb.curvature(yy) - s1002.curvature(yy))[far], 95) < 1.0


@pytest.mark.parametrize("name, inclination, tol_mm",
                         [("MBench_UIC60", "1:40", 0.045), ("EN15302_RAIL_A", "1:20", 0.05)])
def test_measured_rails_match_analytic_60e1(name, inclination, tol_mm, uic60):
    """Pre-inclined rail files, uncanted on loading: normal deviation from the analytic 60E1
    over the head down to 25 mm below the crown (the EN 15302 file ends 12.4 mm below).
    Measured max 0.039 mm (MBench_UIC60, 1:40, z down in the file; 0.023 mm after a best-fit
    shift of 0.017 mm) and 0.043 mm (EN 15302 rail A, 1:20), both at the R80/R13 joint.
    The origin is the head centre found from the faces 10 mm below the crown: taking the
    highest point instead shifts EN 15302 rail A by 0.15 mm (flat R300 crown)."""
    r = P.load(name, kind="rail")
    y = np.linspace(max(r.y_min, uic60.y_min) + 1e-4, min(r.y_max, uic60.y_max) - 1e-4, 4000)
    y = y[uic60.z(y) > -0.025]
    assert _normal_dev(r, uic60, y).max() < tol_mm * MM
    y_s, z_s = r.sample(1e-5)
    assert z_s.max() == pytest.approx(0.0, abs=1e-10)          # z = 0 at the crown
    assert abs(y_s[np.argmax(z_s)]) < 0.5 * MM                 # crown near the centre line


def test_en15302_wheel_a_is_close_to_s1002(s1002):
    """EN 15302 wheel A (file z = -F) is close to, not equal to, S1002 (README: up to 0.5 mm)."""
    a = P.load("EN15302_A")
    yy = np.linspace(-0.065, 0.055, 2000)
    assert np.abs(a.z(yy) - s1002.z(yy)).max() < 0.6 * MM
    assert float(a.z(-0.055)) == pytest.approx(0.028, abs=0.01 * MM)   # same flange height


# ----------------------------------------------------------------------- SIMPACK header keys

def _mbench_variant(tmp_path: Path, edit) -> Path:
    text = (LIB / "MBench_S1002_v3.prw").read_text()
    out = tmp_path / "variant.prw"
    out.write_text(edit(text))
    return out


def _set_key(text: str, key: str, value: str) -> str:
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.strip().startswith(key + " ") or line.strip().startswith(key + "="):
            lines[i] = f"    {key} = {value}"
    return "\n".join(lines) + "\n"


def _map_points(text: str, f) -> str:
    head, rest = text.split("point.begin", 1)
    pts, tail = rest.split("point.end", 1)
    rows = []
    for line in pts.splitlines():
        if line.strip() and not line.strip().startswith("!"):
            y, z = (float(v) for v in line.split()[:2])
            rows.append("{:.9E}\t{:.9E}".format(*f(y, z)))
    return head + "point.begin\n" + "\n".join(rows) + "\n    point.end" + tail


def test_simpack_mirror_shift_units_bounds(tmp_path):
    ref = P.load("MBench_S1002")
    yy = np.linspace(-0.069, 0.059, 301)
    unmirrored = _mbench_variant(tmp_path, lambda t: _map_points(
        _set_key(t, "mirror.y", "0"), lambda y, z: (-y, z)))
    np.testing.assert_allclose(P.load(unmirrored, sigma=1e-4).z(yy), ref.z(yy), atol=1e-12)
    metres = _mbench_variant(tmp_path, lambda t: _map_points(
        _set_key(t, "units.len.f", "1.0"), lambda y, z: (y * MM, z * MM)))
    np.testing.assert_allclose(P.load(metres, sigma=1e-4).z(yy), ref.z(yy), atol=1e-10)
    shifted = _mbench_variant(tmp_path, lambda t: _map_points(
        _set_key(_set_key(t, "shift.y", "-5.0"), "shift.z", "2.0"),
        lambda y, z: (y + 5.0, z - 2.0)))
    np.testing.assert_allclose(P.load(shifted, sigma=1e-4).z(yy), ref.z(yy), atol=1e-10)
    bounded = _mbench_variant(tmp_path, lambda t: _set_key(_set_key(
        t, "bound.y.min", "-40.0"), "bound.y.max", "50.0"))
    b = P.load(bounded, sigma=1e-4)
    assert b.y_min >= -0.050 and b.y_max <= 0.040     # bounds in file y (= -S)


def test_simpack_unsupported_key_is_refused(tmp_path):
    rotated = _mbench_variant(tmp_path, lambda t: _set_key(t, "rotate", "0.01"))
    with pytest.raises(ProfileFileError, match=r"variant\.prw, line \d+: rotate = 0.01"):
        P.load(rotated)
    flag = _mbench_variant(tmp_path, lambda t: _set_key(t, "mirror.y", "2"))
    with pytest.raises(ProfileFileError, match="mirror.y must be 0 or 1"):
        P.load(flag)
    no_points = _mbench_variant(tmp_path, lambda t: t.replace("point.begin", "! gone"))
    with pytest.raises(ProfileFileError, match="no point.begin"):
        P.load(no_points)


# ------------------------------------------------------------------------------- bad input

def test_unknown_name_lists_library():
    with pytest.raises(P.UnknownProfileError, match=r"S1002.*UIC60 \(alias 60E1\)"):
        P.load("S1003")
    assert {"S1002", "UIC60", "MBench_S1002", "MBench_UIC60", "EN15302_A", "EN15302_B",
            "EN15302_H", "EN15302_RAIL_A"} <= set(P.available())


@pytest.mark.parametrize("body, message", [
    ("1 2\n3 x\n", r"line 2: not a number"),
    ("1 2\n3 4 5 6\n", r"line 2: expected 'y z'"),
    ("1 2\n3 nan\n", r"line 2: non-finite"),
    ("1 2\ninf 4\n", r"line 2: non-finite"),
])
def test_malformed_file_names_file_and_line(tmp_path, body, message):
    f = tmp_path / "bad.txt"
    f.write_text(body)
    with pytest.raises(ProfileFileError, match=r"bad\.txt, " + message):
        P.load(f, kind="wheel")


def test_too_few_points(tmp_path, s1002):
    y = np.linspace(-50, 50, 5)
    with pytest.raises(ProfileFileError, match="5 points, at least"):
        P.load(_write(tmp_path / "few.txt", y, s1002.z(y * MM) / MM), kind="wheel")


def test_duplicated_and_non_monotonic_y(tmp_path, s1002):
    y = np.linspace(-60, 50, 40)
    z = s1002.z(y * MM) / MM
    yd = y.copy()
    yd[20] = yd[19]
    with pytest.raises(ProfileFileError, match=r"line 22: duplicated y"):
        P.load(_write(tmp_path / "dup.txt", yd, z), kind="wheel")
    ys = y.copy()
    ys[[10, 11]] = ys[[11, 10]]
    with pytest.raises(ProfileFileError, match=r"not monotonic"):
        P.load(_write(tmp_path / "swap.txt", ys, z), kind="wheel")


def test_contour_folding_back_is_refused(tmp_path):
    # a rail head traced over the gauge corner and back under the head: y turns at -36 mm
    t = np.linspace(0.0, 1.5 * np.pi, 60)
    y, z = -36.0 * np.sin(t), -30.0 + 30.0 * np.cos(t / 3)
    with pytest.raises(ProfileFileError, match=r"folds back"):
        P.load(_write(tmp_path / "fold.txt", y, z), kind="rail")


def test_wheel_where_rail_expected(tmp_path, s1002):
    with pytest.raises(P.ProfileError, match="S1002 is a wheel profile, but a rail"):
        P.load("S1002", kind="rail")
    with pytest.raises(P.ProfileError, match="header says it is a wheel"):
        P.load(LIB / "MBench_S1002_v3.prw", kind="rail")
    y = np.arange(-69.0, 60.0, 0.5)
    f = _write(tmp_path / "wheel.txt", y, s1002.z(y * MM) / MM)
    with pytest.raises(P.ProfileError, match="expected a rail profile, but the points look "
                                             "like a wheel"):
        P.load(f, kind="rail")
    assert P.load(f).kind == "wheel"                         # inferred from the shape
    inverted = _write(tmp_path / "inv.txt", y, -s1002.z(y * MM) / MM)
    with pytest.raises(P.ProfileError, match="z inverted"):
        P.load(inverted, kind="wheel")


def test_cli_lists_the_library():
    out = CliRunner().invoke(main, ["profiles"])
    assert out.exit_code == 0, out.output
    for name in P.available():
        assert name in out.output
