"""The report's figures: success in both worlds per policy (``gap.png``) and
success per rung (``ladder.png``). matplotlib is imported when one is drawn."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from mjcrowd.evaluation.report.labels import ladder_label
from mjcrowd.evaluation.statistics import rate_interval


def plot_gap(runs: list[dict], path: str | Path) -> Path:
    """Success in each world, one pair of bars per policy; one panel per crowd size."""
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


def plot_ladder(runs: list[dict], path: str | Path) -> Path:
    """Success per rung, one line per run (policy), one panel per crowd size and mode."""
    from matplotlib.figure import Figure

    panels: dict[tuple, list[dict]] = {}
    for run in runs:
        panels.setdefault((run["mode"], run["humans"]), []).append(run)
    fig = Figure(figsize=(7.5, 3.6 * len(panels)), layout="constrained")
    axes = fig.subplots(len(panels), 1, squeeze=False)[:, 0]
    for ax, ((mode, humans), group) in zip(axes, panels.items()):
        names = list(dict.fromkeys(row["name"] for run in group for row in run["rungs"]))
        x = {name: i for i, name in enumerate(names)}
        for run in group:
            xs = [x[row["name"]] for row in run["rungs"]]
            ys = [row["summary"]["success_rate"] for row in run["rungs"]]
            radii = "/".join(dict.fromkeys(f"{row['robot_radius']:.2f}" for row in run["rungs"]))
            ax.plot(xs, ys, marker="o", label=f"{ladder_label(run)}, robot radius {radii} m")
        ax.set_xticks(range(len(names)), names, fontsize=8, rotation=20)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("success rate")
        cases = sorted({run["cases"] for run in group})
        what = "single factors on bare MuJoCo" if mode == "factors" else "the sim-to-real ladder"
        ax.set_title(f"{what}: {humans} humans, {'/'.join(map(str, cases))} cases", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path
