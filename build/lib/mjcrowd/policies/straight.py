"""Straight-to-goal: the naive baseline that ignores the crowd."""

from __future__ import annotations

import math

import numpy as np

from mjcrowd.config import CONTROL_DT
from mjcrowd.policies.base import Policy, latest_states


class StraightToGoalPolicy(Policy):
    name = "straight"
    reads_humans_mask = True

    def __init__(self, dt: float = CONTROL_DT) -> None:
        self.dt = dt

    def act(self, observation):
        position = latest_states(observation)[0]
        dx, dy = observation["goal"] - position
        distance = math.hypot(dx, dy)
        step = float(observation["v_pref"][0]) * self.dt
        if distance <= step:
            return np.array([dx, dy])
        return np.array([dx, dy]) * (step / distance)
