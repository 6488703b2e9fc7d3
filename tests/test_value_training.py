"""SARL/RGL training: a tiny run writes its logs and checkpoints, resumes, and
its best checkpoint plays in both worlds; the targets follow CrowdNav's rules
(done mask fixed)."""

import csv
import json
import math
import shutil

import numpy as np
import pytest
import torch

from mjcrowd import cli
from mjcrowd.env import CrowdNavEnv
from mjcrowd.evaluation.run_dir import RunDirError
from mjcrowd.evaluation.rollout import run_episode
from mjcrowd.policies import make_policy, shipped
from mjcrowd.policies.checkpoint import load_checkpoint
from mjcrowd.policies.value_networks import VALUE_FORMAT
from training import ship as ship_module
from training.common.episodes import discounted_returns
from training.value.config import ValueTrainConfig, parse_args
from training.value.memory import ValueMemory, _values
from training.value.trainer import ValueTrainer
from training.value_train import main

TINY = dict(n_humans=2, il_episodes=6, il_epochs=2, rl_episodes=6, n_envs=3, val_interval=3, val_cases=3,
            log_interval=3, batch_size=16, batches_per_episode=2, memory_size=2000, threads=1)


def _rows(path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


pytestmark = pytest.mark.usefixtures("one_torch_thread")


@pytest.fixture(scope="module", params=["sarl", "rgl"])
def tiny_run(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(f"{request.param}_run")
    trainer = ValueTrainer(ValueTrainConfig(variant=request.param, out=str(out), **TINY))
    trainer.run()
    return request.param, out, trainer


def test_a_run_writes_config_logs_and_checkpoints(tiny_run):
    variant, out, _ = tiny_run
    for name in ("config.json", "train.csv", "validation.csv", "latest.pt", "best.pt", "learning_curve.png"):
        assert (out / name).exists(), name
    assert any("tfevents" in p.name for p in (out / "tb").iterdir())
    config = json.loads((out / "config.json").read_text())
    # The variant's defaults are resolved and recorded.
    assert (config["optimizer"], config["il_lr"], config["target_update_interval"]) == (
        ("sgd", 0.01, 50) if variant == "sarl" else ("adam", 0.001, 1000))
    assert [int(r["episodes"]) for r in _rows(out / "validation.csv")] == [0, 3, 6]
    train = _rows(out / "train.csv")
    assert [(r["stage"], int(r["episodes"])) for r in train] == [("imitation", 0), ("rl", 3), ("rl", 6)]
    assert float(train[-1]["epsilon"]) == pytest.approx(0.1)
    assert "loss_predictor" in train[-1] if variant == "rgl" else "loss_predictor" not in train[-1]
    latest = load_checkpoint(out / "latest.pt", expected_format=VALUE_FORMAT)
    assert latest["training"]["state"]["episodes"] == 6 and latest["training"]["state"]["updates"] == 12
    best = load_checkpoint(out / "best.pt", expected_format=VALUE_FORMAT)
    assert "training" not in best and best["env"]["reward"] == "crowdnav"


@pytest.mark.parametrize("world", ["holonomic", "mujoco"])
def test_the_best_checkpoint_plays_an_episode(tiny_run, world):
    variant, out, _ = tiny_run
    policy = make_policy(variant, checkpoint=out / "best.pt")
    env = CrowdNavEnv(n_humans=2, world=world)
    record = run_episode(env, policy, seed=0)
    env.close()
    assert record.outcome in ("success", "collision", "timeout") and record.steps >= 1


def test_the_memory_caches_the_target_networks_values(tiny_run):
    _, _, trainer = tiny_run
    memory = trainer.memory
    assert memory.size > 0
    a = memory.arrays
    expected = _values(lambda r, h: trainer.model.evaluate(r, h, network=trainer.target),
                       a["next_robot"][:memory.size], a["next_humans"][:memory.size])
    np.testing.assert_allclose(a["bootstrap"][:memory.size], expected, rtol=1e-5, atol=1e-6)


def test_resume_continues_the_run(tiny_run, tmp_path):
    variant, out, trainer = tiny_run
    run = tmp_path / "run"
    shutil.copytree(out, run)
    resumed = ValueTrainer(ValueTrainConfig(variant=variant, out=str(run), resume=True, **{**TINY, "rl_episodes": 9}))
    resumed.prepare()
    assert resumed.state["episodes"] == 6 and resumed.memory.added == trainer.memory.added
    for name, value in trainer.model.state_dict().items():
        torch.testing.assert_close(resumed.model.state_dict()[name], value, rtol=0, atol=0)
    resumed.reinforcement()
    assert resumed.state["episodes"] == 9
    assert [int(r["episodes"]) for r in _rows(run / "validation.csv")] == [0, 3, 6, 9]
    # Starting over in the same directory needs --resume.
    with pytest.raises(RunDirError, match="--resume"):
        ValueTrainer(ValueTrainConfig(variant=variant, out=str(run), **TINY)).prepare()


def test_resume_from_a_bad_checkpoint_is_a_clear_error(tiny_run, tmp_path, capsys):
    variant, out, _ = tiny_run
    run = tmp_path / "run"
    shutil.copytree(out, run)
    (run / "latest.pt").write_bytes(b"garbage")
    assert main(["--variant", variant, "--out", str(run), "--resume", "--n-humans", "2"]) == 2
    assert "corrupt" in capsys.readouterr().err
    (run / "latest.pt").unlink()
    assert main(["--variant", variant, "--out", str(run), "--resume", "--n-humans", "2"]) == 2
    assert "does not exist" in capsys.readouterr().err
    # best.pt is an inference checkpoint: nothing to resume from.
    shutil.copyfile(out / "best.pt", run / "latest.pt")
    assert main(["--variant", variant, "--out", str(run), "--resume", "--n-humans", "2"]) == 2
    assert "not a training checkpoint" in capsys.readouterr().err


def test_shipping_a_run_makes_it_the_default_policy(tiny_run, tmp_path, monkeypatch):
    variant, out, _ = tiny_run
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    for module in (ship_module, shipped):
        monkeypatch.setattr(module, "CHECKPOINT_DIR", folder)
        monkeypatch.setattr(module, "MANIFEST", folder / "manifest.json")
    entry = ship_module.ship(out, records=tmp_path / "records")
    assert (entry["file"], entry["variant"], entry["humans"]) == (f"{variant}_h2.pt", variant, 2)
    assert entry["batches_per_episode"] == 2 and entry["rl_episodes_trained"] == 6
    assert (tmp_path / "records" / f"{variant}_h2" / "validation.csv").exists()
    policy = make_policy(variant, n_humans=2)
    assert policy.checkpoint == str(folder / f"{variant}_h2.pt")
    # The CLI finds it the same way.
    assert cli.main(["eval", "--policy", variant, "--humans", "2", "--cases", "1", "--workers", "1", "--quiet"]) == 0


# -- the targets ------------------------------------------------------------------------


def test_imitation_targets_are_discounted_returns():
    rewards = np.array([0.0, -0.01, 0.0, 1.0], np.float32)
    g = 0.9 ** 0.25
    expected = [sum(g ** (k - t) * rewards[k] for k in range(t, 4)) for t in range(4)]
    np.testing.assert_allclose(discounted_returns(rewards, g), expected, rtol=1e-6)


def test_rl_targets_stop_at_the_end_of_an_episode(monkeypatch):
    trainer = ValueTrainer(ValueTrainConfig(variant="rgl", out="unused", **TINY))
    memory = trainer.memory
    n = 2
    transitions = {"robot": np.zeros((n, 8), np.float32), "humans": np.zeros((n, 2, 5), np.float32),
                   "reward": np.array([0.5, -0.25], np.float32), "next_robot": np.zeros((n, 8), np.float32),
                   "next_humans": np.zeros((n, 2, 5), np.float32), "terminated": np.array([0.0, 1.0], np.float32)}
    transitions["robot"][:, 7] = 1.0  # v_pref
    memory.add(transitions, trainer._target_values)
    memory.arrays["bootstrap"][:2] = 10.0
    captured = {}
    monkeypatch.setattr(trainer, "_step", lambda batch, target: captured.update(batch=batch, target=target) or {})
    trainer._rl_step()
    reward, target = captured["batch"]["reward"], captured["target"]
    np.testing.assert_allclose(target[reward < 0], -0.25)  # the collision: no value after it
    np.testing.assert_allclose(target[reward > 0], 0.5 + 0.9 ** 0.25 * 10.0, rtol=1e-6)


def test_memory_keeps_the_newest_transitions():
    memory = ValueMemory(5, n_humans=1)

    for start in (0, 3, 6):
        values = np.arange(start, start + 3, dtype=np.float32)
        memory.add({"robot": np.zeros((3, 8), np.float32), "humans": np.zeros((3, 1, 5), np.float32),
                    "reward": values, "next_robot": np.zeros((3, 8), np.float32),
                    "next_humans": np.zeros((3, 1, 5), np.float32), "terminated": np.zeros(3, np.float32)},
                   lambda robot, humans: np.zeros(len(robot)))
    assert (memory.size, memory.added) == (5, 9)
    assert sorted(memory.arrays["reward"].tolist()) == [4, 5, 6, 7, 8]
    restored = ValueMemory(5, n_humans=1)
    restored.load_state_dict(memory.state_dict())
    np.testing.assert_array_equal(restored.arrays["reward"], memory.arrays["reward"])


def test_epsilon_falls_linearly_over_the_first_forty_percent():
    config = ValueTrainConfig(rl_episodes=1000, out="unused")
    assert config.epsilon(0) == pytest.approx(0.5)
    assert config.epsilon(200) == pytest.approx(0.3)
    assert config.epsilon(400) == pytest.approx(0.1)
    assert config.epsilon(999) == pytest.approx(0.1)
    assert math.isclose(ValueTrainConfig(rl_episodes=0, out="unused").epsilon(0), 0.1)


def test_the_command_line_resolves_and_checks_the_config(capsys):
    config = parse_args(["--variant", "rgl", "--n-humans", "10"])
    assert (config.optimizer, config.il_episodes, config.target_update_interval, config.out) == (
        "adam", 2000, 1000, "runs/rgl_h10_seed0")
    assert parse_args(["--il-lr", "0.05"]).il_lr == 0.05
    with pytest.raises(SystemExit) as exit_info:
        parse_args(["--batch-size", "lots"])
    assert exit_info.value.code == 2
    with pytest.raises(ValueError, match="SARL plans one step"):
        ValueTrainConfig(variant="sarl", planning_depth=2)
    with pytest.raises(ValueError, match="epsilon_start"):
        ValueTrainConfig(epsilon_start=1.5)
