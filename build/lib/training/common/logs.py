"""Training logs: CSV files keyed by RL episode, and TensorBoard scalars.

A resumed run continues from its checkpoint, so rows and events written after
that checkpoint (by the run that was interrupted) are dropped: ``CsvLog.cut``
removes the rows, and TensorBoard hides the events because the writer opens
with ``purge_step`` (TensorBoard discards earlier events at or past that step).
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path

from tensorboardX import SummaryWriter

from mjcrowd.atomic import atomic_write


def open_tensorboard(log_dir: str | Path, purge_step: int) -> SummaryWriter:
    """A writer whose events replace any earlier ones at steps >= ``purge_step``."""
    # tensorboardX names the file by the second and opens it with "wb": a
    # resume within the same second would wipe the earlier file. The
    # nanoseconds keep names unique and in the order TensorBoard reads them.
    return SummaryWriter(str(log_dir), purge_step=purge_step, filename_suffix=f".{time.time_ns() % 10**9:09d}")


def write_scalars(writer: SummaryWriter, values: dict[str, float], step: int) -> None:
    """Tags carry their group (``charts/``, ``losses/``, ``validation/``,
    ``imitation/``). NaN (no successful episode to time) is left out: the CSV
    keeps it, a chart has nothing to plot."""
    for tag, value in values.items():
        if math.isfinite(value):
            writer.add_scalar(tag, float(value), step)


class CsvLog:
    """Rows appended to a CSV file; new columns are appended to the header."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def read(self) -> tuple[list[str], list[dict]]:
        if not self.path.exists():
            return [], []
        with open(self.path, newline="") as f:
            reader = csv.DictReader(f)
            return list(reader.fieldnames or []), list(reader)

    def _rewrite(self, fields: list[str], rows: list[dict]) -> None:
        def write(tmp: Path) -> None:
            with open(tmp, "w", newline="") as f:
                writer = csv.DictWriter(f, fields)
                writer.writeheader()
                writer.writerows(rows)

        atomic_write(self.path, write)

    def write(self, row: dict) -> None:
        fields, rows = self.read()
        new_fields = [k for k in row if k not in fields]
        if new_fields and self.path.exists():
            self._rewrite(fields + new_fields, rows)  # a wider header for the rows already there
        fields += new_fields
        new = not self.path.exists()
        with open(self.path, "a", newline="") as f:
            writer = csv.DictWriter(f, fields)
            if new:
                writer.writeheader()
            writer.writerow(row)

    def cut(self, last_episode: int) -> int:
        """Drop the rows past ``last_episode`` (a negative value drops all).
        Returns how many were dropped."""
        fields, rows = self.read()
        kept = [r for r in rows if int(r["episodes"]) <= last_episode]
        if len(kept) < len(rows):
            self._rewrite(fields, kept)
        return len(rows) - len(kept)
