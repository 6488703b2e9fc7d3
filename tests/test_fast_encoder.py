"""The encoder's training forward (mjcrowd/policies/fast_encoder.py) is
StateEncoder.forward's maths: same state features and same parameter
gradients, to rounding, with ties in the max-pools and with masks."""

from __future__ import annotations

import pytest
import torch

from mjcrowd.policies.fast_encoder import encode_fast, subgraph_pooled
from mjcrowd.policies.networks import NetworkConfig, SacgnnModel

RTOL64 = 1e-12
RTOL32 = 1e-5


def _rel(a: torch.Tensor, b: torch.Tensor) -> float:
    return ((a - b).norm() / b.norm().clamp_min(1e-30)).item()


def _inputs(n_humans: int, size: int, dtype, seed: int, history: int = 3):
    generator = torch.Generator().manual_seed(seed)
    agents = torch.randn(size, n_humans + 1, history, 7, generator=generator, dtype=dtype)
    agents[: size // 4] = agents[: size // 4, :, :1]  # episode starts: the whole history tied
    agents[size // 4: size // 2, :, -1] = agents[size // 4: size // 2, :, 0]  # two steps tied
    hidden = torch.randn(size, 3, generator=generator, dtype=dtype)
    weights = torch.randn(size, NetworkConfig().state_dim, generator=generator, dtype=dtype)
    return agents, hidden, weights


def _features_and_grads(encoder, forward, agents, hidden, weights, mask=None):
    encoder.zero_grad(set_to_none=True)
    state = forward(encoder, agents, hidden, mask)
    (state * weights).sum().backward()
    return state.detach(), {name: p.grad.clone() for name, p in encoder.named_parameters()}


def _plain(encoder, agents, hidden, mask):
    return encoder(agents, hidden, mask)[0]


@pytest.mark.parametrize("dtype, rtol", [(torch.float64, RTOL64), (torch.float32, RTOL32)])
@pytest.mark.parametrize("n_humans", [1, 5, 10])
def test_fast_encoder_values_and_gradients_match_the_forward(n_humans, dtype, rtol):
    torch.manual_seed(n_humans)
    encoder = SacgnnModel(NetworkConfig(n_humans=n_humans)).encoder.to(dtype)
    agents, hidden, weights = _inputs(n_humans, 48, dtype, seed=n_humans)
    state_ref, grads_ref = _features_and_grads(encoder, _plain, agents, hidden, weights)
    state, grads = _features_and_grads(encoder, encode_fast, agents, hidden, weights)
    assert _rel(state, state_ref) <= rtol
    assert grads.keys() == grads_ref.keys() and len(grads) == 14  # every subgraph and GNN parameter
    bad = {name: _rel(grads[name], g) for name, g in grads_ref.items() if not _rel(grads[name], g) <= rtol}
    assert not bad, bad


def test_fast_encoder_matches_without_history():
    """SACGNN's encoder reads one step (H = 1): each max-pool is the identity."""
    torch.manual_seed(5)
    encoder = SacgnnModel(NetworkConfig(variant="sacgnn")).encoder.double()
    agents, hidden, weights = _inputs(5, 32, torch.float64, seed=5, history=1)
    state_ref, grads_ref = _features_and_grads(encoder, _plain, agents, hidden, weights)
    state, grads = _features_and_grads(encoder, encode_fast, agents, hidden, weights)
    assert _rel(state, state_ref) <= RTOL64
    assert all(_rel(grads[name], g) <= RTOL64 for name, g in grads_ref.items())


def test_fast_encoder_gradients_match_with_masks():
    torch.manual_seed(7)
    encoder = SacgnnModel(NetworkConfig(n_humans=4)).encoder.double()
    agents, hidden, weights = _inputs(4, 32, torch.float64, seed=7)
    mask = torch.ones(32, 5, dtype=torch.bool)
    mask[:, 3] = False
    mask[5, 1:] = False
    state_ref, grads_ref = _features_and_grads(encoder, _plain, agents, hidden, weights, mask)
    state, grads = _features_and_grads(encoder, encode_fast, agents, hidden, weights, mask)
    assert _rel(state, state_ref) <= RTOL64
    assert all(_rel(grads[name], g) <= RTOL64 for name, g in grads_ref.items())


def test_subgraph_pooled_is_half_the_subgraph_output():
    torch.manual_seed(3)
    subgraph = SacgnnModel(NetworkConfig()).encoder.subgraph.double()
    agents, _, _ = _inputs(5, 16, torch.float64, seed=3)
    pooled = subgraph_pooled(subgraph, agents)
    assert _rel(torch.cat([pooled, pooled], -1), subgraph(agents)) <= RTOL64


def test_comparison_can_fail():
    """A 1e-9 change to one subgraph weight shows in the gradients, far above the tolerance."""
    torch.manual_seed(4)
    encoder = SacgnnModel(NetworkConfig(n_humans=3)).encoder.double()
    agents, hidden, weights = _inputs(3, 32, torch.float64, seed=4)
    _, grads_ref = _features_and_grads(encoder, _plain, agents, hidden, weights)
    with torch.no_grad():
        encoder.subgraph.layers[2][0].weight.mul_(1 + 1e-9)
    _, grads = _features_and_grads(encoder, encode_fast, agents, hidden, weights)
    assert max(_rel(grads[name], g) for name, g in grads_ref.items()) > 100 * RTOL64
