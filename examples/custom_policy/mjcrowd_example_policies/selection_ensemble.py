"""An ensemble of SH-SACGNN checkpoints, built from mjcrowd's public pieces.

Every member samples its m actions from its own actor; each candidate is
scored by every member's selection network, and the scores are combined
(``"mean"``, or ``"min"``: a candidate one member rates low is held back);
the best candidate is played. Portable numerics, as the built-ins'
default: float64 networks, the next point on a 0.1 mm grid.

One member plays exactly what ``make_policy("sh-sacgnn", checkpoint=C,
rule="selection")`` plays. The ensemble of run Y's two seeds is an issue-25
experiment (docs/experiments/decision-rules.md):

    PYTHONPATH=examples/custom_policy mjcrowd eval \\
      --policy mjcrowd_example_policies.selection_ensemble:SelectionEnsemble \\
      --policy-arg 'checkpoints=["A.pt", "B.pt"]' --policy-arg combine=mean \\
      --humans 10 --rung mujoco --seed-start 5000 --cases 200
"""

from __future__ import annotations

import numpy as np
import torch

from mjcrowd.policies import numerics as numerics_module
from mjcrowd.policies.checkpoint import load_model, trained_body_radius
from mjcrowd.policies.features import inputs_and_mask
from mjcrowd.policies.numerics import snap_to_grid

COMBINE = ("mean", "min")


class SelectionEnsemble:
    """SH-SACGNN checkpoints deciding together (see the module docstring)."""

    name = "sh-sacgnn-ensemble"
    reads_humans_mask = True

    def __init__(self, checkpoints: list[str], combine: str = "mean") -> None:
        if combine not in COMBINE:
            raise ValueError(f"combine must be one of {', '.join(COMBINE)}, got {combine!r}")
        if isinstance(checkpoints, str) or not checkpoints:
            raise ValueError(f"checkpoints must be a non-empty list of paths, got {checkpoints!r}")
        self.combine = combine
        self.numerics = numerics_module.resolve("portable")
        loaded = [load_model(path) for path in checkpoints]
        self.models = [model.to(self.numerics.dtype) for model, _ in loaded]
        first = self.models[0].config
        for path, model in zip(checkpoints, self.models):
            if model.selection is None or model.config.inputs != first.inputs:
                raise ValueError(f"{path}: every member must be an SH-SACGNN checkpoint with the first one's inputs")
        self.config = first
        self.trained_radius, self.trained_footprint = trained_body_radius(loaded[0][1].get("env", {}))
        self._generator = torch.Generator().manual_seed(0)

    def reset(self, rng: np.random.Generator) -> None:
        self._generator.manual_seed(int(rng.integers(2**62)))

    @torch.no_grad()
    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        agents, hidden, mask = inputs_and_mask([observation], self.config.inputs, masked=True)
        dtype = self.numerics.dtype
        agents, hidden = torch.from_numpy(agents).to(dtype), torch.from_numpy(hidden).to(dtype)
        mask = None if mask is None else torch.from_numpy(mask)
        states = [model.encoder(agents, hidden, mask)[0] for model in self.models]
        samples = torch.cat([model.actor.sample(state, model.config.n_samples, generator=self._generator)[0]
                             for model, state in zip(self.models, states)], dim=1)  # (1, K·m, 2)
        scores = torch.stack([model.selection(state, samples) for model, state in zip(self.models, states)])
        combined = scores.mean(0) if self.combine == "mean" else scores.amin(0)
        best = int(combined[0].argmax())
        return snap_to_grid(samples[0, best].numpy().astype(np.float64), self.numerics.action_grid)
