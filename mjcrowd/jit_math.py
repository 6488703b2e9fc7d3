"""CPython's ``math.hypot`` of two floats, compiled (``mjcrowd.jit``).

numba's ``math.hypot`` calls the C library's ``hypot``, which rounds
differently from CPython's (about 0.6 % of random inputs differ in the last
bit on glibc 2.36). ``python_hypot`` is CPython 3.10/3.11's algorithm
(``vector_norm`` in Modules/mathmodule.c): scale by a power of two, square
each coordinate exactly through a Veltkamp split, add with compensation,
take the square root, then one differential correction. Every operation is
a single IEEE operation on doubles (no FMA: the kernels are compiled
without fastmath, so LLVM does not contract them), so the result does not
depend on the CPU.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from mjcrowd.jit import njit

_T27 = 134217729.0  # 2 ** 27 + 1, the Veltkamp splitter
_DBL_MIN = 2.2250738585072014e-308


@njit
def python_hypot(x: float, y: float) -> float:
    """``math.hypot(x, y)`` of CPython 3.10/3.11, bit for bit."""
    ax, ay = abs(x), abs(y)
    largest = 0.0
    if ax > largest:
        largest = ax
    if ay > largest:
        largest = ay
    if math.isinf(largest):
        return largest
    if math.isnan(ax) or math.isnan(ay):
        return math.nan
    if largest == 0.0:
        return largest
    max_e = math.frexp(largest)[1]
    csum, frac1, frac2, frac3 = 1.0, 0.0, 0.0, 0.0
    if max_e < -1023:  # a subnormal largest: divide by it instead of scaling
        for value in (ax, ay):
            value = value / largest
            value = value * value
            old = csum
            csum += value
            frac1 += (old - csum) + value
        return largest * math.sqrt(csum - 1.0 + frac1)
    scale = math.ldexp(1.0, -max_e)
    for value in (ax, ay):
        value = value * scale
        t = value * _T27
        hi = t - (t - value)
        lo = value - hi
        part = hi * hi
        old = csum
        csum += part
        frac1 += (old - csum) + part
        part = 2.0 * hi * lo
        old = csum
        csum += part
        frac2 += (old - csum) + part
        frac3 += lo * lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    t = h * _T27
    hi = t - (t - h)
    lo = h - hi
    part = -hi * hi
    old = csum
    csum += part
    frac1 += (old - csum) + part
    part = -2.0 * hi * lo
    old = csum
    csum += part
    frac2 += (old - csum) + part
    part = -lo * lo
    old = csum
    csum += part
    frac3 += (old - csum) + part
    part = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + part / (2.0 * h)) / scale


@njit
def hypot_many(pairs: np.ndarray) -> np.ndarray:
    """``python_hypot`` of each row of an (n, 2) array (for tests and the self-check)."""
    out = np.empty(pairs.shape[0])
    for i in range(pairs.shape[0]):
        out[i] = python_hypot(pairs[i, 0], pairs[i, 1])
    return out


@functools.cache
def self_check() -> bool:
    """The compiled ``python_hypot`` against ``math.hypot`` on a fixed set
    of inputs (scales from 1e-320 to 1e300, signed zeros, the robot's
    metres): True when every result is the same double."""
    rng = np.random.default_rng(26)
    values = [rng.uniform(-scale, scale, (200, 2)) for scale in (1e-320, 1e-300, 1e-8, 0.01, 1.0, 5.0, 1e300)]
    values.append(np.array([[0.0, 0.0], [-0.0, 0.0], [0.0, -3.0], [3.0, 4.0], [1e-310, 1e-300]]))
    pairs = np.concatenate(values)
    want = np.array([math.hypot(x, y) for x, y in pairs.tolist()])
    return hypot_many(pairs).tobytes() == want.tobytes()
