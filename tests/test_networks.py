import numpy as np
import pytest
import torch

from mjcrowd.env import CrowdNavEnv
from mjcrowd.policies.features import network_inputs, stack_observations
from mjcrowd.policies.networks import NetworkConfig, SacgnnModel


def _batch(n_humans=5, batch=4, history=3, seed=0):
    env = CrowdNavEnv(n_humans=n_humans)
    rng = np.random.default_rng(seed)
    observations = []
    for case in range(batch):
        obs, _ = env.reset(seed=1000 + case)
        for _ in range(3):
            obs, *_ = env.step(rng.uniform(-0.25, 0.25, 2))
        observations.append(obs)
    agents, hidden = network_inputs(stack_observations(observations), history)
    return torch.from_numpy(agents), torch.from_numpy(hidden)


@pytest.mark.parametrize("variant, history, selection", [("sacgnn", 1, False), ("h-sacgnn", 3, False), ("sh-sacgnn", 3, True)])
def test_shapes_and_ablation_switches(variant, history, selection):
    torch.manual_seed(0)
    config = NetworkConfig(variant=variant)
    assert config.history_len == history and config.uses_selection == selection
    model = SacgnnModel(config)
    agents, hidden = _batch(history=history)
    assert agents.shape == (4, 6, history, 7) and hidden.shape == (4, 3)
    state, attention = model.encoder(agents, hidden)
    assert state.shape == (4, 128 + 3)
    assert attention.shape == (4, 6)
    torch.testing.assert_close(attention.sum(-1), torch.ones(4))
    action, log_prob = model.actor.sample(state)
    assert action.shape == (4, 2) and log_prob.shape == (4,)
    assert action.abs().max() <= config.action_bound
    many, _ = model.actor.sample(state, 4)
    assert many.shape == (4, 4, 2)
    q1, q2 = model.critic(state, action)
    assert q1.shape == q2.shape == (4,)
    assert (model.selection is not None) == selection
    out = model.decide(agents, hidden)
    assert out["action"].shape == (4, 2)
    if selection:
        assert out["samples"].shape == (4, 4, 2) and out["scores"].shape == (4, 4)


def test_paper_sizes():
    model = SacgnnModel(NetworkConfig())
    widths = [m.out_features for m in model.actor.body if isinstance(m, torch.nn.Linear)]
    assert widths == [256, 256, 256]
    assert [m.out_features for m in model.selection.net if isinstance(m, torch.nn.Linear)] == [256, 256, 1]
    assert model.encoder.gnn.qkv.out_features == 3 * 128
    assert len(model.encoder.subgraph.layers) == 3
    assert all(layer[0].out_features == 64 for layer in model.encoder.subgraph.layers)


def test_permuting_humans_keeps_the_robot_feature():
    torch.manual_seed(0)
    model = SacgnnModel(NetworkConfig())
    agents, hidden = _batch()
    permutation = torch.tensor([0, 3, 1, 5, 2, 4])
    state, attention = model.encoder(agents, hidden)
    permuted_state, permuted_attention = model.encoder(agents[:, permutation], hidden)
    torch.testing.assert_close(state, permuted_state, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(attention[:, permutation], permuted_attention, atol=1e-6, rtol=1e-5)
    # A different crowd gives a different feature (the test can fail).
    moved = agents.clone()
    moved[:, 1:, :, 5] += 1.0
    assert not torch.allclose(model.encoder(moved, hidden)[0], state)


class _PreferTarget(torch.nn.Module):
    """A stand-in selection network: Q = -distance of the action to a target."""

    def __init__(self, target):
        super().__init__()
        self.target = torch.tensor(target)

    def forward(self, state, action):
        return -(action - self.target).norm(dim=-1)


def test_selection_takes_the_highest_scoring_sample():
    torch.manual_seed(0)
    model = SacgnnModel(NetworkConfig(n_samples=8))
    model.selection = _PreferTarget([0.25, 0.0])
    agents, hidden = _batch()
    out = model.decide(agents, hidden, generator=torch.Generator().manual_seed(3))
    distances = (out["samples"] - torch.tensor([0.25, 0.0])).norm(dim=-1)
    closest = out["samples"][torch.arange(4), distances.argmin(dim=-1)]
    torch.testing.assert_close(out["action"], closest)
    # Not simply the first sample.
    assert not torch.allclose(out["action"], out["samples"][:, 0])
