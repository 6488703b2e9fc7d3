"""The update's forwards of the Q heads: ``QNetwork``'s maths with less work.

Each is exact in real arithmetic and differs from the networks' own forwards
by rounding only; tests/test_fast_heads.py checks values and gradients.

- ``q_fast``: the first Linear of [state, action] split, state·W_sᵀ + b once
  per state plus action·W_aᵀ: no concatenation, no expanded state for n
  actions per state, and the backward computes an input gradient only for
  the inputs that need one; ReLUs in place.
- ``min_twin_q``: the actor loss's min(Q1, Q2)(s, a) for frozen critics. Its
  gradient in a flows through the smaller critic of each row only (torch's
  minimum sends it all there, half to each on a tie), so the backward runs
  each critic on its own rows: half the rows of two full backwards.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def q_fast(q, state: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
    """QNetwork(state, actions); actions (B, 2), or (B, n, 2) for n actions per state."""
    first = q.net[0]
    d = state.shape[-1]
    h = F.linear(state, first.weight[:, :d], first.bias)
    if actions.dim() == state.dim() + 1:
        h = h.unsqueeze(-2)
    h = h + F.linear(actions, first.weight[:, d:])
    for layer in q.net[1:]:
        # ReLU in place: no Linear's backward reads its output.
        h = h.relu_() if isinstance(layer, nn.ReLU) else layer(h)
    return h.squeeze(-1)


def twin_q_fast(critic, state: torch.Tensor, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    return q_fast(critic.q1, state, action), q_fast(critic.q2, state, action)


def _linears(q) -> list[nn.Linear]:
    return [layer for layer in q.net if isinstance(layer, nn.Linear)]


class _MinTwinQ(torch.autograd.Function):
    @staticmethod
    def forward(ctx, action: torch.Tensor, state: torch.Tensor, critic) -> torch.Tensor:
        d = state.shape[-1]
        values, hidden = [], []
        for q in (critic.q1, critic.q2):
            first, *middle, last = _linears(q)
            h = torch.addmm(first.bias, state, first.weight[:, :d].t()).add_(torch.mm(action, first.weight[:, d:].t()))
            layers = [h.relu_()]
            for linear in middle:
                layers.append(torch.addmm(linear.bias, layers[-1], linear.weight.t()).relu_())
            values.append(torch.addmm(last.bias, layers[-1], last.weight.t()).squeeze(-1))
            hidden.append(layers)
        ctx.critic, ctx.d = critic, d
        ctx.save_for_backward(*values, *hidden[0], *hidden[1])
        return torch.minimum(*values)

    @staticmethod
    @torch.autograd.function.once_differentiable
    def backward(ctx, grad: torch.Tensor):
        q1, q2, *saved = ctx.saved_tensors
        depth = len(saved) // 2
        grad_action = torch.zeros(len(grad), 2, dtype=grad.dtype, device=grad.device)
        # torch.minimum's gradient: all to the smaller value, half to each when equal.
        share = torch.where(q1 == q2, 0.5, 1.0).to(grad.dtype) * grad
        for q, hidden, chosen in ((ctx.critic.q1, saved[:depth], q1 <= q2), (ctx.critic.q2, saved[depth:], q2 <= q1)):
            rows = chosen.nonzero().squeeze(-1)
            first, *middle, last = _linears(q)
            g = torch.mm(share[rows, None], last.weight)
            for linear, h in zip(reversed([first, *middle]), reversed(hidden)):
                g = torch.ops.aten.threshold_backward(g, h[rows], 0.0)
                weight = linear.weight if linear is not first else linear.weight[:, ctx.d:]
                g = torch.mm(g, weight)
            grad_action.index_add_(0, rows, g)
        return grad_action, None, None


def min_twin_q(critic, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    """min(Q1(state, action), Q2(state, action)), differentiable in ``action``
    only: for the actor loss, whose critics are frozen and state detached."""
    if state.requires_grad or any(p.requires_grad for p in critic.parameters()):
        raise ValueError("min_twin_q gives no gradient to the state or the critics: freeze and detach them")
    return _MinTwinQ.apply(action, state, critic)
