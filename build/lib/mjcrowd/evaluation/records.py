"""The files the runners leave, by name, and how to read their episodes back.

Runners (``evaluate``, ``gap``, ``ladder``, ``sweep``) write these files and
the report (``mjcrowd.evaluation.report``) reads them; both import this
module, which imports neither.
"""

from __future__ import annotations

import json
from pathlib import Path

from mjcrowd.evaluation.metrics import EpisodeRecord

# One evaluation's directory (``mjcrowd.evaluation.run_dir``).
SPEC_FILE = "spec.json"
EPISODES_FILE = "episodes.jsonl"
SUMMARY_FILE = "summary.json"
# Beside a gap's two runs, and beside a ladder's rungs.
GAP_FILE = "gap.json"
GAP_TABLE_FILE = "gap.txt"
LADDER_FILE = "ladder.json"
LADDER_TABLE_FILE = "ladder.txt"
LADDER_FIGURE_FILE = "ladder.png"


def read_episode_file(path: str | Path) -> tuple[dict[int, EpisodeRecord], list[int]]:
    """The episodes in an ``episodes.jsonl``, by seed, and the numbers (from 1)
    of the lines that are not whole records; a missing file has neither."""
    path = Path(path)
    if not path.exists():
        return {}, []
    done, bad = {}, []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if line.strip():
            try:
                record = EpisodeRecord.from_json(json.loads(line))
            except (ValueError, TypeError, KeyError):  # JSONDecodeError is a ValueError
                bad.append(number)
                continue
            done[record.seed] = record
    return done, bad


def read_episodes(path: str | Path) -> dict[int, EpisodeRecord]:
    """The episodes in an ``episodes.jsonl``, by seed. A line that is not a
    record is skipped: a run cut short leaves its last line torn, and resuming
    plays that case again (the report, which must not drop cases, uses
    ``read_episode_file``)."""
    return read_episode_file(path)[0]
