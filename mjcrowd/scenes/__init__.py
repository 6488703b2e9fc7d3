"""Scenario files (TOML): a family of cases with walls, regions and a crowd.

``make_case(seed, scenario_config, robot, human)`` is the one entry for a
case: CrowdNav's generators (``mjcrowd.scenarios.make_scenario``) for
``circle_crossing``/``square_crossing``, a family's draw otherwise.
``check_config(env_config)`` reads and checks an ``EnvConfig``'s family and
``obstacle_slots(env_config)`` gives its observation's obstacle rows.

``load_family(name_or_path)`` reads a shipped family (``corridor``,
``doorway``, ``intersection``, ``parallel``, ``groups``: the ``*.toml`` next
to this module, package data) or a user's file, checks it and returns a
``Family``; ``draw_case(family, seed, n_humans)`` draws its case for a seed.
The format is in docs/scenarios.md. A bad file fails on load with its path
and the key: unknown keys, missing ones, walls through the robot's start,
regions where no start clears the walls.
"""

from __future__ import annotations

import functools
import math
import tomllib
from pathlib import Path

from mjcrowd.config import SCENE_FAMILIES, AgentConfig, ScenarioConfig
from mjcrowd.scenarios import Scenario, make_scenario
from mjcrowd.obstacles import WALL_THICKNESS, ObstacleMap, Polygon, Segment
from mjcrowd.scenes.family import (WALL_CLEARANCE, Family, Flow, Groups, Pillar, Region, draw_case,
                                   draw_obstacles)

SCENES_DIR = Path(__file__).resolve().parent
_TOP_KEYS = {"name", "description", "n_humans", "crowd", "robot", "walls", "pillars", "flows", "groups"}
_REQUIRED = {"name", "robot", "flows"}


class ScenarioFileError(ValueError):
    """A scenario file that cannot describe a family (names the file and the key)."""


def family_path(name_or_path: str) -> Path:
    """The file of a shipped family's name, else the path itself."""
    if name_or_path in SCENE_FAMILIES:
        return SCENES_DIR / f"{name_or_path}.toml"
    return Path(name_or_path)


class _Reader:
    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, where: str, message: str) -> ScenarioFileError:
        return ScenarioFileError(f"{self.path}: {where}: {message}")

    def keys(self, table, where: str, allowed: set, required: set = frozenset()) -> dict:
        if not isinstance(table, dict):
            raise self.fail(where, f"must be a table, got {table!r}")
        unknown = sorted(set(table) - allowed)
        if unknown:
            raise self.fail(where, f"unknown key{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}; "
                                   f"the keys are {', '.join(sorted(allowed))}")
        missing = sorted(required - set(table))
        if missing:
            raise self.fail(where, f"missing key{'s' if len(missing) > 1 else ''} {', '.join(missing)}")
        return table

    def number(self, value, where: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(where, f"must be a finite number, got {value!r}")
        return float(value)

    def point(self, value, where: str) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(where, f"must be a point [x, y], got {value!r}")
        return self.number(value[0], where), self.number(value[1], where)

    def region(self, value, where: str) -> Region:
        if isinstance(value, list):  # a fixed point [x, y]
            x, y = self.point(value, where)
            return Region((x, x), (y, y))
        table = self.keys(value, where, {"x", "y"}, {"x", "y"})
        spans = [self.point(table[axis], f"{where}.{axis}") for axis in ("x", "y")]
        try:
            return Region(*spans)
        except ValueError as error:
            raise self.fail(where, str(error)) from None

    def wall(self, value, where: str):
        table = self.keys(value, where, {"points", "closed", "thickness"}, {"points"})
        points = table["points"]
        if not isinstance(points, list) or len(points) < 2:
            raise self.fail(f"{where}.points", f"must list at least two points, got {points!r}")
        points = [self.point(p, f"{where}.points[{i}]") for i, p in enumerate(points)]
        thickness = self.number(table.get("thickness", WALL_THICKNESS), f"{where}.thickness")
        try:
            if table.get("closed", False):
                return (Polygon(tuple(points), thickness),)
            return tuple(Segment(a, b, thickness) for a, b in zip(points, points[1:]))
        except ValueError as error:
            raise self.fail(where, str(error)) from None

    def flow(self, value, where: str) -> Flow:
        table = self.keys(value, where, {"start", "goal", "via", "speed"}, {"start", "goal"})
        speed = self.number(table.get("speed", 1.0), f"{where}.speed")
        if speed <= 0.0:
            raise self.fail(f"{where}.speed", f"must be positive, got {speed:g}")
        via = self.point(table["via"], f"{where}.via") if "via" in table else None
        return Flow(self.region(table["start"], f"{where}.start"), self.region(table["goal"], f"{where}.goal"),
                    via, speed)

    def pillar(self, value, where: str) -> Pillar:
        table = self.keys(value, where, {"centre", "radius", "jitter"}, {"centre", "radius"})
        radius, jitter = self.number(table["radius"], f"{where}.radius"), self.number(table.get("jitter", 0.0),
                                                                                       f"{where}.jitter")
        if radius <= 0.0 or jitter < 0.0:
            raise self.fail(where, f"radius must be positive and jitter non-negative, got {radius:g}, {jitter:g}")
        return Pillar(self.point(table["centre"], f"{where}.centre"), radius, jitter)

    def groups(self, value, where: str) -> Groups:
        table = self.keys(value, where, {"count", "size", "region", "spacing"}, {"count", "size", "region"})
        count, size = table["count"], table["size"]
        if not isinstance(count, int) or count < 1:
            raise self.fail(f"{where}.count", f"must be an integer >= 1, got {count!r}")
        if not (isinstance(size, list) and len(size) == 2 and all(isinstance(s, int) for s in size)
                and 2 <= size[0] <= size[1]):
            raise self.fail(f"{where}.size", f"must be [min, max] people per group with 2 <= min <= max, got {size!r}")
        spacing = self.number(table.get("spacing", 0.75), f"{where}.spacing")
        return Groups(count, (size[0], size[1]), self.region(table["region"], f"{where}.region"), spacing)


def _check_feasible(reader: _Reader, family: Family, human: AgentConfig, robot: AgentConfig) -> None:
    """Every region holds a point that clears the walls (the pillars where
    their centres are): else no case can ever be drawn."""
    walls = ObstacleMap(draw_obstacles(family, 0))

    def check(region: Region, radius: float, where: str) -> None:
        clear = walls.clearance(region.grid()) >= radius + WALL_CLEARANCE
        if not clear.any():
            kind = "crosses" if region.x[0] == region.x[1] and region.y[0] == region.y[1] else "covers"
            raise reader.fail(where, f"a wall {kind} it: no {radius:g} m disc fits {region} clear of the walls "
                                     f"(by {WALL_CLEARANCE:g} m)")

    check(family.robot_start, robot.radius, "robot.start")
    check(family.robot_goal, robot.radius, "robot.goal")
    for i, flow in enumerate(family.flows):
        check(flow.start, human.radius, f"flows[{i}].start")
        check(flow.goal, human.radius, f"flows[{i}].goal")
    if family.groups is not None:
        check(family.groups.region, human.radius + family.groups.spacing, "groups.region")
    # A draw that fails on the first seeds fails on most: say so now, naming it.
    try:
        draw_case(family, 0, family.n_humans, robot, human)
    except ValueError as error:
        raise reader.fail("regions", f"no feasible case for {family.n_humans} humans: {error}") from None


def parse_family(text: str, source: str = "<string>") -> Family:
    """A ``Family`` from the TOML ``text`` (``source`` names it in errors)."""
    reader = _Reader(Path(source))
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise reader.fail("TOML", str(error)) from None
    raw = reader.keys(raw, "top level", _TOP_KEYS, _REQUIRED)
    robot = reader.keys(raw["robot"], "robot", {"start", "goal", "heading"}, {"start", "goal"})
    flows = raw["flows"]
    if not isinstance(flows, list) or not flows:
        raise reader.fail("flows", "must be one or more [[flows]] tables")
    n_humans = raw.get("n_humans", 5)
    if not isinstance(n_humans, int) or n_humans < 1:
        raise reader.fail("n_humans", f"must be an integer >= 1, got {n_humans!r}")
    name = raw["name"]
    if not isinstance(name, str) or not name:
        raise reader.fail("name", f"must be a non-empty string, got {name!r}")
    walls = tuple(w for i, table in enumerate(raw.get("walls", [])) for w in reader.wall(table, f"walls[{i}]"))
    family = Family(
        name=name,
        description=str(raw.get("description", "")),
        walls=walls,
        pillars=tuple(reader.pillar(t, f"pillars[{i}]") for i, t in enumerate(raw.get("pillars", []))),
        robot_start=reader.region(robot["start"], "robot.start"),
        robot_goal=reader.region(robot["goal"], "robot.goal"),
        robot_heading=reader.number(robot["heading"], "robot.heading") if "heading" in robot else None,
        flows=tuple(reader.flow(t, f"flows[{i}]") for i, t in enumerate(flows)),
        groups=reader.groups(raw["groups"], "groups") if "groups" in raw else None,
        n_humans=n_humans,
        crowd=str(raw.get("crowd", "orca")),
        source=source,
    )
    try:
        family.check_crowd(family.n_humans)
    except ValueError as error:
        raise reader.fail("n_humans", str(error)) from None
    _check_feasible(reader, family, AgentConfig(), AgentConfig())
    return family


@functools.lru_cache(maxsize=32)
def _load(path: Path, stamp: float) -> Family:
    return parse_family(path.read_text(), str(path))


def load_family(name_or_path: str) -> Family:
    """The family a shipped name or a file path describes (cached per file version)."""
    path = family_path(name_or_path)
    if not path.is_file():
        shipped = ", ".join(SCENE_FAMILIES)
        raise ScenarioFileError(f"no scenario file {str(path)!r} (the shipped families are {shipped})")
    return _load(path.resolve(), path.stat().st_mtime)


def make_case(seed: int, config: ScenarioConfig, robot: AgentConfig = AgentConfig(),
              human: AgentConfig = AgentConfig()) -> Scenario:
    """The case of ``seed`` in the scenario ``config`` names (a ``ScenarioConfig``)."""
    if not config.is_family:
        return make_scenario(seed, config, robot, human)
    return draw_case(load_family(config.family_source), seed, config.n_humans, robot, human)


def check_config(env_config) -> None:
    """An ``EnvConfig``'s family reads, checks and fits its crowd (nothing to do for CrowdNav's)."""
    scenario = env_config.scenario_config()
    if scenario.is_family:
        load_family(scenario.family_source).check_crowd(env_config.n_humans)


def obstacle_slots(env_config) -> int:
    """Rows of the observation's ``obstacles`` (and MuJoCo's obstacle pool):
    the family's capsules, 0 in CrowdNav's families."""
    scenario = env_config.scenario_config()
    return load_family(scenario.family_source).obstacle_slots if scenario.is_family else 0


__all__ = ["SCENES_DIR", "Family", "ScenarioFileError", "check_config", "draw_case", "family_path", "load_family",
           "make_case", "obstacle_slots", "parse_family"]
