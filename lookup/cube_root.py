"""Cube root inlined into the kernels, without a libm call.

The forces pipeline takes two cube roots per pose (the closed-form approach of a sole contact,
and N^(1/3) for the semi-axes). A call to libm's ``cbrt`` from the large pipeline function makes
the caller save and restore its live vector registers around it (all of them are caller-saved);
inlined, the same arithmetic costs no call. The algorithm is the classic one of fdlibm/FreeBSD
``cbrt``: divide the exponent by three on the bit pattern (about 5 correct bits), a polynomial
step to about 23 bits, rounding to 32 bits, then one Newton step, which leaves an error below
0.67 ulp (tests/test_cube_root.py: within 1 ulp of numpy's over 620 decades, both signs and
the subnormals). Measured on forces_kernel, 200 000 random poses: 282 -> 263 and 288 -> 272 ns
per loaded contact.
"""

import numba

from lookup.intrinsics import bits_to_float, float_to_bits

_B1 = 715094163  # (1023 - 1023/3 - 0.03306235651) * 2**20: the exponent bias after dividing by 3
_B2 = 696219795  # the same for subnormals scaled by 2**54: (1023 - 1023/3 - 54/3 - 0.03306...)
_P0 = 1.87595182427177009643
_P1 = -1.88497979543377169875
_P2 = 1.621429720105354466140
_P3 = -0.758397934778766047437
_P4 = 0.145996192886612446982
_TINY = 2.2250738585072014e-308  # smallest normal float64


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
