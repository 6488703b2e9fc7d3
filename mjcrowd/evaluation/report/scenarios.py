"""The per-scenario table: success of each gap run by scenario family
(``env_kwargs["scenario"]``), shown once runs of more than CrowdNav's
circle crossing are present."""

from __future__ import annotations

from pathlib import Path

from mjcrowd.evaluation.report import collisions
from mjcrowd.evaluation.report.labels import WORLD_NAMES
from mjcrowd.evaluation.report.tables import Table
from mjcrowd.evaluation.statistics import format_rate

DEFAULT_SCENARIO = "circle_crossing"  # EnvConfig's default: a spec without the key ran it


def scenario_of(run: dict) -> str:
    """The family a run played: its scenario file's stem, or its ``--scenario``."""
    env_kwargs = run.get("env_kwargs") or {}
    if env_kwargs.get("scenario_file"):
        return Path(env_kwargs["scenario_file"]).stem
    return env_kwargs.get("scenario") or DEFAULT_SCENARIO


def scenario_label(label: str, run: dict) -> str:
    """A row label that names what differs from CrowdNav's protocol: the family
    when it is not circle crossing, and humans who react (another crowd model,
    or ORCA humans who see the robot), so such runs never share a row with the
    protocol's."""
    env_kwargs = run.get("env_kwargs") or {}
    parts = [label]
    if scenario_of(run) != DEFAULT_SCENARIO:
        parts.append(scenario_of(run))
    if env_kwargs.get("crowd", "orca") != "orca":
        parts.append(f"{env_kwargs['crowd']} humans")
    if env_kwargs.get("robot_visible"):
        parts.append("humans see the robot")
    return " · ".join(parts)


def scenario_table(runs: list[dict]) -> Table | None:
    """One row per scenario, policy and crowd size; None while every run is circle crossing."""
    if all(scenario_of(run) == DEFAULT_SCENARIO for run in runs):
        return None
    obstacles = collisions.shows_obstacles((run["env_kwargs"], run["summaries"].values()) for run in runs)
    who = collisions.shows_who_hit_whom(s for run in runs for s in run["summaries"].values())
    what = ("success [95 %]", "collision", *([collisions.OBSTACLE_HEADER] if obstacles else []))
    headers = ["scenario", "policy", "humans", *(f"{name}: {w}" for name in WORLD_NAMES.values() for w in what),
               *([f"{WORLD_NAMES['mujoco']}: {collisions.WHO_HIT_WHOM_HEADER}"] if who else [])]
    rows = []
    for run in sorted(runs, key=scenario_of):
        cells = []
        for world in WORLD_NAMES:
            s = run["summaries"][world]
            cells += [format_rate(s["success_rate"], s["episodes"]), f"{s['collision_rate']:.3f}",
                      *([collisions.obstacle_cell(s)] if obstacles else [])]
        if who:
            cells.append(collisions.who_hit_whom_cell(run["summaries"]["mujoco"]))
        # The family has its own column: the label without it (what else differs stays).
        label = run["label"].replace(f" · {scenario_of(run)}", "", 1)
        rows.append([scenario_of(run), label, str(run["humans"]), *cells])
    return Table("Per scenario family", headers, rows)
