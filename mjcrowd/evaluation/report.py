"""Tables I and II and the gap table, gathered from ``mjcrowd gap`` outputs,
and the ladder tables from ``mjcrowd ladder`` outputs (``*/ladder.json``).

``make eval`` runs one ``mjcrowd gap`` per policy and crowd size into
``outputs/eval/<name>/``; ``mjcrowd report --dir outputs/eval`` reads every
``gap.json`` below it and writes ``report.md`` (the paper-format tables next
to the paper's figures, the gap table and the paired comparisons of the
learned policies) and ``gap.png``.

Every rate carries its Wilson 95 % interval. The gap is a paired comparison
(the same cases in both worlds): the change in success with its paired 95 %
interval and McNemar's exact p, from the per-case outcome table in
``gap.json``. Policies are compared the same way, case by case, from the
runs' ``episodes.jsonl`` (``mjcrowd.evaluation.statistics``).
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np

from mjcrowd.evaluation.metrics import OUTCOMES
from mjcrowd.evaluation.paper_results import DISPLAY_NAMES, PAPER_TABLES
from mjcrowd.evaluation.statistics import (
    format_interval,
    format_p,
    format_rate,
    paired_from_counts,
    paired_records,
    rate_interval,
)

WORLD_NAMES = {"holonomic": "holonomic", "mujoco": "MuJoCo"}
# Rows in the order the paper lists its methods.
_ORDER = ("orca", "straight", "sarl", "rgl", "sacgnn", "h-sacgnn", "sh-sacgnn")
# Compared with each other case by case, at each crowd size and in each world.
FAMILY = ("sacgnn", "h-sacgnn", "sh-sacgnn")


# How a decision rule reads in a row label (mjcrowd.policies.decision_rules).
RULE_NAMES = {"mean": "mean action", "selection": "samples + selection", "turn-aware": "turn-aware selection"}


def policy_label(policy: str, policy_kwargs: dict) -> str:
    label = DISPLAY_NAMES.get(policy, policy)
    if policy_kwargs.get("trained_world", "holonomic") != "holonomic":
        world = policy_kwargs["trained_world"]
        # A world: fine-tuned there from a holonomic run; a rung: trained on it.
        label += f" (fine-tuned in {WORLD_NAMES[world]})" if world in WORLD_NAMES else f" (trained on {world})"
    if policy_kwargs.get("checkpoint"):
        label += f" ({Path(policy_kwargs['checkpoint']).name})"
    # A rule is in the kwargs when it is not the variant's default (or was asked for).
    rule = "mean" if policy_kwargs.get("deterministic") else policy_kwargs.get("rule")
    if rule is not None:
        label += f" [{RULE_NAMES.get(rule, rule)}]"
    return label


def load_gap_runs(directory: str | Path) -> list[dict]:
    """Every gap.json below ``directory``, each with its row label."""
    runs = []
    for path in sorted(Path(directory).glob("*/gap.json")):
        run = json.loads(path.read_text())
        run["label"] = policy_label(run["policy"], run["policy_kwargs"])
        run["humans"] = run["env_kwargs"].get("n_humans", 5)
        run["dir"] = str(path.parent)
        runs.append(run)
    if not runs:
        raise ValueError(f"no gap.json under {directory}; run `mjcrowd gap --out {directory}/NAME ...` first")

    def key(run):
        rank = _ORDER.index(run["policy"]) if run["policy"] in _ORDER else len(_ORDER)
        return run["humans"], rank, run["label"]
    return sorted(runs, key=key)


def _cells(s: dict) -> list[str]:
    """Success, collision and timeout with their Wilson 95 % intervals, and the time."""
    return [*(format_rate(s[f"{o}_rate"], s["episodes"]) for o in OUTCOMES), f"{s['nav_time']:.2f}"]


def _paper_cells(values) -> list[str]:
    return [f"{v:.3f}" for v in values[:3]] + [f"{values[3]:.2f}"]


def paper_tables(runs: list[dict]) -> str:
    """Table I (5 humans) and Table II (10 humans): mjcrowd in both worlds, then the paper."""
    out = []
    for humans in sorted({r["humans"] for r in runs}):
        number = {5: "Table I: ", 10: "Table II: "}.get(humans, "")
        out.append(f"### {number}{humans} humans")
        out.append("")
        out.append("| method | world | success [95 %] | collision [95 %] | timeout [95 %] | time (s) |")
        out.append("|---|---|---|---|---|---|")
        for run in (r for r in runs if r["humans"] == humans):
            for world, name in WORLD_NAMES.items():
                out.append("| " + " | ".join([run["label"], name, *_cells(run["summaries"][world])]) + " |")
        for method, values in PAPER_TABLES.get(humans, {}).items():
            out.append("| " + " | ".join([f"*{DISPLAY_NAMES[method]} (paper)*", "holonomic",
                                          *_paper_cells(values)]) + " |")
        out.append("")
    out.append("Rates with Wilson 95 % intervals; the paper's rows as published (no interval).")
    out.append("")
    return "\n".join(out)


def gap_comparison(run: dict):
    """The gap in success as a paired comparison: MuJoCo against holonomic on the same cases,
    from gap.json's per-case outcome table (``statistics.PairedComparison``)."""
    confusion = run["pairs"]["confusion"]
    count = lambda a, b: confusion.get(f"{a}->{b}", 0)
    others = [o for o in OUTCOMES if o != "success"]
    return paired_from_counts(run["pairs"]["cases"], sum(count("success", o) for o in OUTCOMES),
                              lost=sum(count("success", o) for o in others),
                              gained=sum(count(o, "success") for o in others))


def _change(paired) -> str:
    return f"{paired.difference:+.3f} {format_interval(paired.low, paired.high, '{:+.3f}')}"


def gap_table(runs: list[dict]) -> str:
    """One row per policy and crowd size: the success it loses and what the loss is made of."""
    out = ["| policy | humans | success holonomic [95 %] | success MuJoCo [95 %] | change [paired 95 %] "
           "| McNemar p | outcome agreement | tracking error mean (m) | turn rate mean (rad/s) "
           "| episodes with contact | MuJoCo collisions: with contact / disc only |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for run in runs:
        h, m, p = run["summaries"]["holonomic"], run["summaries"]["mujoco"], run["pairs"]
        paired = gap_comparison(run)
        out.append("| " + " | ".join([
            run["label"], str(run["humans"]), format_rate(h["success_rate"], h["episodes"]),
            format_rate(m["success_rate"], m["episodes"]), _change(paired), format_p(paired.p_mcnemar),
            f"{p['outcome_agreement']:.3f}", f"{p['tracking_error_mean']:.3f}", f"{p['omega_mean']:.2f}",
            f"{p['episodes_with_contact']:.3f}", f"{p['collisions_with_contact']} / {p['collisions_disc_only']}"])
            + " |")
    out += ["", "Change: MuJoCo minus holonomic success, paired by case (normal interval of the per-case "
                "differences); McNemar: exact two-sided test on the cases whose success differs."]
    return "\n".join(out)


def _episodes(run: dict, world: str, cache: dict) -> dict | None:
    """A gap run's episodes in one world, by seed (None when its episodes.jsonl is missing)."""
    from mjcrowd.evaluation.run_dir import EPISODES_FILE, read_episodes

    key = (run["dir"], world)
    if key not in cache:
        path = Path(run["dir"]) / world / EPISODES_FILE
        cache[key] = read_episodes(path) if path.exists() else None
    return cache[key]


def policy_comparisons(runs: list[dict], family=FAMILY) -> str:
    """The learned policies against each other, case by case: every pair of
    runs of ``family`` at the same crowd size, in each world, on the cases
    both played. Empty when no crowd size has two such runs."""
    out, cache = [], {}
    for humans in sorted({r["humans"] for r in runs}):
        members = [r for r in runs if r["humans"] == humans and r["policy"] in family]
        for world, world_name in WORLD_NAMES.items():
            for a, b in itertools.combinations(members, 2):
                first, second = _episodes(a, world, cache), _episodes(b, world, cache)
                if not first or not second or set(first) != set(second):
                    continue  # not the same cases: no pairing
                paired = paired_records(first.values(), second.values())
                out.append("| " + " | ".join([
                    str(humans), world_name, a["label"], b["label"], format_rate(paired.rate_a, paired.n),
                    format_rate(paired.rate_b, paired.n), _change(paired), f"{paired.gained} / {paired.lost}",
                    format_p(paired.p_mcnemar)]) + " |")
    if not out:
        return ""
    header = ["| humans | world | A | B | success A [95 %] | success B [95 %] | B − A [paired 95 %] "
              "| cases only B / only A succeeds | McNemar p |", "|---|---|---|---|---|---|---|---|---|"]
    return "\n".join(header + out)


def plot_gap(runs: list[dict], path: str | Path) -> Path:
    """Success in each world, one pair of bars per policy; one panel per crowd size."""
    import textwrap

    from matplotlib.figure import Figure

    sizes = sorted({r["humans"] for r in runs})
    panels = [[r for r in runs if r["humans"] == n] for n in sizes]
    widest = max(len(panel) for panel in panels)
    fig = Figure(figsize=(max(6.0, 1.15 * widest), 3.6 * len(panels)), layout="constrained")
    cases = sorted({r["summaries"]["mujoco"]["episodes"] for r in runs})
    bars = {"capsize": 2, "error_kw": {"elinewidth": 0.8, "ecolor": "#333333"}}
    for row, (humans, panel) in enumerate(zip(sizes, panels)):
        ax = fig.add_subplot(len(panels), 1, row + 1)
        x = np.arange(len(panel))
        for offset, world, name, color in ((-0.2, "holonomic", "holonomic (kinematic)", "#4c72b0"),
                                           (0.2, "mujoco", "MuJoCo (skid-steer + PID)", "#dd8452")):
            summaries = [r["summaries"][world] for r in panel]
            rates = np.array([s["success_rate"] for s in summaries])
            spans = np.array([rate_interval(s["success_rate"], s["episodes"]) for s in summaries])
            # Wilson 95 %, as distances below and above the bar
            ax.bar(x + offset, rates, 0.4, yerr=np.array([rates - spans[:, 0], spans[:, 1] - rates]), label=name,
                   color=color, **bars)
            for xi, rate in zip(x, rates):
                ax.text(xi + offset, rate + 0.01, f"{rate:.2f}", ha="center", va="bottom", fontsize=7)
        # Long labels ("SH-SACGNN (fine-tuned in MuJoCo) [mean action]") wrap instead of overlapping.
        ax.set_xticks(x, [textwrap.fill(r["label"], 18, break_long_words=False) for r in panel], fontsize=7)
        ax.set_xlim(-0.6, widest - 0.4)  # equal bar widths in every panel
        ax.set_ylim(0, 1.25)
        ax.set_ylabel(f"success, {' / '.join(map(str, cases))} cases\n(95 % Wilson)")
        ax.set_title(f"The sim-to-real gap: same policy, same cases, {humans} humans")
        ax.legend(loc="upper left", fontsize=8, ncols=2)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    return path


def ladder_tables(runs: list[dict]) -> str:
    """Success per rung (one row per policy and crowd size), then each run's full table."""
    from mjcrowd.evaluation.ladder import ladder_label, ladder_markdown

    out = []
    for mode, title in (("ladder", "Success per rung"), ("factors", "Single factors on bare MuJoCo: success")):
        group = [r for r in runs if r["mode"] == mode]
        if not group:
            continue
        names = list(dict.fromkeys(row["name"] for run in group for row in run["rungs"]))
        out += [f"### {title}", "", "| policy | humans | robot radius | " + " | ".join(names) + " |",
                "|" + "---|" * (len(names) + 3)]
        for run in group:
            cells = {row["name"]: f"{row['summary']['success_rate']:.3f}" for row in run["rungs"]}
            radii = sorted({f"{row['robot_radius']:.3f}" for row in run["rungs"]})
            out.append("| " + " | ".join([ladder_label(run), str(run["humans"]), " / ".join(radii),
                                          *(cells.get(n, "-") for n in names)]) + " |")
        out.append("")
    out += ["### Rung by rung", ""]
    for run in runs:
        out += [ladder_markdown(run), ""]
    return "\n".join(out)


def write_report(directory: str | Path) -> tuple[str, Path]:
    """report.md from the */gap.json and */ladder.json below ``directory``, and
    gap.png and/or ladder.png; returns the text and the first figure."""
    from mjcrowd.evaluation.ladder import load_ladder_runs, plot_ladder

    directory = Path(directory)
    ladders = load_ladder_runs(directory, required=False)
    try:
        runs = load_gap_runs(directory)
    except ValueError:
        if not ladders:
            raise ValueError(f"no gap.json or ladder.json under {directory}; run `mjcrowd gap --out "
                             f"{directory}/NAME ...` or `mjcrowd ladder --out {directory}/NAME ...` first") from None
        runs = []
    parts, figures = [], []
    if runs:
        parts += ["## Tables I and II", "", paper_tables(runs), "## The sim-to-real gap", "", gap_table(runs), ""]
        comparisons = policy_comparisons(runs)
        if comparisons:
            parts += ["## The learned policies compared, case by case", "", comparisons, ""]
        figures.append(plot_gap(runs, directory / "gap.png"))
    if ladders:
        figure = plot_ladder(ladders, directory / "ladder.png")
        parts += ["## The sim-to-real ladder", "", f"![success per rung]({figure.name})", "", ladder_tables(ladders)]
        figures.append(figure)
    text = "\n".join(parts)
    (directory / "report.md").write_text(text)
    return text, figures[0]
