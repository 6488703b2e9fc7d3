"""How a world feeds the tracking layer within one control step.

Every world that runs ``PointTracker`` (the unicycle world; the MuJoCo world
computes the same numbers inline) splits the 0.25 s step into control ticks
and, in trajectory mode, hands the tracker a reference that slides along the
straight line from the step's start to the next point. Keeping the scheme here
makes "same tracking layer" literal: the same ticks, references and speed.
"""

from __future__ import annotations

import math
from typing import Sequence


def ticks_per_step(dt: float, tracking) -> int:
    """Control ticks in a control step of ``dt`` seconds (must be whole);
    ``tracking`` is a robot's tracking config (its ``dt``: one tick)."""
    value = dt / tracking.dt
    count = round(value)
    if count < 1 or abs(value - count) > 1e-9 * max(1.0, value):
        raise ValueError(
            f"control step / control tick (dt * control_rate_hz) must be a whole number, got {value:g}"
        )
    return count


def line_references(
    start: Sequence[float], target: Sequence[float], ticks: int, dt: float, feedforward: bool
) -> tuple[list[tuple[float, float] | None], float]:
    """Per-tick references for ticks 1..ticks and the speed to feed forward.

    Tick k aims at where the reference is at its end: the fraction k / ticks
    of the way from ``start`` to ``target``, so the last tick aims at the
    point itself. Without feedforward (point mode) every reference is None and
    the speed 0: the tracker brakes to stop on the point.
    """
    if not feedforward:
        return [None] * ticks, 0.0
    x0, y0 = start
    step_x, step_y = target[0] - x0, target[1] - y0
    speed = math.hypot(step_x, step_y) / dt
    # Written as MujocoWorld.step writes it (fraction first), so the floats agree.
    references = []
    for tick in range(1, ticks + 1):
        fraction = tick / ticks
        references.append((x0 + fraction * step_x, y0 + fraction * step_y))
    return references, speed
