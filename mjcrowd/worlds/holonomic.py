"""The kinematic world of CrowdNav and the paper: the robot jumps to the point.

Robot velocity V = ΔP / Δt; humans move with their commanded velocity. The
robot–human check is continuous over the step, as CrowdNav's; so is the
robot–obstacle check (the disc swept along the step's straight motion
against the scenario's capsules, ``ObstacleMap.swept_clearance``).

The step's arithmetic runs compiled (``holonomic_kernels.motion``, numba
through ``mjcrowd.jit``) once the process has run
``mjcrowd.jit.WARM_STEPS["holonomic"]`` steps (at once with
``MJCROWD_JIT=1``), from the next episode on: the same doubles as the
numpy code below.
"""

from __future__ import annotations

import math

import numpy as np

from mjcrowd import jit
from mjcrowd.scenarios import Scenario
from mjcrowd.geometry import closest_approach
from mjcrowd.worlds.base import StepReport, World, WorldState
from mjcrowd.worlds.shape_gap import holonomic_step_gaps, robot_shape


def numpy_motion(robot_position, next_point, human_positions, human_velocities, human_radii, robot_radius, dt):
    """``holonomic_kernels.motion`` in numpy: (robot velocity, new human positions, gaps)."""
    robot_velocity = (next_point - robot_position) / dt
    new_positions = human_positions + human_velocities * dt
    gaps = closest_approach(human_positions - robot_position, new_positions - next_point)
    gaps -= robot_radius
    gaps -= human_radii
    return robot_velocity, new_positions, gaps


def _load_motion():
    """The compiled ``motion``, or None where it does not give numpy's doubles
    on a few fixed cases (a numba or libm that rounds otherwise)."""
    from mjcrowd.worlds import holonomic_kernels

    rng = np.random.default_rng(0)
    for n in (1, 5, 10):
        case = (rng.normal(size=2), rng.normal(size=2), rng.normal(size=(n, 2)) * 3.0, rng.normal(size=(n, 2)),
                np.full(n, 0.3), 0.422, 0.25)
        if not all(np.array_equal(a, b) for a, b in zip(holonomic_kernels.motion(*case), numpy_motion(*case))):
            return None
    return holonomic_kernels.motion


class HolonomicWorld(World):
    def __init__(self, config) -> None:
        self.dt = config.dt
        self._robot_radius = config.robot_body_radius
        self._human_radius = config.human.radius
        # EnvConfig.footprint_shape: the robot's shape instead of its disc (mjcrowd.worlds.shape_gap).
        self._shape = robot_shape(config) if config.footprint_shape else None
        self._state: WorldState | None = None

    def reset(self, scenario: Scenario) -> WorldState:
        n = scenario.n_humans
        self._obstacles = scenario.obstacle_map
        self._has_obstacles = len(scenario.obstacle_map) > 0
        self._human_radii = np.full(n, self._human_radius)
        # Decided per episode: the compiled motion once warm (a call per step would cost what it saves).
        self._motion = jit.loaded_after_warm_up("holonomic", _load_motion)
        self._state = WorldState(
            time=0.0,
            robot_position=scenario.robot_start.copy(),
            robot_velocity=np.zeros(2),
            robot_heading=float(scenario.robot_heading),
            robot_radius=self._robot_radius,
            human_positions=scenario.human_starts.copy(),
            human_velocities=np.zeros((n, 2)),
            human_radii=self._human_radii,
        )
        return self._state

    def step(self, next_point: np.ndarray, human_velocities: np.ndarray) -> StepReport:
        s = self._state
        if s is None:
            raise RuntimeError("HolonomicWorld.step called before reset")
        dt = self.dt
        next_point = np.asarray(next_point, dtype=float)
        human_velocities = np.asarray(human_velocities, dtype=float)
        motion = self._motion
        if motion is None:
            motion = numpy_motion
            jit.STEPS["holonomic"] += 1
        robot_velocity, human_positions, gaps = motion(s.robot_position, next_point, s.human_positions,
                                                       human_velocities, s.human_radii, s.robot_radius, dt)
        vx, vy = robot_velocity.tolist()
        heading = math.atan2(vy, vx) if (vx or vy) else s.robot_heading
        self._state = WorldState(
            time=s.time + dt,
            robot_position=next_point,
            robot_velocity=robot_velocity,
            robot_heading=heading,
            robot_radius=s.robot_radius,
            human_positions=human_positions,
            human_velocities=human_velocities,
            human_radii=s.human_radii,
        )
        obstacle_gap = (self._obstacles.swept_clearance(s.robot_position, next_point) - s.robot_radius
                        if self._has_obstacles else math.inf)
        if self._shape is not None:
            return StepReport(min_gap=holonomic_step_gaps(
                self._shape, s.robot_position, next_point, heading, s.human_positions,
                human_positions, s.human_radii), obstacle_gap=obstacle_gap)
        return StepReport(min_gap=gaps, obstacle_gap=obstacle_gap)

    @property
    def state(self) -> WorldState:
        if self._state is None:
            raise RuntimeError("world has not been reset")
        return self._state
