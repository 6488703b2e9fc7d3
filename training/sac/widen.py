"""Start the kinodynamic variant from an SH-SACGNN checkpoint.

``sh-sacgnn-kd`` is SH-SACGNN with KINODYNAMIC_SIZE more hidden inputs
(``mjcrowd.policies.features``). They enter the state feature after the
encoder, so only the first Linear of each head reads them: the actor's, the
selection network's and the critics' (whose input is [state, action]). Those
layers get zero columns for the new inputs, so the widened network computes
exactly what the loaded one did, and training decides what the heading and
the last turn are worth.
"""

from __future__ import annotations

import dataclasses

import torch

from mjcrowd.policies.networks import NetworkConfig

# The first Linear of each head: its input is the state (actor) or [state, action] (the Q networks).
FIRST_LAYERS = ("actor.body.0.weight", "selection.net.0.weight", "critic.q1.net.0.weight", "critic.q2.net.0.weight")


def can_widen(loaded: NetworkConfig, target: NetworkConfig) -> bool:
    """Whether ``loaded`` is ``target`` without the kinodynamic inputs."""
    return (target.kinodynamic and not loaded.kinodynamic and loaded.uses_selection
            and dataclasses.replace(loaded, variant=target.variant) == target)


def widen_weights(weights: dict[str, torch.Tensor], loaded: NetworkConfig,
                  target: NetworkConfig) -> dict[str, torch.Tensor]:
    """``weights`` of a ``loaded`` model as ``target``'s: zero columns for the
    new hidden inputs, inserted where they sit in the state (after the old
    state, before a Q network's action)."""
    if not can_widen(loaded, target):
        raise ValueError(f"a {loaded.variant} network does not widen to {target.variant}")
    start, extra = loaded.state_dim, target.state_dim - loaded.state_dim
    widened = dict(weights)
    for key in FIRST_LAYERS:
        if key in weights:
            weight = weights[key]
            zeros = weight.new_zeros(weight.shape[0], extra)
            widened[key] = torch.cat([weight[:, :start], zeros, weight[:, start:]], dim=1)
    return widened
