"""Tables I and II: mjcrowd's runs in both worlds beside the SH-SACGNN paper's rows.

``PAPER_TABLES`` holds the paper's Tables I and II (500 test cases, robot
invisible): success, collision and timeout as fractions, and the mean
navigation time of successful episodes in seconds. The paper has no ORCA row
at 10 humans.
"""

from __future__ import annotations

from mjcrowd.evaluation.metrics import OUTCOMES
from mjcrowd.evaluation.report import collisions
from mjcrowd.evaluation.report.labels import DISPLAY_NAMES, WORLD_NAMES
from mjcrowd.evaluation.report.tables import Table
from mjcrowd.evaluation.statistics import format_rate

PAPER_TABLES: dict[int, dict[str, tuple[float, float, float, float]]] = {
    5: {
        "orca": (0.434, 0.566, 0.000, 10.91),
        "rgl": (0.930, 0.040, 0.030, 9.98),
        "sacgnn": (0.978, 0.018, 0.004, 10.51),
        "h-sacgnn": (0.984, 0.016, 0.000, 11.49),
        "sh-sacgnn": (0.994, 0.006, 0.000, 10.98),
    },
    10: {
        "rgl": (0.886, 0.056, 0.058, 12.55),
        "sacgnn": (0.951, 0.039, 0.010, 12.51),
        "h-sacgnn": (0.968, 0.030, 0.002, 12.82),
        "sh-sacgnn": (0.984, 0.016, 0.000, 12.15),
    },
}

HEADERS = ["method", "world", "success [95 %]", "collision [95 %]", "timeout [95 %]", "time (s)"]


def rate_cells(summary: dict) -> list[str]:
    """Success, collision and timeout with their Wilson 95 % intervals, and the time."""
    return [*(format_rate(summary[f"{o}_rate"], summary["episodes"]) for o in OUTCOMES), f"{summary['nav_time']:.2f}"]


def _paper_cells(values) -> list[str]:
    return [f"{v:.3f}" for v in values[:3]] + [f"{values[3]:.2f}"]


PAPER_NOTE = "Rates with Wilson 95 % intervals; the paper's rows as published (no interval)."


def paper_table_list(runs: list[dict]) -> list[Table]:
    """Table I (5 humans) and Table II (10 humans), and one per other crowd size:
    mjcrowd in both worlds, then the paper."""
    tables = []
    for humans in sorted({r["humans"] for r in runs}):
        number = {5: "Table I: ", 10: "Table II: "}.get(humans, "")
        group = [run for run in runs if run["humans"] == humans]
        obstacles = collisions.shows_obstacles((run["env_kwargs"], run["summaries"].values()) for run in group)
        who = collisions.shows_who_hit_whom(s for run in group for s in run["summaries"].values())
        extra = [*([collisions.obstacle_cell] if obstacles else []), *([collisions.who_hit_whom_cell] if who else [])]
        rows = [[run["label"], name, *rate_cells(s := run["summaries"][world]), *(cell(s) for cell in extra)]
                for run in group for world, name in WORLD_NAMES.items()]
        rows += [[f"*{DISPLAY_NAMES[method]} (paper)*", "holonomic", *_paper_cells(values), *("-" for _ in extra)]
                 for method, values in PAPER_TABLES.get(humans, {}).items()]
        headers = [*HEADERS, *(["collision: " + collisions.OBSTACLE_HEADER] if obstacles else []),
                   *([collisions.WHO_HIT_WHOM_HEADER] if who else [])]
        tables.append(Table(f"{number}{humans} humans", headers, rows, PAPER_NOTE))
    return tables


def paper_tables(runs: list[dict]) -> str:
    """Tables I and II as markdown."""
    out = []
    for table in paper_table_list(runs):
        out += [f"### {table.title}", "", table.markdown(), ""]
    return "\n".join([*out, PAPER_NOTE, ""])
