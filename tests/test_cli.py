import json

import pytest

from mjcrowd.cli import main
from mjcrowd.evaluation.evaluate import EvalSpec, case_seeds, evaluate


def parse_eval_args(argv):
    """``mjcrowd eval`` arguments, parsed and checked as the command does."""
    from mjcrowd.cli.commands import check_args
    from mjcrowd.cli.parser import build_parser

    args = build_parser().parse_args(["eval", *argv])
    check_args(args)
    return args


def eval_request(args):
    from mjcrowd.evaluation.request import request_from_values

    request = request_from_values(args)
    return request.spec, list(request.seeds)


def _read(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_eval_cli_writes_episodes_and_summary(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["eval", "--policy", "orca", "--humans", "5", "--cases", "6", "--split", "test",
                 "--world", "holonomic", "--out", str(out), "--quiet", "--workers", "2"])
    assert code == 0
    table = capsys.readouterr().out
    assert "success" in table and "orca" in table
    rows = _read(out / "episodes.jsonl")
    assert sorted(r["seed"] for r in rows) == list(range(1000, 1006))
    for row in rows:
        assert row["outcome"] in {"success", "collision", "timeout"}
        assert {"case", "seed", "nav_time", "human_starts"} <= set(row)
        assert len(row["human_starts"]) == 5
    first = next(r for r in rows if r["seed"] == 1000)
    assert first["human_starts"][0] == pytest.approx([-2.6626, -2.8380], abs=1e-4)
    summary = json.loads((out / "summary.json").read_text())
    n_success = sum(r["outcome"] == "success" for r in rows)
    assert summary["success_rate"] == pytest.approx(n_success / 6)


def test_seed_start_and_worker_count_do_not_change_results(tmp_path):
    spec = EvalSpec("orca", {"safety_space": 0.0}, {"n_humans": 5})
    seeds = case_seeds(None, 8, seed_start=5000)
    assert seeds == list(range(5000, 5008))
    one, _ = evaluate(spec, seeds, workers=1, progress=False)
    two, _ = evaluate(spec, seeds, workers=2, progress=False)
    assert one == two


def test_interrupted_eval_resumes(tmp_path):
    spec = EvalSpec("orca", {"safety_space": 0.0}, {"n_humans": 5})
    seeds = case_seeds("val", 6)
    _, full = evaluate(spec, seeds, out_dir=tmp_path, progress=False)
    path = tmp_path / "episodes.jsonl"
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:3]) + "\n" + lines[3][:20])  # torn last line
    _, resumed = evaluate(spec, seeds, out_dir=tmp_path, progress=False)
    assert resumed == full
    assert len(_read(path)) == 6


def _refused(argv, capsys) -> str:
    """main(argv) refuses with exit 2 and one `mjcrowd: error:` line; returns it."""
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's refusals
        code = exit_.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("mjcrowd: error: ") and "Traceback" not in err, err
    return err


def test_cli_rejects_bad_input(tmp_path, capsys):
    assert "unknown policy 'nope'" in _refused(["eval", "--policy", "nope", "--cases", "2", "--quiet"], capsys)
    err = _refused(["eval", "--policy", "orca", "--world", "flat", "--cases", "2"], capsys)
    assert "invalid choice: 'flat'" in err and "holonomic" in err
    assert "101 requested" in _refused(["eval", "--policy", "orca", "--split", "val", "--cases", "101"], capsys)
    assert "--workers: must be >= 1" in _refused(["eval", "--policy", "orca", "--workers", "0"], capsys)
    for policy in ("orca", "straight"):
        err = _refused(["eval", "--policy", policy, "--checkpoint", "x.pt", "--cases", "2"], capsys)
        assert "--checkpoint is for the trained policies" in err
    # video and plot refuse a case beyond the split before building anything.
    err = _refused(["video", "--policy", "orca", "--split", "val", "--case", "100", "--out", str(tmp_path / "v.mp4")],
                   capsys)
    assert "the val split has 100 cases (0-99), case 100 requested" in err
    assert "case 500 requested" in _refused(["plot", "--policy", "orca", "--case", "500", "--out", str(tmp_path)],
                                            capsys)
    assert not list(tmp_path.iterdir())


def _eval(out, *args):
    return ["eval", "--quiet", "--workers", "1", "--out", str(out), *args]


def test_eval_refuses_another_run_in_its_out_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(_eval(out, "--policy", "orca", "--cases", "3", "--world", "mujoco")) == 0
    first = (out / "episodes.jsonl").read_text()
    err = _refused(_eval(out, "--policy", "straight", "--cases", "2"), capsys)
    for difference in ("policy: 'orca' here, 'straight' asked", "env_kwargs.world: 'mujoco' here, 'holonomic' asked",
                       "seeds: episodes of 1000-1002 here, 1000-1001 asked", "--overwrite"):
        assert difference in err
    # Fewer cases of the same run would drop episodes: refused too.
    assert "seeds:" in _refused(_eval(out, "--policy", "orca", "--cases", "2", "--world", "mujoco"), capsys)
    assert (out / "episodes.jsonl").read_text() == first
    # The same run with more cases resumes: the episodes on file stay, one is added.
    assert main(_eval(out, "--policy", "orca", "--cases", "4", "--world", "mujoco")) == 0
    assert (out / "episodes.jsonl").read_text().startswith(first)
    assert len(_read(out / "episodes.jsonl")) == 4
    assert main(_eval(out, "--policy", "straight", "--cases", "2", "--overwrite")) == 0
    assert [r["seed"] for r in _read(out / "episodes.jsonl")] == [1000, 1001]
    assert json.loads((out / "spec.json").read_text())["policy"] == "straight"


def test_a_run_resumes_whatever_env_defaults_its_spec_spelled_out(tmp_path):
    # Env arguments compare as the EnvConfig they make: a spec.json that
    # leaves defaults out (the API, older versions) is the CLI's run.
    out = tmp_path / "run"
    evaluate(EvalSpec("straight", {}, {"n_humans": 5}), [1000, 1001], out_dir=out, progress=False)
    first = (out / "episodes.jsonl").read_text()
    assert main(_eval(out, "--policy", "straight", "--cases", "2")) == 0
    assert (out / "episodes.jsonl").read_text() == first


def test_gap_checks_both_worlds_before_playing(tmp_path, capsys):
    out = tmp_path / "gap"
    gap = ["gap", "--quiet", "--workers", "1", "--cases", "2", "--out", str(out)]
    assert main([*gap, "--policy", "orca"]) == 0
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    err = _refused([*gap, "--policy", "straight"], capsys)
    assert "gap/holonomic holds another run" in err and "gap/mujoco holds another run" in err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert main([*gap, "--policy", "orca"]) == 0  # the same run: resumes (nothing to play)
    assert main([*gap, "--policy", "straight", "--overwrite"]) == 0
    assert json.loads((out / "gap.json").read_text())["policy"] == "straight"


def test_an_out_that_cannot_be_written_is_refused(tmp_path, capsys):
    file = tmp_path / "file"
    file.write_text("not a directory")
    assert "is a file" in _refused(_eval(file, "--policy", "straight", "--cases", "2"), capsys)
    # Under a regular file nothing can be created, even by root.
    for command in ("eval", "gap"):
        argv = [command, "--policy", "straight", "--cases", "2", "--quiet", "--out", str(file / "sub")]
        assert "cannot write to output directory" in _refused(argv, capsys)
    assert "is a file" in _refused(["plot", "--policy", "straight", "--out", str(file)], capsys)
    assert file.read_text() == "not a directory"


def test_hostile_or_corrupt_checkpoint_is_refused_without_torch_advice(tmp_path, capsys):
    import os

    import torch

    from mjcrowd.policies.checkpoint import CheckpointError, load_checkpoint

    marker = tmp_path / "code-ran"

    class Hostile:
        def __reduce__(self):  # unpickling would call os.mkdir(marker)
            return os.mkdir, (str(marker),)

    hostile, corrupt, empty = tmp_path / "hostile.pt", tmp_path / "corrupt.pt", tmp_path / "empty.pt"
    torch.save({"format": "mjcrowd-sacgnn-v1", "model": Hostile()}, hostile)
    corrupt.write_bytes(b"not a checkpoint \x00\x01")
    empty.write_bytes(b"")
    for path, reason in ((hostile, "unsupported GLOBAL"), (corrupt, "Unsupported operand"), (empty, "EOFError")):
        with pytest.raises(CheckpointError) as refusal:
            load_checkpoint(path)
        message = str(refusal.value)
        assert reason in message and "weights_only" not in message, message
        assert refusal.value.__cause__ is None and refusal.value.__suppress_context__
    err = _refused(["eval", "--policy", "sh-sacgnn", "--checkpoint", str(hostile), "--cases", "2", "--quiet"], capsys)
    assert "unsupported GLOBAL" in err and "weights_only" not in err
    assert not marker.exists()


def test_env_flags_are_envconfig_fields_with_its_defaults():
    import dataclasses

    from mjcrowd.cli import build_parser
    from mjcrowd.evaluation.request import env_kwargs as _env_kwargs
    from mjcrowd.config import EnvConfig

    scalar = {f.name for f in dataclasses.fields(EnvConfig) if type(f.default) in (int, float, bool, str)}
    defaults = _env_kwargs(build_parser().parse_args(["eval", "--policy", "orca"]))
    # The default tracker is left out, so a run of it keeps the spec.json it had
    # before EnvConfig.tracker existed (tests/test_tracker_options.py).
    assert "tracker" not in defaults
    assert set(defaults) | {"tracker"} == scalar and {"n_humans", "world", "dt"} <= scalar
    assert EnvConfig(**defaults) == EnvConfig()
    # The spellings the Makefile and README use.
    args = build_parser().parse_args([
        "eval", "--policy", "orca", "--humans", "10", "--world", "mujoco", "--scenario", "square_crossing",
        "--robot-visible", "--reward", "crowdnav", "--time-limit", "12", "--history-len", "2",
        "--collision-check", "crowdnav", "--collision-source", "contact"])
    assert _env_kwargs(args) == {**defaults, "n_humans": 10, "world": "mujoco", "scenario": "square_crossing",
                                 "robot_visible": True, "reward": "crowdnav", "time_limit": 12.0, "history_len": 2,
                                 "collision_check": "crowdnav", "collision_source": "contact"}
    video = build_parser().parse_args(["video", "--policy", "orca", "--out", "v.mp4"])
    assert _env_kwargs(video)["world"] == "mujoco"  # video's own default


def test_every_flag_shows_its_default():
    import argparse

    from mjcrowd.cli import build_parser

    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    for name, command in commands.items():
        formatter = command._get_formatter()
        for action in command._actions:
            if action.option_strings and not action.required and action.default is not argparse.SUPPRESS:
                text = formatter._format_action(action)
                assert "(default" in text, f"mjcrowd {name} {action.option_strings[0]}: {text}"


def test_rule_flags_reach_the_policy_only_when_given(capsys):

    plain, _ = eval_request(parse_eval_args(["--policy", "sh-sacgnn", "--cases", "1"]))
    # Runs from before the flags keep their policy_kwargs, so their --out directories stay theirs.
    assert plain.policy_kwargs == {"n_humans": 5, "checkpoint": None, "numerics": "portable"}
    spec, _ = eval_request(parse_eval_args(["--policy", "sh-sacgnn", "--rule", "turn-aware", "--turn-cost", "0.2"]))
    assert (spec.policy_kwargs["rule"], spec.policy_kwargs["turn_cost"]) == ("turn-aware", 0.2)
    mean, _ = eval_request(parse_eval_args(["--policy", "sh-sacgnn", "--deterministic", "--rule", "mean"]))
    assert mean.policy_kwargs["deterministic"] is True and mean.policy_kwargs["rule"] == "mean"
    eval_ = ["eval", "--cases", "1", "--quiet"]
    assert "--deterministic is --rule mean; --rule selection" in _refused(
        [*eval_, "--policy", "sh-sacgnn", "--deterministic", "--rule", "selection"], capsys)
    for policy in ("sarl", "rgl"):
        assert f"--rule: {policy} takes no decision rule" in _refused([*eval_, "--policy", policy, "--rule", "mean"],
                                                                       capsys)
    assert "--rule is for sh-sacgnn, h-sacgnn, sacgnn, sh-sacgnn-kd, sh-sacgnn-obs; orca takes none" in _refused(
        [*eval_, "--policy", "orca", "--rule", "mean"], capsys)
    assert "--turn-cost is for --rule turn-aware, not --rule selection" in _refused(
        [*eval_, "--policy", "sh-sacgnn", "--rule", "selection", "--turn-cost", "1"], capsys)
    assert "the selection rule scores samples with the selection network" in _refused(
        [*eval_, "--policy", "sacgnn", "--rule", "selection"], capsys)
    assert "invalid choice: 'best'" in _refused([*eval_, "--policy", "sh-sacgnn", "--rule", "best"], capsys)


def test_eval_of_a_shipped_checkpoint_runs_on_its_deploy_rung_unless_told(monkeypatch, capsys):
    from mjcrowd.evaluation import evaluate as evaluate_module
    from mjcrowd.policies.shipped import CHECKPOINT_DIR

    def where(*argv):
        spec, _ = eval_request(parse_eval_args(["--policy", "sh-sacgnn", *argv]))
        return spec.env_kwargs["world"], spec.env_kwargs["footprint"]

    # Fine-tuned in bare MuJoCo at 0.3 m: the mujoco rung at the policy's own radius.
    assert where("--trained-world", "mujoco") == ("mujoco", False)
    assert where("--trained-world", "holonomic+footprint") == ("holonomic", True)
    assert where() == ("holonomic", False)
    for told in (["--world", "holonomic"], ["--rung", "holonomic"], ["--no-footprint"], ["--observation-delay", "0"]):
        assert where("--trained-world", "mujoco", *told)[0] == "holonomic", told
    # Issue 23 item 6: --trained-world names a shipped file; with --checkpoint it would only mislabel the run.
    with pytest.raises(ValueError, match="--trained-world picks a shipped checkpoint"):
        where("--trained-world", "mujoco", "--checkpoint", str(CHECKPOINT_DIR / "sh-sacgnn_h5_mujoco.pt"))

    played = []
    monkeypatch.setattr(evaluate_module, "evaluate",
                        lambda spec, seeds, **_: played.append(spec) or ([], {"success_rate": 1.0}))
    monkeypatch.setattr("mjcrowd.evaluation.report.format_table", lambda rows: rows[0][0])
    assert main(["eval", "--policy", "sh-sacgnn", "--trained-world", "mujoco", "--cases", "1", "--quiet"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == ("sh-sacgnn trained on mujoco: evaluating on its deploy rung mujoco "
                      "(training/checkpoints/manifest.json; --world or --rung chooses another)")
    assert "rung mujoco" in out[1] and played[0].env_kwargs["world"] == "mujoco"
    assert main(["eval", "--policy", "sh-sacgnn", "--cases", "1", "--quiet"]) == 0
    assert "deploy rung" not in capsys.readouterr().out
