"""The report: result files in, tables and figures out.

Runners (``evaluate``, ``gap``, ``ladder``, ``sweep``) write their files;
this package reads them (``sources``) and presents them: labels and row
order (``labels``), the one table helper and the eval and sweep tables
(``tables``), the gap's tables (``gap``), the ladder's (``ladder``), the
paper's Tables I and II (``paper``), policies compared case by case
(``comparisons``), the figures (``figures``) and ``report.md``
(``document``). It never imports a runner, and no runner imports it
(``tests/test_import_graph.py``).
"""

from mjcrowd.evaluation.report.comparisons import policy_comparisons
from mjcrowd.evaluation.report.document import WrittenReport, write_report
from mjcrowd.evaluation.report.figures import plot_gap, plot_ladder
from mjcrowd.evaluation.report.gap import format_gap_table, gap_comparison, gap_table, present_gap
from mjcrowd.evaluation.report.labels import (
    DISPLAY_NAMES, FAMILY, POLICY_ORDER, RULE_NAMES, WORLD_NAMES, ladder_label, policy_label)
from mjcrowd.evaluation.report.ladder import (
    format_ladder_table, ladder_cells, ladder_markdown, ladder_tables, present_ladder)
from mjcrowd.evaluation.report.paper import PAPER_TABLES, paper_tables
from mjcrowd.evaluation.report.sources import Skipped, load_gap_runs, load_ladder_runs
from mjcrowd.evaluation.report.tables import format_sweep_table, format_table

__all__ = [
    "DISPLAY_NAMES", "FAMILY", "PAPER_TABLES", "POLICY_ORDER", "RULE_NAMES", "WORLD_NAMES", "Skipped",
    "WrittenReport", "format_gap_table", "format_ladder_table", "format_sweep_table", "format_table",
    "gap_comparison", "gap_table", "ladder_cells", "ladder_label", "ladder_markdown", "ladder_tables",
    "load_gap_runs", "load_ladder_runs", "paper_tables", "plot_gap", "plot_ladder", "policy_comparisons",
    "policy_label", "present_gap", "present_ladder", "write_report",
]
