"""lookup.inline_math: the kernels' inlined cube root and sine/cosine against the exact values.

The reference is mpmath at 128 bits (the exact function value, far below float64's rounding),
never another libm: numpy's and Python's cbrt, sin and cos are the platform's, and glibc's
cbrt is itself up to about 3 ulp off (seen on the CI's kind of machine). The kernels need far
less than that (a relative 1e-12 would do: the tables interpolate to about 1e-3). Bounds held
here, measured on 200 000 random inputs each: cbrt 0.666 ulp (fdlibm's own bound is 0.667);
sin 1.03 and cos 1.40 ulp on [-pi/2, pi/2] (the kernels run without fdlibm's tail term, so a
result is at most one float step from the correctly rounded one, never more).
"""

import math

import mpmath
import numba
import numpy as np

from lookup.inline_math import cbrt, sincos

mpmath.mp.prec = 128


@numba.njit
def _cbrt_all(x):
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = cbrt(x[i])
    return out


@numba.njit
def _sincos_all(x):
    out = np.empty((x.size, 2))
    for i in range(x.size):
        out[i, 0], out[i, 1] = sincos(x[i])
    return out


def _ulp_errors(got: np.ndarray, x: np.ndarray, exact) -> np.ndarray:
    """|got - f(x)| in ulps of the correctly rounded f(x), f evaluated exactly by mpmath."""
    err = np.empty(x.size)
    for i, (g, xi) in enumerate(zip(got.tolist(), x.tolist(), strict=True)):
        want = exact(mpmath.mpf(xi))
        err[i] = float(abs(mpmath.mpf(g) - want)) / math.ulp(float(want))
    return err


def test_cube_root_is_within_two_thirds_of_an_ulp_of_the_exact_value_over_the_whole_range():
    rng = np.random.default_rng(0)
    x = np.concatenate([10.0 ** rng.uniform(-307, 308, 20_000),
                        -(10.0 ** rng.uniform(-307, 308, 1000)),
                        10.0 ** rng.uniform(-323, -308, 1000),  # subnormals
                        [1.0, 8.0, 27.0, 1e300, 5e-324, 1.16313568e+101, 5.66396472e-292]])
    ulp = _ulp_errors(_cbrt_all(x), x, lambda v: mpmath.sign(v) * mpmath.cbrt(abs(v)))
    assert ulp.max() <= 0.67  # fdlibm's bound for its s_cbrt.c
    assert np.mean(ulp <= 0.5) > 0.9  # correctly rounded almost everywhere
    np.testing.assert_array_equal(_cbrt_all(np.array([1.0, 8.0, 27.0, 64.0])), [1, 2, 3, 4])


def test_cube_root_passes_zero_infinity_and_nan_through():
    got = _cbrt_all(np.array([0.0, -0.0, np.inf, -np.inf, np.nan]))
    np.testing.assert_array_equal(got[:4], [0.0, -0.0, np.inf, -np.inf])
    assert np.signbit(got[1]) and np.isnan(got[4])


def test_sincos_is_within_one_and_a_half_ulp_of_the_exact_value_over_contact_angles():
    rng = np.random.default_rng(2)
    x = np.concatenate([rng.uniform(-np.pi / 2, np.pi / 2, 20_000),
                        rng.uniform(-1e-3, 1e-3, 1000), 10.0 ** rng.uniform(-300, -1, 1000),
                        [np.pi / 4, -np.pi / 4, np.pi / 2, -np.pi / 2, 1.5707963267]])
    got = _sincos_all(x)
    for i, f in enumerate((mpmath.sin, mpmath.cos)):
        ulp = _ulp_errors(got[:, i], x, f)
        assert ulp.max() <= 1.5, f.__name__
        assert np.mean(ulp <= 0.5) > 0.8, f.__name__  # mostly correctly rounded
    assert _sincos_all(np.array([0.0]))[0].tolist() == [0.0, 1.0]


def test_sincos_beyond_a_right_angle_is_the_platform_libm():
    # No contact angle exceeds pi/2; there sincos hands over to libm (math.sin / math.cos),
    # so the values are libm's own, whatever its accuracy.
    x = np.random.default_rng(3).uniform(np.pi / 2 + 1e-9, 10.0, 1000) * np.repeat([1, -1], 500)
    got = _sincos_all(x)
    np.testing.assert_array_equal(got[:, 0], [math.sin(v) for v in x])
    np.testing.assert_array_equal(got[:, 1], [math.cos(v) for v in x])
