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

from mjcrowd.env import CrowdNavEnv
from mjcrowd.policies.lookahead import joint_state
from training.common.episodes import EpisodeResult, training_case_seed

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


class EpisodeCollector:
    """Steps ``n_envs`` envs in lockstep; a finished env starts the next case.

    ``act(observations, robot, humans, mask) -> displacements (k, 2)`` decides
    for the k active envs at once. Case seeds come from ``seeds`` when given
    (validation), else from ``rng`` in the training range (>= 2000).
    """

    def __init__(self, env_kwargs: dict, n_envs: int) -> None:
        self.envs = [CrowdNavEnv(**env_kwargs) for _ in range(n_envs)]

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def start(self, n_episodes: int, rng: np.random.Generator, seeds: list[int] | None = None) -> None:
        self._rng = rng
        self._seeds = list(seeds) if seeds is not None else None
        self._to_start = n_episodes
        self._obs: dict[int, dict] = {}
        self._state: dict[int, tuple] = {}
        self._steps: dict[int, list] = {}
        self._seed_of: dict[int, int] = {}
        for i in range(min(len(self.envs), n_episodes)):
            self._begin(i)

    @property
    def active(self) -> bool:
        return bool(self._obs)

    def _begin(self, i: int) -> None:
        if self._seeds is not None:
            seed = self._seeds.pop(0)
        else:
            seed = training_case_seed(self._rng)
        self._obs[i], _ = self.envs[i].reset(seed=seed)
        self._state[i] = joint_state(self._obs[i])
        self._seed_of[i], self._steps[i] = seed, []
        self._to_start -= 1

    def tick(self, act) -> tuple[int, list[Episode]]:
        """One step of every active env: (steps taken, episodes that ended)."""
        ids = sorted(self._obs)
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
                del self._obs[i], self._state[i]
                if self._to_start > 0:
                    self._begin(i)
            else:
                self._obs[i], self._state[i] = obs, nxt
        return len(ids), finished

    def run(self, act) -> list[Episode]:
        """Every episode of ``start``, in the order they ended."""
        episodes = []
        while self.active:
            episodes.extend(self.tick(act)[1])
        return episodes
