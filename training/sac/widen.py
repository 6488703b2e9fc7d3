"""Start a variant of SH-SACGNN from an SH-SACGNN checkpoint.

Each variant reads more than SH-SACGNN (``mjcrowd.policies.networks``):
- ``sh-sacgnn-kd``: KINODYNAMIC_SIZE more hidden inputs, which enter the state
  feature after the encoder, so only the first Linear of each head reads
  them: the actor's, the selection network's and the critics' (whose input
  is [state, action]);
- ``sh-sacgnn-obs``: obstacle nodes, whose vectors have one more column (the
  node type), read by the subgraph encoder's first Linear.

Those layers get zero columns for the new inputs. The kinodynamic variant then
computes exactly what the loaded network did; the obstacle-aware one does on
a floor without obstacles (its nodes are masked out), and near walls sees
each obstacle node as the loaded network sees a human at rest of the
capsule's radius. Training decides what the new inputs are worth.
"""

from __future__ import annotations

import dataclasses

import torch

from mjcrowd.policies.networks import NetworkConfig

# The first Linear of each head: its input is the state (actor) or [state, action] (the Q networks).
HEAD_FIRST_LAYERS = ("actor.body.0.weight", "selection.net.0.weight", "critic.q1.net.0.weight",
                     "critic.q2.net.0.weight")
# The first Linear of the subgraph encoder: its input is one node's vector.
ENCODER_FIRST_LAYER = "encoder.subgraph.layers.0.0.weight"


def can_widen(loaded: NetworkConfig, target: NetworkConfig) -> bool:
    """Whether ``target`` is a variant of the SH-SACGNN network ``loaded``."""
    return (loaded.variant == "sh-sacgnn" and target.variant != loaded.variant
            and (target.kinodynamic or target.obstacle_nodes > 0)
            and dataclasses.replace(loaded, variant=target.variant) == target)


def _insert_zero_columns(weight: torch.Tensor, at: int, count: int) -> torch.Tensor:
    zeros = weight.new_zeros(weight.shape[0], count)
    return torch.cat([weight[:, :at], zeros, weight[:, at:]], dim=1)


def widen_weights(weights: dict[str, torch.Tensor], loaded: NetworkConfig,
                  target: NetworkConfig) -> dict[str, torch.Tensor]:
    """``weights`` of a ``loaded`` model as ``target``'s: zero columns for the
    new inputs, inserted where they sit (new hidden inputs after the old
    state, before a Q network's action; the node type after a vector)."""
    if not can_widen(loaded, target):
        raise ValueError(f"a {loaded.variant} network does not widen to {target.variant}")
    widened = dict(weights)
    extra_hidden = target.state_dim - loaded.state_dim
    if extra_hidden:
        for key in HEAD_FIRST_LAYERS:
            if key in weights:
                widened[key] = _insert_zero_columns(weights[key], loaded.state_dim, extra_hidden)
    extra_columns = target.vector_size - loaded.vector_size
    if extra_columns:
        widened[ENCODER_FIRST_LAYER] = _insert_zero_columns(weights[ENCODER_FIRST_LAYER], loaded.vector_size,
                                                            extra_columns)
    return widened
