"""The conservative critics of a fine-tune: CQL(H)'s penalty in the critics' loss."""

from __future__ import annotations

import pytest
import torch

from mjcrowd.policies.fast_encoder import encode_fast
from mjcrowd.policies.networks import NetworkConfig
from tests.test_fast_update import _batch
from training.sac.config import TrainConfig
from training.sac.agent import SacAgent

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _q_gap_after_updates(weight: float, updates: int = 100) -> float:
    """Mean Q at uniform actions minus mean Q at the replayed ones, on the
    batches' states, after ``updates`` critic updates."""
    torch.manual_seed(0)
    agent = SacAgent(NetworkConfig(n_humans=2), 1e-3, 0.05, 0.99, 0.005, conservative=weight)
    batches = [_batch(2, 64, seed % 4) for seed in range(updates)]
    for batch in batches:
        agent.update_critics(batch)
    gaps = []
    for batch in batches[:4]:
        b = agent.tensors(batch)
        with torch.no_grad():
            state = encode_fast(agent.model.encoder, b["agents"], b["hidden"])
            bound = agent.model.actor.action_bound
            off = (torch.rand(state.shape[0], 16, 2) * 2 - 1) * bound
            q_off = agent.model.critic.q1(state, off).mean()
            q_data = agent.model.critic.q1(state, b["action"]).mean()
        gaps.append((q_off - q_data).item())
    return sum(gaps) / len(gaps)


def test_the_penalty_lowers_q_off_the_replayed_actions():
    plain, conservative = _q_gap_after_updates(0.0), _q_gap_after_updates(5.0)
    assert conservative < plain - 0.1, (plain, conservative)


def test_a_negative_weight_is_refused():
    with pytest.raises(ValueError, match="conservative"):
        SacAgent(NetworkConfig(n_humans=2), 1e-3, 0.05, 0.99, 0.005, conservative=-1.0)
    with pytest.raises(ValueError, match="conservative"):
        TrainConfig(conservative=-0.5)
