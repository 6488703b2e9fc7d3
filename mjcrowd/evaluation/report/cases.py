"""The case browser's data: for each gap run, every case it played with its
outcome in each world, read from the worlds' episodes.jsonl.

Trajectories are not in episodes.jsonl and the report replays nothing, so a
case shows what the episodes record (outcome, time, closest gap, path, contact,
the humans' start positions) and the figures and videos whose path names that
case (``media``).
"""

from __future__ import annotations

from pathlib import Path

from mjcrowd.evaluation.report.labels import WORLD_NAMES
from mjcrowd.evaluation.report.media import Media
from mjcrowd.evaluation.report.sources import GapEpisodes


def _rounded(value, digits: int = 3):
    return round(value, digits) if isinstance(value, float) else value


def _episode(record) -> dict:
    return {"outcome": record.outcome, "time": _rounded(record.nav_time, 2), "min_gap": _rounded(record.min_gap),
            "path": _rounded(record.path_length, 2), "contact": record.contact, "disc_overlap": record.disc_overlap}


def case_browser(runs: list[dict], episodes: GapEpisodes, media: list[Media]) -> list[dict]:
    """One entry per gap run: its label, crowd size and cases (JSON-ready).
    A case's media are those naming its case number and this run's policy, or no policy."""
    entries = []
    for run in runs:
        worlds = {world: episodes(run, world) or {} for world in WORLD_NAMES}
        seeds = sorted(set().union(*worlds.values()))
        cases = []
        for seed in seeds:
            records = {world: found[seed] for world, found in worlds.items() if seed in found}
            first = next(iter(records.values()))
            cases.append({
                "case": first.case, "seed": seed,
                "humans": [[_rounded(x, 2), _rounded(y, 2)] for x, y in first.human_starts],
                "worlds": {world: _episode(record) for world, record in records.items()},
                "media": [m.path for m in media if m.case == first.case and m.policy in (run["policy"], None)]})
        entries.append({"id": Path(run["dir"]).name, "label": run["label"], "humans": run["humans"],
                        "radius": run["env_kwargs"].get("circle_radius", 4.0), "cases": cases})
    return entries
