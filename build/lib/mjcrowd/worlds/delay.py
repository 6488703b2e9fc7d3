"""Actuation delay (sim-to-real ladder, +delay): a new next point reaches the
tracking layer late, and the old command runs meanwhile.

``EnvConfig.actuation_delay`` = k tracking ticks (10 ms each at 100 Hz,
0 <= k < ticks per control step). The policy's next point of control step n
is handed to the tracking layer at tick k of that step instead of tick 0;
until then the tracking layer keeps running the command of step n - 1 where
it left off. Every command is therefore applied exactly as without delay,
only k ticks later:

- a command's line (trajectory mode) starts where the robot is when the
  command arrives, and its reference slides to the point over one full
  control step (dt), so it reaches the point k ticks into the next step;
- ticks 1..k of step n run the last k ticks of step n - 1's line
  (references at fractions (ticks - k + j) / ticks of it, same target and
  feedforward speed);
- before the first command of an episode arrives the base holds still
  (wheel speed targets 0; the unicycle's twist stays 0) and the tracking
  layer is not run, so its state is untouched.

On the ideal unicycle this is an exact time shift: with delay k the robot's
per-tick trajectory is the undelayed one k ticks later, bit for bit
(tests/test_delay.py). In MuJoCo the physics also runs during the first k
ticks (the humans move, the base settles), so it is a shift of the applied
command, not of the whole state. k = 0 runs the same floating-point
operations as a world without the factor (bit-identical episodes).

Assumed rung value: ``mjcrowd.config.DEFAULT_ACTUATION_DELAY`` (30 ms).
"""

from __future__ import annotations

import numpy as np


def actuation_delay_ticks(delay: float, tick_dt: float, control_ticks: int) -> int:
    """The delay (s) in whole tracking ticks of ``tick_dt`` s; 0 <= k < control_ticks."""
    value = float(delay) / tick_dt
    ticks = round(value)
    if ticks < 0 or abs(value - ticks) > 1e-9 * max(1.0, value):
        raise ValueError(f"actuation_delay must be a whole number of {tick_dt:g} s tracking ticks, got {delay!r}")
    if ticks >= control_ticks:
        raise ValueError(f"actuation_delay ({delay:g} s) must be shorter than one control step ({control_ticks} ticks)")
    return ticks


def tracked_points(control_ticks: int, delay_ticks: int, previous_target, target) -> np.ndarray:
    """The point tracked at each tick of a step, shape (ticks, 2): row j-1 is
    tick j. The first ``delay_ticks`` rows are the previous step's point (NaN
    before the episode's first point, when the base held still)."""
    rows = np.empty((control_ticks, 2))
    rows[:delay_ticks] = np.nan if previous_target is None else previous_target
    rows[delay_ticks:] = target
    return rows
