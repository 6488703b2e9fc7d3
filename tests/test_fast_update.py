"""The fast SAC update (training/sac/agent.py) is the same algorithm as the
reference update (tests/sac_reference.py, the code before the rewrite, op for op): for
fixed weights, batch and RNG, its losses, the gradients each optimiser steps
on, and the parameters after the update agree to ~1e-6 relative. The fast
path changes rounding only (summation order, fused Adam), never the maths."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch

from mjcrowd.policies.fast_encoder import encode_fast
from mjcrowd.policies.networks import NetworkConfig
from sac_reference import ReferenceSacAgent
from training.sac.agent import SacAgent

# Per tensor, ‖fast − reference‖ / ‖reference‖. In float64 the two updates
# agree to ~1e-14: the same maths. In float32 (training) the losses agree to
# ~1e-7; a few gradients to ~1e-5, where the tensor is a sum that nearly cancels
# (e.g. an output bias: the mean TD residual), and the rounding is amplified.
RTOL64 = 1e-11
RTOL32_LOSS = 1e-6
RTOL32 = 5e-5


def _batch(n_humans: int, size: int, seed: int, dtype=np.float32) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    agents = rng.normal(size=(size, n_humans + 1, 3, 7)).astype(np.float32)
    # Episode starts repeat the first vector over the history: ties in the max-pools.
    agents[: size // 4] = agents[: size // 4, :, :1]
    next_agents = rng.normal(size=agents.shape).astype(np.float32)
    batch = {
        "agents": agents, "hidden": rng.normal(size=(size, 3)).astype(np.float32),
        "action": rng.uniform(-0.25, 0.25, size=(size, 2)).astype(np.float32),
        "reward": rng.normal(size=size).astype(np.float32),
        "next_agents": next_agents, "next_hidden": rng.normal(size=(size, 3)).astype(np.float32),
        "terminated": (rng.random(size) < 0.2).astype(np.float32),
    }
    return {k: v.astype(dtype) for k, v in batch.items()}


def _record_steps(agent: SacAgent) -> dict[str, list[torch.Tensor]]:
    """Wraps each optimiser's step to keep the gradients it steps on."""
    seen: dict[str, list[torch.Tensor]] = {}
    for name in ("critic_optim", "actor_optim", "selection_optim"):
        optim = getattr(agent, name)
        step = optim.step

        def recording(*args, _name=name, _optim=optim, _step=step, **kwargs):
            seen[_name] = [p.grad.clone() for g in _optim.param_groups for p in g["params"]]
            return _step(*args, **kwargs)

        optim.step = recording
    return seen


def _rel(a: torch.Tensor, b: torch.Tensor) -> float:
    return ((a - b).norm() / b.norm().clamp_min(1e-30)).item()


def _run_pair(n_humans: int, perturb: float = 0.0, updates: int = 2, dtype=torch.float32):
    torch.manual_seed(0)
    reference = ReferenceSacAgent(NetworkConfig(n_humans=n_humans), 3e-4, 0.05, 0.99, 0.005)
    fast = SacAgent(NetworkConfig(n_humans=n_humans), 3e-4, 0.05, 0.99, 0.005)
    for agent in (reference, fast):  # in place: the optimisers keep their parameters
        agent.model.to(dtype), agent.target.to(dtype)
    fast.model.load_state_dict(reference.model.state_dict())
    fast.target.load_state_dict(reference.target.state_dict())
    if perturb:
        with torch.no_grad():
            fast.model.encoder.subgraph.layers[1][0].weight.mul_(1.0 + perturb)
    worst = {}
    for k in range(updates):
        batch = _batch(n_humans, 64, seed=k, dtype=np.float64 if dtype == torch.float64 else np.float32)
        seen_ref, seen_fast = _record_steps(reference), _record_steps(fast)
        torch.manual_seed(100 + k)
        loss_ref = reference.update(batch)
        torch.manual_seed(100 + k)
        loss_fast = fast.update(batch)
        for key, value in loss_ref.items():
            worst[f"loss {key}"] = max(worst.get(f"loss {key}", 0.0), abs(loss_fast[key] - value) / max(abs(value), 1e-12))
        for name, grads in seen_ref.items():
            for i, (g_ref, g_fast) in enumerate(zip(grads, seen_fast[name])):
                worst[f"{name} grad {i}"] = max(worst.get(f"{name} grad {i}", 0.0), _rel(g_fast, g_ref))
        for (name, p_ref), p_fast in zip(reference.model.named_parameters(), fast.model.parameters()):
            worst[f"param {name}"] = max(worst.get(f"param {name}", 0.0), _rel(p_fast, p_ref))
        for (name, p_ref), p_fast in zip(reference.target.named_parameters(), fast.target.parameters()):
            worst[f"target {name}"] = max(worst.get(f"target {name}", 0.0), _rel(p_fast, p_ref))
    return worst


@pytest.mark.parametrize("n_humans", [3, 10])
def test_fast_update_is_the_same_maths_float64(n_humans):
    worst = _run_pair(n_humans, dtype=torch.float64)
    bad = {k: v for k, v in worst.items() if not v <= RTOL64}
    assert not bad, bad
    assert len(worst) > 50  # losses, every optimiser's gradients, parameters and targets were compared


@pytest.mark.parametrize("n_humans", [5, 10])
def test_fast_update_matches_reference_float32(n_humans):
    worst = _run_pair(n_humans)
    bad = {k: v for k, v in worst.items()
           if not v <= (RTOL32_LOSS if k.startswith("loss") else RTOL32)}
    assert not bad, bad


def test_comparison_can_fail():
    """A 1e-8 relative change to one encoder weight is caught in float64."""
    worst = _run_pair(3, perturb=1e-8, updates=1, dtype=torch.float64)
    assert max(worst.values()) > 100 * RTOL64


def test_fast_encoder_matches_forward():
    torch.manual_seed(1)
    agent = SacAgent(NetworkConfig(n_humans=4), 3e-4, 0.05, 0.99, 0.005)
    b = agent.tensors(_batch(4, 32, seed=3))
    with torch.no_grad():
        state_ref, _ = agent.model.encoder(b["agents"], b["hidden"])
        state_fast = encode_fast(agent.model.encoder, b["agents"], b["hidden"])
    assert _rel(state_fast, state_ref) <= RTOL32_LOSS
    # Inference is untouched: decide() still uses the reference forward.
    model = copy.deepcopy(agent.model)
    assert torch.equal(model.decide(b["agents"], b["hidden"], deterministic=True)["action"],
                       agent.model.decide(b["agents"], b["hidden"], deterministic=True)["action"])


def test_fast_encoder_ignores_masked_agents_as_the_forward_does():
    torch.manual_seed(2)
    agent = SacAgent(NetworkConfig(n_humans=4), 3e-4, 0.05, 0.99, 0.005)
    b = agent.tensors(_batch(4, 16, seed=5))
    mask = torch.ones(16, 5, dtype=torch.bool)
    mask[:, 2] = False
    mask[3, 1:] = False  # no human seen at all
    garbage = b["agents"].clone()
    garbage[:, 2] = 1e3
    garbage[3, 1:] = -7.0
    with torch.no_grad():
        state = encode_fast(agent.model.encoder, b["agents"], b["hidden"], mask)
        # What a masked slot holds changes nothing, bit for bit.
        assert torch.equal(encode_fast(agent.model.encoder, garbage, b["hidden"], mask), state)
        assert not torch.equal(encode_fast(agent.model.encoder, garbage, b["hidden"]), state)
        state_ref, _ = agent.model.encoder(b["agents"], b["hidden"], mask)
    assert _rel(state, state_ref) <= RTOL32_LOSS
