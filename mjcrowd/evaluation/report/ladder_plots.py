"""The ladder as interactive plots (Plotly): success per rung, one line per
run, one figure per mode and crowd size; hovering a point gives its Wilson
interval and the paired change against the rung it is compared with.
The headline's cells get the same kind of plot (``headline_figures``): each
policy at its deploy rule on the worlds and rungs it ran, which is the
ladder ``make eval`` measures. Plotly is imported when a plot is made."""

from __future__ import annotations

from mjcrowd.evaluation.report.labels import ladder_label
from mjcrowd.evaluation.statistics import rate_interval

TITLES = {"ladder": "The sim-to-real ladder", "factors": "Single factors on bare MuJoCo"}


def _hover(row: dict) -> str:
    s, change = row["summary"], row["change"]
    low, high = rate_interval(s["success_rate"], s["episodes"])
    lines = [f"<b>{row['name']}</b>", f"success {s['success_rate']:.3f} [{low:.3f}, {high:.3f}] of {s['episodes']}",
             f"collision {s['collision_rate']:.3f}, robot radius {row['robot_radius']:.3f} m"]
    if change is not None:
        lines.append(f"Δ success vs {change.get('compared_to', 'the rung before')}: {change['success_rate']:+.3f} "
                     f"± {1.96 * change['success_rate_se']:.3f} (paired 95 %)")
    return "<br>".join(lines)


def ladder_figures(runs: list[dict]) -> list[tuple[str, object]]:
    """[(title, plotly Figure)], one per (mode, crowd size) in the runs' order."""
    import plotly.graph_objects as go

    panels: dict[tuple, list[dict]] = {}
    for run in runs:
        panels.setdefault((run["mode"], run["humans"]), []).append(run)
    figures = []
    for (mode, humans), group in panels.items():
        fig = go.Figure()
        for run in group:
            rows = run["rungs"]
            rates = [row["summary"]["success_rate"] for row in rows]
            spans = [rate_interval(r["summary"]["success_rate"], r["summary"]["episodes"]) for r in rows]
            fig.add_trace(go.Scatter(
                x=[row["name"] for row in rows], y=rates, mode="lines+markers", name=ladder_label(run),
                error_y={"type": "data", "symmetric": False, "array": [hi - r for r, (_, hi) in zip(rates, spans)],
                         "arrayminus": [r - lo for r, (lo, _) in zip(rates, spans)], "thickness": 1},
                hovertext=[_hover(row) for row in rows], hoverinfo="text"))
        cases = "/".join(map(str, sorted({run["cases"] for run in group})))
        title = f"{TITLES[mode]}: {humans} humans, {cases} cases"
        fig.update_layout(title=title, yaxis={"title": "success rate (95 % Wilson)", "range": [0, 1.05]},
                          xaxis={"title": "rung"}, height=420, margin={"t": 60, "b": 60},
                          legend={"orientation": "h", "y": -0.25}, template="plotly_white")
        figures.append((title, fig))
    return figures


HEADLINE_TITLE = "Each policy at its deploy rule, per world and rung"


def headline_figures(cells: dict, rung_order: list[str]) -> list[tuple[str, object]]:
    """[(title, plotly Figure)] from ``headline.headline_cells``: one per crowd
    size with two or more rungs, one line per policy. The points are not
    paired (a rung may have been run on fewer cases: the hover says how many),
    so no change between rungs is given; the ladder plots give those."""
    import plotly.graph_objects as go

    rank = {name: i for i, name in enumerate(rung_order)}
    figures = []
    for humans in sorted({h for _, h, _ in cells}):
        rungs = sorted({r for _, h, r in cells if h == humans}, key=lambda r: (rank.get(r, len(rank)), r))
        if len(rungs) < 2:
            continue
        fig = go.Figure()
        for label in dict.fromkeys(label for label, h, _ in cells if h == humans):
            points = [(rung, *cells[(label, humans, rung)]) for rung in rungs if (label, humans, rung) in cells]
            spans = [rate_interval(rate, n) for _, rate, n in points]
            fig.add_trace(go.Scatter(
                x=[rung for rung, _, _ in points], y=[rate for _, rate, _ in points], mode="lines+markers",
                name=label,
                error_y={"type": "data", "symmetric": False,
                         "array": [hi - rate for (_, rate, _), (_, hi) in zip(points, spans)],
                         "arrayminus": [rate - lo for (_, rate, _), (lo, _) in zip(points, spans)], "thickness": 1},
                hovertext=[f"<b>{label}</b><br>{rung}: success {rate:.3f} [{lo:.3f}, {hi:.3f}] of {n} cases"
                           for (rung, rate, n), (lo, hi) in zip(points, spans)],
                hoverinfo="text"))
        title = f"{HEADLINE_TITLE}: {humans} humans"
        fig.update_layout(title=title, yaxis={"title": "success rate (95 % Wilson)", "range": [0, 1.05]},
                          xaxis={"title": "world or rung", "categoryorder": "array", "categoryarray": rungs},
                          height=420, margin={"t": 60, "b": 60}, legend={"orientation": "h", "y": -0.25},
                          template="plotly_white")
        figures.append((title, fig))
    return figures
