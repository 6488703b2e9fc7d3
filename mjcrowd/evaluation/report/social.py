"""The report's "social metrics" table: per run and world (gap runs) or rung
(ladders), each social metric's mean over the episodes with its 95 %
percentile-bootstrap interval (``statistics.bootstrap_mean_interval``), and
who hit whom in the physical worlds. Runs whose episodes carry no social
metrics (files written before them) have no row; with none, no table."""

from __future__ import annotations

from pathlib import Path

from mjcrowd.evaluation.metrics import social_values
from mjcrowd.evaluation.records import EPISODES_FILE, read_episode_file
from mjcrowd.evaluation.report.labels import WORLD_NAMES, ladder_label
from mjcrowd.evaluation.report.tables import Table, markdown
from mjcrowd.evaluation.social import PERSON_INTO_ROBOT, ROBOT_INTO_PERSON, SOCIAL_METRICS
from mjcrowd.evaluation.statistics import bootstrap_mean_interval, format_interval

COLUMNS = {  # metric -> (header, number format)
    "personal_space_compliance": ("compliance", "{:.3f}"),
    "intimate_fraction": ("intimate", "{:.3f}"),
    "personal_fraction": ("personal", "{:.3f}"),
    "social_fraction": ("social", "{:.3f}"),
    "min_time_to_collision": ("min TTC (s)", "{:.2f}"),
    "path_irregularity": ("irregularity (rad/m)", "{:.3f}"),
    "jerk": ("jerk (m/s³)", "{:.2f}"),
    "path_length_ratio": ("path ratio (successes)", "{:.3f}"),
    "time_not_moving": ("not moving (s)", "{:.2f}"),
    "obstacle_clearance": ("obstacle clearance (m)", "{:.3f}"),
}
assert tuple(COLUMNS) == SOCIAL_METRICS  # one column per metric, in order
HEADERS = ["run", "where", "episodes", *(header for header, _ in COLUMNS.values()), "robot→person / person→robot"]


def mean_cell(values: list[float], spec: str) -> str:
    """``mean [low, high]``; ``-`` without values."""
    if not values:
        return "-"
    mean = sum(values) / len(values)
    return f"{spec.format(mean)} {format_interval(*bootstrap_mean_interval(values), spec)}"


def social_row(label: str, where: str, records: list) -> list[str] | None:
    """One row of the table, or None when no episode has social metrics."""
    if not any(r.social is not None for r in records):
        return None
    hits = [r.who_hit_whom for r in records if r.who_hit_whom is not None]
    who = (f"{sum(h[ROBOT_INTO_PERSON] for h in hits)} / {sum(h[PERSON_INTO_ROBOT] for h in hits)}"
           if hits else "-")
    cells = [mean_cell(social_values(records, name), spec) for name, (_, spec) in COLUMNS.items()]
    return [label, where, str(len(records)), *cells, who]


def _records(path: Path) -> list:
    records, _ = read_episode_file(path)  # torn lines are the other tables' to report
    return list(records.values())


def _rows(runs: list[dict], ladders: list[dict]) -> list[list[str]]:
    rows = []
    for run in runs:
        for world in WORLD_NAMES:
            records = _records(Path(run["dir"]) / world / EPISODES_FILE)
            rows.append(social_row(f"{run['label']} ({run['humans']} humans)", WORLD_NAMES[world], records))
    for ladder in ladders:
        for rung in ladder["rungs"]:
            if rung["same_as"] is None and "path" in ladder:
                records = _records(Path(ladder["path"]).parent / rung["dir"] / EPISODES_FILE)
                rows.append(social_row(f"{ladder_label(ladder)} ({ladder['humans']} humans)", rung["name"], records))
    return [row for row in rows if row is not None]


CAPTION = ("Per-episode means with 95 % percentile-bootstrap intervals (docs/social-metrics.md); "
           "who hit whom: contacts that began, physical worlds only.")


def social_metrics_table(runs: list[dict], ladders: list[dict]) -> Table | None:
    """The table as cells (the HTML page's); None when no episode has social metrics."""
    rows = _rows(runs, ladders)
    return Table("Social metrics", HEADERS, rows, CAPTION) if rows else None


def social_table(runs: list[dict], ladders: list[dict]) -> str:
    """The markdown table over gap runs (each world) and ladders (each rung
    played); "" when no episode has social metrics."""
    rows = _rows(runs, ladders)
    if not rows:
        return ""
    return "\n".join([f"*{CAPTION}*", "", markdown(HEADERS, rows)])
