"""Goes for the goal, and veers right of any human ahead within ``radius``."""

import numpy as np


class KeepRight:
    """A reactive rule with one random choice per episode, drawn from the
    ``rng`` that ``reset`` is given (so a case seed replays it exactly).

    It honours ``humans_mask``: slots without a human are ignored.
    """

    name = "keep-right"
    reads_humans_mask = True

    def __init__(self, radius: float = 1.5, dt: float = 0.25):
        self.radius, self.dt = radius, dt
        self.veer = 0.5

    def reset(self, rng: np.random.Generator) -> None:
        self.veer = float(rng.uniform(0.4, 0.6))  # rad, how hard it turns away

    def act(self, observation: dict) -> np.ndarray:
        robot = observation["robot"][-1]
        position = robot[5:7]
        to_goal = observation["goal"] - position
        heading = np.arctan2(to_goal[1], to_goal[0])
        humans = observation["humans"][:, -1, 5:7]
        mask = observation.get("humans_mask", np.ones(len(humans), bool))
        offsets = humans[mask] - position
        ahead = [o for o in offsets if np.hypot(*o) < self.radius and np.dot(o, to_goal) > 0]
        if ahead:
            heading -= self.veer  # clockwise: to the right of the way to the goal
        step = min(float(observation["v_pref"][0]) * self.dt, float(np.hypot(*to_goal)))
        return step * np.array([np.cos(heading), np.sin(heading)])
