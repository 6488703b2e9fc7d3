"""Many envs stepped together, so a policy decides for all of them in one
batched call; a finished env starts the next case at once."""

from __future__ import annotations

import numpy as np

from mjcrowd.env import CrowdNavEnv
from training.common.episodes import training_case_seed


def perceives(env_kwargs: dict | list[dict]) -> bool:
    """Whether the envs of ``env_kwargs`` (one dict or a list) sense the humans through perception."""
    kinds = env_kwargs if isinstance(env_kwargs, list) else [env_kwargs]
    return any(kind.get("perception") is not None for kind in kinds)


class LockstepEnvs:
    """The envs and the cases they play. ``start`` queues ``n_episodes``: the
    cases of ``seeds`` when given (validation), else drawn from ``rng`` in the
    training range. A subclass's ``tick`` steps the envs in ``active_ids`` and
    calls ``_finish(i)`` for each whose episode ended; ``_episode_started(i)``
    resets what it keeps per episode."""

    def __init__(self, env_kwargs: dict | list[dict], n_envs: int) -> None:
        # A list: env i from entry i mod its length (a mix of scenario families).
        kinds = env_kwargs if isinstance(env_kwargs, list) else [env_kwargs]
        self.envs = [CrowdNavEnv(**kinds[i % len(kinds)]) for i in range(n_envs)]

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def start(self, n_episodes: int, rng: np.random.Generator, seeds: list[int] | None = None) -> None:
        self._rng = rng
        self._seeds = list(seeds) if seeds is not None else None
        self._to_start = n_episodes
        self._obs: dict[int, dict] = {}
        self._seed_of: dict[int, int] = {}
        for i in range(min(len(self.envs), n_episodes)):
            self._begin(i)

    @property
    def active(self) -> bool:
        return bool(self._obs)

    @property
    def active_ids(self) -> list[int]:
        return sorted(self._obs)

    def _begin(self, i: int) -> None:
        seed = self._seeds.pop(0) if self._seeds is not None else training_case_seed(self._rng)
        self._obs[i], _ = self.envs[i].reset(seed=seed)
        self._seed_of[i] = seed
        self._to_start -= 1
        self._episode_started(i)

    def _episode_started(self, i: int) -> None:
        """Reset what the subclass keeps per episode of env ``i``."""

    def _finish(self, i: int) -> None:
        """Env ``i``'s episode ended: it starts the next queued case, if any."""
        del self._obs[i]
        if self._to_start > 0:
            self._begin(i)
