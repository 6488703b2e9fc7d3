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
the Python ticks; docs/performance.md has the measurements. The same
switch and rules gate the perception kernels (``mjcrowd.perception.kernels``:
the LiDAR's beam cull, detection and the tracker's bookkeeping; kind
"perception", checked by their own ``self_check``), and the protocol step's
two (the holonomic world's motion, ``mjcrowd.worlds.holonomic_kernels``, and
the env's human-overlap count, ``mjcrowd.env.overlap_kernel``; kinds
"holonomic" and "overlaps", each checked against its numpy twin when it loads).

The kernels may run when ``enabled()``: numba installed, a CPython whose
``math.hypot`` is the algorithm copied in ``mjcrowd.jit_math`` (3.10 and
3.11; 3.12 changed it), ``MJCROWD_JIT`` not ``0``; and a world loads them
when ``worth_compiling`` (``MJCROWD_JIT=1``: at once; by default once the
process has run ``WARM_STEPS`` steps of its kind, at the next episode's
start) and the compiled hypot agrees with ``math.hypot`` on a fixed set of
inputs (``mjcrowd.jit_math.self_check``). Otherwise the Python ticks run:
the same numbers, slower.

Kernels are compiled on first use and cached on disk (``cache=True``): in
the package's ``__pycache__`` where that is writable, else in numba's
user-wide cache folder (``NUMBA_CACHE_DIR`` sets it); a cache that cannot be
written only costs the compile again in the next process.
"""

from __future__ import annotations

import functools
import importlib.util
import os
import sys

ENV_VAR = "MJCROWD_JIT"  # "0": always the Python ticks; "1": the kernels from the first step; else auto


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


# A process pays ≈ 1 s to import numba and load the kernels from its cache
# (docs/performance.md); a step saves ≈ 0.09 ms on the unicycle rung and
# ≈ 0.35 ms on the MuJoCo rung. By default ("auto") a world switches to its
# kernels at an episode's start once the process has run this many steps of
# its kind with the Python ticks (about the break-even): a short run never
# pays the start-up, a long one loses at most as much again.
# Perception's kernels (mjcrowd.perception.kernels) save ≈ 1 ms a control
# step with a LiDAR: about 1 s of start-up after 1,000 such steps.
#
# Two smaller kernels count calls instead of steps (``loaded_after_warm_up``),
# at the same break-even: the social-force walls' terms
# (``mjcrowd.humans.wall_kernels``; ≈ 60 µs a call saved at 10 humans and a
# corridor's 2 walls, called once a kinematic step and at every tick in
# MuJoCo) and the robot's swept wall check (``mjcrowd.few_capsules``; ≈ 10 µs).
#
# The protocol step's two kernels count calls too: the holonomic world's
# motion (``mjcrowd.worlds.holonomic_kernels``; ≈ 13 µs a step saved) and
# the env's human-overlap count (≈ 3 µs a step, every world).
WARM_STEPS = {"unicycle": 12_000, "mujoco": 3_000, "perception": 1_000, "walls": 15_000, "swept": 100_000,
              "holonomic": 75_000, "overlaps": 300_000}
STEPS = {kind: 0 for kind in WARM_STEPS}  # Python-tick steps run in this process, by world kind


def mode() -> str:
    """``MJCROWD_JIT``: "0" never the kernels, "1" from the first step, else "auto" (``WARM_STEPS``)."""
    value = os.environ.get(ENV_VAR, "auto")
    return value if value in ("0", "1") else "auto"


@functools.cache
def _available() -> bool:
    if sys.implementation.name != "cpython" or sys.version_info[:2] not in ((3, 10), (3, 11)):
        return False
    return importlib.util.find_spec("numba") is not None  # without importing it


def enabled() -> bool:
    """Whether the compiled ticks may run: numba installed, CPython 3.10 or
    3.11, ``MJCROWD_JIT`` not ``0``. A world runs them when, in addition,
    ``worth_compiling`` says so and ``mjcrowd.jit_math.self_check()`` passes."""
    return mode() != "0" and _available()


def worth_compiling(kind: str) -> bool:
    """Whether a world of ``kind`` ("unicycle", "mujoco"; "perception": the env's sensing) should load its
    kernels now: ``MJCROWD_JIT=1``, or (auto) ``WARM_STEPS[kind]`` Python-tick
    steps of that kind already run in this process."""
    current = mode()
    return current == "1" or (current == "auto" and STEPS[kind] >= WARM_STEPS[kind])


_LOADED: dict = {}  # kind -> what ``loaded_after_warm_up`` loaded (None: it cannot run)


def loaded_after_warm_up(kind: str, load):
    """For a kernel whose plain-Python twin gives the same doubles: ``load()``'s
    result (loaded once per process; None where it cannot run) once
    ``enabled()`` and ``worth_compiling(kind)``; before that None, and this
    call is counted towards ``WARM_STEPS[kind]``."""
    if not enabled():
        return None
    if kind in _LOADED:
        return _LOADED[kind]
    if not worth_compiling(kind):
        STEPS[kind] += 1
        return None
    _LOADED[kind] = load()
    return _LOADED[kind]


def is_loaded(kind: str) -> bool:
    """Whether ``loaded_after_warm_up(kind, ...)`` has loaded a kernel that runs."""
    return _LOADED.get(kind) is not None
