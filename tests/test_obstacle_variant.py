"""The obstacle-aware variant ``sh-sacgnn-obs``: SH-SACGNN whose graph also holds
the obstacles' nearest points as static nodes (issue 24, item 5)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mjcrowd.env import CrowdNavEnv
from mjcrowd.env.observation import VECTOR_SIZE
from mjcrowd.policies import make_policy
from mjcrowd.policies.features import inputs_and_mask, obstacle_points
from mjcrowd.policies.networks import OBSTACLE_NODES, NetworkConfig, SacgnnModel
from mjcrowd.policies.shipped import shipped_checkpoint
from training.sac.config import TrainConfig
from training.sac.trainer import Trainer
from training.sac.widen import can_widen, widen_weights

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _observation(robot_xy, capsules):
    robot = np.zeros((3, VECTOR_SIZE))
    robot[:, 5:7] = robot_xy
    capsules = np.asarray(capsules, dtype=float).reshape(-1, 5)
    return {"robot": robot, "obstacles": capsules, "obstacles_mask": np.ones(len(capsules), bool)}


def test_obstacle_points_are_the_nearest_points_of_the_nearest_capsules_in_reach():
    walls = [[-7, -1.4, 7, -1.4, 0.05],  # below, 1.35 m of surface gap from (1, 0)
             [-7, 1.4, 7, 1.4, 0.05],  # above, the same
             [3, -1, 3, 1, 0.1],  # a post ahead: its axis ends at (3, ±1), nearest (3, 0), gap 1.9
             [10, 0, 10, 0, 0.2]]  # a pillar 8.8 m away: out of reach
    points = obstacle_points(_observation((1.0, 0.0), walls), count=4)
    np.testing.assert_allclose(points, [[1, -1.4, 0.05, 1], [1, 1.4, 0.05, 1], [3, 0, 0.1, 1], [0, 0, 0, 0]])
    # Past the wall's end the nearest point is its end; only `count` rows, nearest first.
    points = obstacle_points(_observation((-9.0, -1.4), walls), count=1)
    np.testing.assert_allclose(points, [[-7, -1.4, 0.05, 1]])
    masked = {**_observation((1.0, 0.0), walls), "obstacles_mask": np.array([False, True, False, False])}
    np.testing.assert_allclose(obstacle_points(masked, 2)[:, 1], [1.4, 0.0])  # a masked row is no obstacle
    assert not obstacle_points({"robot": np.zeros((3, 7)), "obstacles": np.zeros((0, 5)),
                                "obstacles_mask": np.zeros(0, bool)}, 4).any()


def test_the_graph_gets_flagged_static_nodes_and_their_mask():
    env = CrowdNavEnv(scenario="corridor", n_humans=5)
    obs, _ = env.reset(options={"case_seed": 0})
    config = NetworkConfig(variant="sh-sacgnn-obs")
    agents, hidden, mask = inputs_and_mask([obs, obs], config.inputs, masked=False)
    assert agents.shape == (2, 1 + 5 + OBSTACLE_NODES, 3, 8) and hidden.shape == (2, 3)
    np.testing.assert_array_equal(agents[0, :6, :, 7], 0.0)  # robot and humans: agents
    np.testing.assert_array_equal(agents[0, 6:, :, 7], 1.0)  # the rest: obstacle nodes
    # The corridor's two walls, 1.4 m either side of the robot's line, and nothing else in reach.
    assert mask[0].tolist() == [True] * 6 + [True, True] + [False] * (OBSTACLE_NODES - 2)
    walls = agents[0, 6:8, -1]
    np.testing.assert_allclose(sorted(walls[:, 6]), [-1.4, 1.4], atol=1e-6)  # relative to the robot
    np.testing.assert_array_equal(walls[:, 2:4], 0.0)  # at rest
    np.testing.assert_array_equal(agents[0, 6:8, 0], agents[0, 6:8, -1])  # the same at every history step
    plain, _, plain_mask = inputs_and_mask([obs], 3, masked=False)
    np.testing.assert_array_equal(agents[0, :6, :, :7], plain[0])
    assert plain_mask is None


def test_widened_weights_decide_as_sh_sacgnn_where_there_are_no_obstacles():
    torch.manual_seed(1)
    plain_config, obs_config = NetworkConfig(variant="sh-sacgnn"), NetworkConfig(variant="sh-sacgnn-obs")
    assert can_widen(plain_config, obs_config)
    plain = SacgnnModel(plain_config)
    variant = SacgnnModel(obs_config)
    variant.load_state_dict({**variant.state_dict(), **widen_weights(plain.state_dict(), plain_config, obs_config)})
    env = CrowdNavEnv(n_humans=5)
    obs, _ = env.reset(options={"case_seed": 2})
    agents, hidden, mask = (torch.from_numpy(x) for x in inputs_and_mask([obs], obs_config.inputs, masked=False))
    plain_agents, plain_hidden, _ = inputs_and_mask([obs], 3, masked=False)
    want = plain.decide(torch.from_numpy(plain_agents), torch.from_numpy(plain_hidden), deterministic=True)
    got = variant.decide(agents, hidden, deterministic=True, mask=mask)
    torch.testing.assert_close(got["action"], want["action"], rtol=0, atol=1e-7)
    assert float(got["attention"][0, 6:].abs().max()) == 0.0  # masked nodes get no attention


def test_a_fine_tune_on_a_mix_of_families_starts_from_sh_sacgnn(tmp_path):
    source = shipped_checkpoint("sh-sacgnn", 5)
    config = TrainConfig(variant="sh-sacgnn-obs", out=str(tmp_path / "obs"), init_from=str(source),
                         scenarios=("corridor", "circle_crossing"), critic_warmup=4, value_pretrain_episodes=2,
                         value_pretrain_epochs=1, rl_episodes=4, n_envs=2, val_interval=4, val_cases=2,
                         log_interval=2, batch_size=16, replay_size=4000, updates_per_step=0.25, learning_starts=20,
                         threads=1)
    trainer = Trainer(config)
    assert [kind["scenario"] for kind in trainer.env_kwargs] == ["corridor", "circle_crossing"]
    trainer.prepare()
    assert trainer.replay.agents.shape[1:] == (1 + 5 + OBSTACLE_NODES, 3, 8) and trainer.replay.masked
    trainer.reinforcement()
    assert trainer.state["updates"] > 0
    policy = make_policy("sh-sacgnn-obs", checkpoint=str(tmp_path / "obs" / "best.pt"))
    assert policy.name == "sh-sacgnn-obs" and policy.rule == "selection"
    env = CrowdNavEnv(scenario="corridor", n_humans=5)
    obs, _ = env.reset(options={"case_seed": 1})
    policy.reset(np.random.default_rng(0))
    assert np.all(np.abs(policy.act(obs)) <= 0.25)
    assert np.count_nonzero(policy.last_decision["attention"][6:]) == 2  # the two walls, nothing else
    with pytest.raises(ValueError, match="scenarios"):
        TrainConfig(scenarios=("corridor", "corridor"))
    with pytest.raises(ValueError, match="scenarios"):
        TrainConfig(scenarios=("atrium",))
