"""A scenario family: fixed walls, regions to draw starts and goals from, and its seeded cases.

A case is drawn from its seed as CrowdNav's are (validation case i: seed i,
test case i: seed 1000 + i), but from numpy Generators, not CrowdNav's legacy
stream: the agents from ``default_rng([seed, AGENT_STREAM])``, the random
parts of the obstacles (pillar jitter) from ``default_rng([seed,
OBSTACLE_STREAM])``, so moving a pillar never moves a person.

Placement: rejection sampling. A start (or goal) is kept when its disc clears
every obstacle by ``WALL_CLEARANCE`` and every agent placed so far by
CrowdNav's rule (both radii plus the discomfort distance).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mjcrowd.config import DISCOMFORT_DIST, AgentConfig
from mjcrowd.obstacles import Circle, ObstacleMap, capsule_count
from mjcrowd.scenarios import Scenario

AGENT_STREAM = 0x4147454E  # "AGEN"
OBSTACLE_STREAM = 0x4F425354  # "OBST"
# m between an agent's disc and a wall at its start or goal.
WALL_CLEARANCE = 0.1
# Draws per agent before a case is declared impossible.
MAX_DRAWS = 2_000
# Grid step (m) of the load-time check that a region holds a feasible start.
FEASIBILITY_GRID = 0.05


@dataclasses.dataclass(frozen=True)
class Region:
    """An axis-aligned box [x_min, x_max] x [y_min, y_max]; a point when both spans are zero."""

    x: tuple[float, float]
    y: tuple[float, float]

    def __post_init__(self) -> None:
        for name in ("x", "y"):
            low, high = getattr(self, name)
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise ValueError(f"a region's {name} must be [low, high] with low <= high, got {[low, high]}")

    def sample(self, rng: np.random.Generator) -> tuple[float, float]:
        return float(rng.uniform(*self.x)), float(rng.uniform(*self.y))

    def grid(self) -> np.ndarray:
        xs = np.arange(self.x[0], self.x[1] + 1e-9, FEASIBILITY_GRID) if self.x[1] > self.x[0] else np.array([self.x[0]])
        ys = np.arange(self.y[0], self.y[1] + 1e-9, FEASIBILITY_GRID) if self.y[1] > self.y[0] else np.array([self.y[0]])
        return np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)


@dataclasses.dataclass(frozen=True)
class Flow:
    """Humans who walk from ``start`` to ``goal`` (through ``via`` when set)
    at ``speed`` times their preferred speed."""

    start: Region
    goal: Region
    via: tuple[float, float] | None = None
    speed: float = 1.0


@dataclasses.dataclass(frozen=True)
class Pillar:
    """A round obstacle, its centre moved per case by up to ``jitter`` (m) in x and y."""

    centre: tuple[float, float]
    radius: float
    jitter: float = 0.0


@dataclasses.dataclass(frozen=True)
class Groups:
    """Up to ``count`` standing groups of ``size`` (min, max) people each,
    centred in ``region``, members on a ring of ``spacing`` (m) around the
    centre. A small crowd stands fewer: the groups take at most the humans
    left over after one walker per flow, and a group that would have fewer
    than ``size[0]`` people is left out."""

    count: int
    size: tuple[int, int]
    region: Region
    spacing: float = 0.75

    @property
    def most(self) -> int:
        return self.count * self.size[1]


@dataclasses.dataclass(frozen=True)
class Family:
    """One scenario family (``mjcrowd.scenes.load_family`` reads it from TOML).

    ``n_humans`` and ``crowd`` are the family's reference crowd (what its
    docs and tables use); an env plays its own ``EnvConfig.n_humans`` and
    ``crowd``. Humans are dealt to the flows in turn, after the standing
    groups' members (who fill the first slots).
    """

    name: str
    description: str
    walls: tuple  # Segment / Polygon
    pillars: tuple[Pillar, ...]
    robot_start: Region
    robot_goal: Region
    robot_heading: float | None  # None: facing the goal
    flows: tuple[Flow, ...]
    groups: Groups | None
    n_humans: int
    crowd: str
    source: str  # the file it came from

    @property
    def obstacle_slots(self) -> int:
        return capsule_count(self.walls) + len(self.pillars)

    def check_crowd(self, n_humans: int) -> None:
        """A crowd of ``n_humans`` fits: one walker per flow (and one smallest group)."""
        least = len(self.flows) + (self.groups.size[0] if self.groups is not None else 0)
        if n_humans < least:
            raise ValueError(
                f"scenario family {self.name!r} ({self.source}) has {len(self.flows)} flow(s)"
                f"{' and standing groups' if self.groups else ''}: it needs at least {least} humans, got {n_humans}")


def draw_obstacles(family: Family, seed: int) -> tuple:
    """The case's obstacles: the walls, then the pillars at their jittered centres."""
    rng = np.random.default_rng([int(seed) % 2**64, OBSTACLE_STREAM])
    pillars = []
    for pillar in family.pillars:
        dx, dy = rng.uniform(-pillar.jitter, pillar.jitter, 2) if pillar.jitter else (0.0, 0.0)
        pillars.append(Circle((pillar.centre[0] + dx, pillar.centre[1] + dy), pillar.radius))
    return tuple(family.walls) + tuple(pillars)


class _Placer:
    """Rejection sampling against the obstacles and the agents placed so far."""

    def __init__(self, family: Family, obstacles: ObstacleMap, rng: np.random.Generator) -> None:
        self.family, self.obstacles, self.rng = family, obstacles, rng
        self.points: list[tuple[float, float]] = []
        self.radii: list[float] = []

    def free(self, point, radius: float) -> bool:
        if self.obstacles.clearance(np.array([point]))[0] < radius + WALL_CLEARANCE:
            return False
        return all(math.hypot(point[0] - p[0], point[1] - p[1]) >= radius + r + DISCOMFORT_DIST
                   for p, r in zip(self.points, self.radii))

    def place(self, region: Region, radius: float, what: str) -> tuple[float, float]:
        for _ in range(MAX_DRAWS):
            point = region.sample(self.rng)
            if self.free(point, radius):
                self.points.append(point)
                self.radii.append(radius)
                return point
        raise ValueError(f"scenario family {self.family.name!r}: cannot place {what} in {region} after "
                         f"{MAX_DRAWS} draws; use fewer humans or larger regions")


def _group_members(placer: _Placer, groups: Groups, n_free: int, radius: float) -> list[tuple[float, float]]:
    members: list[tuple[float, float]] = []
    rng = placer.rng
    for index in range(groups.count):
        size = min(int(rng.integers(groups.size[0], groups.size[1] + 1)), n_free - len(members))
        if size < groups.size[0]:  # no room left for another group
            break
        for _ in range(MAX_DRAWS):
            centre = groups.region.sample(rng)
            turn = rng.uniform(0.0, 2.0 * math.pi)
            ring = [(centre[0] + groups.spacing * math.cos(turn + 2 * math.pi * k / size),
                     centre[1] + groups.spacing * math.sin(turn + 2 * math.pi * k / size)) for k in range(size)]
            # Members stand closer than the discomfort rule: they clear walls and other agents only.
            if placer.free(centre, radius + groups.spacing) and all(
                    placer.obstacles.clearance(np.array([p]))[0] >= radius + WALL_CLEARANCE for p in ring):
                break
        else:
            raise ValueError(f"scenario family {placer.family.name!r}: cannot place group {index + 1} in "
                             f"{groups.region} after {MAX_DRAWS} draws")
        placer.points.append(centre)
        placer.radii.append(groups.spacing + radius)
        members.extend(ring)
    return members


def draw_case(family: Family, seed: int, n_humans: int, robot: AgentConfig = AgentConfig(),
              human: AgentConfig = AgentConfig()) -> Scenario:
    """The case drawn from ``seed`` with ``n_humans`` humans."""
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    family.check_crowd(n_humans)
    obstacles = draw_obstacles(family, seed)
    placer = _Placer(family, ObstacleMap(obstacles), np.random.default_rng([int(seed) % 2**64, AGENT_STREAM]))
    robot_start = placer.place(family.robot_start, robot.radius, "the robot's start")
    robot_goal = family.robot_goal.sample(placer.rng)
    if placer.obstacles.clearance(np.array([robot_goal]))[0] < robot.radius + WALL_CLEARANCE:
        raise ValueError(f"scenario family {family.name!r}: the robot's goal {robot_goal} lies in a wall")
    walkers = len(family.flows)  # at least one per flow
    standing = _group_members(placer, family.groups, n_humans - walkers, human.radius) if family.groups else []
    starts, goals, vias, speeds = list(standing), list(standing), [(math.nan, math.nan)] * len(standing), \
        [1.0] * len(standing)
    goal_placer = _Placer(family, placer.obstacles, placer.rng)
    goal_placer.points, goal_placer.radii = [robot_goal, *standing], [robot.radius] + [human.radius] * len(standing)
    for index in range(n_humans - len(standing)):
        flow = family.flows[index % len(family.flows)]
        what = f"human {len(starts) + 1} of {n_humans}"
        starts.append(placer.place(flow.start, human.radius, f"{what}'s start"))
        goals.append(goal_placer.place(flow.goal, human.radius, f"{what}'s goal"))
        vias.append(flow.via if flow.via is not None else (math.nan, math.nan))
        speeds.append(flow.speed)
    heading = family.robot_heading
    if heading is None:
        heading = math.atan2(robot_goal[1] - robot_start[1], robot_goal[0] - robot_start[0])
    vias = np.array(vias, dtype=float)
    speeds = np.array(speeds, dtype=float)
    return Scenario(
        seed=int(seed),
        robot_start=np.array(robot_start, dtype=float),
        robot_goal=np.array(robot_goal, dtype=float),
        robot_heading=float(heading),
        human_starts=np.array(starts, dtype=float).reshape(-1, 2),
        human_goals=np.array(goals, dtype=float).reshape(-1, 2),
        obstacles=obstacles,
        human_waypoints=None if np.isnan(vias).all() else vias,
        human_speed_scale=None if (speeds == 1.0).all() else speeds,
    )
