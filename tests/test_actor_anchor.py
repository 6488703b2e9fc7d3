"""The actor anchor of a fine-tune: β·KL(π ‖ π₀) in the actor's loss."""

from __future__ import annotations

import pytest
import torch

from mjcrowd.policies.fast_encoder import encode_fast
from mjcrowd.policies.networks import NetworkConfig
from tests.test_fast_update import _batch
from training.sac.config import TrainConfig
from training.sac.agent import SacAgent, gaussian_kl

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def test_gaussian_kl_is_torchs():
    torch.manual_seed(0)
    mean, mean0 = torch.randn(5, 2), torch.randn(5, 2)
    log_std, log_std0 = torch.randn(5, 2) * 0.3, torch.randn(5, 2) * 0.3
    expected = torch.distributions.kl_divergence(torch.distributions.Normal(mean, log_std.exp()),
                                                 torch.distributions.Normal(mean0, log_std0.exp())).sum(-1)
    torch.testing.assert_close(gaussian_kl(mean, log_std, mean0, log_std0), expected)
    assert torch.all(gaussian_kl(mean, log_std, mean, log_std).abs() < 1e-6)


def _kl_from_start(weight: float, updates: int = 30) -> float:
    """KL(π ‖ π at the start) on a batch's states after ``updates`` SAC updates."""
    torch.manual_seed(0)
    agent = SacAgent(NetworkConfig(n_humans=2), 1e-3, 0.05, 0.99, 0.005)
    start = {k: v.clone() for k, v in agent.model.actor.state_dict().items()}
    if weight:
        agent.anchor_actor(weight)
    batches = [_batch(2, 64, seed) for seed in range(updates)]
    for batch in batches:
        losses = agent.update(batch)
    assert ("anchor_kl" in losses) == bool(weight)
    b = agent.tensors(batches[0])
    with torch.no_grad():
        features = encode_fast(agent.model.encoder, b["agents"], b["hidden"])
        now = agent.model.actor.distribution(features)
        agent.model.actor.load_state_dict(start)
        before = agent.model.actor.distribution(features)
    return gaussian_kl(*now, *before).mean().item()


def test_the_anchor_holds_the_actor_near_where_it_started():
    free, anchored = _kl_from_start(0.0), _kl_from_start(100.0)
    assert free > 0.01
    assert anchored < free / 5


def test_the_anchor_is_kept_in_the_agents_state():
    torch.manual_seed(0)
    agent = SacAgent(NetworkConfig(n_humans=2), 1e-3, 0.05, 0.99, 0.005)
    agent.anchor_actor(0.5)
    agent.update(_batch(2, 32, 0))
    resumed = SacAgent(NetworkConfig(n_humans=2), 1e-3, 0.05, 0.99, 0.005)
    resumed.load_state_dict(agent.state_dict())
    assert resumed.anchor_weight == 0.5
    for name, value in agent.anchor.state_dict().items():
        torch.testing.assert_close(resumed.anchor.state_dict()[name], value, rtol=0, atol=0)
    # The anchor is the actor the run started from, not the one it has reached.
    assert any(not torch.equal(value, agent.model.actor.state_dict()[name])
               for name, value in resumed.anchor.state_dict().items())
    resumed.drop_anchor()
    assert "anchor" not in resumed.state_dict()
    with pytest.raises(ValueError, match="> 0"):
        resumed.anchor_actor(0.0)


def test_a_bad_anchor_is_refused():
    with pytest.raises(ValueError, match="needs init_from"):
        TrainConfig(actor_anchor=1.0)
    with pytest.raises(ValueError, match="values_only takes none"):
        TrainConfig(actor_anchor=1.0, init_from="x.pt", values_only=True)
    with pytest.raises(ValueError, match="actor_anchor"):
        TrainConfig(actor_anchor=-1.0, init_from="x.pt")
