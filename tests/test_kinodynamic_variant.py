"""The kinodynamic variant ``sh-sacgnn-kd``: SH-SACGNN with the robot's heading
and last turn in its hidden input (issue 25, item 5)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mjcrowd.config import CONTROL_DT
from mjcrowd.env import CrowdNavEnv
from mjcrowd.policies import make_policy
from mjcrowd.policies.checkpoint import load_model
from mjcrowd.policies.features import network_inputs, stack_observations
from mjcrowd.policies.networks import NetworkConfig, SacgnnModel
from mjcrowd.policies.shipped import shipped_checkpoint
from training.sac.config import TrainConfig
from training.sac.trainer import Trainer
from training.sac.widen import can_widen, widen_weights

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _observations(n_humans=5, steps=4):
    env = CrowdNavEnv(world="unicycle", n_humans=n_humans)
    obs, _ = env.reset(options={"case_seed": 3})
    seen = [obs]
    for _ in range(steps):
        obs, *_ = env.step(np.array([0.15, 0.1]))
        seen.append(obs)
    return seen


def test_the_hidden_input_adds_the_heading_and_the_last_turn():
    observations = _observations()
    batch = stack_observations(observations, kinodynamic=True)
    plain_agents, plain = network_inputs(batch, 3)
    agents, hidden = network_inputs(batch, 3, kinodynamic=True)
    assert plain.shape == (5, 3) and hidden.shape == (5, 6)
    np.testing.assert_array_equal(agents, plain_agents)
    np.testing.assert_array_equal(hidden[:, :3], plain)
    headings = np.array([o["heading"][0] for o in observations])
    turns = np.array([o["yaw_rate"][0] for o in observations]) * CONTROL_DT
    np.testing.assert_allclose(hidden[:, 3:], np.column_stack([np.cos(headings), np.sin(headings), turns]), rtol=1e-6)
    assert hidden[0, 5] == 0.0 and np.abs(hidden[1:, 5]).max() > 0.01  # at rest first, then turning
    legacy = [{k: v for k, v in o.items() if k != "yaw_rate"} for o in observations]
    with pytest.raises(ValueError, match="yaw_rate"):
        network_inputs(stack_observations(legacy, kinodynamic=True), 3, kinodynamic=True)


def test_the_variant_is_sh_sacgnn_with_three_more_inputs():
    plain, kd = NetworkConfig(variant="sh-sacgnn"), NetworkConfig(variant="sh-sacgnn-kd")
    assert kd.uses_selection and kd.kinodynamic and not plain.kinodynamic
    assert kd.state_dim == plain.state_dim + 3 and kd.history_len == plain.history_len
    assert can_widen(plain, kd) and not can_widen(kd, plain)
    assert not can_widen(NetworkConfig(variant="h-sacgnn"), kd)  # no selection network to carry over
    assert not can_widen(NetworkConfig(variant="sh-sacgnn", n_humans=10), kd)


def test_widened_weights_decide_exactly_as_the_loaded_network_whatever_the_heading():
    torch.manual_seed(0)
    plain_config, kd_config = NetworkConfig(variant="sh-sacgnn"), NetworkConfig(variant="sh-sacgnn-kd")
    plain = SacgnnModel(plain_config)
    weights = {**SacgnnModel(kd_config).state_dict(), **widen_weights(plain.state_dict(), plain_config, kd_config)}
    kd = SacgnnModel(kd_config)
    kd.load_state_dict(weights)
    batch = stack_observations(_observations(), kinodynamic=True)
    agents, hidden = (torch.from_numpy(x) for x in network_inputs(batch, 3))
    _, kd_hidden = (torch.from_numpy(x) for x in network_inputs(batch, 3, kinodynamic=True))
    kd_hidden[:, 3:] = torch.randn(len(kd_hidden), 3)  # any heading and turn: their weights are 0
    state, _ = plain.encoder(agents, hidden)
    kd_state, _ = kd.encoder(agents, kd_hidden)
    torch.testing.assert_close(kd.actor.mean_action(kd_state), plain.actor.mean_action(state), rtol=0, atol=1e-7)
    action = torch.full((len(state), 2), 0.1)
    torch.testing.assert_close(kd.selection(kd_state, action), plain.selection(state, action), rtol=0, atol=1e-6)
    torch.testing.assert_close(kd.critic(kd_state, action)[0], plain.critic(state, action)[0], rtol=0, atol=1e-6)
    with pytest.raises(ValueError, match="does not widen"):
        widen_weights(kd.state_dict(), kd_config, plain_config)


def test_a_fine_tune_starts_the_variant_from_a_shipped_sh_sacgnn_checkpoint(tmp_path):
    source = shipped_checkpoint("sh-sacgnn", 5)
    config = TrainConfig(variant="sh-sacgnn-kd", out=str(tmp_path / "kd"), world="unicycle", init_from=str(source),
                         critic_warmup=10_000, value_pretrain_episodes=1, value_pretrain_epochs=1, rl_episodes=2,
                         n_envs=2, val_interval=2, val_cases=2, log_interval=2, batch_size=16, replay_size=2000,
                         updates_per_step=0.25, learning_starts=20, threads=1, freeze_encoder=True,
                         actor_anchor=0.1, val_rule="mean")
    trainer = Trainer(config)
    trainer.prepare()
    assert trainer.replay.hidden.shape[1] == 6 and trainer.replay.size > 0
    loaded = load_model(source)[0].state_dict()
    weights = trainer.agent.model.state_dict()
    first = weights["actor.body.0.weight"]
    torch.testing.assert_close(first[:, :131], loaded["actor.body.0.weight"])
    assert torch.count_nonzero(first[:, 131:]) == 0
    trainer.reinforcement()
    best = tmp_path / "kd" / "best.pt"
    policy = make_policy("sh-sacgnn-kd", checkpoint=str(best), rule="mean")
    assert policy.name == "sh-sacgnn-kd" and policy.config.kinodynamic
    obs = _observations(steps=1)[-1]
    assert np.all(np.abs(policy.act(obs)) <= 0.25)
    with pytest.raises(Exception, match="sh-sacgnn-kd"):
        make_policy("sh-sacgnn", checkpoint=str(best))  # a variant is not SH-SACGNN
    with pytest.raises(ValueError, match="no shipped sh-sacgnn-kd"):
        make_policy("sh-sacgnn-kd", n_humans=5)
