"""The social-metric table: how each gap run treated the humans, per world.

The discomfort columns are in every summary. Any other number a summary
carries beyond the outcome columns (the social metrics that runs record as
they are added, e.g. proxemic-zone time) gets a column of its own, named by
its key, so a metric shows up here without this module naming it.
"""

from __future__ import annotations

import math

from mjcrowd.evaluation.report.labels import WORLD_NAMES
from mjcrowd.evaluation.report.tables import Table

# Summary keys shown elsewhere (outcomes, time, path) or not social.
NOT_SOCIAL = {"episodes", "success_rate", "success_rate_se", "collision_rate", "timeout_rate", "nav_time",
              "path_length", "mean_return"}
KNOWN = {"discomfort_frequency": "discomfort (fraction of steps)",
         "discomfort_mean_d_min": "d_min in discomfort (m)",
         "human_collisions": "human–human overlaps"}


def _cell(value) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return "-"
    if isinstance(value, float) and math.isnan(value):
        return "-"
    return str(value) if isinstance(value, int) else f"{value:.3f}"


def social_table(runs: list[dict]) -> Table | None:
    """One row per gap run and world; None without gap runs."""
    summaries = [(run, world, run["summaries"][world]) for run in runs for world in WORLD_NAMES]
    if not summaries:
        return None
    extra = sorted({key for _, _, s in summaries for key, value in s.items()
                    if key not in NOT_SOCIAL and key not in KNOWN and isinstance(value, (int, float))})
    keys = [*KNOWN, *extra]
    headers = ["policy", "humans", "world", *(KNOWN.get(key, key) for key in keys)]
    rows = [[run["label"], str(run["humans"]), WORLD_NAMES[world], *(_cell(s.get(key)) for key in keys)]
            for run, world, s in summaries]
    return Table("Social metrics", headers, rows,
                 "Discomfort: steps with a human closer than the discomfort distance; further columns are "
                 "the summaries' other metrics, by key.")
