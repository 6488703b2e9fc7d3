"""The trained SACGNN family as a Policy (inference only)."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import torch

from mjcrowd.policies import numerics as numerics_module
from mjcrowd.policies.base import Policy
from mjcrowd.policies.checkpoint import CheckpointError, load_model, trained_body_radius
from mjcrowd.policies.decision_rules import DecisionRule, decision_rule, robot_velocity, turn_aware_scores
from mjcrowd.policies.features import inputs_and_mask
from mjcrowd.policies.numerics import Numerics, snap_to_grid


class SacgnnPolicy(Policy):
    """SH-SACGNN (m samples + selection), H-SACGNN or SACGNN from a checkpoint.

    ``rule`` (``mjcrowd.policies.decision_rules``): "selection", "mean" or
    "turn-aware" (with ``turn_cost``); default: selection for SH-SACGNN, the
    mean for the others, which have no selection network. ``deterministic``
    is the older switch: True is the mean rule, False selection.
    ``numerics``: ``"portable"`` (default) runs the network in float64 and
    snaps the action to a 1e-4 m grid, so that machines with different CPU
    kernels (AVX-512, AVX2) play the same episodes; ``"fast"`` is the float32
    path of training, raw action (see ``mjcrowd.policies.numerics``).
    After each ``act`` the decision's attention weights (robot over all
    agents, robot first; exactly 0 on masked humans) and, for the selection and turn-aware rules, the sampled
    actions and their selection scores are in ``last_decision`` (turn-aware adds ``turn_aware_scores``, the
    penalised ones it chose by); its ``action`` is the one returned.
    """

    reads_humans_mask = True

    def __init__(
        self,
        checkpoint: str | Path,
        rule: str | None = None,
        turn_cost: float | None = None,
        deterministic: bool | None = None,
        expected_variant: str | None = None,
        numerics: str | Numerics = numerics_module.DEFAULT,
    ) -> None:
        if rule is not None:  # a bad name fails before the file is read
            DecisionRule(rule, turn_cost)
        self.model, payload = load_model(checkpoint)
        self.config = self.model.config
        if expected_variant is not None and self.config.variant != expected_variant:
            raise CheckpointError(
                f"checkpoint {checkpoint} holds {self.config.variant}, not {expected_variant}"
            )
        self.numerics = numerics_module.resolve(numerics)
        # The float32 weights convert to float64 exactly; a copy keeps self.model as loaded.
        self._net = self.model if self.numerics.dtype == torch.float32 else copy.deepcopy(self.model).to(self.numerics.dtype)
        self.name = self.config.variant
        chosen = decision_rule(self.config.uses_selection, rule, turn_cost, deterministic,
                               what=f"the {self.name} checkpoint {checkpoint}")
        self.rule, self.turn_cost = chosen.name, chosen.turn_cost
        self.checkpoint = str(checkpoint)
        self.trained_env = payload.get("env", {})
        # The robot's body radius in training: the ladder runs its rungs at it.
        self.trained_radius, self.trained_footprint = trained_body_radius(self.trained_env)
        self._generator = torch.Generator().manual_seed(0)
        self.last_decision: dict[str, np.ndarray] = {}

    @property
    def deterministic(self) -> bool:
        return self.rule == "mean"

    def reset(self, rng: np.random.Generator) -> None:
        self._generator.manual_seed(int(rng.integers(2**62)))

    def act(self, observation):
        # Attention takes any number of humans; the history must be long enough.
        if observation["robot"].shape[0] < self.config.history_len:
            raise ValueError(
                f"{self.name} needs history_len >= {self.config.history_len}, "
                f"the observation has {observation['robot'].shape[0]}"
            )
        # The inputs are rounded to float32 as in training, then widened exactly.
        agents, hidden, mask = inputs_and_mask([observation], self.config.inputs, masked=True)
        dtype = self.numerics.dtype
        out = self._net.decide(
            torch.from_numpy(agents).to(dtype), torch.from_numpy(hidden).to(dtype), self.deterministic, self._generator,
            mask=None if mask is None else torch.from_numpy(mask),
        )
        self.last_decision = decision = {k: v[0].numpy() for k, v in out.items()}
        chosen = decision["action"]
        if self.rule == "turn-aware":
            penalised = turn_aware_scores(decision["samples"], decision["scores"], robot_velocity(observation),
                                          self.turn_cost)
            decision["turn_aware_scores"] = penalised
            chosen = decision["samples"][int(np.argmax(penalised))]
        action = snap_to_grid(chosen.astype(np.float64), self.numerics.action_grid)
        self.last_decision["action"] = action
        return action
