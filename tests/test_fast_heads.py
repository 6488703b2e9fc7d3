"""The update's Q-head forwards (training/sac/fast_heads.py) are QNetwork's
maths: same values and same gradients as the networks' own forwards, to rounding."""

from __future__ import annotations

import copy

import pytest
import torch

from mjcrowd.policies.networks import NetworkConfig, SacgnnModel
from training.sac.fast_heads import min_twin_q, q_fast, twin_q_fast

RTOL64 = 1e-12


def _rel(a: torch.Tensor, b: torch.Tensor) -> float:
    return ((a - b).norm() / b.norm().clamp_min(1e-30)).item()


def _model(seed: int) -> SacgnnModel:
    torch.manual_seed(seed)
    return SacgnnModel(NetworkConfig()).double()


def _inputs(seed: int, size: int = 64, n: int | None = None):
    generator = torch.Generator().manual_seed(seed)
    state = torch.randn(size, NetworkConfig().state_dim, generator=generator, dtype=torch.float64)
    shape = (size, 2) if n is None else (size, n, 2)
    action = 0.25 * torch.rand(shape, generator=generator, dtype=torch.float64)
    return state, action


@pytest.mark.parametrize("n", [None, 4])
def test_q_fast_values_and_gradients_match_the_forward(n):
    model = _model(1)
    state, action = _inputs(1, n=n)
    for net in (model.selection, model.critic.q2):
        grads = []
        for forward in (net, lambda s, a, net=net: q_fast(net, s, a)):
            net.zero_grad(set_to_none=True)
            s, a = state.clone().requires_grad_(True), action.clone().requires_grad_(True)
            value = forward(s, a)
            value.pow(2).sum().backward()
            grads.append([value.detach(), s.grad, a.grad, *(p.grad for p in net.parameters())])
        assert all(_rel(fast, ref) <= RTOL64 for fast, ref in zip(grads[1], grads[0]))


def test_twin_q_fast_is_both_critics():
    model = _model(2)
    state, action = _inputs(2)
    for fast, ref in zip(twin_q_fast(model.critic, state, action), model.critic(state, action)):
        assert _rel(fast, ref) <= RTOL64


def _min_q_and_action_grad(critic, state, action, fast: bool):
    a = action.clone().requires_grad_(True)
    value = min_twin_q(critic, state, a) if fast else torch.min(*critic(state, a))
    (value * torch.linspace(-1, 2, len(value), dtype=value.dtype)).sum().backward()
    return value.detach(), a.grad


@pytest.mark.parametrize("tied", [False, True])
def test_min_twin_q_matches_torch_min_of_both_critics(tied):
    model = _model(3)
    critic = model.critic.requires_grad_(False)
    state, action = _inputs(3)
    if tied:  # equal critics: every row a tie, where torch's minimum sends half the gradient to each
        critic.q2.load_state_dict(critic.q1.state_dict())
    else:  # shift Q2 so that each critic is the smaller on about half the rows, no row near a tie
        # (at a tie within rounding the minimum's gradient jumps; the fast forward rounds differently)
        q1, q2 = critic(state, action)
        critic.q2.net[-1].bias += (q1 - q2).median() + 1e-4
    value_ref, grad_ref = _min_q_and_action_grad(critic, state, action, fast=False)
    value, grad = _min_q_and_action_grad(critic, state, action, fast=True)
    assert _rel(value, value_ref) <= RTOL64
    assert _rel(grad, grad_ref) <= RTOL64
    if not tied:  # both critics are the minimum somewhere: both backward paths ran
        q1, q2 = critic(state, action)
        assert 0 < (q1 < q2).sum() < len(q1)


def test_min_twin_q_refuses_trainable_critics_and_can_fail():
    model = _model(4)
    state, action = _inputs(4)
    with pytest.raises(ValueError, match="freeze"):
        min_twin_q(model.critic, state, action)
    critic = model.critic.requires_grad_(False)
    other = copy.deepcopy(critic)
    with torch.no_grad():
        other.q1.net[2].weight.mul_(1 + 1e-9)
    _, grad_ref = _min_q_and_action_grad(critic, state, action, fast=False)
    _, grad = _min_q_and_action_grad(other, state, action, fast=True)
    assert _rel(grad, grad_ref) > 100 * RTOL64
