"""ORCA as the robot's policy (CrowdNav's ``ORCA`` with the robot as agent 0)."""

from __future__ import annotations

import numpy as np

from mjcrowd.config import CONTROL_DT, OrcaConfig
from mjcrowd.humans.orca import RvoSolver, preferred_velocity
from mjcrowd.obstacles import ObstacleMap
from mjcrowd.policies.base import Policy, visible_states


def _observed_polygons(observation) -> tuple:
    """RVO2 polygons of the observed obstacles (none without the entries)."""
    rows = observation.get("obstacles")
    if rows is None or not len(rows):
        return ()
    capsules = np.asarray(rows)[np.asarray(observation["obstacles_mask"], dtype=bool)]
    return tuple(tuple(map(tuple, p)) for p in ObstacleMap.from_capsules(capsules).rvo_polygons())


class OrcaPolicy(Policy):
    """The robot runs ORCA against the humans it observes.

    It sees the humans of the unmasked slots only. The humans' goals are
    unknown to it, so their preferred velocity is zero;
    ``safety_space`` inflates every agent's radius (CrowdNav used 0 for the
    baseline, 0.15 for imitation demonstrations). Static obstacles come
    from the observation (``obstacles``/``obstacles_mask``: the robot's map)
    and go to RVO2 as polygons, rebuilt when the map changes.
    """

    name = "orca"
    reads_humans_mask = True

    def __init__(self, safety_space: float = 0.0, dt: float = CONTROL_DT, config: OrcaConfig | None = None) -> None:
        base = config or OrcaConfig()
        self.config = OrcaConfig(**{**base.__dict__, "safety_space": safety_space})
        self.dt = dt
        self._solver: RvoSolver | None = None
        self._map: tuple = (None, ())  # the last observed map's bytes and its polygons

    def _polygons(self, observation) -> tuple:
        """``_observed_polygons``, rebuilt only when the observed map changes
        (a layout's map is the same every step: a quarter of a decision's cost)."""
        rows = observation.get("obstacles")
        if rows is None or not len(rows):
            return ()
        key = (np.asarray(rows).tobytes(), np.asarray(observation["obstacles_mask"]).tobytes())
        if key != self._map[0]:
            self._map = (key, _observed_polygons(observation))
        return self._map[1]

    def act(self, observation):
        robot_p, robot_v, robot_r, human_p, human_v, human_r = visible_states(observation)
        v_pref = float(observation["v_pref"][0])
        n = len(human_p)
        polygons = self._polygons(observation)
        if self._solver is None or self._solver.n_agents != n + 1 or self._solver.obstacles != polygons:
            radii = [robot_r, *human_r.tolist()]
            self._solver = RvoSolver(radii, [v_pref] + [1.0] * n, self.config, self.dt, polygons)
        positions = [robot_p.tolist(), *human_p.tolist()]
        velocities = [robot_v.tolist(), *human_v.tolist()]
        prefs = [preferred_velocity(positions[0], observation["goal"].tolist())] + [(0.0, 0.0)] * n
        vx, vy = self._solver.solve(positions, velocities, prefs, 1)[0]
        return np.array([vx * self.dt, vy * self.dt])
