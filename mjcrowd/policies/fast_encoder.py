"""The encoder's training-only forward: ``StateEncoder.forward``'s maths in
fewer, smaller tensor passes (the SAC update's encoder passes were half of
it; with this, a third at 5 humans, two fifths at 10).

Same maths, different arithmetic (summation order), so nothing that acts
or evaluates a checkpoint calls it: ``decide()`` keeps the plain forward,
bit for bit. Only ``training/sac/agent.py``'s update does, and
tests/test_fast_encoder.py checks values and gradients against the plain
forward.

Three rewrites, each exact in real arithmetic:

- Subgraph layer i > 0 reads cat([a, expand(pooled)]): its Linear is
  a·W_aᵀ + (pooled·W_pᵀ + b), the second term once per agent, broadcast over
  the history; the final max-pool over that concatenation is cat([p, p]).
- ``SubgraphPooled``: the three subgraph blocks (Linear, LayerNorm, ReLU,
  max-pool) as one autograd function on history-major (H·B·A, C) matrices. Its
  backward sends a max-pool's gradient to one maximum per channel (torch
  splits it among tied maxima: the same sum, as tied entries come from equal
  history rows with equal gradients downstream), adds it in place to the
  next block's input gradient, and keeps no per-op autograd graph.
- The GNN needs only the robot's row, and its input is cat([p, p]), so
  Q/K/V read p·(W_1 + W_2)ᵀ. Scores q·kⱼ = (q·W_k)·pⱼ + q·b_k, and as the
  attention's weights sum to 1, Σⱼ wⱼ vⱼ = (Σⱼ wⱼ pⱼ)·W_vᵀ + b_v: no K or V
  for every agent.

Masks as ``StateEncoder.forward``: a masked agent gets no attention, and what
its slot holds changes nothing.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from mjcrowd.policies.networks import StateEncoder, SubgraphEncoder


def _block_forward(y: torch.Tensor, norm: nn.LayerNorm, history: int):
    """LayerNorm and ReLU (in place) of one block's pre-activation y
    (H·B·A, C), then the max-pool over the history."""
    out, mean, rstd = torch.native_layer_norm(y, norm.normalized_shape, norm.weight, norm.bias, norm.eps)
    a = out.relu_()
    return a, a.view(history, -1, a.shape[-1]).amax(dim=0), mean, rstd


def _add_max_pool_grad(grad_a: torch.Tensor, a: torch.Tensor, pooled: torch.Tensor, grad_pooled: torch.Tensor,
                       fresh: bool) -> None:
    """grad_a (H, B·A, C) += the max-pool's gradient, all of it to the last
    history step that holds each channel's maximum; ``fresh``: grad_a holds
    nothing yet (it is written, not added to). Float masks: torch's bool
    comparisons and bool-float products are several times slower here."""
    write = torch.Tensor.copy_ if fresh else torch.Tensor.add_
    rest = grad_pooled
    mask = torch.empty_like(grad_pooled)
    for h in range(a.shape[0] - 1, 0, -1):
        share = torch.eq(a[h], pooled, out=mask).mul_(rest)
        write(grad_a[h], share)
        rest = rest - share if rest is grad_pooled else rest.sub_(share)
    write(grad_a[0], rest)


class SubgraphPooled(torch.autograd.Function):
    """(B·A, H, 7) history vectors → the last block's max-pool p (B·A, hidden).
    Parameters come flat, four per block: Linear weight and bias, LayerNorm
    weight and bias (``SubgraphEncoder``'s order). Inside, rows are history
    step major, (H·B·A, C): the pools and the broadcasts over the history
    then run on H contiguous (B·A, C) blocks."""

    @staticmethod
    def forward(ctx, vectors: torch.Tensor, norms: tuple[nn.LayerNorm, ...], *params: torch.Tensor):
        history = vectors.shape[1]
        x = vectors.transpose(0, 1).reshape(-1, vectors.shape[-1])
        saved = [x]
        a = pooled = None
        for i, norm in enumerate(norms):
            weight, bias = params[4 * i], params[4 * i + 1]
            if i == 0:
                y = torch.addmm(bias, x, weight.t())
            else:
                c = a.shape[-1]
                y = torch.mm(a, weight[:, :c].t())
                y.view(history, -1, c).add_(torch.addmm(bias, pooled, weight[:, c:].t()))
            a, pooled, mean, rstd = _block_forward(y, norm, history)
            saved += [y, a, pooled, mean, rstd]
        ctx.save_for_backward(*saved, *params)
        ctx.norms, ctx.history = norms, history
        return pooled

    @staticmethod
    @torch.autograd.function.once_differentiable
    def backward(ctx, grad_pooled: torch.Tensor):
        norms, history = ctx.norms, ctx.history
        x, *rest = ctx.saved_tensors
        n_blocks = len(norms)
        blocks = [rest[5 * i: 5 * i + 5] for i in range(n_blocks)]
        params = rest[5 * n_blocks:]
        grads: list[torch.Tensor | None] = [None] * len(params)
        grad_a = None  # the gradient reaching block i's output a from block i + 1
        for i in reversed(range(n_blocks)):
            y, a, pooled, mean, rstd = blocks[i]
            weight = params[4 * i]
            c = a.shape[-1]
            fresh = grad_a is None  # the last block: only the output's max-pool reaches it
            if fresh:
                grad_a = torch.empty_like(a)
            _add_max_pool_grad(grad_a.view(history, -1, c), a.view(history, -1, c), pooled, grad_pooled, fresh)
            # ReLU's backward in place: grad_a is this function's own buffer.
            grad_out = torch.ops.aten.threshold_backward.grad_input(grad_a, a, 0.0, grad_input=grad_a)
            grad_y, grads[4 * i + 2], grads[4 * i + 3] = torch.ops.aten.native_layer_norm_backward(
                grad_out, y, norms[i].normalized_shape, mean, rstd, params[4 * i + 2], params[4 * i + 3],
                [True, True, True])
            if i == 0:
                # (xᵀ·grad_y)ᵀ: MKL runs this long-K, 7-column product several times faster than grad_yᵀ·x.
                grads[0] = torch.mm(x.t(), grad_y).t().contiguous()
                grads[1] = grad_y.sum(0)
                break
            _, a_in, pooled_in, _, _ = blocks[i - 1]
            grad_per_agent = grad_y.view(history, -1, c).sum(0)  # the broadcast term's gradient
            grads[4 * i] = torch.cat([torch.mm(grad_y.t(), a_in), torch.mm(grad_per_agent.t(), pooled_in)], dim=1)
            grads[4 * i + 1] = grad_per_agent.sum(0)
            grad_a = torch.mm(grad_y, weight[:, :c])
            grad_pooled = torch.mm(grad_per_agent, weight[:, c:])
        return None, None, *grads


def subgraph_pooled(subgraph: SubgraphEncoder, vectors: torch.Tensor) -> torch.Tensor:
    """p (..., hidden) with subgraph(vectors) == cat([p, p], -1); vectors (..., H, 7)."""
    lead = vectors.shape[:-2]
    params = [p for layer in subgraph.layers for p in (layer[0].weight, layer[0].bias, layer[1].weight, layer[1].bias)]
    norms = tuple(layer[1] for layer in subgraph.layers)
    flat = vectors.reshape(-1, *vectors.shape[-2:])
    return SubgraphPooled.apply(flat, norms, *params).view(*lead, -1)


def encode_fast(encoder: StateEncoder, agents: torch.Tensor, hidden: torch.Tensor,
                mask: torch.Tensor | None = None) -> torch.Tensor:
    """StateEncoder.forward(agents, hidden, mask)[0], training-only: agents
    (B, 1+N, H, 7) with the robot first, hidden (B, 3)."""
    p = subgraph_pooled(encoder.subgraph, agents)  # (B, A, d)
    gnn = encoder.gnn
    d = p.shape[-1]
    w, bias = gnn.qkv.weight, gnn.qkv.bias
    w = w[:, :d] + w[:, d:]
    dim = w.shape[0] // 3
    w_k, b_k = w[dim:2 * dim], bias[dim:2 * dim]
    q = nn.functional.linear(p[:, 0], w[:dim], bias[:dim])  # (B, dim): the robot's query only
    # q·kⱼ = (q·W_k)·pⱼ + q·b_k: the robot's row of the scores from p itself.
    # Products and sums, not bmm: these (B, A, d) shapes are too small for batched GEMMs.
    query = (q @ w_k).unsqueeze(1)
    scores = ((p * query).sum(-1) + (q * b_k).sum(-1, keepdim=True)) * gnn.scale  # (B, A)
    if mask is not None:
        scores = scores.masked_fill(~mask, -math.inf)
    weights = torch.softmax(scores, dim=-1)  # summing to 1 over the agents
    robot = torch.relu(nn.functional.linear((weights.unsqueeze(-1) * p).sum(1), w[2 * dim:], bias[2 * dim:]))
    return torch.cat([robot, hidden], dim=-1)
