"""The one table helper (fixed-width text and markdown), and the tables of
summaries that ``mjcrowd eval`` and ``mjcrowd sweep`` print."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

from mjcrowd.evaluation.metrics import OUTCOMES
from mjcrowd.evaluation.statistics import format_interval, format_rate

# A summary's columns in ``format_table`` and the gap's console table: header, key, format.
SUMMARY_COLUMNS = (
    ("success", "success_rate", "{:.3f}"),
    ("collision", "collision_rate", "{:.3f}"),
    ("timeout", "timeout_rate", "{:.3f}"),
    ("time (s)", "nav_time", "{:.2f}"),
    ("discomfort", "discomfort_frequency", "{:.3f}"),
    ("d_min disc. (m)", "discomfort_mean_d_min", "{:.3f}"),
    ("path (m)", "path_length", "{:.2f}"),
    ("h-h coll.", "human_collisions", "{:d}"),
)


def fixed_width(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Columns as wide as their widest cell: the first left-aligned, the rest
    right-aligned, under a rule of dashes."""
    widths = [max([len(h), *(len(row[i]) for row in rows)]) for i, h in enumerate(headers)]

    def line(cells):
        return "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths)))
    return "\n".join([line(headers), line(["-" * w for w in widths]), *(line(row) for row in rows)])


def markdown_row(cells: Sequence[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def markdown(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    return "\n".join([markdown_row(headers), "|" + "---|" * len(headers), *(markdown_row(row) for row in rows)])


@dataclasses.dataclass(frozen=True)
class Table:
    """A table as cells, so report.md and the HTML page show the same rows."""

    title: str
    headers: list[str]
    rows: list[list[str]]
    note: str = ""

    def markdown(self) -> str:
        return markdown(self.headers, self.rows)


def paired_change(paired) -> str:
    """A ``statistics.PairedComparison``'s difference with its paired interval."""
    return f"{paired.difference:+.3f} {format_interval(paired.low, paired.high, '{:+.3f}')}"


def format_table(rows: Sequence[tuple[str, dict]]) -> str:
    """``mjcrowd eval``'s table: one row per (label, summary)."""
    body = [[label, *(fmt.format(summary[key]) for _, key, fmt in SUMMARY_COLUMNS)] for label, summary in rows]
    return fixed_width(["method", *(header for header, _, _ in SUMMARY_COLUMNS)], body)


def format_sweep_table(summaries: Mapping[str, dict]) -> str:
    """``mjcrowd sweep``'s table: each cell's rates with Wilson 95 % intervals."""
    headers = ["cell", "episodes", "success (95 %)", "collision (95 %)", "timeout (95 %)", "time (s)"]
    body = [[name, str(s["episodes"]), *(format_rate(s[f"{o}_rate"], s["episodes"]) for o in OUTCOMES),
             f"{s['nav_time']:.2f}"] for name, s in summaries.items()]
    return fixed_width(headers, body)
