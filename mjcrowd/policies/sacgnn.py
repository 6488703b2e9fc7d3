"""The trained SACGNN family as a Policy (inference only)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from mjcrowd.policies.base import Policy
from mjcrowd.policies.checkpoint import CheckpointError, load_model
from mjcrowd.policies.features import network_inputs, stack_observations


class SacgnnPolicy(Policy):
    """SH-SACGNN (m samples + selection), H-SACGNN or SACGNN from a checkpoint.

    ``deterministic=True`` takes the actor's mean action instead of sampling.
    After each ``act`` the decision's attention weights (robot over all
    agents, robot first) and, for SH-SACGNN, the sampled actions and their
    selection scores are in ``last_decision``.
    """

    def __init__(self, checkpoint: str | Path, deterministic: bool = False, expected_variant: str | None = None) -> None:
        self.model, payload = load_model(checkpoint)
        self.config = self.model.config
        if expected_variant is not None and self.config.variant != expected_variant:
            raise CheckpointError(
                f"checkpoint {checkpoint} holds {self.config.variant}, not {expected_variant}"
            )
        self.name = self.config.variant
        self.deterministic = deterministic
        self.checkpoint = str(checkpoint)
        self.trained_env = payload.get("env", {})
        self._generator = torch.Generator().manual_seed(0)
        self.last_decision: dict[str, np.ndarray] = {}

    def reset(self, rng: np.random.Generator) -> None:
        self._generator.manual_seed(int(rng.integers(2**62)))

    def act(self, observation):
        # Attention takes any number of humans; the history must be long enough.
        if observation["robot"].shape[0] < self.config.history_len:
            raise ValueError(
                f"{self.name} needs history_len >= {self.config.history_len}, "
                f"the observation has {observation['robot'].shape[0]}"
            )
        agents, hidden = network_inputs(stack_observations([observation]), self.config.history_len)
        out = self.model.decide(
            torch.from_numpy(agents), torch.from_numpy(hidden), self.deterministic, self._generator
        )
        self.last_decision = {k: v[0].numpy() for k, v in out.items()}
        return out["action"][0].double().numpy()
