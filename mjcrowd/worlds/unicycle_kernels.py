"""The unicycle world's control step, compiled (``mjcrowd.jit``).

``drive_step`` is ``UnicycleWorld._drive`` over a whole control step in one
call: the carried segment of a delayed point, then the step's own line
(references as ``robots.reference.line_references`` computes them), each
tick ``PointTracker.command`` (``point_command``) and the exact arc.
``min_gaps`` is the world's robot–human gap over the ticks
(``geometry.closest_approach`` per tick and human, the minimum over the
ticks, minus the reach). Both are the Python's floats bit for bit
(tests/test_unicycle_fast.py).

Arrays, not arguments, carry the numbers (each argument of a compiled call
costs its type check): ``constants`` is the tracker's
(``tracker_constants``) followed by the world's (``W_*``), ``io`` holds
the tracker's state, the pose and twist, the target and the carried
segment (``IO_*``), and the kernel writes the trace rows in place.
"""

from __future__ import annotations

import math

import numpy as np

from mjcrowd.geometry_kernels import segment_distance
from mjcrowd.jit import njit
from mjcrowd.jit_math import python_hypot
from mjcrowd.robots.scout_mini.tracking_kernels import TRACKER_CONSTANTS, TRACKER_STATE, point_command

# The world's numbers after the tracker's in ``constants``.
W_TICKS, W_DELAY, W_DT, W_TICK_DT, W_FEEDFORWARD = range(TRACKER_CONSTANTS, TRACKER_CONSTANTS + 5)
CONSTANTS = TRACKER_CONSTANTS + 5
# ``io`` after the tracker's state: pose and twist (in: the step's start,
# out: its end), the step's target, and the carried segment (its target,
# the start of its line, its speed; out: this step's, to carry into the next).
IO_X, IO_Y, IO_THETA, IO_V, IO_OMEGA, IO_TARGET_X, IO_TARGET_Y, IO_CARRIED, IO_CARRIED_TARGET_X, \
    IO_CARRIED_TARGET_Y, IO_CARRIED_START_X, IO_CARRIED_START_Y, IO_CARRIED_SPEED = range(TRACKER_STATE,
                                                                                         TRACKER_STATE + 13)
IO = TRACKER_STATE + 13


@njit
def _segment(c, io, trace, x, y, theta, v, omega, target_x, target_y, start_x, start_y, speed, offset, first,
             last):
    """Ticks ``first`` to ``last`` on the line from ``start`` to ``target``
    whose tick 1 is step tick ``offset + 1``: rows into ``trace``."""
    ticks = int(c[W_TICKS])
    h = c[W_TICK_DT]
    has_reference = c[W_FEEDFORWARD] != 0.0
    step_x, step_y = target_x - start_x, target_y - start_y
    reference_x = reference_y = 0.0
    for tick in range(first, last + 1):
        if has_reference:
            fraction = (tick - offset) / ticks
            reference_x = start_x + fraction * step_x
            reference_y = start_y + fraction * step_y
        v, omega = point_command(c, io, x, y, theta, v, omega, target_x, target_y, has_reference, reference_x,
                                 reference_y, speed)
        half = 0.5 * omega * h
        chord = v * h * (math.sin(half) / half if half != 0.0 else 1.0)
        x += chord * math.cos(theta + half)
        y += chord * math.sin(theta + half)
        theta += omega * h
        trace[tick, 0] = x
        trace[tick, 1] = y
        trace[tick, 2] = theta
        trace[tick, 3] = v
        trace[tick, 4] = omega
    return x, y, theta, v, omega


@njit
def drive_step(c, io, trace):
    """One control step of ticks: reads the start and the segments from
    ``io``, writes ``trace`` (ticks + 1, 5) and the end pose, twist, tracker
    state and segment to carry into ``io``."""
    ticks = int(c[W_TICKS])
    delay = int(c[W_DELAY])
    x, y, theta, v, omega = io[IO_X], io[IO_Y], io[IO_THETA], io[IO_V], io[IO_OMEGA]
    trace[0, 0] = x
    trace[0, 1] = y
    trace[0, 2] = theta
    trace[0, 3] = v
    trace[0, 4] = omega
    if delay:
        if io[IO_CARRIED] != 0.0:  # the previous point's line, ticks 1..delay
            x, y, theta, v, omega = _segment(c, io, trace, x, y, theta, v, omega, io[IO_CARRIED_TARGET_X],
                                             io[IO_CARRIED_TARGET_Y], io[IO_CARRIED_START_X],
                                             io[IO_CARRIED_START_Y], io[IO_CARRIED_SPEED], delay - ticks, 1, delay)
        else:  # none yet: the base stands
            for tick in range(1, delay + 1):
                trace[tick] = trace[0]
    target_x, target_y = io[IO_TARGET_X], io[IO_TARGET_Y]
    start_x, start_y = x, y
    speed = 0.0
    if c[W_FEEDFORWARD] != 0.0:  # line_references' speed
        speed = python_hypot(target_x - start_x, target_y - start_y) / c[W_DT]
    x, y, theta, v, omega = _segment(c, io, trace, x, y, theta, v, omega, target_x, target_y, start_x, start_y,
                                     speed, delay, delay + 1, ticks)
    io[IO_X] = x
    io[IO_Y] = y
    io[IO_THETA] = theta
    io[IO_V] = v
    io[IO_OMEGA] = omega
    if delay:
        io[IO_CARRIED] = 1.0
        io[IO_CARRIED_TARGET_X] = target_x
        io[IO_CARRIED_TARGET_Y] = target_y
        io[IO_CARRIED_START_X] = start_x
        io[IO_CARRIED_START_Y] = start_y
        io[IO_CARRIED_SPEED] = speed


@njit
def min_gaps(trace, positions, step, fractions, reach):
    """Per human, the smallest gap over the step: ``closest_approach`` of
    the relative motion (human minus robot) tick to tick, its minimum over
    the ticks, minus ``reach`` (robot plus human radius). Humans at tick k:
    ``positions + fractions[k] * step``, as the world computes them."""
    ticks = trace.shape[0] - 1
    n = positions.shape[0]
    out = np.empty(n)
    for i in range(n):
        px, py = positions[i, 0], positions[i, 1]
        sx, sy = step[i, 0], step[i, 1]
        start_x = (px + fractions[0] * sx) - trace[0, 0]
        start_y = (py + fractions[0] * sy) - trace[0, 1]
        smallest = math.inf
        for k in range(1, ticks + 1):
            end_x = (px + fractions[k] * sx) - trace[k, 0]
            end_y = (py + fractions[k] * sy) - trace[k, 1]
            centre = segment_distance(start_x, start_y, end_x, end_y)
            if centre < smallest or centre != centre:  # a NaN, once there, stays
                smallest = centre
            start_x, start_y = end_x, end_y
        out[i] = smallest - reach[i]
    return out
