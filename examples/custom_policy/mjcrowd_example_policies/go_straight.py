"""Heads for the goal at a fixed fraction of the preferred speed; sees no one."""

import numpy as np


class GoStraight:
    """The smallest policy mjcrowd runs: ``reset(rng)`` and ``act(observation)``.

    ``speed`` is a fraction of the robot's preferred speed ``v_pref``
    (``--policy-kwargs '{"speed": 0.8}'``).
    """

    name = "go-straight"

    def __init__(self, speed: float = 1.0, dt: float = 0.25):
        if not 0.0 < speed <= 1.0:
            raise ValueError(f"speed is a fraction of v_pref in (0, 1], got {speed}")
        self.speed, self.dt = speed, dt

    def reset(self, rng: np.random.Generator) -> None:
        pass  # nothing random, nothing to forget

    def act(self, observation: dict) -> np.ndarray:
        position = observation["robot"][-1, 5:7]  # the newest history vector's P_t (world frame)
        to_goal = observation["goal"] - position
        step = self.speed * float(observation["v_pref"][0]) * self.dt
        distance = float(np.hypot(*to_goal))
        return to_goal if distance <= step else to_goal / distance * step
