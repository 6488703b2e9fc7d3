"""``index.html``: the report as one static page, ``mjcrowd report --html``.

The page reads nothing at view time but its own folder: the tables are in
the HTML, Plotly's JavaScript is copied beside it (``assets/plotly.min.js``,
from the plotly package, so the page works from disk with no network), and
videos and figures are linked by paths relative to the page. It is made with
Jinja2 from ``templates/`` and shows the same rows as report.md (the
``Table``s of ``paper``, ``gap``, ``ladder`` and ``comparisons``), plus the
headline table, the social-metric and per-scenario tables, the ladder as
interactive plots, each policy's media and a case browser (``cases``).
"""

from __future__ import annotations

import dataclasses
import datetime
from pathlib import Path

from mjcrowd.atomic import atomic_write_text
from mjcrowd.evaluation.report.cases import case_browser
from mjcrowd.evaluation.report.comparisons import HEADERS as COMPARISON_HEADERS
from mjcrowd.evaluation.report.comparisons import check_baseline, comparison_rows
from mjcrowd.evaluation.report.document import GAP_FIGURE_FILE
from mjcrowd.evaluation.report.gap import GAP_NOTE, gap_headers, gap_rows
from mjcrowd.evaluation.report.headline import RUNG_ORDER, headline_cells, headline_table
from mjcrowd.evaluation.report.labels import DISPLAY_NAMES
from mjcrowd.evaluation.report.ladder import rung_table, success_per_rung
from mjcrowd.evaluation.report.ladder_plots import headline_figures, ladder_figures
from mjcrowd.evaluation.report.media import Media, find_media
from mjcrowd.evaluation.report.paper import paper_table_list
from mjcrowd.evaluation.report.scenarios import scenario_table
from mjcrowd.evaluation.report.social import social_metrics_table
from mjcrowd.evaluation.report.sources import (
    GapEpisodes, Skipped, load_eval_runs, load_gap_runs, load_ladder_runs)
from mjcrowd.evaluation.report.tables import Table
from mjcrowd.evaluation.report.versions import mixed_versions, run_versions

PAGE_FILE = "index.html"
ASSETS_DIR = "assets"  # beside the page; the media search skips it
PLOTLY_FILE = "plotly.min.js"
UNNAMED = "Several policies, or none named"  # media whose path names no one policy


@dataclasses.dataclass(frozen=True)
class WrittenPage:
    path: Path  # index.html
    skipped: list[Skipped]  # inputs not read, and why (also listed on the page)
    warnings: list[str]  # what the reader must know before comparing (also on the page)


def _copy_plotly(directory: Path) -> str:
    """Plotly's bundled JavaScript beside the page (rewritten only when it
    changed: it is ~4.8 MB); returns its path relative to the page."""
    from plotly.offline import get_plotlyjs

    path = directory / ASSETS_DIR / PLOTLY_FILE
    script = get_plotlyjs()
    if not path.exists() or path.read_text(encoding="utf-8") != script:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, script)
    return f"{ASSETS_DIR}/{PLOTLY_FILE}"


def _media_by_policy(media: list[Media]) -> list[tuple[str, list[Media]]]:
    groups: dict[str, list[Media]] = {}
    for item in media:
        groups.setdefault(DISPLAY_NAMES.get(item.policy, item.policy) if item.policy else UNNAMED, []).append(item)
    # Videos first within a policy; the unnamed group last.
    return sorted(((name, sorted(items, key=lambda m: (m.kind != "video", m.path))) for name, items in groups.items()),
                  key=lambda group: (group[0] == UNNAMED, group[0]))


def _plots(figures: list[tuple[str, object]], prefix: str) -> list[tuple[str, str]]:
    """[(title, the figure's HTML div)]; Plotly's script is loaded once by the page."""
    return [(title, fig.to_html(full_html=False, include_plotlyjs=False, div_id=f"{prefix}-{i}",
                                config={"displaylogo": False, "responsive": True}))
            for i, (title, fig) in enumerate(figures)]


def _environment():
    import jinja2

    return jinja2.Environment(loader=jinja2.PackageLoader("mjcrowd.evaluation.report", "templates"),
                              autoescape=jinja2.select_autoescape(enabled_extensions=("j2",)),
                              undefined=jinja2.StrictUndefined, trim_blocks=False)


def page_context(directory: Path, baseline: str | None, skipped: list[Skipped]) -> dict:
    """What the template shows, from the runs below ``directory``."""
    runs, ladders = load_gap_runs(directory, skipped), load_ladder_runs(directory, skipped)
    evals = load_eval_runs(directory, skipped)
    if not runs and not ladders and not evals:
        raise ValueError(f"no readable run under {directory} to put on a page (no */gap.json, */ladder.json or "
                         f"*/summary.json that can be read); run `mjcrowd gap`, `mjcrowd ladder` or `mjcrowd eval` "
                         f"with --out {directory}/NAME first")
    if baseline is not None:
        check_baseline(runs, baseline)
    episodes = GapEpisodes(skipped)
    policies = sorted({run["policy"] for run in [*runs, *ladders, *evals]} | set(DISPLAY_NAMES))
    media = find_media(directory, policies, skip=(ASSETS_DIR,))
    comparisons = comparison_rows(runs, baseline, episodes)
    gap = Table("One row per policy and crowd size", gap_headers(runs), gap_rows(runs), GAP_NOTE) if runs else None
    sections = {
        "headline": headline_table(runs, evals, ladders),
        "headline_plots": _plots(headline_figures(headline_cells(runs, evals, ladders), RUNG_ORDER), "headline-plot"),
        "ladder_plots": _plots(ladder_figures(ladders), "ladder-plot"),
        "ladder_tables": success_per_rung(ladders),
        "rung_tables": [rung_table(run) for run in ladders],
        "paper": paper_table_list(runs),
        "gap": gap,
        "gap_figure": GAP_FIGURE_FILE if runs and (directory / GAP_FIGURE_FILE).exists() else None,
        "comparisons": Table("Policies compared case by case" if baseline is None
                             else f"Every policy against the baseline ({baseline})",
                             COMPARISON_HEADERS, comparisons) if comparisons else None,
        "scenarios": scenario_table(runs),
        "social": social_metrics_table(runs, ladders),
        "cases": case_browser(runs, episodes, media),
        "media": _media_by_policy(media),
    }
    names = {"headline": "Headline", "ladder_plots": "Ladder", "paper": "Tables I/II", "gap": "Gap",
             "scenarios": "Scenarios", "social": "Social metrics", "cases": "Case browser", "media": "Media"}
    anchors = {"ladder_plots": "ladder"}
    warning = mixed_versions(directory)
    return {**sections, "title": str(directory), "versions": list(run_versions(directory)),
            "written": datetime.datetime.now().strftime("%Y-%m-%d %H:%M"),
            "contents": [(anchors.get(key, key), name) for key, name in names.items() if sections[key]],
            "warnings": [warning] if warning else [], "skipped": skipped}


def write_page(directory: str | Path, baseline: str | None = None) -> WrittenPage:
    """Write ``directory/index.html`` (and its assets) from the runs below it.
    Raises ValueError when no run can be read, or no gap run is the baseline."""
    directory = Path(directory)
    skipped: list[Skipped] = []
    context = page_context(directory, baseline, skipped)
    context["plotly_src"] = _copy_plotly(directory) if context["ladder_plots"] or context["headline_plots"] else None
    html = _environment().get_template("page.html.j2").render(context)
    return WrittenPage(atomic_write_text(directory / PAGE_FILE, html), skipped, context["warnings"])
