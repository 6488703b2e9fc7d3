import csv
import dataclasses
import json

import numpy as np
import pytest
import torch

from mjcrowd.env import CrowdNavEnv
from mjcrowd.policies import make_policy
from mjcrowd.policies.checkpoint import CheckpointError, load_model, save_checkpoint
from mjcrowd.policies.features import network_inputs, stack_observations
from mjcrowd.policies.networks import NetworkConfig
from mjcrowd.policies.sacgnn import SacgnnPolicy
from training.config import TrainConfig, parse_args
from training.imitation import collect_demonstrations, pretrain
from training.logger import read_records
from training.sac import SacAgent
from training.train import Trainer, main

TINY = dict(il_episodes=6, il_epochs=1, rl_episodes=12, n_envs=4, val_interval=6, val_cases=4,
            log_interval=6, batch_size=32, replay_size=5000, updates_per_step=0.25, threads=1)


def test_imitation_loss_falls():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    demos, returns, outcomes = collect_demonstrations({"n_humans": 3}, 8, 0.15, 3, 0.99, rng, progress=False)
    assert len(returns) == len(demos["reward"]) > 50 and sum(outcomes.values()) == 8
    # Returns are the discounted sums of the rewards that follow.
    first_episode_end = int(np.argmax(demos["terminated"] + 0)) if demos["terminated"].any() else None
    if first_episode_end is not None:
        assert returns[first_episode_end] == pytest.approx(demos["reward"][first_episode_end])
    agent = SacAgent(NetworkConfig(n_humans=3), 3e-4, 0.05, 0.99, 0.005)
    history = pretrain(agent, demos, returns, epochs=6, lr=1e-3, batch_size=32, rng=rng, progress=False)
    assert history[-1]["il_nll"] < history[0]["il_nll"]
    assert history[-1]["il_value"] < history[0]["il_value"]


def test_truncation_keeps_bootstrapping():
    torch.manual_seed(0)
    agent = SacAgent(NetworkConfig(n_humans=2), 3e-4, 0.05, 0.99, 0.005)
    rng = np.random.default_rng(0)
    agents = rng.normal(size=(1, 3, 3, 7)).astype(np.float32).repeat(2, 0)
    hidden = rng.normal(size=(1, 3)).astype(np.float32).repeat(2, 0)
    batch = agent.tensors({
        "agents": agents, "hidden": hidden, "action": np.zeros((2, 2), np.float32),
        "reward": np.array([0.5, 0.5], np.float32), "next_agents": agents, "next_hidden": hidden,
        # Same transition twice: a real end, and a time-limit truncation (stored as 0).
        "terminated": np.array([1.0, 0.0], np.float32),
    })
    critic_target, selection_target = agent.targets(batch)
    assert critic_target[0].item() == pytest.approx(0.5)
    assert selection_target[0].item() == pytest.approx(0.5)
    assert critic_target[1].item() != pytest.approx(0.5)
    assert selection_target[1].item() != pytest.approx(0.5)


def _run(tmp_path, **overrides):
    config = TrainConfig(out=str(tmp_path / "run"), **{**TINY, **overrides})
    Trainer(config).run()
    return config


def test_sac_smoke_run_checkpoints_resumes_and_reproduces_actions(tmp_path):
    config = _run(tmp_path)
    run = tmp_path / "run"
    for name in ("latest.pt", "best.pt", "config.json", "train.csv", "validation.csv", "learning_curve.png"):
        assert (run / name).exists(), name
    assert json.loads((run / "config.json").read_text())["rl_episodes"] == 12
    validation = list(csv.DictReader(open(run / "validation.csv")))
    assert [int(r["episodes"]) for r in validation] == [0, 6, 12]
    assert read_records(next((run / "tb").iterdir()))  # CRCs check out

    # Reload: the same actions for the same observation and random stream.
    model, _ = load_model(run / "latest.pt")
    trainer = Trainer(TrainConfig(out=str(run), resume=True, **{**TINY, "rl_episodes": 18}))
    trainer.prepare()
    assert trainer.state["episodes"] == 12 and trainer.replay.size > 0
    env = CrowdNavEnv(n_humans=5)
    obs, _ = env.reset(seed=1000)
    agents, hidden = (torch.from_numpy(x) for x in network_inputs(stack_observations([obs]), 3))
    a = model.decide(agents, hidden, generator=torch.Generator().manual_seed(1))["action"]
    b = trainer.agent.model.decide(agents, hidden, generator=torch.Generator().manual_seed(1))["action"]
    torch.testing.assert_close(a, b)

    # Resuming continues the schedule from where it stopped.
    trainer.reinforcement()
    assert trainer.state["episodes"] == 18

    # The small best.pt serves as a policy through the registry.
    policy = make_policy("sh-sacgnn", checkpoint=str(run / "best.pt"))
    policy.reset(np.random.default_rng(0))
    first = policy.act(obs)
    policy.reset(np.random.default_rng(0))
    np.testing.assert_array_equal(first, policy.act(obs))
    assert np.linalg.norm(first) <= 0.25 * np.sqrt(2) + 1e-9


def test_refuses_to_overwrite_a_run(tmp_path):
    _run(tmp_path, rl_episodes=0, il_episodes=2)
    with pytest.raises(SystemExit, match="--resume"):
        Trainer(TrainConfig(out=str(tmp_path / "run"), **{**TINY, "rl_episodes": 0})).prepare()


def test_corrupt_and_mismatched_checkpoints_are_rejected(tmp_path):
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a checkpoint at all")
    with pytest.raises(CheckpointError, match="corrupt"):
        load_model(garbage)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    with pytest.raises(CheckpointError, match="not an mjcrowd checkpoint"):
        load_model(foreign)
    agent = SacAgent(NetworkConfig(), 3e-4, 0.05, 0.99, 0.005)
    mismatched = tmp_path / "mismatched.pt"
    network = {"variant": "sh-sacgnn", "n_humans": 5, "actor_hidden": [128, 128, 128]}
    save_checkpoint(mismatched, {"network": network, "model": agent.model.state_dict()})
    with pytest.raises(CheckpointError, match="does not match"):
        load_model(mismatched)
    with pytest.raises(CheckpointError, match="does not exist"):
        SacgnnPolicy(tmp_path / "missing.pt")
    truncated = tmp_path / "truncated.pt"
    save_checkpoint(truncated, {"network": {"variant": "sh-sacgnn"}, "model": agent.model.state_dict()})
    truncated.write_bytes(truncated.read_bytes()[:1000])
    with pytest.raises(CheckpointError, match="corrupt"):
        load_model(truncated)


def test_bad_training_config_names_the_field():
    with pytest.raises(ValueError, match="variant"):
        parse_args(["--variant", "rgl"])
    with pytest.raises(ValueError, match="gamma"):
        TrainConfig(gamma=1.5)
    assert main(["--variant", "rgl"]) == 2
    config = parse_args(["--variant", "h-sacgnn", "--n-humans", "10", "--rl-episodes", "5"])
    assert config.out == "runs/h-sacgnn_h10_seed0" and config.rl_episodes == 5


def test_fine_tuning_in_mujoco_starts_from_another_run(tmp_path):
    _run(tmp_path, n_humans=2, rl_episodes=6)
    source = tmp_path / "run" / "latest.pt"
    config = TrainConfig(out=str(tmp_path / "tuned"), world="mujoco", init_from=str(source), lr=1e-4,
                         learning_starts=40, **{**TINY, "n_humans": 2, "rl_episodes": 6, "val_interval": 3})
    trainer = Trainer(config)
    trainer.prepare()
    # It starts from the source's weights, at the new rate, with an empty buffer and no imitation.
    source_model, _ = load_model(source)
    for name, tensor in source_model.state_dict().items():
        torch.testing.assert_close(trainer.agent.model.state_dict()[name], tensor)
    assert all(g["lr"] == 1e-4 for g in trainer.agent.critic_optim.param_groups)
    assert trainer.state["stage"] == "rl" and trainer.state["episodes"] == 0
    assert trainer.env_kwargs["world"] == "mujoco"
    trainer.reinforcement()
    validation = list(csv.DictReader(open(tmp_path / "tuned" / "validation.csv")))
    # Episode 0 is the starting point in the MuJoCo world; best.pt never falls below it.
    assert [int(r["episodes"]) for r in validation] == [0, 3, 6]
    assert load_model(tmp_path / "tuned" / "best.pt")[1]["validation"] == max(float(r["success"]) for r in validation)
    assert trainer.state["updates"] > 0 and trainer.replay.size >= 40

    # `make finetune ARGS=--resume` keeps --init-from: the run continues, it does not restart.
    resumed = Trainer(dataclasses.replace(config, resume=True, rl_episodes=9))
    resumed.prepare()
    assert resumed.state["episodes"] == 6 and resumed.state["updates"] == trainer.state["updates"]
    weights = resumed.agent.model.state_dict()
    tuned_model, _ = load_model(tmp_path / "tuned" / "latest.pt")
    for name, tensor in tuned_model.state_dict().items():
        torch.testing.assert_close(weights[name], tensor)
    assert any(not torch.equal(weights[k], v) for k, v in source_model.state_dict().items())
    assert json.loads((tmp_path / "tuned" / "config.json").read_text())["init_from"] == str(source)


def test_fine_tuning_needs_a_training_checkpoint(tmp_path):
    _run(tmp_path, n_humans=2, rl_episodes=0, il_episodes=2)
    small = tmp_path / "run" / "best.pt"  # no critics: cannot continue SAC
    with pytest.raises(CheckpointError, match="latest.pt"):
        Trainer(TrainConfig(out=str(tmp_path / "tuned"), init_from=str(small), **{**TINY, "n_humans": 2})).prepare()
    with pytest.raises(ValueError, match="world"):
        TrainConfig(world="gazebo")
    assert parse_args(["--world", "mujoco"]).out == "runs/sh-sacgnn_h5_mujoco_seed0"


def test_validation_curves_of_several_runs(tmp_path):
    from training.plots import main as plots_main

    for name, rates in (("a", (0.2, 0.9)), ("b", (0.4, 1.0))):
        (tmp_path / name).mkdir()
        rows = "".join(f"{500 * i},{rate}\n" for i, rate in enumerate(rates))
        (tmp_path / name / "validation.csv").write_text("episodes,success\n" + rows)
    out = tmp_path / "curves.png"
    assert plots_main([str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(out)]) == 0
    assert out.stat().st_size > 0
    assert plots_main([str(tmp_path / "missing"), "--out", str(out)]) == 2
