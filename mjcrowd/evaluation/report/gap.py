"""The gap's tables: ``mjcrowd gap``'s printed one (``gap.txt``) and the
report's, one row per policy and crowd size, with the gap as a paired comparison."""

from __future__ import annotations

from pathlib import Path

from mjcrowd.atomic import atomic_write_text
from mjcrowd.evaluation.metrics import OUTCOMES
from mjcrowd.evaluation.records import GAP_TABLE_FILE
from mjcrowd.evaluation.report import collisions
from mjcrowd.evaluation.report.tables import SUMMARY_COLUMNS, markdown, paired_change
from mjcrowd.evaluation.statistics import format_p, format_rate, paired_from_counts

# The pair statistics below the summary rows: label, key in gap.json's "pairs", format, note.
_PAIR_ROWS = (
    ("path length ratio", "path_length_ratio", "{:.3f}", "mujoco / holonomic, cases both succeed"),
    ("nav time delta (s)", "nav_time_delta", "{:+.2f}", "cases both succeed"),
    ("tracking error mean (m)", "tracking_error_mean", "{:.3f}", "commanded point vs position one step later"),
    ("tracking error max (m)", "tracking_error_max", "{:.3f}", ""),
    ("turn rate mean (rad/s)", "omega_mean", "{:.2f}", "|yaw rate|"),
    ("turn rate max (rad/s)", "omega_max", "{:.2f}", ""),
    ("wheel speed mean (rad/s)", "wheel_speed_mean", "{:.1f}", "|measured wheel speed|"),
    ("wheel speed max (rad/s)", "wheel_speed_max", "{:.1f}", ""),
    ("max human speed (m/s)", "human_speed_max", "{:.2f}", ""),
    ("episodes with contact", "episodes_with_contact", "{:.3f}", "robot and human geoms touched"),
    ("episodes with disc overlap", "episodes_with_disc_overlap", "{:.3f}", "benchmark discs (0.3 m) overlapped"),
    ("collisions with contact", "collisions_with_contact", "{:d}", "of the MuJoCo collisions"),
    ("collisions, disc only", "collisions_disc_only", "{:d}", "no geom contact"),
)


def format_gap_table(label: str, summaries: dict[str, dict], pairs: dict) -> str:
    h, m = summaries["holonomic"], summaries["mujoco"]
    lines = [f"sim-to-real gap: {label}", f"{'metric':<28}{'holonomic':>11}{'mujoco':>11}{'delta':>11}"]
    for name, key, fmt in SUMMARY_COLUMNS:
        a, b = h[key], m[key]
        lines.append(f"{name:<28}{fmt.format(a):>11}{fmt.format(b):>11}{fmt.format(b - a):>11}")
    lines.append("")
    lines.append(f"{'outcome agreement':<28}{pairs['outcome_agreement']:>11.3f}   (same outcome, case by case)")
    changed = {k: v for k, v in pairs["confusion"].items() if v and k.split("->")[0] != k.split("->")[1]}
    lines.append(f"{'outcome changes':<28}   " + (", ".join(f"{k} {v}" for k, v in changed.items()) or "none"))
    for name, key, fmt, note in _PAIR_ROWS:
        lines.append(f"{name:<28}{fmt.format(pairs[key]):>11}   {note}")
    return "\n".join(lines)


def present_gap(run: dict, seeds: list[int], out_dir: str | Path | None = None) -> str:
    """The printed table of a gap run (``run_gap``'s gap.json payload, on
    ``seeds``); with ``out_dir``, also written there as gap.txt."""
    label = (f"{run['policy']}, {run['env_kwargs'].get('n_humans', 5)} humans, {len(seeds)} cases "
             f"(seeds {seeds[0]}-{seeds[-1]})")
    table = format_gap_table(label, run["summaries"], run["pairs"])
    if out_dir is not None:
        atomic_write_text(Path(out_dir) / GAP_TABLE_FILE, table + "\n")
    return table


def gap_comparison(run: dict):
    """The gap in success as a paired comparison: MuJoCo against holonomic on the same cases,
    from gap.json's per-case outcome table (``statistics.PairedComparison``)."""
    confusion = run["pairs"]["confusion"]
    count = lambda a, b: confusion.get(f"{a}->{b}", 0)
    others = [o for o in OUTCOMES if o != "success"]
    return paired_from_counts(run["pairs"]["cases"], sum(count("success", o) for o in OUTCOMES),
                              lost=sum(count("success", o) for o in others),
                              gained=sum(count(o, "success") for o in others))


GAP_HEADERS = ["policy", "humans", "success holonomic [95 %]", "success MuJoCo [95 %]", "change [paired 95 %]",
               "McNemar p", "outcome agreement", "tracking error mean (m)", "turn rate mean (rad/s)",
               "episodes with contact", "MuJoCo collisions: with contact / disc only"]


GAP_NOTE = ("Change: MuJoCo minus holonomic success, paired by case (normal interval of the per-case "
            "differences); McNemar: exact two-sided test on the cases whose success differs.")


def _extra_columns(runs: list[dict]) -> tuple[bool, bool]:
    """Whether the table shows MuJoCo's obstacle collisions, and who hit whom (``report.collisions``)."""
    mujoco = [run["summaries"]["mujoco"] for run in runs]
    return (collisions.shows_obstacles((run["env_kwargs"], [s]) for run, s in zip(runs, mujoco)),
            collisions.shows_who_hit_whom(mujoco))


def gap_headers(runs: list[dict]) -> list[str]:
    """GAP_HEADERS, then MuJoCo's obstacle collisions and who hit whom where the runs have them."""
    obstacles, who = _extra_columns(runs)
    return [*GAP_HEADERS, *(["MuJoCo collisions: " + collisions.OBSTACLE_HEADER] if obstacles else []),
            *(["MuJoCo who hit whom: " + collisions.WHO_HIT_WHOM_HEADER] if who else [])]


def gap_rows(runs: list[dict]) -> list[list[str]]:
    """One row per policy and crowd size: the success it loses and what the loss is made of."""
    rows = []
    obstacles, who = _extra_columns(runs)
    for run in runs:
        h, m, p = run["summaries"]["holonomic"], run["summaries"]["mujoco"], run["pairs"]
        paired = gap_comparison(run)
        rows.append([
            run["label"], str(run["humans"]), format_rate(h["success_rate"], h["episodes"]),
            format_rate(m["success_rate"], m["episodes"]), paired_change(paired), format_p(paired.p_mcnemar),
            f"{p['outcome_agreement']:.3f}", f"{p['tracking_error_mean']:.3f}", f"{p['omega_mean']:.2f}",
            f"{p['episodes_with_contact']:.3f}", f"{p['collisions_with_contact']} / {p['collisions_disc_only']}",
            *([collisions.obstacle_cell(m)] if obstacles else []), *([collisions.who_hit_whom_cell(m)] if who else [])])
    return rows


def gap_table(runs: list[dict]) -> str:
    return "\n".join([markdown(gap_headers(runs), gap_rows(runs)), "", GAP_NOTE])
