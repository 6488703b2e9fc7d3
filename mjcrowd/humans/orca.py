"""ORCA velocities through RVO2 itself (the ``pyrvo`` binding of RVO2 2.x).

CrowdNav gives every human its own RVO2 simulator holding that human and the
agents it can see, and keeps only that human's new velocity. ORCA for one agent
reads only its neighbours' current positions and velocities, so a single
simulator holding every human (and the robot when it is visible) yields the
same velocities for all humans in one call; ``tests/test_orca.py`` checks this
against the per-human construction on random scenes.

Static obstacles go to RVO2 itself (``add_obstacle`` with counter-clockwise
polygons, ``mjcrowd.obstacles.ObstacleMap.rvo_polygons``, then
``process_obstacles`` before the first step): agents then keep
``time_horizon_obst`` clear of them. RVO2 cannot remove an obstacle, so a
solver is built per layout; without obstacles none is ever added.
"""

from __future__ import annotations

import numpy as np
import pyrvo

from mjcrowd.config import CONTROL_DT, OrcaConfig
from mjcrowd.humans.base import Crowd


def preferred_velocity(position, goal) -> tuple[float, float]:
    """Towards the goal, scaled to unit length when longer than 1 (as CrowdNav)."""
    dx, dy = goal[0] - position[0], goal[1] - position[1]
    length = (dx * dx + dy * dy) ** 0.5
    if length > 1.0:
        return dx / length, dy / length
    return dx, dy


class RvoSolver:
    """One RVO2 simulator with a fixed set of agents; states are set every call."""

    def __init__(self, radii, max_speeds, config: OrcaConfig, dt: float, obstacles=()) -> None:
        self._sim = pyrvo.RVOSimulator()
        self._sim.set_time_step(dt)
        # Counter-clockwise polygons (RVO2's rule for a solid obstacle).
        self.obstacles = tuple(tuple(map(tuple, polygon)) for polygon in obstacles)
        for polygon in self.obstacles:
            self._sim.add_obstacle(list(polygon))
        if self.obstacles:
            self._sim.process_obstacles()
        margin = config.radius_margin + config.safety_space
        for radius, max_speed in zip(radii, max_speeds):
            self._sim.add_agent(
                (0.0, 0.0),
                config.neighbor_dist,
                config.max_neighbors,
                config.time_horizon,
                config.time_horizon_obst,
                float(radius) + margin,
                float(max_speed),
                (0.0, 0.0),
            )
        self.n_agents = len(radii)
        self._setters = (self._sim.set_agent_position, self._sim.set_agent_velocity, self._sim.set_agent_pref_velocity)
        # The humans' velocities RVO2 holds after the last crowd_velocities: the
        # array it returned, and its values (see there).
        self._held, self._held_values = None, None

    def solve(self, positions, velocities, pref_velocities, n_out: int) -> list[tuple[float, float]]:
        """New velocities of the first ``n_out`` agents; inputs are (x, y) sequences."""
        self._held = self._held_values = None
        sim = self._sim
        for i, (p, v, u) in enumerate(zip(positions, velocities, pref_velocities)):
            sim.set_agent_position(i, p)
            sim.set_agent_velocity(i, v)
            sim.set_agent_pref_velocity(i, u)
        sim.do_step()
        return [sim.get_agent_velocity(i).to_tuple() for i in range(n_out)]

    def crowd_velocities(self, positions: list, velocities: list, targets: list, speed_scale: list | None,
                         robot: tuple | None, velocity_array: np.ndarray | None = None) -> np.ndarray:
        """The humans' new velocities (N, 2) from their (x, y) lists towards
        their targets, slowed by ``speed_scale`` where given, with ``robot``
        ((x, y), (vx, vy)) as the last, goal-less agent when it is visible.

        ``solve`` for a crowd, in one pass: RVO2's per-agent setters are the
        cost of a step, so nothing else is built per agent (tuples, which
        pybind11 converts faster than lists; ``preferred_velocity`` inline).

        ``velocity_array``: the array ``velocities`` was read from. When it is
        the array the last call returned, unchanged (a kinematic world moves
        the humans at exactly the velocities it was given), RVO2 already holds
        those velocities: its step ends with velocity = new velocity, which
        the returned floats are. Their setters are then skipped; the solver's
        inputs, and so its floats, are the same."""
        set_position, set_velocity, set_pref = self._setters
        held = velocity_array is not None and velocity_array is self._held and velocities == self._held_values
        for i, ((px, py), (vx, vy), (gx, gy)) in enumerate(zip(positions, velocities, targets)):
            position = (px, py)
            set_position(i, position)
            if not held:
                set_velocity(i, (vx, vy))
            u, v = gx - px, gy - py  # preferred_velocity(position, target), inline
            length = (u * u + v * v) ** 0.5
            if length > 1.0:
                u, v = u / length, v / length
            if speed_scale is not None:  # slower walkers (a family's flow speed)
                k = speed_scale[i]
                u, v = u * k, v * k
            set_pref(i, (u, v))
        if robot is not None:
            i = len(positions)
            set_position(i, robot[0])
            set_velocity(i, robot[1])
            set_pref(i, (0.0, 0.0))
        sim = self._sim
        sim.do_step()
        get = sim.get_agent_velocity
        out = np.array([get(i).to_tuple() for i in range(len(positions))])
        self._held, self._held_values = out, out.tolist()
        return out


class OrcaCrowd(Crowd):
    """Each human's ORCA velocity for one control step (the ``Crowd`` "orca").

    Humans see each other, and the robot only when ``robot_visible``. Every
    human steers towards its goal and keeps running ORCA after reaching it.
    Deterministic and memoryless: ``reset`` has nothing to do, and the
    velocities hold for the whole step (no per-tick hook).
    """

    @classmethod
    def from_env_config(cls, config) -> "OrcaCrowd":
        """The crowd an ``EnvConfig`` asks for (the crowd registry's "orca")."""
        return cls(
            n_humans=config.n_humans,
            human_radius=config.human.radius,
            human_v_pref=config.human.v_pref,
            robot_radius=config.robot_body_radius,
            robot_visible=config.robot_visible,
            config=config.orca,
            dt=config.dt,
        )

    def __init__(
        self,
        n_humans: int,
        human_radius: float,
        human_v_pref: float,
        robot_radius: float,
        robot_visible: bool,
        config: OrcaConfig = OrcaConfig(),
        dt: float = CONTROL_DT,
    ) -> None:
        radii = [human_radius] * n_humans
        # CrowdNav gives the other agents in a human's simulator max speed 1.
        speeds = [human_v_pref] * n_humans
        if robot_visible:
            radii.append(robot_radius)
            speeds.append(1.0)
        self.n_humans = n_humans
        self.robot_visible = robot_visible
        self._agents = (radii, speeds, config, dt)
        self._solver = RvoSolver(radii, speeds, config, dt)
        self._speed_scale = None

    def reset(self, scenario, rng) -> None:
        """A solver for the scenario's obstacles (kept while the layout
        repeats), and its humans' speed factors."""
        polygons = tuple(tuple(map(tuple, p)) for p in scenario.obstacle_map.rvo_polygons())
        if polygons != self._solver.obstacles:
            self._solver = RvoSolver(*self._agents, obstacles=polygons)
        scale = scenario.human_speed_scale
        self._speed_scale = None if scale is None else np.asarray(scale, dtype=float).tolist()

    def velocities(self, human_pos, human_vel, human_goals, robot_pos, robot_vel) -> np.ndarray:
        robot = (tuple(robot_pos.tolist()), tuple(robot_vel.tolist())) if self.robot_visible else None
        return self._solver.crowd_velocities(human_pos.tolist(), human_vel.tolist(), human_goals.tolist(),
                                             self._speed_scale, robot, human_vel)


def crowdnav_orca_velocity(
    self_position,
    self_velocity,
    self_goal,
    self_radius: float,
    self_v_pref: float,
    other_positions,
    other_velocities,
    other_radii,
    config: OrcaConfig = OrcaConfig(),
    dt: float = CONTROL_DT,
) -> tuple[float, float]:
    """One agent's ORCA velocity built exactly as CrowdNav's ``ORCA.predict``.

    The agent is added first, the others after it with max speed 1 and zero
    preferred velocity (their goals are unknown to it).
    """
    n_others = len(other_positions)
    solver = RvoSolver(
        [self_radius, *other_radii], [self_v_pref] + [1.0] * n_others, config, dt
    )
    pref = [preferred_velocity(self_position, self_goal)] + [(0.0, 0.0)] * n_others
    return solver.solve(
        [tuple(self_position), *map(tuple, other_positions)],
        [tuple(self_velocity), *map(tuple, other_velocities)],
        pref,
        1,
    )[0]
