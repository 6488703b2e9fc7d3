"""Per-episode records and their aggregation (the tables are the report's:
``mjcrowd.evaluation.report.tables``).

Aggregates follow CrowdNav's explorer: rates over all episodes, navigation
time over successful episodes only, discomfort frequency = discomfort steps /
all steps, and the mean d_min over the discomfort steps.
"""

from __future__ import annotations

import dataclasses
import math

OUTCOMES = ("success", "collision", "timeout")


@dataclasses.dataclass(frozen=True)
class EpisodeRecord:
    case: int  # index within the evaluated range
    seed: int  # the case seed (test case i: 1000 + i)
    outcome: str  # success / collision / timeout
    nav_time: float  # s, time at the end of the episode
    steps: int
    discomfort_steps: int
    discomfort_gap_sum: float  # sum of d_min over discomfort steps
    min_gap: float  # smallest robot–human surface gap of the episode
    path_length: float  # m, robot path
    human_collisions: int  # human–human overlaps summed over steps
    return_: float  # undiscounted sum of rewards
    human_starts: list  # [[x, y], ...]
    disc_overlap: bool = False  # the benchmark discs overlapped at some step
    contact: bool = False  # robot and human geoms touched at some step (physical worlds)
    tracking: dict | None = None  # physical worlds: tracking statistics of the episode
    # With perception: the episode's tracking totals (info["perception"]; add
    # them over episodes, then mjcrowd.perception.metrics.summarise). Left out
    # of the JSON when None, so runs without perception keep their files.
    perception: dict | None = None
    # What a collision was with: "human", "obstacle" (a wall, a pillar), or
    # None (no collision). Left out of the JSON when None, so files without
    # it (and runs without collisions) read and write as before.
    collision_with: str | None = None
    # Social metrics of the episode (mjcrowd.evaluation.social.SOCIAL_METRICS:
    # name -> value, None where undefined); None in files written before them.
    social: dict | None = None
    # Physical worlds: the contacts that began, counted by who ran into whom
    # ({"robot_into_person": n, "person_into_robot": m}, SEAN 2.0's metric).
    who_hit_whom: dict | None = None

    def to_json(self) -> dict:
        row = dataclasses.asdict(self)
        row["return"] = row.pop("return_")
        for optional in ("perception", "collision_with", "social", "who_hit_whom"):  # absent, as in the files before them
            if row[optional] is None:
                del row[optional]
        return row

    @classmethod
    def from_json(cls, row: dict) -> "EpisodeRecord":
        row = dict(row)
        row["return_"] = row.pop("return")
        return cls(**row)


def _mean(values) -> float:
    values = list(values)
    return sum(values) / len(values) if values else float("nan")


def summarize(records: list[EpisodeRecord]) -> dict:
    """Aggregates of a list of episodes (a JSON-ready dict)."""
    n = len(records)
    if n == 0:
        raise ValueError("no episodes to summarize")
    counts = {o: sum(r.outcome == o for r in records) for o in OUTCOMES}
    successes = [r for r in records if r.outcome == "success"]
    steps = sum(r.steps for r in records)
    discomfort_steps = sum(r.discomfort_steps for r in records)
    success_rate = counts["success"] / n
    return {
        "episodes": n,
        "success_rate": success_rate,
        # Normal-approximation standard error, to read differences against.
        "success_rate_se": math.sqrt(success_rate * (1 - success_rate) / n),
        "collision_rate": counts["collision"] / n,
        # The part of collision_rate that hit a wall or a pillar (0 in CrowdNav's families).
        "obstacle_collision_rate": sum(r.collision_with == "obstacle" for r in records) / n,
        "timeout_rate": counts["timeout"] / n,
        "nav_time": _mean(r.nav_time for r in successes),
        "discomfort_frequency": discomfort_steps / steps if steps else 0.0,
        "discomfort_mean_d_min": (
            sum(r.discomfort_gap_sum for r in records) / discomfort_steps
            if discomfort_steps else float("nan")
        ),
        "path_length": _mean(r.path_length for r in successes),
        "human_collisions": sum(r.human_collisions for r in records),
        "mean_return": _mean(r.return_ for r in records),
        **social_summary(records),
    }


# Averaged over successful episodes only, as CrowdNav averages time and path:
# a collision's short path says nothing about detours.
SUCCESS_ONLY = ("path_length_ratio",)


def social_values(records: list[EpisodeRecord], name: str) -> list[float]:
    """The episodes' values of one social metric, where defined (successes
    only for ``SUCCESS_ONLY``)."""
    return [r.social[name] for r in records
            if r.social is not None and r.social.get(name) is not None
            and (name not in SUCCESS_ONLY or r.outcome == "success")]


def social_summary(records: list[EpisodeRecord]) -> dict:
    """``{"social": {metric: mean or None}, "who_hit_whom": {kind: total}}``, each only
    where the records carry it (files written before them: {})."""
    from mjcrowd.evaluation.social import SOCIAL_METRICS

    out = {}
    if any(r.social is not None for r in records):
        # None, not NaN, where no episode defines it (no obstacles): JSON, and equal to itself on resume.
        out["social"] = {name: _mean(values) if (values := social_values(records, name)) else None
                         for name in SOCIAL_METRICS}
    hits = [r.who_hit_whom for r in records if r.who_hit_whom is not None]
    if hits:
        out["who_hit_whom"] = {kind: sum(h[kind] for h in hits) for kind in hits[0]}
    return out
