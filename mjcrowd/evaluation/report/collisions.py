"""What hit what, as optional columns of the report's tables: the part of
the collision rate that hit a wall or a pillar (a summary's
``obstacle_collision_rate``, from the episodes' ``collision_with``) and, in
MuJoCo, who hit whom (a summary's ``who_hit_whom``: contacts that began,
robot into person / person into robot).

Each column appears only where a run of the table has it: summaries written
before these keys carry neither, so their tables are what they were. The
obstacle column also needs a run whose scenario has walls (a scenario
family or file) or an obstacle collision: on CrowdNav's open floors it would
be a column of zeros.
"""

from __future__ import annotations

from collections.abc import Iterable

from mjcrowd.config import CROWDNAV_SCENARIOS
from mjcrowd.evaluation.social import PERSON_INTO_ROBOT, ROBOT_INTO_PERSON

OBSTACLE_KEY = "obstacle_collision_rate"
WHO_HIT_WHOM_KEY = "who_hit_whom"
OBSTACLE_HEADER = "of which obstacles"
WHO_HIT_WHOM_HEADER = "robot→person / person→robot"


def plays_walls(env_kwargs: dict) -> bool:
    """Whether a run's scenario can have obstacles (a family or a file, not CrowdNav's)."""
    return bool(env_kwargs.get("scenario_file")) or env_kwargs.get("scenario", CROWDNAV_SCENARIOS[0]) \
        not in CROWDNAV_SCENARIOS


def shows_obstacles(runs: Iterable[tuple[dict, Iterable[dict]]]) -> bool:
    """Whether a table of (env_kwargs, summaries) runs gets the obstacle column."""
    for env_kwargs, summaries in runs:
        rates = [s[OBSTACLE_KEY] for s in summaries if OBSTACLE_KEY in s]
        if rates and (plays_walls(env_kwargs) or any(rate > 0 for rate in rates)):
            return True
    return False


def shows_who_hit_whom(summaries: Iterable[dict]) -> bool:
    return any(WHO_HIT_WHOM_KEY in s for s in summaries)


def obstacle_cell(summary: dict) -> str:
    return f"{summary[OBSTACLE_KEY]:.3f}" if OBSTACLE_KEY in summary else "-"


def who_hit_whom_cell(summary: dict) -> str:
    hits = summary.get(WHO_HIT_WHOM_KEY)
    return f"{hits[ROBOT_INTO_PERSON]} / {hits[PERSON_INTO_ROBOT]}" if hits else "-"
