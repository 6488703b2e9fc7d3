"""Test cases: initial positions and goals of the robot and the humans.

Case generation follows CrowdNav's ``CrowdSim.generate_*_human`` draw for draw,
so ``circle_crossing(1000 + i, ...)`` is CrowdNav's test case ``i`` human for
human. That needs the legacy ``numpy.random.RandomState`` stream (one
``random_sample()`` per draw, in CrowdNav's order); the stream is a local
object seeded per case, never the global numpy state.
"""

from __future__ import annotations

import dataclasses
import math
import threading

import numpy as np

from mjcrowd.config import DISCOMFORT_DIST, OBSERVATION_BOUND, AgentConfig, ScenarioConfig
from mjcrowd.obstacles import ObstacleMap, obstacle_map


@dataclasses.dataclass(frozen=True)
class Scenario:
    """Initial state of one episode. Arrays are float64, positions in metres."""

    seed: int
    robot_start: np.ndarray  # (2,)
    robot_goal: np.ndarray  # (2,)
    robot_heading: float  # rad, CCW from +x
    human_starts: np.ndarray  # (N, 2)
    human_goals: np.ndarray  # (N, 2)
    # Static obstacles (mjcrowd.obstacles: Segment, Polygon, Circle); none in
    # CrowdNav's families.
    obstacles: tuple = ()
    # Scenario families (mjcrowd.scenes): a point each human walks to before
    # its goal (a door, a crossing; NaN rows: none), and a factor on each
    # human's preferred velocity (slower walkers to overtake). None: neither.
    human_waypoints: np.ndarray | None = None  # (N, 2)
    human_speed_scale: np.ndarray | None = None  # (N,)
    # Walking groups (friends, families) for crowds that model them (the
    # social-force crowd): a label per human, humans with the same label
    # >= 0 walk together, -1 walks alone. None: nobody is in a group.
    human_groups: np.ndarray | None = None  # (N,) int

    def __post_init__(self) -> None:
        # A hand-made case fails here, naming the field, rather than as a NaN
        # observation or a MuJoCo BADQPOS warning several calls later.
        heading = self.robot_heading
        if not isinstance(heading, (int, float, np.floating)) or not math.isfinite(heading):
            raise ValueError(f"scenario.robot_heading must be a finite angle in radians, got {heading!r}")
        for name, shape in (("robot_start", (2,)), ("robot_goal", (2,)), ("human_starts", None), ("human_goals", None)):
            array = getattr(self, name)
            if shape is not None and np.shape(array) != shape:
                raise ValueError(f"scenario.{name} must be a (2,) array, got shape {np.shape(array)}")
            if shape is None and (np.ndim(array) != 2 or np.shape(array)[1] != 2):
                raise ValueError(f"scenario.{name} must be an (N, 2) array, got shape {np.shape(array)}")
            if not np.isfinite(array).all():
                raise ValueError(f"scenario.{name} must be finite, got {np.asarray(array).tolist()}")
            if np.abs(array).max(initial=0.0) >= OBSERVATION_BOUND:
                raise ValueError(
                    f"scenario.{name} lies beyond the observation bound of ±{OBSERVATION_BOUND:g} m: "
                    f"{np.asarray(array).tolist()}"
                )
        if np.shape(self.human_starts) != np.shape(self.human_goals):
            raise ValueError(
                f"scenario.human_goals has shape {np.shape(self.human_goals)}, "
                f"human_starts {np.shape(self.human_starts)}: one goal per human"
            )
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        ObstacleMap(self.obstacles)  # every obstacle is one of the shapes
        n = len(self.human_starts)
        if self.human_waypoints is not None and np.shape(self.human_waypoints) != (n, 2):
            raise ValueError(f"scenario.human_waypoints must be an ({n}, 2) array, got {np.shape(self.human_waypoints)}")
        if self.human_speed_scale is not None:
            scale = np.asarray(self.human_speed_scale)
            if scale.shape != (n,) or not (np.isfinite(scale).all() and (scale > 0).all()):
                raise ValueError(f"scenario.human_speed_scale must be ({n},) positive factors, got {scale.tolist()}")
        if self.human_groups is not None:
            groups = np.asarray(self.human_groups)
            if groups.shape != (n,) or not np.issubdtype(groups.dtype, np.integer) or (groups < -1).any():
                raise ValueError(f"scenario.human_groups must be ({n},) integer labels (-1: alone), got "
                                 f"{groups.tolist()}")

    @property
    def obstacle_map(self) -> ObstacleMap:
        """The obstacles as capsules (``mjcrowd.obstacles.ObstacleMap``), cached per layout."""
        return obstacle_map(self.obstacles)

    @property
    def n_humans(self) -> int:
        return len(self.human_starts)

    @classmethod
    def from_positions(cls, robot_start, robot_goal, human_starts, human_goals=None,
                       robot_heading: float = math.pi / 2, seed: int = 0, obstacles=()) -> "Scenario":
        """A hand-made case (``env.reset(options={"scenario": ...})``). Without
        ``human_goals`` every human's goal is its start: it stands still."""
        starts = np.asarray(human_starts, dtype=float).reshape(-1, 2)
        goals = starts.copy() if human_goals is None else np.asarray(human_goals, dtype=float).reshape(-1, 2)
        return cls(seed=seed, robot_start=np.asarray(robot_start, dtype=float),
                   robot_goal=np.asarray(robot_goal, dtype=float), robot_heading=robot_heading,
                   human_starts=starts, human_goals=goals, obstacles=tuple(obstacles))


class _Placed:
    """Starts and goals of the agents placed so far (robot first)."""

    def __init__(self, start: np.ndarray, goal: np.ndarray, radius: float) -> None:
        self.starts = [start]
        self.goals = [goal]
        self.radii = [radius]

    def add(self, start, goal, radius: float) -> None:
        self.starts.append(np.asarray(start, dtype=float))
        self.goals.append(np.asarray(goal, dtype=float))
        self.radii.append(radius)

    @staticmethod
    def _too_close(point, others, radii, radius: float) -> bool:
        # CrowdNav: rejected when norm < r + r_other + discomfort_dist.
        for other, other_radius in zip(others, radii):
            limit = radius + other_radius + DISCOMFORT_DIST
            if math.hypot(point[0] - other[0], point[1] - other[1]) < limit:
                return True
        return False

    def start_clashes(self, point, radius: float) -> bool:
        return self._too_close(point, self.starts, self.radii, radius)

    def goal_clashes(self, point, radius: float) -> bool:
        return self._too_close(point, self.goals, self.radii, radius)


def _impossible(config: ScenarioConfig, index: int, what: str) -> ValueError:
    return ValueError(
        f"cannot place human {index + 1} of {config.n_humans} in {config.name} "
        f"({what}) after {config.max_draws_per_human} draws: the crowd does not fit; "
        "use fewer humans or a larger circle_radius/square_width"
    )


def _robot_start_goal(config: ScenarioConfig) -> tuple[np.ndarray, np.ndarray]:
    r = config.circle_radius
    return np.array([0.0, -r]), np.array([0.0, r])


def _circle_human(rng, config, placed, human: AgentConfig, index: int):
    for _ in range(config.max_draws_per_human):
        angle = rng.random_sample() * np.pi * 2
        noise_x = (rng.random_sample() - 0.5) * human.v_pref
        noise_y = (rng.random_sample() - 0.5) * human.v_pref
        start = (
            config.circle_radius * np.cos(angle) + noise_x,
            config.circle_radius * np.sin(angle) + noise_y,
        )
        if not (placed.start_clashes(start, human.radius) or placed.goal_clashes(start, human.radius)):
            return start, (-start[0], -start[1])
    raise _impossible(config, index, "start and antipodal goal")


def _square_human(rng, config, placed, human: AgentConfig, index: int):
    half = config.square_width * 0.5
    sign = -1.0 if rng.random_sample() > 0.5 else 1.0
    for _ in range(config.max_draws_per_human):
        start = (rng.random_sample() * half * sign, (rng.random_sample() - 0.5) * config.square_width)
        if not placed.start_clashes(start, human.radius):
            break
    else:
        raise _impossible(config, index, "start")
    for _ in range(config.max_draws_per_human):
        goal = (rng.random_sample() * half * -sign, (rng.random_sample() - 0.5) * config.square_width)
        if not placed.goal_clashes(goal, human.radius):
            return start, goal
    raise _impossible(config, index, "goal")


_HUMAN_PLACERS = {"circle_crossing": _circle_human, "square_crossing": _square_human}


_streams = threading.local()


def _case_stream(seed: int) -> np.random.RandomState:
    """The legacy stream for ``seed``. Building a RandomState costs ~100 µs,
    reseeding one ~1 µs, so each thread reseeds its own; no state survives
    between cases."""
    stream = getattr(_streams, "stream", None)
    if stream is None:
        stream = _streams.stream = np.random.RandomState()
    stream.seed(seed)
    return stream


def make_scenario(
    seed: int,
    config: ScenarioConfig = ScenarioConfig(),
    robot: AgentConfig = AgentConfig(),
    human: AgentConfig = AgentConfig(),
) -> Scenario:
    """The case drawn from ``seed``; raises ValueError when the crowd cannot be placed."""
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if config.is_family:
        raise ValueError(f"{config.family_source!r} is a scenario family: draw its cases with "
                         "mjcrowd.scenes.make_case (CrowdNav's generators are circle_crossing and square_crossing)")
    rng = _case_stream(int(seed))
    robot_start, robot_goal = _robot_start_goal(config)
    placed = _Placed(robot_start, robot_goal, robot.radius)
    place = _HUMAN_PLACERS[config.name]
    starts, goals = [], []
    for index in range(config.n_humans):
        start, goal = place(rng, config, placed, human, index)
        placed.add(start, goal, human.radius)
        starts.append(start)
        goals.append(goal)
    return Scenario(
        seed=int(seed),
        robot_start=robot_start,
        robot_goal=robot_goal,
        robot_heading=np.pi / 2,
        human_starts=np.array(starts, dtype=float),
        human_goals=np.array(goals, dtype=float),
    )


def circle_crossing(seed: int, n_humans: int, **kwargs) -> Scenario:
    return make_scenario(seed, ScenarioConfig(name="circle_crossing", n_humans=n_humans, **kwargs))


def square_crossing(seed: int, n_humans: int, **kwargs) -> Scenario:
    return make_scenario(seed, ScenarioConfig(name="square_crossing", n_humans=n_humans, **kwargs))
