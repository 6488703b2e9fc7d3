"""Many envs stepped together, so the policy runs one batched forward a tick."""

from __future__ import annotations

import numpy as np

from mjcrowd.policies.features import inputs_and_mask
from training.common.episodes import EpisodeResult
from training.common.lockstep import LockstepEnvs


class VecCollector(LockstepEnvs):
    """Steps ``n_envs`` envs in lockstep; finished envs start the next case.

    ``act(observations, agents, hidden, mask) -> actions (k, 2)`` decides for
    the active envs; ``mask`` (k, 1+N) bool marks the agents present where the
    env has perception (``humans_mask``), else it is None. Transitions then
    carry ``mask`` and ``next_mask``. ``kinodynamic``: the hidden inputs carry
    the heading and last turn (``features.network_inputs``). Case seeds come from ``seeds`` when given (validation), else
    they are drawn from ``rng`` in the training range (>= 2000).
    """

    def __init__(self, env_kwargs: dict, n_envs: int, history_len: int, kinodynamic: bool = False) -> None:
        super().__init__(env_kwargs, n_envs)
        self.history_len, self.kinodynamic = history_len, kinodynamic
        self.masked = env_kwargs.get("perception") is not None
        self._returns: dict[int, float] = {}
        self._steps: dict[int, int] = {}

    def _episode_started(self, i: int) -> None:
        self._returns[i], self._steps[i] = 0.0, 0

    def tick(self, act):
        """One step of every active env. Returns the transitions (a dict of
        arrays, network inputs) and the episodes that ended."""
        ids = self.active_ids
        observations = [self._obs[i] for i in ids]
        agents, hidden, mask = inputs_and_mask(observations, self.history_len, self.masked, self.kinodynamic)
        actions = np.asarray(act(observations, agents, hidden, mask), dtype=np.float64)
        next_observations, rewards, terminated, finished = [], [], [], []
        for k, i in enumerate(ids):
            obs, reward, term, trunc, info = self.envs[i].step(actions[k])
            self._returns[i] += reward
            self._steps[i] += 1
            next_observations.append(obs)
            rewards.append(reward)
            terminated.append(term)
            if term or trunc:
                finished.append(EpisodeResult(self._seed_of[i], info["event"], info["time"], self._returns[i],
                                              self._steps[i]))
                self._finish(i)
            else:
                self._obs[i] = obs
        next_agents, next_hidden, next_mask = inputs_and_mask(next_observations, self.history_len, self.masked,
                                                                 self.kinodynamic)
        transitions = {
            "agents": agents,
            "hidden": hidden,
            "action": actions.astype(np.float32),
            "reward": np.asarray(rewards, np.float32),
            "next_agents": next_agents,
            "next_hidden": next_hidden,
            "terminated": np.asarray(terminated, np.float32),
        }
        if mask is not None:
            transitions["mask"], transitions["next_mask"] = mask, next_mask
        return transitions, finished
