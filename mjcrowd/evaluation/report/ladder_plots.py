"""The ladder as interactive plots (Plotly): success per rung, one line per
run, one figure per mode and crowd size; hovering a point gives its Wilson
interval and the paired change against the rung it is compared with.
Plotly is imported when a plot is made."""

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
