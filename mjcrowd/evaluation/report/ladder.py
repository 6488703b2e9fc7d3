"""The ladder's tables: ``mjcrowd ladder``'s printed one (``ladder.txt``),
its markdown form, and the report's success-per-rung tables over many runs."""

from __future__ import annotations

import math
from pathlib import Path

from mjcrowd.atomic import atomic_write_text
from mjcrowd.evaluation.records import LADDER_FIGURE_FILE, LADDER_TABLE_FILE
from mjcrowd.evaluation.report import collisions
from mjcrowd.evaluation.report.figures import plot_ladder
from mjcrowd.evaluation.report.labels import ladder_label
from mjcrowd.evaluation.report.tables import Table, fixed_width, markdown

LADDER_HEADERS = ["rung", "radius (m)", "success", "Δ success (95 %)", "collision", "Δ collision", "timeout",
                  "time (s)", "recall", "pos RMSE (m)", "vel RMSE (m/s)", "id switches", "false tracks"]


def _fmt(value, spec: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return spec.format(value)


def _extra_columns(run: dict) -> tuple[bool, bool]:
    """Whether a ladder's table shows obstacle collisions, and who hit whom (``report.collisions``)."""
    summaries = [row["summary"] for row in run["rungs"]]
    return (collisions.shows_obstacles([(run.get("env_kwargs", {}), summaries)]),
            collisions.shows_who_hit_whom(summaries))


def ladder_headers(run: dict) -> list[str]:
    """LADDER_HEADERS, then obstacle collisions and who hit whom where the rungs have them."""
    obstacles, who = _extra_columns(run)
    return [*LADDER_HEADERS, *(["collision: " + collisions.OBSTACLE_HEADER] if obstacles else []),
            *([collisions.WHO_HIT_WHOM_HEADER] if who else [])]


def ladder_rows(run: dict) -> list[list[str]]:
    obstacles, who = _extra_columns(run)
    return [[*ladder_cells(row), *([collisions.obstacle_cell(row["summary"])] if obstacles else []),
             *([collisions.who_hit_whom_cell(row["summary"])] if who else [])] for row in run["rungs"]]


def ladder_cells(row: dict) -> list[str]:
    """The cells of one rung: radius, outcomes, change, perception metrics."""
    s, c, p = row["summary"], row["change"], row["perception"] or {}
    change = "" if c is None else f"{c['success_rate']:+.3f} ± {1.96 * c['success_rate_se']:.3f}"
    name = row["name"] if row["same_as"] is None else f"{row['name']} (= {row['same_as']})"
    return [name, f"{row['robot_radius']:.3f}", f"{s['success_rate']:.3f}", change or "-",
            f"{s['collision_rate']:.3f}", _fmt(None if c is None else c["collision_rate"], "{:+.3f}"),
            f"{s['timeout_rate']:.3f}", _fmt(s["nav_time"], "{:.2f}"),
            _fmt(p.get("recall"), "{:.3f}"), _fmt(p.get("position_rmse"), "{:.3f}"),
            _fmt(p.get("velocity_rmse"), "{:.3f}"), _fmt(p.get("id_switches"), "{:d}"),
            _fmt(p.get("false_tracks"), "{:d}")]


def _caption(run: dict) -> str:
    what = "each factor alone vs bare-mujoco" if run["mode"] == "factors" else "each rung vs the one before"
    return (f"sim-to-real ladder: {ladder_label(run)}, {run['humans']} humans, {run['cases']} cases "
            f"(seeds {run['seeds'][0]}-{run['seeds'][1]}); Δ: {what}, paired by case; "
            f"robot radius: {run['footprint']['why']}{_robot_note(run)}")


def _robot_note(run: dict) -> str:
    """The robot and the v_pref it was told (ladder.json's "robot"; older files have none)."""
    robot = run.get("robot")
    if not robot:
        return ""
    return (f"; robot {robot['name']}, v_pref {robot['v_pref']:g} m/s "
            f"(its top speed {robot['top_speed']:g} m/s)")


def format_ladder_table(run: dict) -> str:
    return "\n".join([_caption(run), fixed_width(ladder_headers(run), ladder_rows(run))])


def ladder_markdown(run: dict) -> str:
    return "\n".join([f"*{_caption(run)}*", "", markdown(ladder_headers(run), ladder_rows(run))])


def present_ladder(run: dict, out_dir: str | Path | None = None) -> str:
    """The printed table of a ladder run (``run_ladder``'s ladder.json payload);
    with ``out_dir``, also written there as ladder.txt, with ladder.png."""
    table = format_ladder_table(run)
    if out_dir is not None:
        atomic_write_text(Path(out_dir) / LADDER_TABLE_FILE, table + "\n")
        plot_ladder([run], Path(out_dir) / LADDER_FIGURE_FILE)
    return table


LADDER_MODES = (("ladder", "Success per rung"), ("factors", "Single factors on bare MuJoCo: success"))


def success_per_rung(runs: list[dict]) -> list[Table]:
    """One table per mode: a row per policy and crowd size, a column per rung."""
    tables = []
    for mode, title in LADDER_MODES:
        group = [r for r in runs if r["mode"] == mode]
        if not group:
            continue
        names = list(dict.fromkeys(row["name"] for run in group for row in run["rungs"]))
        rows = []
        for run in group:
            cells = {row["name"]: f"{row['summary']['success_rate']:.3f}" for row in run["rungs"]}
            radii = sorted({f"{row['robot_radius']:.3f}" for row in run["rungs"]})
            rows.append([ladder_label(run), str(run["humans"]), " / ".join(radii), *(cells.get(n, "-") for n in names)])
        tables.append(Table(title, ["policy", "humans", "robot radius", *names], rows))
    return tables


def rung_table(run: dict) -> Table:
    """One ladder run rung by rung, its caption as the title."""
    return Table(_caption(run), ladder_headers(run), ladder_rows(run))


def ladder_tables(runs: list[dict]) -> str:
    """Success per rung (one row per policy and crowd size), then each run's full table."""
    out = []
    for table in success_per_rung(runs):
        out += [f"### {table.title}", "", table.markdown(), ""]
    out += ["### Rung by rung", ""]
    for run in runs:
        out += [ladder_markdown(run), ""]
    return "\n".join(out)
