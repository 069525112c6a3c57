"""Fast CSV formatting of float blocks: C printf's ``%.10g``, compiled.

``np.savetxt`` costs about 8 us per 33-column row here (a Python format call per value), more than the
physics step itself. :func:`format_block` writes the same text as ``"%.10g" % x`` for every finite
double (correctly rounded: the decimal scaling is exact for magnitudes 1e-13..1e32, where the rounding
decision uses the exact product; outside that range the last digit may differ in rare ties), ``nan``,
``inf`` and ``-inf`` as printf does, and ``0`` for both zeros (no ``-0`` in our files).
"""

from __future__ import annotations

import math

import numpy as np

from bulletrov._jit import ahead, kernel

DIGITS = 10  #: significant digits
_MAX_CHARS = 24  #: longest text of one value plus its separator ("-1.234567891e-100,")
_POW10 = np.array([10.0 ** i for i in range(23)])  # exact doubles


@kernel
def _two_product(a: float, b: float) -> tuple:
    """(p, e) with p = fl(a b) and a b = p + e exactly (Dekker; no FMA needed)."""
    p = a * b
    split = 134217729.0  # 2^27 + 1
    t = split * a
    ah = t - (t - a)
    al = a - ah
    t = split * b
    bh = t - (t - b)
    bl = b - bh
    e = ((ah * bh - p) + ah * bl + al * bh) + al * bl
    return p, e


@kernel
def _scaled_integer(a: float, k: int, c: float) -> float:
    """round-half-even(a * 10^k) as a float; ``c`` is 10^|k| (exact for |k| <= 22, where the rounding
    decision uses the exact product)."""
    if 0 <= k <= 22:
        p, err = _two_product(a, c)
    elif -22 <= k < 0:
        p = a / c
        hi, lo = _two_product(p, c)  # p c = hi + lo exactly; a - p c is the exact remainder
        err = ((a - hi) - lo) / c
    else:  # beyond the exact powers: scale in steps that cannot overflow (the last digit may be off)
        p = a
        while k > 200:
            p *= 1e200
            k -= 200
        while k < -200:
            p /= 1e200
            k += 200
        p = p * math.pow(10.0, float(k))  # the C library's pow both ways (numba squares for an int power)
        err = 0.0
    f = math.floor(p)
    frac = p - f  # exact for p < 2^52
    if frac > 0.5 or (frac == 0.5 and err > 0.0):
        return f + 1.0
    if frac < 0.5 or (frac == 0.5 and err < 0.0):
        return f
    return f + 1.0 if (f % 2.0) == 1.0 else f  # an exact tie: round half to even


@kernel
def _format_block(block: np.ndarray, buf: np.ndarray, pow10: np.ndarray) -> int:
    """``%.10g`` of every value, comma-separated, a newline after each row; returns the bytes written."""
    pos = 0
    rows, cols = block.shape
    digits = np.empty(20, dtype=np.uint64)  # scratch
    ten = np.uint64(10)
    for i in range(rows):
        for j in range(cols):
            x = block[i, j]
            if x != x:
                buf[pos] = 110  # nan
                buf[pos + 1] = 97
                buf[pos + 2] = 110
                pos += 3
            elif x == 0.0:
                buf[pos] = 48
                pos += 1
            else:
                if x < 0.0:
                    buf[pos] = 45  # -
                    pos += 1
                    x = -x
                if x == math.inf:
                    buf[pos] = 105  # inf
                    buf[pos + 1] = 110
                    buf[pos + 2] = 102
                    pos += 3
                else:
                    e10 = int(math.floor(math.log10(x)))
                    k = DIGITS - 1 - e10
                    m = _scaled_integer(x, k, pow10[min(abs(k), 22)])
                    if m >= 1e10:  # log10 was an underestimate, or rounding carried into a new digit
                        e10 += 1
                        k -= 1
                        m = _scaled_integer(x, k, pow10[min(abs(k), 22)])
                        if m >= 1e10:
                            m = 1e9
                    elif m < 1e9:
                        e10 -= 1
                        k += 1
                        m = _scaled_integer(x, k, pow10[min(abs(k), 22)])
                    mant = np.uint64(m)
                    for d in range(DIGITS - 1, -1, -1):
                        digits[d] = mant % ten
                        mant //= ten
                    last = DIGITS - 1  # the last significant (non-zero) digit
                    while last > 0 and digits[last] == 0:
                        last -= 1
                    if -4 <= e10 < DIGITS:  # fixed notation
                        if e10 >= 0:
                            for d in range(e10 + 1):
                                buf[pos] = 48 + digits[d]
                                pos += 1
                            if last > e10:
                                buf[pos] = 46  # .
                                pos += 1
                                for d in range(e10 + 1, last + 1):
                                    buf[pos] = 48 + digits[d]
                                    pos += 1
                        else:
                            buf[pos] = 48
                            buf[pos + 1] = 46
                            pos += 2
                            for _ in range(-e10 - 1):
                                buf[pos] = 48
                                pos += 1
                            for d in range(last + 1):
                                buf[pos] = 48 + digits[d]
                                pos += 1
                    else:  # scientific notation, at least two exponent digits
                        buf[pos] = 48 + digits[0]
                        pos += 1
                        if last > 0:
                            buf[pos] = 46
                            pos += 1
                            for d in range(1, last + 1):
                                buf[pos] = 48 + digits[d]
                                pos += 1
                        buf[pos] = 101  # e
                        buf[pos + 1] = 43 if e10 >= 0 else 45
                        pos += 2
                        ex = abs(e10)
                        if ex >= 100:
                            buf[pos] = 48 + ex // 100
                            pos += 1
                        buf[pos] = 48 + (ex // 10) % 10
                        buf[pos + 1] = 48 + ex % 10
                        pos += 2
            buf[pos] = 44 if j < cols - 1 else 10  # , or newline
            pos += 1
    return pos


ahead(_format_block, np.zeros((1, 1)), np.zeros(1, dtype=np.uint8), _POW10)  # whoever imports this writes CSV


def format_block(block: np.ndarray) -> bytes:
    """CSV lines (``%.10g``, comma-separated, one per row) of a 2-D float block."""
    block = np.ascontiguousarray(block, dtype=np.float64)
    if block.ndim != 2:
        raise ValueError("format_block expects a 2-D array")
    buf = np.empty(block.size * _MAX_CHARS + 1, dtype=np.uint8)
    n = _format_block(block, buf, _POW10)
    return buf[:n].tobytes()
