"""Rows of floats as CSV text, compiled: the ``%.9g`` format, many times faster than ``savetxt``.

:func:`format_rows` writes a block of rows into a byte buffer the way C's ``printf("%.9g")``
prints each value: 9 significant digits, fixed notation for decimal exponents -4 to 8 and
scientific (``1.5e-05``, ``2e+10``) otherwise, trailing zeros dropped; ``nan``, ``inf``,
``-inf``, ``0`` and ``-0`` as printf writes them. The 9 digits come from one scaling by an exact
power of ten and one rounding, so a value whose 10th digit is a 5 within a rounding error may
print one unit of the last digit away from printf's correctly rounded result; the value read
back is within 1e-8 (relative) of the value written either way.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

DIGITS = 9
#: Longest text of one value: sign, 9 digits, point, "0.000" of the smallest fixed values or
#: the exponent, plus the separator.
MAX_VALUE_BYTES = 24

_POWERS = np.array([10.0**k for k in range(23)])  # exact in float64
_TEN_FIRST = -330
_TEN_LAST = 309
_TEN = np.array([float(f"1e{k}") for k in range(_TEN_FIRST, _TEN_LAST)])  # correctly rounded
_LOW = 10**8
_HIGH = 10**9


@njit(cache=True, inline="always", error_model="numpy")
def _scale(a: float, k: int) -> float:
    """``a * 10**k`` with exact powers of ten (one rounding for |k| <= 22)."""
    while k > 22:
        a *= 1e22
        k -= 22
    while k < -22:
        a /= 1e22
        k += 22
    return a * _POWERS[k] if k >= 0 else a / _POWERS[-k]


@njit(cache=True, inline="always", error_model="numpy")
def _digits(buf: np.ndarray, pos: int, value: int, width: int) -> int:
    """``value`` as ``width`` decimal digits (zero-padded) at ``buf[pos:]``."""
    v = np.uint32(value)  # < 10**9: unsigned 32-bit division by a constant is a multiply
    ten = np.uint32(10)
    for i in range(width - 1, -1, -1):
        q = v // ten
        buf[pos + i] = np.uint8(48 + (v - q * ten))
        v = q
    return pos + width


@njit(cache=True, inline="always", error_model="numpy")
def _point_after(buf: np.ndarray, pos: int, digits: int, n: int, lead: int) -> int:
    """The ``n`` digits of ``digits`` with a decimal point after the first ``lead``: written
    one place to the right, then the leading ones moved back (no division by a variable)."""
    _digits(buf, pos + 1, digits, n)
    for i in range(lead):
        buf[pos + i] = buf[pos + 1 + i]
    buf[pos + lead] = 46  # .
    return pos + n + 1


@njit(cache=True, inline="always", error_model="numpy")
def format_value(x: float, buf: np.ndarray, pos: int) -> int:
    """Write ``x`` as ``%.9g`` text into ``buf`` from ``pos``; returns the position after it."""
    if x != x:
        buf[pos], buf[pos + 1], buf[pos + 2] = 110, 97, 110  # nan
        return pos + 3
    if x < 0.0 or (x == 0.0 and math.copysign(1.0, x) < 0.0):
        buf[pos] = 45  # -
        pos += 1
    a = abs(x)
    if a == 0.0:
        buf[pos] = 48
        return pos + 1
    if a == math.inf:
        buf[pos], buf[pos + 1], buf[pos + 2] = 105, 110, 102  # inf
        return pos + 3
    # The decimal exponent from the binary one (log10(2) = 0.30103), corrected by one
    # comparison with the power of ten.
    e = int(math.floor((math.frexp(a)[1] - 1) * 0.30102999566398120))
    if e + 1 < _TEN_LAST and a >= _TEN[e + 1 - _TEN_FIRST]:
        e += 1
    digits = int(_scale(a, DIGITS - 1 - e) + 0.5)
    if digits < _LOW:  # log10 overestimated the exponent
        e -= 1
        digits = int(_scale(a, DIGITS - 1 - e) + 0.5)
    if digits >= _HIGH:  # rounded up to the next power of ten (or log10 underestimated)
        e += 1
        digits = int(_scale(a, DIGITS - 1 - e) + 0.5)
        if digits >= _HIGH:
            digits = _LOW
    n = DIGITS  # significant digits left after dropping trailing zeros
    while n > 1 and digits % 10 == 0:
        digits //= 10
        n -= 1
    if -4 <= e < DIGITS:
        if e >= 0:
            if n <= e + 1:  # an integer: the digits, then zeros up to the point
                pos = _digits(buf, pos, digits, n)
                for _ in range(e + 1 - n):
                    buf[pos] = 48
                    pos += 1
                return pos
            return _point_after(buf, pos, digits, n, e + 1)
        buf[pos], buf[pos + 1] = 48, 46  # 0.
        pos += 2
        for _ in range(-e - 1):
            buf[pos] = 48
            pos += 1
        return _digits(buf, pos, digits, n)
    if n > 1:
        pos = _point_after(buf, pos, digits, n, 1)
    else:
        pos = _digits(buf, pos, digits, 1)
    buf[pos] = 101  # e
    buf[pos + 1] = 45 if e < 0 else 43
    exponent = abs(e)
    return _digits(buf, pos + 2, exponent, 3 if exponent >= 100 else 2)


@njit(cache=True, nogil=True, error_model="numpy")
def format_rows(rows: np.ndarray, buf: np.ndarray) -> int:
    """Write ``rows[n, c]`` as CSV lines (``,`` between values, ``\\n`` after each row) into
    ``buf`` (at least ``n * c * MAX_VALUE_BYTES`` bytes); returns the bytes written."""
    pos = 0
    for i in range(rows.shape[0]):
        for j in range(rows.shape[1]):
            if j:
                buf[pos] = 44
                pos += 1
            pos = format_value(rows[i, j], buf, pos)
        buf[pos] = 10
        pos += 1
    return pos


def rows_text(rows: np.ndarray) -> bytes:
    """``rows[n, c]`` (float64) as CSV text, one line per row."""
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    if rows.ndim != 2:
        raise ValueError(f"rows must be 2-D, got shape {rows.shape}")
    buf = np.empty(rows.shape[0] * rows.shape[1] * MAX_VALUE_BYTES + rows.shape[0], np.uint8)
    return buf[: format_rows(rows, buf)].tobytes()
