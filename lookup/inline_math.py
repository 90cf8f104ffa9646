"""Cube root and sine/cosine inlined into the kernels, without a libm call.

A call to libm from the large forces pipeline makes it save and restore its live vector
registers around the call (all of them are caller-saved); inlined, the same arithmetic costs no
call. The pipeline takes two cube roots per pose (the closed-form approach of a sole contact,
N^(1/3) for the semi-axes) and the sine and cosine of each contact angle (the track-frame
resultant). The algorithms are fdlibm's (FreeBSD ``s_cbrt.c``, ``k_sin.c``, ``k_cos.c``), from
their published constants:

* ``cbrt``: divide the exponent by three on the bit pattern (about 5 correct bits), a
  polynomial step to about 23 bits, rounding to 32 bits, then one Newton step (< 0.67 ulp);
* ``sincos``: the minimax polynomials of degree 13 (sine) and 14 (cosine) on [-pi/4, pi/4];
  for pi/4 < |x| <= pi/2 (flange contacts) the same at pi/2 - |x|, with pi/2 in two parts so
  that the reduction is exact to 1e-21; beyond pi/2 (no contact angle gets there) libm's.

tests/test_inline_math.py, against the exact values (mpmath): cbrt within 0.67 ulp over 620
decades, both signs and the subnormals; sin and cos within 1.5 ulp over [-pi/2, pi/2] (measured
1.03 and 1.40: the kernels drop fdlibm's tail term, so a result is at most one float step from
the correctly rounded value). The kernels need far less (the tables interpolate to ~1e-3).
Measured on forces_kernel, 200 000 random poses (interleaved A/B, two runs each): cbrt
282 -> 263 and 288 -> 272, sincos 256 -> 243 and 251 -> 241 ns per loaded contact.
"""

import math

import numba

from lookup._intrinsics import bits_to_float, float_to_bits

_B1 = 715094163  # (1023 - 1023/3 - 0.03306235651) * 2**20: the exponent bias after dividing by 3
_B2 = 696219795  # the same for subnormals scaled by 2**54: (1023 - 1023/3 - 54/3 - 0.03306...)
_P0 = 1.87595182427177009643
_P1 = -1.88497979543377169875
_P2 = 1.621429720105354466140
_P3 = -0.758397934778766047437
_P4 = 0.145996192886612446982
_TINY = 2.2250738585072014e-308  # smallest normal float64
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11
_PIO4 = 0.78539816339744830962
_PIO2_1 = 1.57079632673412561417e+00  # pi/2, its first 33 bits
_PIO2_1T = 6.07710050650619224932e-11  # pi/2 - _PIO2_1


@numba.njit(cache=True, inline="always")
def cbrt(x):
    """x^(1/3) (float64, any sign; 0, inf and NaN returned as they are), within 0.67 ulp."""
    if not (x != 0.0 and abs(x) < 1.8e308):  # 0, inf, NaN
        return x + x if x != x else x
    sign = -1.0 if x < 0.0 else 1.0
    ax = abs(x)
    if ax < _TINY:
        t = ax * 18014398509481984.0  # 2**54
        t = bits_to_float(((float_to_bits(t) >> 32) // 3 + _B2) << 32)
    else:
        t = bits_to_float(((float_to_bits(ax) >> 32) // 3 + _B1) << 32)
    r = (t * t) * (t / ax)
    t = t * ((_P0 + r * (_P1 + r * _P2)) + ((r * r) * r) * (_P3 + r * _P4))
    t = bits_to_float((float_to_bits(t) + 0x80000000) & -0x40000000)  # round to 32 bits
    s = t * t
    r = ax / s
    w = t + t
    r = (r - t) / (w + r)
    return sign * (t + t * r)


@numba.njit(cache=True, inline="always")
def _sin_kernel(x):
    """sin x for |x| <= pi/4 (fdlibm __kernel_sin with no tail)."""
    z = x * x
    r = _S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))
    return x + z * x * (_S1 + z * r)


@numba.njit(cache=True, inline="always")
def _cos_kernel(x):
    """cos x for |x| <= pi/4 (fdlibm __kernel_cos with no tail)."""
    z = x * x
    r = z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + z * r)


@numba.njit(cache=True, inline="always")
def sincos(x):
    """(sin x, cos x) of a float64 angle (rad), within 1.5 ulp for |x| <= pi/2."""
    ax = abs(x)
    if ax <= _PIO4:
        return _sin_kernel(x), _cos_kernel(x)
    if ax <= _PIO2_1:  # the reduction pi/2 - |x| is exact (Sterbenz), its tail added
        r = (_PIO2_1 - ax) + _PIO2_1T
        return math.copysign(_cos_kernel(r), x), _sin_kernel(r)
    return math.sin(x), math.cos(x)
