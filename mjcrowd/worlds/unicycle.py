"""The unicycle world: the robot's tracking layer on an ideal, no-slip base.

The rung between the holonomic and the MuJoCo world. The robot runs the same
outer tracking loop as in MuJoCo (the robot's ``RobotSpec.point_tracker``,
same gains and limits, same trajectory-mode references from ``robots.reference``) at
``TrackingConfig.control_rate_hz``, but its (v, ω) command is applied to an
ideal unicycle: no mass, no slip, no contacts; the commanded twist is the
twist. So it separates "the base must turn and accelerate" from "the base has
mass, slips and is pushed". The inner (v, ω) loop and the wheel mixing have
nothing to do here: with the measured twist equal to the command they are the
identity (with the default limits, 1 m/s and 2 rad/s, no wheel reaches its
speed limit, so the mixer never trades speed for turn rate).

Integration: exact arcs. The twist is held over each tick (zero-order hold),
so the pose after a tick is the arc of constant (v, ω): chord v·h·sinc(ω·h/2)
along the mid-tick heading. No integration error, no lateral drift, for two
extra trigonometric calls per tick (Euler would move along the tick's start
heading, a small sideways slip per tick that the ideal base does not have).

Humans move as in the holonomic world: constant velocity over the step, so
their end positions are bit-identical to it for the same velocities.

State as in the MuJoCo world: ``robot_velocity`` is the instantaneous
world-frame velocity at the end of the step, v·(cos θ, sin θ) (MuJoCo reads its
free joint's velocity), ``robot_heading`` the unicycle's heading in [-π, π).

Collisions: ``StepReport.min_gap[i]`` is the smallest robot–human disc gap over
the step, with the relative motion taken as straight between consecutive
ticks (every 10 ms; the chord of an arc is within v·ω·h²/8 ≈ 0.03 mm of it), so
a step driven straight at constant speed gives the holonomic world's
continuous check. ``contact`` is always False. ``obstacle_gap`` is the disc
swept along the same tick-to-tick chords against the scenario's obstacles.

``last_step_trace`` holds the per-tick poses and twists of the latest step.

Actuation delay (``EnvConfig.actuation_delay``, ``mjcrowd.worlds.delay``): the
step's next point reaches the tracker ``delay_ticks`` ticks into the step and
the previous point's line runs until then; on this ideal base the trajectory
is the undelayed one shifted by exactly that many ticks. ``last_step_targets``
gives the point tracked at each tick.
"""

from __future__ import annotations

import math

import numpy as np

from mjcrowd import jit
from mjcrowd.geometry import closest_approach, wrap_angle
from mjcrowd.robots.reference import line_references, ticks_per_step
from mjcrowd.robots.scout_mini.tracking import PointTracker
from mjcrowd.scenarios import Scenario
from mjcrowd.worlds.base import StepReport, World, WorldState
from mjcrowd.worlds.shape_gap import min_gaps, robot_shape
from mjcrowd.worlds.delay import actuation_delay_ticks, tracked_points


def _bounded(angle: float) -> float:
    """The angle in [-π, π); an angle already there is returned untouched
    (wrap_angle's arithmetic would round it)."""
    return angle if -math.pi <= angle < math.pi else wrap_angle(angle)


def _kernels_agree() -> bool:
    """The compiled maths checked against the interpreter's (imports numba)."""
    from mjcrowd import jit_math

    return jit_math.self_check()


class UnicycleWorld(World):
    """Unicycle world for an ``mjcrowd.config.EnvConfig``.

    Attributes: ``tracker`` (the ``PointTracker``), ``tick_dt`` (s, one control
    tick), ``control_ticks`` (ticks per control step).
    """

    def __init__(self, config) -> None:
        self.config = config
        self.dt = float(config.dt)
        tracking = config.tracking
        self.tick_dt = float(tracking.dt)
        self.control_ticks = ticks_per_step(self.dt, tracking)
        self.tracker = config.robot_spec.point_tracker(tracking)
        self._feedforward = tracking.feedforward
        self._robot_radius = float(config.robot_body_radius)
        self._human_radius = float(config.human.radius)
        # EnvConfig.footprint_shape: the robot's shape instead of its disc (mjcrowd.worlds.shape_gap).
        self._shape = robot_shape(config) if config.footprint_shape else None
        # Fraction of the step done after each tick; exactly 1.0 at the end
        # (shaped to scale the humans' (N, 2) step).
        self._fractions = (np.arange(self.control_ticks + 1) / self.control_ticks)[:, None, None]
        self._trace: np.ndarray | None = None
        self._state: WorldState | None = None
        # Ladder +delay: whole ticks, and the previous point's segment still to run.
        self.delay_ticks = actuation_delay_ticks(config.actuation_delay, self.tick_dt, self.control_ticks)
        self._carried: tuple | None = None
        self._target = self._previous_target = None
        # The compiled ticks (mjcrowd.jit): for the built-in PointTracker
        # only (a robot's own tracker class runs its own Python), loaded
        # here with MJCROWD_JIT=1, else at an episode's start once the
        # process has run enough steps (jit.worth_compiling).
        self._kernels = None
        self._compilable = type(self.tracker) is PointTracker and jit.enabled()
        if self._compilable and jit.worth_compiling("unicycle"):
            self._load_kernels()

    def _load_kernels(self) -> None:
        """Switch to the compiled ticks (imports numba, loads or compiles the kernels)."""
        self._compilable = False  # decided once
        if not _kernels_agree():
            return
        from mjcrowd.robots.scout_mini import tracking_kernels
        from mjcrowd.worlds import unicycle_kernels

        self._constants = np.concatenate([
            tracking_kernels.tracker_constants(self.tracker),
            [self.control_ticks, self.delay_ticks, self.dt, self.tick_dt, float(self._feedforward)]])
        self._io = np.zeros(unicycle_kernels.IO)
        self._fractions_flat = self._fractions.ravel().copy()
        self._kernels = unicycle_kernels

    def reset(self, scenario: Scenario) -> WorldState:
        n = scenario.n_humans
        self._obstacles = scenario.obstacle_map
        self._human_radii = np.full(n, self._human_radius)
        self._reach = self._robot_radius + self._human_radii
        start = scenario.robot_start
        self._pose = (float(start[0]), float(start[1]), _bounded(float(scenario.robot_heading)))
        self._twist = (0.0, 0.0)
        self.tracker.reset()
        self._steps = 0
        self._trace = None
        self._carried = None
        self._target = self._previous_target = None
        if self._compilable and jit.worth_compiling("unicycle"):
            self._load_kernels()
        if self._kernels is not None:
            self._io[self._kernels.IO_CARRIED] = 0.0
        self._state = self._make_state(np.zeros((n, 2)), scenario.human_starts.copy())
        return self._state

    def step(self, next_point: np.ndarray, human_velocities: np.ndarray) -> StepReport:
        s = self._state
        if s is None:
            raise RuntimeError("UnicycleWorld.step called before reset")
        target = (float(next_point[0]), float(next_point[1]))
        if not (math.isfinite(target[0]) and math.isfinite(target[1])):
            raise ValueError(f"next_point must be finite, got {target}")
        human_velocities = np.array(human_velocities, dtype=float)
        if human_velocities.shape != s.human_positions.shape:
            raise ValueError(
                f"human_velocities must have shape {s.human_positions.shape}, got {human_velocities.shape}"
            )

        if self._kernels is not None:
            return self._step_compiled(s, target, human_velocities)
        if self._compilable:
            jit.STEPS["unicycle"] += 1
        ticks, delay = self.control_ticks, self.delay_ticks
        # Row k of the trace: the pose after tick k, the twist during it,
        # flat (x, y, θ, v, ω, x, ...): one array at the end, not one per row.
        pose, twist = self._pose, self._twist
        rows = [*pose, *twist]
        # The point's line starts where the robot is when the point reaches
        # the tracking layer: at tick 0 without delay, at tick k with an
        # actuation delay of k ticks, the previous point's segment running
        # until then (mjcrowd.worlds.delay; None before the first: hold still).
        if delay:
            pose, twist = self._drive(rows, pose, twist, self._carried, 1, delay)
        references, speed = line_references(pose[:2], target, ticks, self.dt, self._feedforward)
        segment = (target, references, speed, delay)
        (x, y, theta), twist = self._drive(rows, pose, twist, segment, delay + 1, ticks)
        self._pose, self._twist = (x, y, _bounded(theta)), twist
        if delay:  # the rest of this point's line runs in the next step's first ticks
            self._carried = (target, references, speed, delay - ticks)
        self._previous_target, self._target = self._target, target
        self._trace = trace = np.fromiter(rows, float, len(rows)).reshape(ticks + 1, 5)

        # Humans at every tick: the holonomic world's constant-velocity step,
        # sampled; the last row is its end position bit for bit.
        human_step = human_velocities * self.dt
        humans = s.human_positions + self._fractions * human_step  # (ticks + 1, N, 2)
        if self._shape is not None:
            self._steps += 1
            self._state = self._make_state(human_velocities, s.human_positions + human_step)
            return StepReport(min_gap=min_gaps(self._shape, trace[:, :3], humans, self._human_radii))
        relative = humans - trace[:, None, :2]
        n = len(human_velocities)
        centre = closest_approach(relative[:-1].reshape(-1, 2), relative[1:].reshape(-1, 2))
        min_centre = np.minimum.reduce(centre.reshape(self.control_ticks, n))  # over the ticks

        self._steps += 1
        self._state = self._make_state(human_velocities, s.human_positions + human_step)
        obstacle_gap = (self._obstacles.swept_clearance_path(trace[:, :2]) - self._robot_radius
                        if len(self._obstacles) else math.inf)
        return StepReport(min_gap=min_centre - self._reach, obstacle_gap=obstacle_gap)

    def _step_compiled(self, s: WorldState, target: tuple[float, float],
                       human_velocities: np.ndarray) -> StepReport:
        """``step`` through the compiled kernels (``unicycle_kernels``): the
        same floats as the Python ticks and gaps below, in two calls."""
        kernels, tracker, io = self._kernels, self.tracker, self._io
        ticks = self.control_ticks
        # The tracker's state, the pose, twist and target into io; the carried segment is already there.
        io[:kernels.IO_CARRIED] = (*tracker._command, tracker._distance_integral, tracker._heading_integral,
                                   tracker._direction, *self._pose, *self._twist, *target)
        self._trace = trace = np.empty((ticks + 1, 5))
        kernels.drive_step(self._constants, io, trace)
        (v_command, omega_command, tracker._distance_integral, tracker._heading_integral, direction,
         x, y, theta, v, omega) = io[:kernels.IO_TARGET_X].tolist()
        tracker._command, tracker._direction = (v_command, omega_command), int(direction)
        self._pose, self._twist = (x, y, _bounded(theta)), (v, omega)
        self._previous_target, self._target = self._target, target

        human_step = human_velocities * self.dt
        positions = s.human_positions
        self._steps += 1
        self._state = self._make_state(human_velocities, positions + human_step)
        if self._shape is not None:
            humans = positions + self._fractions * human_step  # (ticks + 1, N, 2)
            return StepReport(min_gap=min_gaps(self._shape, trace[:, :3], humans, self._human_radii))
        min_gap = kernels.min_gaps(trace, positions, human_step, self._fractions_flat, self._reach)
        obstacle_gap = (self._obstacles.swept_clearance_path(trace[:, :2]) - self._robot_radius
                        if len(self._obstacles) else math.inf)
        return StepReport(min_gap=min_gap, obstacle_gap=obstacle_gap)

    def _drive(self, rows: list, pose: tuple, twist: tuple, segment: tuple | None, first: int,
               last: int) -> tuple[tuple, tuple]:
        """Ticks ``first`` to ``last`` of the step on ``segment`` (the tracked
        point, its references, speed and first tick; None: the base stands):
        appends each tick's row to ``rows``, returns the pose and twist after.
        The tight loop of the rung: locals only, one tracker call per tick."""
        if segment is None:
            rows += (*pose, *twist) * (last - first + 1)
            return pose, twist
        tracked, references, speed, offset = segment
        command, h = self.tracker.command, self.tick_dt
        cos, sin = math.cos, math.sin
        x, y, theta = pose
        v, omega = twist
        for reference in references[first - offset - 1:last - offset]:
            # The ideal base: the commanded twist is the measured twist.
            v, omega = command((x, y, theta), (v, omega), tracked, reference, speed)
            half = 0.5 * omega * h
            chord = v * h * (sin(half) / half if half else 1.0)
            x += chord * cos(theta + half)
            y += chord * sin(theta + half)
            theta += omega * h
            rows += (x, y, theta, v, omega)
        return (x, y, theta), (v, omega)

    @property
    def state(self) -> WorldState:
        if self._state is None:
            raise RuntimeError("world has not been reset")
        return self._state

    @property
    def last_step_trace(self) -> np.ndarray:
        """Per-tick log of the latest step, shape (ticks + 1, 5): columns x, y,
        θ (unwrapped within the step), v, ω. Row 0 is the start of the step
        with the twist carried in; row k the pose after tick k and the twist
        held during tick k. Empty (0, 5) before the first step since reset."""
        if self._trace is None:
            return np.zeros((0, 5))
        return self._trace.copy()

    @property
    def last_step_targets(self) -> np.ndarray:
        """The point tracked at each tick of the latest step, shape (ticks, 2)
        (row j-1 = tick j): with an actuation delay of k ticks the first k
        rows are the previous step's point (NaN before the episode's first
        point). Empty (0, 2) before the first step since reset."""
        if self._trace is None:
            return np.zeros((0, 2))
        return tracked_points(self.control_ticks, self.delay_ticks, self._previous_target, self._target)

    def _make_state(self, human_velocities: np.ndarray, human_positions: np.ndarray) -> WorldState:
        x, y, theta = self._pose
        v = self._twist[0]
        return WorldState(
            time=self._steps * self.dt,
            robot_position=np.array([x, y]),
            robot_velocity=np.array([v * math.cos(theta), v * math.sin(theta)]),
            robot_heading=theta,
            robot_radius=self._robot_radius,
            human_positions=human_positions,
            human_velocities=human_velocities,
            human_radii=self._human_radii,
        )
