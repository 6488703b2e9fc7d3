"""Paper-style figures (matplotlib, no GL): they work for either world.

- ``plot_trajectory`` / ``plot_trajectory_panels``: robot and human paths of
  one episode (SH-SACGNN Fig. 4, CrowdNav's ``traj`` render): the robot's path
  thick and gold, each human in its own colour, discs at the start and every
  ``mark_every`` seconds with the time written next to them, the goal as a
  star; the panel variant puts several policies on the same case side by side.
- ``plot_attention``: the robot's attention weights over the agents at one
  step (Fig. 5): humans coloured and annotated by weight.
- ``plot_sampled_points``: the m next position points sampled by the policy,
  their selection Q-values and the chosen one (Fig. 6).

Inputs are what ``mjcrowd.evaluation.rollout.run_episode(..., trajectory=traj)``
records, a list of ``(WorldState, action)``, and what ``DecisionRecorder``
captures from a policy's ``last_decision`` (``SacgnnPolicy``). Every function
saves a PNG and returns its path. Figures are built with
``matplotlib.figure.Figure`` (Agg), never pyplot, so nothing global changes
and nothing is shown.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib import patheffects
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize, to_hex
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from matplotlib.patches import Polygon as MplPolygon

from mjcrowd.config import DISCOMFORT_DIST
from mjcrowd.palette import HUMAN_COLOURS
from mjcrowd.policies.base import Policy

# The robot is gold as in the paper; humans use tab10 without its grey, the
# same colours as the humans' clothes in mjcrowd.worlds.scene (cycled).
ROBOT_COLOR = (1.0, 0.78, 0.0, 1.0)
HUMAN_COLORS = HUMAN_COLOURS
GOAL_COLOR = "red"
_DPI = 150


def human_color(index: int):
    return HUMAN_COLORS[index % len(HUMAN_COLORS)]


def _save(fig: Figure, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=_DPI, bbox_inches="tight")
    return path


def _states(trajectory) -> list:
    """WorldStates of a recorded trajectory ((state, action) pairs or states)."""
    states = [item[0] if isinstance(item, tuple) else item for item in trajectory]
    if not states:
        raise ValueError("the trajectory is empty")
    return states


def _mark_indices(times: np.ndarray, every: float | None) -> list[int]:
    """Indices of the states at multiples of ``every`` seconds, plus the last."""
    if not every:
        return [0, len(times) - 1] if len(times) > 1 else [0]
    ratio = times / every
    marks = [k for k, r in enumerate(ratio) if abs(r - round(r)) < 1e-6]
    if marks[-1:] != [len(times) - 1]:
        marks.append(len(times) - 1)
    return marks


def _limits(points: np.ndarray, margin: float) -> tuple[tuple[float, float], tuple[float, float]]:
    low, high = points.min(axis=0) - margin, points.max(axis=0) + margin
    return (float(low[0]), float(high[0])), (float(low[1]), float(high[1]))


OBSTACLE_COLOR = "#8c857b"  # the MuJoCo scene's wall colour (worlds.scene.OBSTACLE_RGBA), a shade darker


def _capsules(obstacles) -> np.ndarray:
    """(K, 5) capsule rows from an ``ObstacleMap``, a capsule array or None."""
    if obstacles is None:
        return np.zeros((0, 5))
    return np.asarray(getattr(obstacles, "capsules", obstacles), dtype=float).reshape(-1, 5)


def _draw_obstacles(ax, obstacles) -> np.ndarray:
    """The walls and pillars as filled capsules (their true thickness);
    returns their end points (for limits)."""
    capsules = _capsules(obstacles)
    style = dict(facecolor=OBSTACLE_COLOR, edgecolor="none", zorder=1)
    for x1, y1, x2, y2, r in capsules.tolist():
        length = math.hypot(x2 - x1, y2 - y1)
        for centre in ((x1, y1), (x2, y2)) if length else ((x1, y1),):
            ax.add_patch(Circle(centre, r, **style))
        if length:
            nx, ny = -(y2 - y1) / length * r, (x2 - x1) / length * r
            ax.add_patch(MplPolygon([(x1 + nx, y1 + ny), (x2 + nx, y2 + ny), (x2 - nx, y2 - ny), (x1 - nx, y1 - ny)],
                                    closed=True, **style))
    return capsules[:, :4].reshape(-1, 2)


def _draw_trajectory(ax, states, goal, mark_every, time_labels, human_labels, obstacles=None) -> np.ndarray:
    """Draw one episode on ``ax`` (over its ``obstacles``); returns all plotted points (for limits)."""
    times = np.array([s.time for s in states])
    robot = np.array([s.robot_position for s in states], dtype=float)
    humans = np.array([s.human_positions for s in states], dtype=float).reshape(len(states), -1, 2)
    robot_r = float(states[0].robot_radius)
    human_r = np.asarray(states[0].human_radii, dtype=float)
    marks = _mark_indices(times, mark_every)
    outline = [patheffects.Stroke(linewidth=5.5, foreground="black"), patheffects.Normal()]

    for i in range(humans.shape[1]):
        color = human_color(i)
        ax.plot(humans[:, i, 0], humans[:, i, 1], color=color, lw=1.4, zorder=2)
        for k in marks:
            ax.add_patch(Circle(humans[k, i], human_r[i], facecolor=(*color[:3], 0.18), edgecolor=color,
                                lw=1.2, zorder=3))
        if time_labels == "all":
            for k in _spread(humans[:, i], marks, human_r[i]):
                _time_text(ax, humans[k, i], human_r[i], times[k], color)
        if human_labels:
            ax.text(*humans[0, i], str(i), ha="center", va="center", fontsize=7, weight="bold",
                    color=to_hex(color), zorder=6)
    ax.plot(robot[:, 0], robot[:, 1], color=ROBOT_COLOR, lw=3.5, path_effects=outline, zorder=4,
            solid_capstyle="round")
    for k in marks:
        ax.add_patch(Circle(robot[k], robot_r, facecolor=ROBOT_COLOR, edgecolor="black", lw=1.0, zorder=5))
    if time_labels in ("all", "robot"):
        for k in _spread(robot, marks, robot_r):
            _time_text(ax, robot[k], robot_r, times[k], "black")
    points = [robot, humans.reshape(-1, 2), _draw_obstacles(ax, obstacles)]
    if goal is not None:
        goal = np.asarray(goal, dtype=float)
        ax.plot(*goal, marker="*", color=GOAL_COLOR, markersize=16, markeredgecolor="black",
                markeredgewidth=0.6, linestyle="none", zorder=7)
        points.append(goal[None])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.3, alpha=0.5)
    return np.vstack(points)


def _spread(positions: np.ndarray, marks: list[int], radius: float) -> list[int]:
    """The marks to write a time next to: the last one, and earlier ones
    at least 1.6 radii from every mark already labelled (an agent that
    waits would otherwise pile its labels up unreadably)."""
    chosen: list[int] = [marks[-1]]
    for k in reversed(marks[:-1]):
        if all(np.hypot(*(positions[k] - positions[j])) >= 1.6 * radius for j in chosen):
            chosen.append(k)
    return sorted(chosen)


def _time_text(ax, position, radius, time, color) -> None:
    ax.text(position[0] + 0.75 * radius, position[1] + 0.75 * radius, f"{time:.1f}", fontsize=6,
            color=to_hex(color), zorder=8)


def _legend(ax, goal) -> None:
    handles = [Line2D([], [], color=ROBOT_COLOR, lw=3.5, marker="o", markeredgecolor="black", label="Robot")]
    if goal is not None:
        handles.append(Line2D([], [], color=GOAL_COLOR, marker="*", markersize=12, markeredgecolor="black",
                              markeredgewidth=0.6, linestyle="none", label="Goal"))
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.8)


def plot_trajectory(
    trajectory,
    path,
    *,
    goal=None,
    title: str | None = None,
    mark_every: float | None = 1.0,
    time_labels: str = "robot",
    human_labels: bool = True,
    margin: float = 0.8,
    obstacles=None,
) -> Path:
    """One episode's paths (Fig. 4 style) as a PNG.

    ``trajectory``: (WorldState, action) pairs from ``run_episode``.
    ``goal``: the robot's goal (``env.unwrapped.scenario.robot_goal``); the
    world state does not carry it. ``mark_every``: seconds between the
    discs (None: start and end only). ``time_labels``: "robot" (times next to
    the robot's discs), "all" (every disc, as CrowdNav) or "none".
    ``human_labels`` writes each human's index in its start disc.
    ``obstacles``: the scenario's walls and pillars
    (``env.unwrapped.scenario.obstacle_map``, or its (K, 5) capsules), drawn
    under the paths at their true thickness.
    """
    _check_time_labels(time_labels)
    states = _states(trajectory)
    fig = Figure(figsize=(5.0, 5.0))
    ax = fig.add_subplot()
    points = _draw_trajectory(ax, states, goal, mark_every, time_labels, human_labels, obstacles)
    xlim, ylim = _limits(points, margin)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    _legend(ax, goal)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, path)


def plot_trajectory_panels(
    trajectories: Mapping[str, list] | Sequence[tuple[str, list]],
    path,
    *,
    goal=None,
    ncols: int | None = None,
    mark_every: float | None = 1.0,
    time_labels: str = "robot",
    human_labels: bool = True,
    margin: float = 0.8,
    title: str | None = None,
    obstacles=None,
) -> Path:
    """Several policies on the same case, one panel each, same axes limits.

    ``trajectories``: {panel label: trajectory} (or (label, trajectory)
    pairs), e.g. {"ORCA": traj_a, "SH-SACGNN": traj_b}. Labels are used as
    panel titles; put outcome and time in them if wanted. ``obstacles`` as
    in ``plot_trajectory`` (the same case: the same walls in every panel).
    """
    _check_time_labels(time_labels)
    items = list(trajectories.items()) if isinstance(trajectories, Mapping) else list(trajectories)
    if not items:
        raise ValueError("no trajectories to plot")
    n = len(items)
    ncols = ncols or math.ceil(n / math.ceil(n / 4))  # at most 4 a row, rows as even as possible
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(3.6 * ncols, 3.7 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    all_points = []
    for ax, (label, trajectory) in zip(axes.flat, items):
        all_points.append(_draw_trajectory(ax, _states(trajectory), goal, mark_every, time_labels, human_labels,
                                           obstacles))
        ax.set_title(label, fontsize=10)
    xlim, ylim = _limits(np.vstack(all_points), margin)
    for index, ax in enumerate(axes.flat):
        if index >= n:
            ax.set_visible(False)
            continue
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
    _legend(axes.flat[0], goal)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def _check_time_labels(value: str) -> None:
    if value not in ("robot", "all", "none"):
        raise ValueError(f"time_labels must be 'robot', 'all' or 'none', got {value!r}")


def _draw_agents(ax, state, face_colors=None, velocity_arrows=True, discomfort=False, robot_alpha=1.0) -> None:
    humans = np.asarray(state.human_positions, dtype=float).reshape(-1, 2)
    radii = np.asarray(state.human_radii, dtype=float)
    velocities = np.asarray(state.human_velocities, dtype=float).reshape(-1, 2)
    for i, (position, radius) in enumerate(zip(humans, radii)):
        face = face_colors[i] if face_colors is not None else (*human_color(i)[:3], 0.35)
        ax.add_patch(Circle(position, radius, facecolor=face, edgecolor=human_color(i), lw=1.5, zorder=3))
        if discomfort:
            ax.add_patch(Circle(position, radius + DISCOMFORT_DIST, fill=False, edgecolor=human_color(i),
                                lw=0.8, ls=":", zorder=3))
        if velocity_arrows and np.hypot(*velocities[i]) > 1e-6:
            ax.annotate("", xy=position + velocities[i], xytext=position, zorder=4,
                        arrowprops=dict(arrowstyle="->", color=to_hex(human_color(i)), lw=1.2))
    robot = np.asarray(state.robot_position, dtype=float)
    ax.add_patch(Circle(robot, state.robot_radius, facecolor=(*ROBOT_COLOR[:3], robot_alpha), edgecolor="black",
                        lw=1.0, zorder=5))
    heading = float(state.robot_heading)
    tip = robot + state.robot_radius * np.array([math.cos(heading), math.sin(heading)])
    ax.plot(*np.stack([robot, tip]).T, color="black", lw=1.2, zorder=6)


def plot_attention(
    state,
    weights,
    path,
    *,
    goal=None,
    future: Sequence | None = None,
    title: str | None = None,
    cmap: str = "Reds",
    margin: float = 0.8,
    obstacles=None,
) -> Path:
    """The robot's attention over the agents at one step (Fig. 5) as a PNG.

    ``state``: the WorldState the policy acted on; ``weights``: (N + 1,)
    attention of the robot node over [robot, human 0, …, human N-1] (for
    ``SacgnnPolicy``: ``last_decision["attention"]``). The darker a human's
    disc, the larger its weight; every weight is written next to its agent
    and listed in the upper-left corner. ``future``: WorldStates of the next
    steps (e.g. the trajectory after this step), drawn dashed.
    ``obstacles``: walls and pillars, as in ``plot_trajectory``.
    """
    humans = np.asarray(state.human_positions, dtype=float).reshape(-1, 2)
    weights = np.asarray(weights, dtype=float).reshape(-1)
    if weights.shape != (len(humans) + 1,):
        raise ValueError(
            f"weights must have N + 1 = {len(humans) + 1} entries (robot first), got {weights.shape[0]}"
        )
    colormap = ScalarMappable(Normalize(0.0, max(float(weights.max()), 1e-9)), cmap)
    fig = Figure(figsize=(5.6, 5.0))
    ax = fig.add_subplot()
    faces = [colormap.to_rgba(w) for w in weights[1:]]
    _draw_agents(ax, state, face_colors=faces)
    _draw_obstacles(ax, obstacles)  # not in the limits: the view is the agents'
    points = [humans, np.asarray(state.robot_position, dtype=float)[None]]
    if future:
        path_states = [state, *_states(future)]
        robot_path = np.array([s.robot_position for s in path_states], dtype=float)
        human_paths = np.array([s.human_positions for s in path_states], dtype=float).reshape(len(path_states), -1, 2)
        ax.plot(robot_path[:, 0], robot_path[:, 1], ls="--", color=ROBOT_COLOR, lw=2.0, zorder=2,
                path_effects=[patheffects.Stroke(linewidth=3.5, foreground="black"), patheffects.Normal()])
        for i in range(human_paths.shape[1]):
            ax.plot(human_paths[:, i, 0], human_paths[:, i, 1], ls="--", color=human_color(i), lw=1.2, zorder=2)
        points += [robot_path, human_paths.reshape(-1, 2)]
    for i, (position, radius) in enumerate(zip(humans, state.human_radii)):
        ax.text(*position, str(i), ha="center", va="center", fontsize=8, weight="bold", zorder=7,
                color="white" if weights[i + 1] > 0.6 * weights.max() else "black")
        ax.text(position[0] + radius, position[1] + radius, f"{weights[i + 1]:.2f}", fontsize=7, zorder=7)
    robot = np.asarray(state.robot_position, dtype=float)
    ax.text(robot[0] + state.robot_radius, robot[1] + state.robot_radius, f"{weights[0]:.2f}", fontsize=7, zorder=7)
    if goal is not None:
        goal = np.asarray(goal, dtype=float)
        ax.plot(*goal, marker="*", color=GOAL_COLOR, markersize=14, markeredgecolor="black",
                markeredgewidth=0.6, linestyle="none", zorder=7)
        points.append(goal[None])
    listing = "\n".join([f"robot: {weights[0]:.2f}"] + [f"human {i}: {w:.2f}" for i, w in enumerate(weights[1:])])
    ax.text(0.02, 0.98, listing, transform=ax.transAxes, va="top", ha="left", fontsize=7, family="monospace",
            bbox=dict(facecolor="white", alpha=0.8, edgecolor="0.7"), zorder=9)
    xlim, ylim = _limits(np.vstack(points), margin + 0.4)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.3, alpha=0.5)
    fig.colorbar(colormap, ax=ax, label="attention weight", shrink=0.8)
    ax.set_title(title or f"attention at t = {state.time:.2f} s", fontsize=10)
    return _save(fig, path)


def plot_sampled_points(
    robot_position,
    displacements,
    scores,
    chosen: int,
    path,
    *,
    state=None,
    goal=None,
    reach: float | None = None,
    view_radius: float = 1.5,
    title: str | None = None,
    obstacles=None,
) -> Path:
    """The m sampled next position points and their selection Q-values
    (Fig. 6) as a PNG.

    ``displacements``: (m, 2) sampled actions (Δx, Δy) from
    ``robot_position``; ``scores``: (m,) their Q-values; ``chosen``: index of
    the selected one (red, joined to the robot by a red dashed line). Points
    are numbered 1..m as in the paper. ``state`` (WorldState) adds the humans
    with their velocities and 0.2 m discomfort rings; ``reach`` (v_pref·Δt)
    draws the reachable circle. The view spans ``view_radius`` around the robot.
    ``obstacles``: walls and pillars, as in ``plot_trajectory``.
    """
    robot = np.asarray(robot_position, dtype=float).reshape(2)
    displacements = np.asarray(displacements, dtype=float).reshape(-1, 2)
    scores = np.asarray(scores, dtype=float).reshape(-1)
    m = len(displacements)
    if scores.shape != (m,):
        raise ValueError(f"scores must have one entry per sample ({m}), got {scores.shape[0]}")
    if not 0 <= chosen < m:
        raise ValueError(f"chosen must index the {m} samples, got {chosen}")
    points = robot + displacements
    fig = Figure(figsize=(5.0, 5.0))
    ax = fig.add_subplot()
    _draw_obstacles(ax, obstacles)
    if state is not None:
        _draw_agents(ax, state, discomfort=True, robot_alpha=0.35)
    else:
        ax.add_patch(Circle(robot, 0.3, facecolor=(*ROBOT_COLOR[:3], 0.35), edgecolor="black", lw=1.0, zorder=5))
    if reach:
        ax.add_patch(Circle(robot, reach, fill=False, edgecolor="0.4", lw=0.8, ls="--", zorder=6))
    ax.plot(*np.stack([robot, points[chosen]]).T, ls="--", color="red", lw=1.5, zorder=7)
    ax.plot(*robot, marker="+", color="black", markersize=8, zorder=7)
    for j, (point, score) in enumerate(zip(points, scores)):
        selected = j == chosen
        ax.plot(*point, marker="o", markersize=7, linestyle="none", zorder=8,
                markerfacecolor="red" if selected else "white", markeredgecolor="red" if selected else "black")
        # Number just outside the point, away from the robot.
        away = displacements[j] / max(float(np.hypot(*displacements[j])), 1e-9)
        ax.annotate(str(j + 1), xy=point, xytext=tuple(9 * away), textcoords="offset points", ha="center",
                    va="center", fontsize=8, color="red" if selected else "black", zorder=9,
                    weight="bold" if selected else "normal")
    listing = "\n".join(
        f"{'>' if j == chosen else ' '}{j + 1}: Q = {score:.3f}" for j, score in enumerate(scores)
    )
    ax.text(0.02, 0.98, listing, transform=ax.transAxes, va="top", ha="left", fontsize=7, family="monospace",
            bbox=dict(facecolor="white", alpha=0.85, edgecolor="0.7"), zorder=10)
    if goal is not None:
        goal = np.asarray(goal, dtype=float)
        ax.plot(*goal, marker="*", color=GOAL_COLOR, markersize=14, markeredgecolor="black",
                markeredgewidth=0.6, linestyle="none", zorder=7)
        direction = goal - robot
        distance = float(np.hypot(*direction))
        if distance > view_radius:  # the goal is off the view: show which way it is
            tip = robot + direction / distance * 0.9 * view_radius
            ax.annotate("goal", xy=tip, xytext=robot + direction / distance * 0.65 * view_radius, fontsize=7,
                        color=GOAL_COLOR, arrowprops=dict(arrowstyle="->", color=GOAL_COLOR), zorder=9)
    ax.set_xlim(robot[0] - view_radius, robot[0] + view_radius)
    ax.set_ylim(robot[1] - view_radius, robot[1] + view_radius)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_title(title or f"{m} sampled next points, #{chosen + 1} selected", fontsize=10)
    return _save(fig, path)


class DecisionRecorder(Policy):
    """Wraps a policy and keeps a copy of its ``last_decision`` after every
    ``act`` (empty dicts for policies without one), for the figures above.

    ``decisions[k]`` belongs to the state ``trajectory[k][0]`` the policy
    acted on (``run_episode`` records the start state first)::

        policy = DecisionRecorder(make_policy(...))
        traj = []
        run_episode(env, policy, seed, trajectory=traj)
        d = policy.decisions[k]
        plot_attention(traj[k][0], d["attention"], "attention.png", goal=goal)
        plot_sampled_points(traj[k][0].robot_position, d["samples"], d["scores"],
                            int(np.argmax(d["scores"])), "samples.png", state=traj[k][0])
    """

    def __init__(self, inner: Policy) -> None:
        self.inner = inner
        self.name = getattr(inner, "name", "policy")
        self.decisions: list[dict[str, np.ndarray]] = []

    def reset(self, rng: np.random.Generator) -> None:
        self.decisions.clear()
        self.inner.reset(rng)

    def act(self, observation):
        action = self.inner.act(observation)
        decision = getattr(self.inner, "last_decision", None) or {}
        self.decisions.append({k: np.array(v, copy=True) for k, v in decision.items()})
        return action


def closest_step(trajectory) -> int:
    """Index of the decision state (not the final one) where the robot is
    closest to a human: a default moment for the attention and sample figures."""
    states = _states(trajectory)[:-1] or _states(trajectory)
    gaps = [
        float((np.hypot(*(np.asarray(s.human_positions) - s.robot_position).T) - s.robot_radius - s.human_radii).min())
        for s in states
    ]
    return int(np.argmin(gaps))


def make_figures(env, policies: Mapping[str, Policy], seed: int, out_dir, *, case: int = 0,
                 step: int | None = None, mark_every: float | None = 1.0) -> dict[str, Path]:
    """Play case ``seed`` with each policy and write the paper's figures.

    ``trajectories.png``: all policies side by side (Fig. 4), titled with
    outcome and time; ``trajectory_<name>.png`` for each. For a policy that
    exposes ``last_decision`` (``SacgnnPolicy``): ``attention_<name>.png``
    (Fig. 5, with the next five steps dashed) and, for SH-SACGNN,
    ``samples_<name>.png`` (Fig. 6) at ``step`` (default: its closest
    approach to a human). Returns {figure name: path}.
    """
    from mjcrowd.evaluation.rollout import run_episode

    out_dir = Path(out_dir)
    paths: dict[str, Path] = {}
    panels: dict[str, list] = {}
    goal = None
    reach = float(env.unwrapped.config.max_step_length)
    for name, policy in policies.items():
        recorder = DecisionRecorder(policy)
        trajectory: list = []
        record = run_episode(env, recorder, seed, case=case, trajectory=trajectory)
        goal = env.unwrapped.scenario.robot_goal
        obstacles = env.unwrapped.scenario.obstacle_map
        label = f"{name}: {record.outcome}, {record.nav_time:.2f} s"
        panels[label] = trajectory
        slug = "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
        paths[f"trajectory_{slug}"] = plot_trajectory(
            trajectory, out_dir / f"trajectory_{slug}.png", goal=goal, title=label, mark_every=mark_every,
            obstacles=obstacles)
        k = closest_step(trajectory) if step is None else min(step, len(recorder.decisions) - 1)
        decision = recorder.decisions[k] if recorder.decisions else {}
        state = trajectory[k][0]
        if "attention" in decision:
            paths[f"attention_{slug}"] = plot_attention(
                state, decision["attention"], out_dir / f"attention_{slug}.png", goal=goal,
                future=trajectory[k + 1:k + 6], title=f"{name}: attention at t = {state.time:.2f} s",
                obstacles=obstacles)
        if "samples" in decision and "scores" in decision:
            scores = np.asarray(decision["scores"]).reshape(-1)
            # The turn-aware rule chose by its penalised scores; the others by the scores shown.
            chose_by = np.asarray(decision.get("turn_aware_scores", scores)).reshape(-1)
            paths[f"samples_{slug}"] = plot_sampled_points(
                state.robot_position, decision["samples"], scores, int(np.argmax(chose_by)),
                out_dir / f"samples_{slug}.png", state=state, goal=goal, reach=reach,
                title=f"{name}: sampled next points at t = {state.time:.2f} s", obstacles=obstacles)
    paths["trajectories"] = plot_trajectory_panels(panels, out_dir / "trajectories.png", goal=goal,
                                                   mark_every=mark_every, obstacles=obstacles)
    return paths
