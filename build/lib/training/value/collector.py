"""Episodes for SARL and RGL: many envs stepped together, whole episodes kept.

CrowdNav's value learning keeps only the episodes that ended in success or a
collision, so transitions are held per env until its episode ends. The
decision for every active env comes from one call (one batched forward for
the planners). States are the raw joint states of
``mjcrowd.policies.lookahead``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mjcrowd.policies.lookahead import joint_state
from training.common.episodes import EpisodeResult
from training.common.lockstep import LockstepEnvs

FIELDS = ("robot", "humans", "reward", "next_robot", "next_humans", "terminated")


@dataclasses.dataclass
class Episode:
    """One finished episode: its result and its transitions as arrays
    (robot (T, 8), humans (T, N, 5), reward (T,), next_robot, next_humans,
    terminated (T,) 1.0 only for a real end)."""

    result: EpisodeResult
    transitions: dict[str, np.ndarray]

    @property
    def kept(self) -> bool:
        """Success and collision episodes go to the memory; timeouts do not."""
        return self.result.outcome in ("success", "collision")


class EpisodeCollector(LockstepEnvs):
    """Steps ``n_envs`` envs in lockstep; a finished env starts the next case.

    ``act(observations, robot, humans, mask) -> displacements (k, 2)`` decides
    for the k active envs at once. Case seeds come from ``seeds`` when given
    (validation), else from ``rng`` in the training range (>= 2000).
    """

    def __init__(self, env_kwargs: dict, n_envs: int) -> None:
        super().__init__(env_kwargs, n_envs)
        self._state: dict[int, tuple] = {}
        self._steps: dict[int, list] = {}

    def _episode_started(self, i: int) -> None:
        self._state[i], self._steps[i] = joint_state(self._obs[i]), []

    def tick(self, act) -> tuple[int, list[Episode]]:
        """One step of every active env: (steps taken, episodes that ended)."""
        ids = self.active_ids
        states = [self._state[i] for i in ids]
        robot, humans, mask = (np.stack([s[k] for s in states]) for k in range(3))
        actions = np.asarray(act([self._obs[i] for i in ids], robot, humans, mask), dtype=np.float64)
        finished = []
        for k, i in enumerate(ids):
            obs, reward, term, trunc, info = self.envs[i].step(actions[k])
            nxt = joint_state(obs)
            self._steps[i].append((states[k][0], states[k][1], reward, nxt[0], nxt[1], float(term)))
            if term or trunc:
                steps = self._steps[i]
                transitions = {name: np.asarray([s[j] for s in steps], np.float32) for j, name in enumerate(FIELDS)}
                result = EpisodeResult(self._seed_of[i], info["event"], info["time"],
                                       float(transitions["reward"].sum()), len(steps))
                finished.append(Episode(result, transitions))
                del self._state[i]
                self._finish(i)
            else:
                self._obs[i], self._state[i] = obs, nxt
        return len(ids), finished

    def run(self, act) -> list[Episode]:
        """Every episode of ``start``, in the order they ended."""
        episodes = []
        while self.active:
            episodes.extend(self.tick(act)[1])
        return episodes
