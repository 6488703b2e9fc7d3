"""Many envs stepped together, so the policy runs one batched forward a tick."""

from __future__ import annotations

import numpy as np

from mjcrowd.policies.features import inputs_and_mask
from mjcrowd.policies.networks import InputSpec, input_spec
from training.common.episodes import EpisodeResult
from training.common.lockstep import LockstepEnvs, perceives


class VecCollector(LockstepEnvs):
    """Steps ``n_envs`` envs in lockstep; finished envs start the next case.

    ``act(observations, agents, hidden, mask) -> actions (k, 2)`` decides for
    the active envs; ``mask`` (k, 1+N) bool marks the agents present where the
    env has perception (``humans_mask``), else it is None. Transitions then
    carry ``mask`` and ``next_mask`` (with obstacle nodes too: their presence).
    ``inputs``: what the networks read (``networks.InputSpec``, or a history
    length). ``env_kwargs`` may be a list: env i is built from entry i mod its
    length (a mix of scenario families). Case seeds come from ``seeds`` when given (validation), else
    they are drawn from ``rng`` in the training range (>= 2000).
    """

    def __init__(self, env_kwargs: dict | list[dict], n_envs: int, inputs: InputSpec | int) -> None:
        super().__init__(env_kwargs, n_envs)
        self.inputs = input_spec(inputs)
        self.masked = perceives(env_kwargs) or self.inputs.obstacle_nodes > 0
        self._returns: dict[int, float] = {}
        self._steps: dict[int, int] = {}

    def _episode_started(self, i: int) -> None:
        self._returns[i], self._steps[i] = 0.0, 0

    def tick(self, act):
        """One step of every active env. Returns the transitions (a dict of
        arrays, network inputs) and the episodes that ended."""
        ids = self.active_ids
        observations = [self._obs[i] for i in ids]
        agents, hidden, mask = inputs_and_mask(observations, self.inputs, self.masked)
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
        next_agents, next_hidden, next_mask = inputs_and_mask(next_observations, self.inputs, self.masked)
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
