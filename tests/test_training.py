import csv
import dataclasses
import json
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest
import torch
from tensorboardX.proto.event_pb2 import Event, SessionLog
from tensorboardX.record_writer import masked_crc32c

from mjcrowd.config import SPLIT_SIZE
from mjcrowd.env import CrowdNavEnv
from mjcrowd.evaluation.run_dir import RunDirError
from mjcrowd.policies import make_policy
from mjcrowd.policies.checkpoint import CheckpointError, load_checkpoint, load_model, save_checkpoint
from mjcrowd.policies.features import network_inputs, stack_observations
from mjcrowd.policies.networks import NetworkConfig
from mjcrowd.policies.sacgnn import SacgnnPolicy
from mjcrowd import rungs
from training.sac.config import RESUMABLE, TrainConfig, parse_args
from training.sac.imitation import collect_demonstrations, pretrain
from training.common.logs import CsvLog
from training.sac.replay import ReplayBuffer
from training.sac.agent import SacAgent
from training.sac.trainer import TIMING_COLUMNS, Trainer
from training.train import main

TINY = dict(il_episodes=6, il_epochs=1, rl_episodes=12, n_envs=4, val_interval=6, val_cases=4,
            log_interval=6, batch_size=32, replay_size=5000, updates_per_step=0.25, threads=1)


def _rows(path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _episodes(path) -> list[int]:
    return [int(r["episodes"]) for r in _rows(path)]


def read_events(log_dir) -> list[Event]:
    """The events in ``log_dir``'s files, in the order TensorBoard reads them
    (by name), with both CRCs of every record checked (tensorboardX's CRC)."""
    events = []
    for path in sorted(p for p in Path(log_dir).iterdir() if "tfevents" in p.name):
        blob, offset = path.read_bytes(), 0
        while offset < len(blob):
            header = blob[offset:offset + 8]
            (length,) = struct.unpack("<Q", header)
            data = blob[offset + 12:offset + 12 + length]
            assert struct.unpack("<I", blob[offset + 8:offset + 12])[0] == masked_crc32c(header), path
            assert struct.unpack("<I", blob[offset + 12 + length:offset + 16 + length])[0] == masked_crc32c(data), path
            events.append(Event.FromString(data))
            offset += 16 + length
    return events


def visible_scalars(events: list[Event]) -> dict[str, list[int]]:
    """Each tag's steps as TensorBoard shows them: a session START at step s
    drops the events read before it at steps >= s."""
    steps: dict[str, list[int]] = {}
    for event in events:
        if event.HasField("session_log") and event.session_log.status == SessionLog.START:
            steps = {tag: [s for s in seen if s < event.step] for tag, seen in steps.items()}
        for value in event.summary.value:
            steps.setdefault(value.tag, []).append(event.step)
    return steps


pytestmark = pytest.mark.usefixtures("one_torch_thread")


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """One finished TINY run (seed 0); tests that change it work on a copy."""
    run = tmp_path_factory.mktemp("tiny") / "run"
    Trainer(TrainConfig(out=str(run), **TINY)).run()
    return run


def _copy(run, tmp_path):
    return Path(shutil.copytree(run, tmp_path / "run"))


def test_validation_judges_by_the_val_rule(tmp_path, monkeypatch):
    deterministic = []
    act = Trainer._act
    monkeypatch.setattr(Trainer, "_act", lambda self, det, generator: deterministic.append(det) or act(self, det, generator))
    cases = [("sh-sacgnn", "", False), ("sh-sacgnn", "mean", True), ("sh-sacgnn", "selection", False),
             ("sacgnn", "", True)]
    for variant, rule, _ in cases:
        config = TrainConfig(out=str(tmp_path / f"{variant}{rule}"), variant=variant, val_rule=rule,
                             **{**TINY, "val_cases": 2, "n_envs": 2})
        trainer = Trainer(config)
        trainer.prepare()
        assert trainer.validate()["success"] >= 0
    assert deterministic == [expected for *_, expected in cases]


def test_a_bad_val_rule_is_refused():
    with pytest.raises(ValueError, match="choose one of selection, mean"):
        TrainConfig(val_rule="turn-aware")
    with pytest.raises(ValueError, match="selection network"):
        TrainConfig(variant="h-sacgnn", val_rule="selection")


def test_imitation_loss_falls():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    demos, returns, outcomes = collect_demonstrations({"n_humans": 3}, 8, 0.15, 3, 0.99, rng, progress=False)
    assert len(returns) == len(demos["reward"]) > 50 and sum(outcomes.values()) == 8
    # These 8 cases all end for real (no timeout), each marked once at its last step.
    ends = np.flatnonzero(demos["terminated"])
    assert outcomes["timeout"] == 0 and len(ends) == 8 and ends[-1] == len(returns) - 1
    # Returns are the discounted sums of the rewards that follow, within each episode.
    following = np.append(returns[1:], 0.0)
    following[ends] = 0.0
    np.testing.assert_allclose(returns, demos["reward"] + 0.99 * following, rtol=1e-5, atol=1e-6)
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


def test_sac_smoke_run_checkpoints_resumes_and_reproduces_actions(tiny_run, tmp_path):
    run = _copy(tiny_run, tmp_path)
    for name in ("latest.pt", "best.pt", "config.json", "train.csv", "validation.csv", "learning_curve.png"):
        assert (run / name).exists(), name
    assert json.loads((run / "config.json").read_text())["rl_episodes"] == 12
    assert _episodes(run / "validation.csv") == [0, 6, 12]
    # TensorBoard scalars by group, each logged step once; imitation epochs in a run of their own.
    scalars = visible_scalars(read_events(run / "tb"))
    assert scalars["validation/success"] == [0, 6, 12]
    assert scalars["charts/return"] == scalars["losses/loss_critic"] == [6, 12]
    assert visible_scalars(read_events(run / "tb" / "imitation"))["imitation/il_nll"] == [0]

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
    with pytest.raises(RunDirError, match="--resume"):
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


def test_same_seed_same_run(tiny_run, tmp_path):
    again = tmp_path / "again"
    Trainer(TrainConfig(out=str(again), **TINY)).run()
    for log in ("train.csv", "validation.csv"):
        first, second = (
            [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in _rows(run / log)]
            for run in (tiny_run, again))
        assert first == second, log
    first, second = (load_checkpoint(run / "latest.pt")["training"]["agent"] for run in (tiny_run, again))
    for part in ("model", "target"):
        assert first[part].keys() == second[part].keys()
        for name, tensor in first[part].items():
            assert torch.equal(tensor, second[part][name]), f"{part}.{name}"


def test_resume_after_a_kill_logs_each_episode_once(tmp_path):
    small = {"n_humans": 2, "il_episodes": 3, "rl_episodes": 8, "val_interval": 4, "log_interval": 2, "val_cases": 2,
             "updates_per_step": 0.05}
    config = TrainConfig(out=str(tmp_path / "run"), **{**TINY, **small})

    class KilledBeforeItsSecondCheckpoint(Trainer):
        def checkpoint(self, best=False):
            if self.state["episodes"] > 4:
                self.tb.flush()  # as TensorBoard's periodic flush may have done before the kill
                raise KeyboardInterrupt
            super().checkpoint(best)

    with pytest.raises(KeyboardInterrupt):
        KilledBeforeItsSecondCheckpoint(config).run()
    run = Path(config.out)
    # The killed run got past its last checkpoint (episode 4) and logged episodes after it.
    assert max(_episodes(run / "train.csv")) > 4 and max(_episodes(run / "validation.csv")) > 4
    assert load_checkpoint(run / "latest.pt")["training"]["state"]["episodes"] == 4

    Trainer(dataclasses.replace(config, resume=True)).run()
    assert _episodes(run / "train.csv") == [0, 2, 4, 6, 8]  # 0: the imitation row
    assert _episodes(run / "validation.csv") == [0, 4, 8]
    events = read_events(run / "tb")
    written = [e.step for e in events for v in e.summary.value if v.tag == "charts/return"]
    assert sorted(written) == [2, 4, 6, 6, 8, 8]  # both runs' events are on disk ...
    scalars = visible_scalars(events)  # ... but TensorBoard shows each step once
    assert scalars["charts/return"] == [2, 4, 6, 8] and scalars["validation/success"] == [0, 4, 8]


def test_replay_written_after_its_checkpoint_is_rewound(tiny_run, tmp_path):
    run = _copy(tiny_run, tmp_path)
    config = TrainConfig(out=str(run), resume=True, **TINY)
    trainer = Trainer(config)
    trainer.prepare()
    replay = trainer.replay
    size, added, agents = replay.size, replay.added, replay.agents[:replay.size].copy()
    assert load_checkpoint(run / "latest.pt")["training"]["replay_added"] == added > 0
    # A crash between the two files: the buffer moved on and was saved, latest.pt was not.
    replay.add(**replay.sample(7, np.random.default_rng(0)))
    replay.save(run / "replay.npz")
    resumed = Trainer(config)
    resumed.prepare()
    assert (resumed.replay.size, resumed.replay.added) == (size, added)
    np.testing.assert_array_equal(resumed.replay.agents[:size], agents)

    # A buffer older than its checkpoint cannot be repaired: refused, naming both files.
    replay.rewind(8)
    replay.save(run / "replay.npz")
    with pytest.raises(CheckpointError, match=r"replay\.npz.*older than .*latest\.pt"):
        Trainer(config).prepare()
    (run / "replay.npz").unlink()
    with pytest.raises(CheckpointError, match=r"latest\.pt.*replay\.npz is missing"):
        Trainer(config).prepare()


def _transitions(rewards) -> dict:
    n = len(rewards)
    values = np.asarray(rewards, np.float32)
    return {"agents": np.broadcast_to(values[:, None, None, None], (n, 1, 1, 7)), "hidden": np.zeros((n, 3)),
            "action": np.zeros((n, 2)), "reward": values, "next_agents": np.zeros((n, 1, 1, 7)),
            "next_hidden": np.zeros((n, 3)), "terminated": np.zeros(n)}


def test_replay_rewind_and_reload_keep_the_order(tmp_path):
    buffer = ReplayBuffer(5, (1, 1, 7))
    buffer.add(**_transitions([1, 2, 3]))
    assert buffer.rewind(1) == 0 and list(buffer.reward[:buffer.size]) == [1, 2]
    buffer.add(**_transitions([3, 4, 5, 6, 7]))  # wraps: 6 and 7 overwrite 1 and 2
    assert buffer.rewind(2) == 2  # back to 3, 4, 5; 1 and 2 are gone
    assert (buffer.size, buffer.added) == (3, 5) and list(buffer.reward[:3]) == [3, 4, 5]
    assert list(buffer.agents[:3, 0, 0, 0]) == [3, 4, 5]
    buffer.add(**_transitions([8]))
    assert list(buffer.reward[:buffer.size]) == [3, 4, 5, 8]
    with pytest.raises(ValueError, match="rewind"):
        buffer.rewind(7)

    full = ReplayBuffer(3, (1, 1, 7))
    full.add(**_transitions([1, 2, 3, 4]))  # slots hold 4, 2, 3; the oldest (2) is next to go
    full.save(tmp_path / "replay.npz")
    # Reloaded, the next transition replaces the oldest; in a larger buffer it follows the newest.
    for capacity, slots in ((3, [4, 5, 3]), (5, [2, 3, 4, 5])):
        loaded = ReplayBuffer(capacity, (1, 1, 7))
        loaded.load(tmp_path / "replay.npz")
        assert loaded.added == 4
        loaded.add(**_transitions([5]))
        assert list(loaded.reward[:loaded.size]) == slots


def test_csv_log_widens_its_header_and_cuts_back(tmp_path):
    log = CsvLog(tmp_path / "train.csv")
    log.write({"episodes": 0, "loss": 1.0})
    log.write({"episodes": 2, "loss": 0.5, "success": 0.5})
    log.write({"episodes": 4, "loss": 0.25, "success": 1.0})
    fields, rows = log.read()
    assert fields == ["episodes", "loss", "success"] and rows[0]["success"] == ""
    assert log.cut(2) == 1 and _episodes(log.path) == [0, 2]
    assert log.cut(2) == 0 and log.cut(-1) == 2 and _episodes(log.path) == []


def test_command_line(capsys, monkeypatch):
    config = parse_args(["--variant", "h-sacgnn", "--n-humans", "10", "--rl-episodes", "5"])
    assert config.out == "runs/h-sacgnn_h10_seed0" and config.rl_episodes == 5 and not config.resume
    # The Makefile's fine-tuning flags.
    config = parse_args(["--resume", "--world", "mujoco", "--init-from", "a/latest.pt", "--lr", "1e-4"])
    assert config.resume and config.world == "mujoco" and config.init_from == "a/latest.pt" and config.lr == 1e-4
    assert config.out == "runs/sh-sacgnn_h5_mujoco_seed0"
    assert not parse_args(["--resume", "--no-resume"]).resume
    assert parse_args(["--out", "elsewhere"]).out == "elsewhere"
    monkeypatch.setenv("COLUMNS", "200")  # help lines unwrapped
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    help_text = capsys.readouterr().out
    for line in ("--il-episodes INT", "(default: 2000)", "--resume, --no-resume", "Discount factor. (default: 0.99)"):
        assert line in help_text, line


@pytest.mark.parametrize("argv, field", [
    (["--variant", "rgl"], "variant"),
    (["--val-cases", str(SPLIT_SIZE["val"] + 1)], "val_cases"),
    (["--gamma", "1.5"], "gamma"),
    (["--n-humans", "many"], "--n-humans"),
])
def test_bad_flags_exit_2_naming_the_field(argv, field, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    assert field in capsys.readouterr().err


def test_bad_training_config_names_the_field(tmp_path, capsys):
    with pytest.raises(ValueError, match="gamma"):
        TrainConfig(gamma=1.5)
    with pytest.raises(ValueError, match="n_envs"):
        TrainConfig(n_envs=0)
    assert TrainConfig(seed=3).out == "runs/sh-sacgnn_h5_seed3"
    # Errors found while running exit the same way, without a traceback.
    missing = tmp_path / "none"
    assert main(["--resume", "--out", str(missing), "--threads", "1", "--replay-size", "10"]) == 2
    assert capsys.readouterr().err.startswith(f"training: error: checkpoint {missing / 'latest.pt'} does not exist")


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


def test_fine_tuning_from_a_checkpoint_without_critics_needs_a_critic_warmup(tmp_path):
    _run(tmp_path, n_humans=2, rl_episodes=0, il_episodes=2)
    small = tmp_path / "run" / "best.pt"  # no critics: SAC cannot continue as it was
    with pytest.raises(CheckpointError, match="latest.pt.*--critic-warmup"):
        Trainer(TrainConfig(out=str(tmp_path / "tuned"), init_from=str(small), **{**TINY, "n_humans": 2})).prepare()
    # The Makefile's rung recipes: values only, no warm-up count.
    tuned = Trainer(TrainConfig(out=str(tmp_path / "values"), init_from=str(small), values_only=True,
                                **{**TINY, "n_humans": 2}))
    tuned.prepare()
    assert tuned.state["stage"] == "rl"
    with pytest.raises(ValueError, match="world"):
        TrainConfig(world="gazebo")
    with pytest.raises(ValueError, match="critic_warmup"):
        TrainConfig(critic_warmup=-1)


def test_a_run_starts_from_a_checkpoint_of_another_crowd_size(tmp_path):
    """The crowd size is not in the weights: a 3-human run takes a 2-human
    checkpoint's policy (a curriculum over crowd sizes), deploy or training
    checkpoint; any other difference of the network is still refused."""
    _run(tmp_path, n_humans=2, rl_episodes=0, il_episodes=2)
    small = tmp_path / "run" / "best.pt"
    policy = {k: v for k, v in load_model(small)[0].state_dict().items() if k.startswith(("encoder.", "actor."))}
    trainer = Trainer(TrainConfig(out=str(tmp_path / "bigger"), init_from=str(small), critic_warmup=100,
                                  **{**TINY, "n_humans": 3}))
    trainer.prepare()
    assert trainer.network_config.n_humans == 3
    weights = trainer.agent.model.state_dict()
    for name, tensor in policy.items():
        torch.testing.assert_close(weights[name], tensor)
    latest = str(tmp_path / "run" / "latest.pt")
    from_latest = Trainer(TrainConfig(out=str(tmp_path / "from-latest"), init_from=latest, **{**TINY, "n_humans": 3}))
    from_latest.prepare()
    assert from_latest.state["stage"] == "rl" and from_latest.network_config.n_humans == 3
    payload = load_checkpoint(small)
    payload["network"] = {**payload["network"], "attention_dim": 7}
    other = tmp_path / "other.pt"
    save_checkpoint(other, {k: v for k, v in payload.items() if k != "format"})
    with pytest.raises(CheckpointError, match="another network config"):
        Trainer(TrainConfig(out=str(tmp_path / "refused"), init_from=str(other), critic_warmup=100,
                            **{**TINY, "n_humans": 3})).prepare()


def test_critic_warmup_trains_fresh_critics_on_a_held_actor(tmp_path):
    _run(tmp_path, n_humans=2, rl_episodes=0, il_episodes=2)
    small = tmp_path / "run" / "best.pt"
    loaded = load_model(small)[0].state_dict()
    policy = {k: v for k, v in loaded.items() if k.startswith(("encoder.", "actor."))}
    config = TrainConfig(out=str(tmp_path / "tuned"), world="mujoco", init_from=str(small), critic_warmup=10_000,
                         learning_starts=40, value_pretrain_episodes=2, value_pretrain_epochs=2, **{**TINY, "n_humans": 2, "rl_episodes": 4, "val_interval": 4})
    trainer = Trainer(config)
    fresh_critics = {k: v.clone() for k, v in trainer.agent.model.state_dict().items() if k.startswith("critic.")}
    trainer.prepare()
    # The loaded policy's episodes seeded the buffer; their returns fitted the value networks.
    pretrained = _rows(tmp_path / "tuned" / "train.csv")[0]
    assert pretrained["stage"] == "value_pretrain" and int(pretrained["env_steps"]) == trainer.replay.size > 0
    assert float(pretrained["il_value"]) >= 0 and "il_nll" not in pretrained
    trainer.reinforcement()
    assert 0 < trainer.state["updates"] < config.critic_warmup
    weights = trainer.agent.model.state_dict()
    # The encoder and the actor are the checkpoint's, untouched by the warm-up; the value networks learnt.
    for name, tensor in policy.items():
        torch.testing.assert_close(weights[name], tensor)
    assert all(not torch.equal(weights[k], v) for k, v in fresh_critics.items())
    assert any(not torch.equal(weights[k], v) for k, v in loaded.items() if k.startswith("selection."))

    # After the warm-up, updates reach the actor (at its own rate); a frozen encoder stays the checkpoint's.
    after = Trainer(dataclasses.replace(config, resume=True, rl_episodes=8, critic_warmup=trainer.state["updates"],
                                        freeze_encoder=True, actor_lr=3e-5))
    after.prepare()
    assert [g["lr"] for g in after.agent.actor_optim.param_groups] == [3e-5]
    assert all(g["lr"] == config.lr for g in after.agent.critic_optim.param_groups)
    after.reinforcement()
    weights = after.agent.model.state_dict()
    assert any(not torch.equal(weights[k], policy[k]) for k in policy if k.startswith("actor."))
    for name in (k for k in policy if k.startswith("encoder.")):
        torch.testing.assert_close(weights[name], policy[name])
    with pytest.raises(ValueError, match="freeze_encoder"):
        TrainConfig(freeze_encoder=True)
    with pytest.raises(ValueError, match="values_only"):
        TrainConfig(values_only=True, variant="sacgnn")

    # values_only: past any warm-up, the updates still reach the value networks alone.
    held = Trainer(dataclasses.replace(config, resume=True, rl_episodes=12, critic_warmup=0, values_only=True))
    held.prepare()
    actor_before = {k: v.clone() for k, v in held.agent.model.state_dict().items() if k.startswith("actor.")}
    updates_before = held.state["updates"]
    held.reinforcement()
    assert held.state["updates"] > updates_before
    assert all(torch.equal(held.agent.model.state_dict()[k], v) for k, v in actor_before.items())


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


def test_ship_command_line(tmp_path, capsys):
    from training.ship import main as ship_main

    with pytest.raises(SystemExit) as exit_:
        ship_main(["--help"])
    help_text = capsys.readouterr().out
    assert exit_.value.code == 0 and {"--records", "--deploy-rule", "--turn-cost"} <= set(help_text.split())
    assert ship_main([str(tmp_path / "no-run"), "--records", str(tmp_path / "records")]) == 2
    assert "training.ship: error:" in capsys.readouterr().err and not (tmp_path / "records").exists()


def test_training_on_a_rung_records_its_radius_and_runs_its_factors(tmp_path, monkeypatch):
    """--rung trains in the rung's world with its factors; the checkpoint
    records the footprint, so the policy knows its trained radius; shipped,
    it is found by ``--trained-world <rung>``, and shipping again is refused."""
    from mjcrowd.policies import shipped
    from mjcrowd.robots.scout_mini.constants import CIRCUMSCRIBED_RADIUS
    from training import ship as ship_module

    config = TrainConfig(out=str(tmp_path / "run"), rung="holonomic+footprint",
                         **{**TINY, "n_humans": 2, "rl_episodes": 6, "val_interval": 3})
    trainer = Trainer(config)
    assert trainer.env_kwargs["footprint"] is True and trainer.env_kwargs["world"] == "holonomic"
    trainer.run()
    payload = load_checkpoint(tmp_path / "run" / "best.pt")
    assert payload["env"]["footprint"] is True and payload["env"]["rung"] == "holonomic+footprint"
    policy = SacgnnPolicy(tmp_path / "run" / "best.pt")
    assert policy.trained_footprint and policy.trained_radius == pytest.approx(CIRCUMSCRIBED_RADIUS)
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    for module in (ship_module, shipped):
        monkeypatch.setattr(module, "CHECKPOINT_DIR", folder)
        monkeypatch.setattr(module, "MANIFEST", folder / "manifest.json")
    entry = ship_module.ship(tmp_path / "run", records=tmp_path / "records")
    assert (entry["file"], entry["world"]) == ("sh-sacgnn_h2_holonomic+footprint.pt", "holonomic+footprint")
    assert make_policy("sh-sacgnn", n_humans=2, trained_world="holonomic+footprint").trained_footprint
    with pytest.raises(ValueError, match="already shipped"):
        ship_module.ship(tmp_path / "run", records=tmp_path / "records")
    assert ship_module.ship(tmp_path / "run", records=tmp_path / "records", replace=True)["file"] == entry["file"]
    # A physical rung brings its factors into the training env.
    physical = Trainer(TrainConfig(out=str(tmp_path / "randomised"), rung="+randomised", **TINY))
    assert physical.env_kwargs["world"] == "mujoco" and physical.env_kwargs["perception"] is None
    assert physical.env_kwargs["randomisation"] is not None and physical.env_kwargs["actuation_delay"] > 0
    with pytest.raises(ValueError, match="contradicts rung"):
        TrainConfig(out=str(tmp_path / "x"), rung="real", world="unicycle")


def test_no_footprint_trains_a_rung_at_the_benchmark_radius(tmp_path):
    """--no-footprint keeps a rung's other factors but the 0.3 m radius, as
    evaluation runs that rung for a 0.3 m checkpoint; the run records it."""
    config = TrainConfig(out=str(tmp_path / "run"), rung="+delay", footprint=False, **TINY)
    kwargs = Trainer(config).env_kwargs
    assert kwargs["footprint"] is False and kwargs["world"] == "mujoco" and kwargs["actuation_delay"] > 0
    assert Trainer(dataclasses.replace(config, footprint=True)).env_kwargs["footprint"] is True
    with pytest.raises(ValueError, match="footprint off applies to a --rung"):
        TrainConfig(out=str(tmp_path / "x"), world="mujoco", footprint=False)


@pytest.mark.parametrize("rung", ["real", "unicycle+delay+perception"])
def test_training_on_a_perception_rung_keeps_the_masks(tmp_path, rung):
    """On the `real` rung (and on its delays and perception over the unicycle
    world) the humans come through LiDAR: slots of unseen humans are masked,
    and the replay buffer, its file and the SAC update carry the masks."""
    config = TrainConfig(out=str(tmp_path / "run"), rung=rung, **{**TINY, "n_humans": 8, "il_episodes": 2,
                                                                  "rl_episodes": 4, "val_interval": 4})
    assert config.env_rung == rungs.get_rung(rung)
    trainer = Trainer(config)
    trainer.run()
    replay = trainer.replay
    assert replay.masked and trainer.state["updates"] > 0
    masks = replay.mask[:replay.size]
    assert masks[:, 0].all() and not masks.all()  # the robot is always there; some humans were not seen
    resumed = Trainer(dataclasses.replace(config, resume=True))
    resumed.prepare()
    np.testing.assert_array_equal(resumed.replay.next_mask[:replay.size], replay.next_mask[:replay.size])
    with pytest.raises(ValueError, match="masked"):
        ReplayBuffer(replay.capacity, replay.agents.shape[1:]).load(tmp_path / "run" / "replay.npz")
    with pytest.raises(ValueError, match="mask"):
        replay.add(**{k: v for k, v in replay.sample(2, np.random.default_rng(0)).items() if "mask" not in k})


def test_keep_validated_keeps_every_validation_points_policy(tmp_path):
    config = _run(tmp_path, keep_validated=True)
    folder = tmp_path / "run" / "validated"
    validated = _rows(tmp_path / "run" / "validation.csv")
    files = sorted(folder.iterdir())
    assert [f.name for f in files] == [f"episode_{int(r['episodes']):05d}.pt" for r in validated]
    for path, row in zip(files, validated):
        payload = load_checkpoint(path)
        assert payload["validation"] == float(row["success"]) and payload["episodes"] == int(row["episodes"])
        assert not any(k.startswith("critic.") for k in payload["model"])
    # best.pt is one of them: the first with the best validation.
    best = load_checkpoint(tmp_path / "run" / "best.pt")
    same = load_checkpoint(folder / f"episode_{best['episodes']:05d}.pt")
    assert all(torch.equal(v, same["model"][k]) for k, v in best["model"].items())
    assert SacgnnPolicy(files[-1]).config.n_humans == config.n_humans
    assert "keep_validated" in RESUMABLE
