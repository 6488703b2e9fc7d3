"""ORCA as the robot's policy (CrowdNav's ``ORCA`` with the robot as agent 0)."""

from __future__ import annotations

import numpy as np

from mjcrowd.config import CONTROL_DT, OrcaConfig
from mjcrowd.humans.orca import RvoSolver, preferred_velocity
from mjcrowd.policies.base import Policy, visible_states


class OrcaPolicy(Policy):
    """The robot runs ORCA against the humans it observes.

    It sees the humans of the unmasked slots only. The humans' goals are
    unknown to it, so their preferred velocity is zero;
    ``safety_space`` inflates every agent's radius (CrowdNav used 0 for the
    baseline, 0.15 for imitation demonstrations).
    """

    name = "orca"
    reads_humans_mask = True

    def __init__(self, safety_space: float = 0.0, dt: float = CONTROL_DT, config: OrcaConfig | None = None) -> None:
        base = config or OrcaConfig()
        self.config = OrcaConfig(**{**base.__dict__, "safety_space": safety_space})
        self.dt = dt
        self._solver: RvoSolver | None = None

    def act(self, observation):
        robot_p, robot_v, robot_r, human_p, human_v, human_r = visible_states(observation)
        v_pref = float(observation["v_pref"][0])
        n = len(human_p)
        if self._solver is None or self._solver.n_agents != n + 1:
            radii = [robot_r, *human_r.tolist()]
            self._solver = RvoSolver(radii, [v_pref] + [1.0] * n, self.config, self.dt)
        positions = [robot_p.tolist(), *human_p.tolist()]
        velocities = [robot_v.tolist(), *human_v.tolist()]
        prefs = [preferred_velocity(positions[0], observation["goal"].tolist())] + [(0.0, 0.0)] * n
        vx, vy = self._solver.solve(positions, velocities, prefs, 1)[0]
        return np.array([vx * self.dt, vy * self.dt])
