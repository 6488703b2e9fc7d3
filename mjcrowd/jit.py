"""Compiled tick loops (numba), and when the plain Python runs instead.

The unicycle world's 25 ``PointTracker`` ticks per control step are one
``numba.njit`` kernel (``mjcrowd.worlds.unicycle_kernels``). Its floats are
the Python's bit for bit: the same operations in the same order, the same
C library calls (``sin``, ``cos``, ``atan2``, ``pow`` through LLVM's
intrinsics resolve to the libm CPython calls), no ``fastmath`` (LLVM may
then neither reassociate nor contract a multiply and an add into an FMA,
whatever the CPU has), and CPython's own ``math.hypot`` algorithm
(``python_hypot``; libm's ``hypot`` differs from it in the last bit for
about 0.6 % of inputs). tests/test_unicycle_fast.py holds the kernels to
the Python ticks; docs/performance.md has the measurements.

The kernels run when ``enabled()``: numba importable, a CPython whose
``math.hypot`` is the algorithm copied in ``mjcrowd.jit_math`` (3.10 and
3.11; 3.12 changed it), ``MJCROWD_JIT`` not ``0``; and when the compiled
hypot agrees with ``math.hypot`` on a fixed set of inputs
(``mjcrowd.jit_math.self_check``). Otherwise the Python ticks run: the
same numbers, slower.

Kernels are compiled on first use and cached on disk (``cache=True``): in
the package's ``__pycache__`` where that is writable, else in numba's
user-wide cache folder (``NUMBA_CACHE_DIR`` sets it); a cache that cannot be
written only costs the compile again in the next process.
"""

from __future__ import annotations

import functools
import os
import sys

ENV_VAR = "MJCROWD_JIT"  # "0": always the Python ticks


def _numba():
    try:
        import numba
    except ImportError:  # numba is a dependency; a build without it runs the Python ticks
        return None
    return numba


def njit(function):
    """``numba.njit(cache=True)`` (no fastmath, no parallel) when numba is
    there; the plain function otherwise."""
    numba = _numba()
    if numba is None:
        return function
    options = dict(fastmath=False, parallel=False, error_model="python")
    try:
        return numba.njit(cache=True, **options)(function)
    except RuntimeError:  # no cache folder it can write ("no locator available"): compile in each process
        return numba.njit(cache=False, **options)(function)


@functools.cache
def enabled() -> bool:
    """Whether the compiled ticks may run: numba importable, CPython 3.10 or
    3.11, ``MJCROWD_JIT`` not ``0``. A world runs them when, in addition,
    ``mjcrowd.jit_math.self_check()`` passes."""
    if os.environ.get(ENV_VAR, "1") == "0" or _numba() is None:
        return False
    return sys.implementation.name == "cpython" and sys.version_info[:2] in ((3, 10), (3, 11))
