"""The fast unicycle ticks (issue 26) against today's ticks, bit for bit: the
reference is the code before the rewrite, op for op (tests/unicycle_reference.py).

Two levels: ``PointTracker.command`` call by call over random poses, twists,
targets and references (every branch: point and trajectory mode, forward and
reverse, the stop inside the goal tolerance, saturated integrals), and the
unicycle world's per-tick trace over random episodes of next points, for
both robots, with and without an actuation delay.
"""

from __future__ import annotations

import dataclasses
import math
import struct

import numpy as np
import pytest

from mjcrowd.config import DEFAULT_ACTUATION_DELAY, EnvConfig
from mjcrowd.robots.kobuki.drive import tracking_config as kobuki_tracking
from mjcrowd.robots.scout_mini.tracking import TRACKER_OPTIONS, PidGains, PointTracker, TrackingConfig
from mjcrowd.scenarios import Scenario
from mjcrowd.worlds import make_world
from unicycle_reference import ReferencePointTracker, ReferenceUnicycle

SCOUT = TrackingConfig()
# Integrals on and clamped small, so the anti-windup and the clamp both act.
WITH_INTEGRALS = dataclasses.replace(
    SCOUT,
    distance=PidGains(kp=4.0, ki=3.0, kd=0.1, integral_limit=0.05),
    heading=PidGains(kp=8.0, ki=5.0, kd=0.1, integral_limit=0.2),
)
CONFIGS = {
    "scout_mini": SCOUT,
    "kobuki": kobuki_tracking(),
    "no-reverse": dataclasses.replace(SCOUT, allow_reverse=False),
    "turn-in-place": dataclasses.replace(SCOUT, **TRACKER_OPTIONS["turn-in-place"]),
    "integrals": WITH_INTEGRALS,
    "kobuki-integrals": dataclasses.replace(kobuki_tracking(), distance=WITH_INTEGRALS.distance,
                                            heading=WITH_INTEGRALS.heading),
    # No integral term and a zero clamp: the one case where the update still runs (a -0.0 can appear).
    "zero-limits": dataclasses.replace(SCOUT, distance=PidGains(kp=4.0, kd=0.1, integral_limit=0.0),
                                       heading=PidGains(kp=8.0, kd=0.1, integral_limit=0.0)),
}


def _bits(*values: float) -> bytes:
    """The floats' IEEE bytes: unlike ==, tells -0.0 from 0.0."""
    return struct.pack(f"{len(values)}d", *values)


def _random_calls(rng: np.random.Generator, calls: int):
    """(pose, twist, target, reference, speed) tuples of Python floats: a
    robot wandering near a target that jumps now and then, so the calls see
    the point ahead, behind, abeam, within the heading radius and within the
    goal tolerance, in point mode (reference None) and trajectory mode."""
    target = rng.uniform(-2.0, 2.0, 2)
    for k in range(calls):
        if k % 40 == 0:
            target = rng.uniform(-2.0, 2.0, 2)
        scale = rng.choice([0.005, 0.05, 0.5, 2.0])  # within tolerance .. far
        pose = (*(target + rng.uniform(-scale, scale, 2)), rng.uniform(-4.0, 4.0))
        twist = tuple(rng.uniform(-2.5, 2.5, 2))
        if rng.random() < 0.5:
            reference, speed = None, 0.0
        else:
            reference = tuple(map(float, target + rng.uniform(-0.3, 0.3, 2)))
            speed = float(rng.uniform(0.0, 1.5))
        yield tuple(map(float, pose)), tuple(map(float, twist)), tuple(map(float, target)), reference, speed


@pytest.mark.parametrize("name", list(CONFIGS))
def test_point_tracker_commands_are_the_references_bit_for_bit(name):
    config = CONFIGS[name]
    fast, reference = PointTracker(config), ReferencePointTracker(config)
    rng = np.random.default_rng(sum(map(ord, name)))
    stops = reversing = 0
    for k, (pose, twist, target, ref, speed) in enumerate(_random_calls(rng, 4000)):
        if k % 500 == 0:  # restart from a carried-in twist now and then
            fast.reset(twist)
            reference.reset(twist)
        got = fast.command(pose, twist, target, ref, speed)
        want = reference.command(pose, twist, target, ref, speed)
        assert _bits(*got) == _bits(*want) and all(type(value) is float for value in got), (k, got, want)
        assert fast.direction == reference.direction and _bits(*fast.last_command) == _bits(*want)
        # The loop state too: a 1-ulp integral can hide under a large command for a while.
        assert _bits(fast._distance_integral, fast._heading_integral) == _bits(
            reference._distance_integral, reference._heading_integral), k
        stops += ref is None and math.dist(pose[:2], target) <= config.goal_tolerance
        reversing += reference.direction < 0
    # Not vacuous: the stop and both directions were exercised.
    assert stops > 50
    assert 500 < reversing < 3500 if config.allow_reverse else reversing == 0


def test_point_tracker_takes_numpy_inputs_as_before():
    """test_control.py hands it numpy arrays: the same numbers as the reference."""
    fast, reference = PointTracker(SCOUT), ReferencePointTracker(SCOUT)
    rng = np.random.default_rng(3)
    for _ in range(500):
        pose, twist, target = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2)
        ref = rng.uniform(-3, 3, 2)
        assert _bits(*fast.command(pose, twist, target)) == _bits(*reference.command(pose, twist, target))
        assert _bits(*fast.command(pose, twist, target, ref, 0.7)) == _bits(
            *reference.command(pose, twist, target, ref, 0.7))


def _next_points(rng: np.random.Generator, start: np.ndarray, steps: int) -> list[tuple[float, float]]:
    """A policy's next points: mostly the env's 0.25 m reach in a drifting
    direction, sometimes a long jump (the limits bind) or standing still."""
    points, here, angle = [], np.array(start, dtype=float), 0.0
    for _ in range(steps):
        angle += rng.normal(0.0, 0.8)
        kind = rng.random()
        reach = 0.0 if kind < 0.1 else (rng.uniform(0.5, 1.5) if kind < 0.25 else rng.uniform(0.0, 0.25))
        here = here + reach * np.array([math.cos(angle), math.sin(angle)])
        points.append((float(here[0]), float(here[1])))
    return points


@pytest.mark.parametrize("robot", ["scout_mini", "kobuki"])
@pytest.mark.parametrize("delay", [0.0, DEFAULT_ACTUATION_DELAY])
@pytest.mark.parametrize("feedforward", [True, False])
def test_unicycle_world_trajectories_are_the_references_bit_for_bit(robot, delay, feedforward):
    base = EnvConfig(n_humans=1, world="unicycle", robot_model=robot)
    config = dataclasses.replace(base, tracking=dataclasses.replace(base.tracking, feedforward=feedforward),
                                 actuation_delay=delay)
    world = make_world("unicycle", config)
    rng = np.random.default_rng(11 + 7 * (robot == "kobuki") + 3 * bool(delay) + feedforward)
    speeds = []
    for episode in range(4):
        start, heading = rng.uniform(-3.0, 3.0, 2), float(rng.uniform(-math.pi, math.pi))
        world.reset(Scenario.from_positions(tuple(start), (5.0, 5.0), [(8.0, 8.0)], robot_heading=heading))
        reference = ReferenceUnicycle(ReferencePointTracker(config.tracking), config.tracking, world.dt,
                                      world.control_ticks, world.delay_ticks, (*map(float, start), heading))
        for point in _next_points(rng, start, 60):
            world.step(np.array(point), np.zeros((1, 2)))
            want = np.array(reference.step(point))
            assert world.last_step_trace.tobytes() == want.tobytes()  # bit for bit, signed zeros too
            speeds.append(want[:, 3])
        state = world.state
        x, y, theta = reference._pose
        assert _bits(*state.robot_position, state.robot_heading) == _bits(x, y, theta)
    # Not vacuous: the base drove both ways.
    speeds = np.concatenate(speeds)
    assert speeds.max() > 0.2 and speeds.min() < -0.2
