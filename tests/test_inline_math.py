"""lookup.inline_math: the kernels' inlined cube root and sine/cosine against numpy's (libm's)."""

import numba
import numpy as np

from lookup.inline_math import cbrt, sincos


@numba.njit
def _cbrt_all(x):
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = cbrt(x[i])
    return out


def test_cube_root_is_within_one_ulp_of_numpy_over_the_whole_range():
    rng = np.random.default_rng(0)
    x = np.concatenate([10.0 ** rng.uniform(-307, 308, 100_000),
                        -(10.0 ** rng.uniform(-307, 308, 1000)),
                        10.0 ** rng.uniform(-323, -308, 1000),  # subnormals
                        [1.0, 8.0, 27.0, 1e300, 5e-324]])
    got, want = _cbrt_all(x), np.cbrt(x)
    ulp = np.abs(got - want) / np.spacing(np.abs(want))
    assert ulp.max() <= 1.0
    assert np.mean(ulp == 0.0) > 0.9
    np.testing.assert_array_equal(_cbrt_all(np.array([1.0, 8.0, 27.0, 64.0])), [1, 2, 3, 4])


def test_cube_root_passes_zero_infinity_and_nan_through():
    got = _cbrt_all(np.array([0.0, -0.0, np.inf, -np.inf, np.nan]))
    np.testing.assert_array_equal(got[:4], [0.0, -0.0, np.inf, -np.inf])
    assert np.signbit(got[1]) and np.isnan(got[4])


@numba.njit
def _sincos_all(x):
    out = np.empty((x.size, 2))
    for i in range(x.size):
        out[i, 0], out[i, 1] = sincos(x[i])
    return out


def test_sincos_is_within_one_ulp_of_numpy_over_contact_angles():
    rng = np.random.default_rng(2)
    x = np.concatenate([rng.uniform(-np.pi / 2, np.pi / 2, 200_000),
                        rng.uniform(-1e-3, 1e-3, 1000), 10.0 ** rng.uniform(-300, -1, 1000),
                        [0.0, np.pi / 4, -np.pi / 4, np.pi / 2, -np.pi / 2, 1.5707963267],
                        rng.uniform(-10.0, 10.0, 1000)])  # beyond pi/2: libm's
    got = _sincos_all(x)
    for i, f in enumerate((np.sin, np.cos)):
        want = f(x)
        ulp = np.abs(got[:, i] - want) / np.spacing(np.abs(want))
        assert ulp.max() <= 1.0, f.__name__
    assert _sincos_all(np.array([0.0]))[0].tolist() == [0.0, 1.0]
