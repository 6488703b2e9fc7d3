"""``report.md``, ``gap.png`` and ``ladder.png`` from the runs one level below
a directory: ``mjcrowd report --dir DIR``.

The report owns these three files. Each is rewritten from the runs it can
read, and a figure with no readable run left to draw is removed, so no file
describes runs that are no longer there. Unreadable inputs are listed (in
``WrittenReport.skipped`` and at the end of report.md); the command exits
non-zero on them unless ``--skip-bad``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from mjcrowd.atomic import atomic_write_text
from mjcrowd.evaluation.records import LADDER_FIGURE_FILE
from mjcrowd.evaluation.report.comparisons import check_baseline, policy_comparisons
from mjcrowd.evaluation.report.figures import plot_gap, plot_ladder
from mjcrowd.evaluation.report.gap import gap_table
from mjcrowd.evaluation.report.headline import headline_table
from mjcrowd.evaluation.report.labels import WORLD_NAMES
from mjcrowd.evaluation.report.ladder import ladder_tables
from mjcrowd.evaluation.report.paper import paper_tables
from mjcrowd.evaluation.report.scenarios import scenario_table
from mjcrowd.evaluation.report.social import social_table
from mjcrowd.evaluation.report.sources import (
    GapEpisodes, Skipped, gap_files, ladder_files, load_eval_runs, load_gap_runs, load_ladder_runs)

REPORT_FILE = "report.md"
GAP_FIGURE_FILE = "gap.png"


@dataclasses.dataclass(frozen=True)
class WrittenReport:
    text: str  # report.md's content
    path: Path  # report.md
    figures: list[Path]  # drawn, gap.png first
    removed: list[Path]  # old figures with no readable run left to draw
    skipped: list[Skipped]  # inputs not read, and why

    def describe(self) -> str:
        line = f"wrote {self.path} and {' and '.join(map(str, self.figures))}"
        if self.removed:
            line += f"; removed {' and '.join(map(str, self.removed))} (no readable run left to draw)"
        return line


def _remove(paths: list[Path]) -> list[Path]:
    gone = [path for path in paths if path.exists()]
    for path in gone:
        path.unlink()
    return gone


def write_report(directory: str | Path, baseline: str | None = None) -> WrittenReport:
    """Write the report of the ``*/gap.json`` and ``*/ladder.json`` below
    ``directory``. ``baseline`` (a row label or policy name): compare every
    policy with it, case by case; None compares the SACGNN family.

    Raises ValueError when there is no such file, when none can be read, or
    when no gap run is the baseline; nothing is written then (but stale
    outputs of runs that cannot be read are removed)."""
    directory = Path(directory)
    found = gap_files(directory) + ladder_files(directory)
    if not found:
        raise ValueError(f"no gap.json or ladder.json under {directory}; run `mjcrowd gap --out "
                         f"{directory}/NAME ...` or `mjcrowd ladder --out {directory}/NAME ...` first")
    skipped: list[Skipped] = []
    runs, ladders = load_gap_runs(directory, skipped), load_ladder_runs(directory, skipped)
    if not runs and not ladders:
        removed = _remove([directory / name for name in (REPORT_FILE, GAP_FIGURE_FILE, LADDER_FIGURE_FILE)])
        raise ValueError(f"none of the {len(found)} gap.json and ladder.json files under {directory} can be read: "
                         + "; ".join(map(str, skipped))
                         + (f"; removed the stale {', '.join(p.name for p in removed)}" if removed else ""))
    if baseline is not None:
        check_baseline(runs, baseline)
    parts, draw = [], []
    headline = headline_table(runs, load_eval_runs(directory, skipped), ladders)
    if headline is not None:
        parts += [f"## Headline: {headline.title}", "", headline.markdown(), "", headline.note, ""]
    if runs:
        parts += ["## Tables I and II", "", paper_tables(runs), "## The sim-to-real gap", "", gap_table(runs), ""]
        scenarios = scenario_table(runs)  # only once runs of more than circle crossing are present
        if scenarios is not None:
            parts += [f"## {scenarios.title}", "", scenarios.markdown(), ""]
        # Every run's episodes are read, compared or not, so none of them is corrupt unsaid.
        episodes = GapEpisodes(skipped)
        for run in runs:
            for world in WORLD_NAMES:
                episodes(run, world)
        comparisons = policy_comparisons(runs, baseline, episodes)
        if comparisons:
            title = ("The learned policies compared" if baseline is None
                     else f"Every policy against the baseline ({baseline})")
            parts += [f"## {title}, case by case", "", comparisons, ""]
        draw.append((plot_gap, runs, directory / GAP_FIGURE_FILE))
    if ladders:
        parts += ["## The sim-to-real ladder", "", f"![success per rung]({LADDER_FIGURE_FILE})", "",
                  ladder_tables(ladders)]
        draw.append((plot_ladder, ladders, directory / LADDER_FIGURE_FILE))
    social = social_table(runs, ladders)
    if social:
        parts += ["", "## Social metrics", "", social, ""]
    if skipped:
        parts += ["", "## Skipped inputs", "", "Not in the tables above: these files could not be read.", "",
                  *(f"- `{entry.path}`: {entry.why}" for entry in skipped), ""]
    text = "\n".join(parts)
    figures = [plot(group, path) for plot, group, path in draw]
    removed = _remove([directory / name for name, group in ((GAP_FIGURE_FILE, runs), (LADDER_FIGURE_FILE, ladders))
                       if not group])
    path = atomic_write_text(directory / REPORT_FILE, text)
    return WrittenReport(text, path, figures, removed, skipped)
