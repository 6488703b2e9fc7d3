"""The humans' current targets: a waypoint (a door, a crossing) until it is reached, then the goal.

ORCA (and any local crowd model) steers straight at its target, so a human
whose goal lies behind a wall would press against it for ever; a family's
flows give such humans a waypoint to walk to first (``Scenario.human_waypoints``).
"""

from __future__ import annotations

import numpy as np

# m: a human this close to its waypoint has passed it and heads for its goal.
WAYPOINT_REACHED = 0.6


class HumanRoutes:
    """``targets`` (N, 2): each human's waypoint while it has one, else its goal."""

    def __init__(self, scenario) -> None:
        self.goals = scenario.human_goals
        waypoints = scenario.human_waypoints
        self._pending = None if waypoints is None else np.isfinite(waypoints).all(axis=1)
        if self._pending is None or not self._pending.any():
            self.targets, self._pending = self.goals, None
        else:
            self._waypoints = waypoints
            self.targets = np.where(self._pending[:, None], waypoints, self.goals)

    def advance(self, human_positions: np.ndarray) -> None:
        """After a step: humans within WAYPOINT_REACHED of their waypoint turn to their goals."""
        if self._pending is None:
            return
        d = human_positions - self._waypoints
        reached = self._pending & (np.hypot(d[:, 0], d[:, 1]) < WAYPOINT_REACHED)
        if reached.any():
            self._pending = self._pending & ~reached
            self.targets = np.where(self._pending[:, None], self._waypoints, self.goals)
