"""A training run directory holds one run (issue 23, items 1, 2, 8 and 11):
each test replays the issue's command, at a tiny budget."""

import errno
import json
import shutil
from pathlib import Path

import pytest

from mjcrowd.evaluation import run_dir as eval_run_dir
from mjcrowd.policies import shipped
from training import ship as ship_module
from training.train import main as train_main
from training.value_train import main as value_main

pytestmark = pytest.mark.usefixtures("one_torch_thread")

# The S, smaller still: two humans, one validation case.
S = ["--n-humans", "2", "--il-episodes", "2", "--il-epochs", "1", "--rl-episodes", "2", "--n-envs", "1",
     "--threads", "1", "--val-cases", "1", "--val-interval", "2", "--log-interval", "2", "--batch-size", "16"]
VALUE_S = [*S, "--batches-per-episode", "1", "--memory-size", "500"]
TRAINERS = {"sac": (train_main, S), "value": (value_main, VALUE_S)}


def _snapshot(run: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}


@pytest.fixture(scope="module", params=list(TRAINERS))
def finished(request, tmp_path_factory):
    """One finished holonomic run (seed 0) of each trainer; tests work on copies."""
    main, flags = TRAINERS[request.param]
    out = tmp_path_factory.mktemp(request.param) / "run"
    assert main([*flags, "--out", str(out)]) == 0
    return main, flags, out


@pytest.fixture
def run(finished, tmp_path):
    main, flags, out = finished
    return main, flags, Path(shutil.copytree(out, tmp_path / "run"))


def test_a_fresh_start_never_replaces_a_runs_best_checkpoint(run, capsys):
    """Item 1: the user deleted latest.pt and replay.npz to save space; best.pt, config.json and the logs remain."""
    main, flags, out = run
    (out / "latest.pt").unlink()
    (out / "replay.npz").unlink(missing_ok=True)
    before = _snapshot(out)
    capsys.readouterr()
    assert main([*flags, "--seed", "3", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("training: error:") and "already holds a run" in err and "best.pt" in err
    assert "--overwrite" in err and "Traceback" not in err
    assert _snapshot(out) == before
    # --overwrite replaces it, with nothing of the old run left.
    assert main([*flags, "--seed", "3", "--out", str(out), "--overwrite"]) == 0
    assert json.loads((out / "config.json").read_text())["seed"] == 3
    assert (out / "latest.pt").exists() and (out / "best.pt").read_bytes() != before["best.pt"]


def test_a_start_into_a_directory_with_only_logs_is_refused(run):
    main, flags, out = run
    for name in ("latest.pt", "best.pt", "replay.npz", "config.json"):
        (out / name).unlink(missing_ok=True)
    with pytest.raises(eval_run_dir.RunDirError, match=r"train\.csv, validation\.csv"):
        from training.common.run_dir import claim
        claim(out, resume=False, overwrite=False)
    assert main([*flags, "--out", str(out)]) == 2


@pytest.mark.parametrize("change, flag", [(["--world", "mujoco"], "--world"), (["--seed", "7"], "--seed"),
                                          (["--il-epochs", "3"], "--il-epochs")])
def test_resume_refuses_another_config_naming_the_field(run, change, flag, capsys):
    """Item 2: ``--resume --world mujoco`` on a holonomic run, and ``--resume --seed 7``."""
    main, flags, out = run
    before = _snapshot(out)
    capsys.readouterr()
    assert main([*flags, "--out", str(out), "--resume", *change]) == 2
    err = capsys.readouterr().err
    assert err.startswith("training: error:") and f"{flag} " in err and "--rl-episodes" in err
    assert _snapshot(out) == before  # config.json still says what the run is


def test_resume_may_extend_the_budget(run):
    main, flags, out = run
    assert main([*flags, "--out", str(out), "--resume", "--rl-episodes", "4", "--threads", "1"]) == 0
    config = json.loads((out / "config.json").read_text())
    assert config["rl_episodes"] == 4 and config["seed"] == 0


def test_resume_and_overwrite_together_are_refused(run, capsys):
    main, flags, out = run
    assert main([*flags, "--out", str(out), "--resume", "--overwrite"]) == 2
    assert "pass one of them" in capsys.readouterr().err


@pytest.mark.parametrize("trainer", list(TRAINERS))
def test_out_on_a_file_or_an_unwritable_directory_is_one_error_line(trainer, tmp_path, capsys, monkeypatch):
    """Item 8: ``training.train --out FILE``, and a read-only filesystem."""
    main, flags = TRAINERS[trainer]
    file = tmp_path / "a_file"
    file.write_text("mine")
    for out, says in ((file, "is a file"), (file / "run", "cannot write")):
        assert main([*flags, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("training: error:") and says in err and "Traceback" not in err, err
        assert len(err.strip().splitlines()) == 1
    assert file.read_text() == "mine"

    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(eval_run_dir.tempfile, "TemporaryFile", read_only)
    assert main([*flags, "--out", str(tmp_path / "ro")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("training: error:") and "Read-only file system" in err and "Traceback" not in err


def test_a_missing_init_from_fails_before_anything_is_written(tmp_path, capsys):
    """Item 11: ``--init-from`` naming a missing file left config.json and tb/ in --out."""
    out = tmp_path / "run"
    assert train_main([*S, "--out", str(out), "--init-from", str(tmp_path / "missing.pt"), "--critic-warmup",
                       "10"]) == 2
    assert "missing.pt does not exist" in capsys.readouterr().err
    assert not out.exists()


@pytest.fixture
def checkpoint_folder(tmp_path, monkeypatch):
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    for module in (ship_module, shipped):
        monkeypatch.setattr(module, "CHECKPOINT_DIR", folder)
        monkeypatch.setattr(module, "MANIFEST", folder / "manifest.json")
    return folder


@pytest.mark.parametrize("field, value, says", [("world", "mujoco", "world/rung 'holonomic'"),
                                                ("variant", "sacgnn", "variant"), ("n_humans", 5, "n_humans")])
def test_ship_refuses_a_checkpoint_its_config_does_not_describe(run, checkpoint_folder, tmp_path, field, value,
                                                                 says):
    """Item 2's end: a holonomic best.pt under a config.json that says mujoco shipped as ``…_mujoco.pt``."""
    main, _, out = run
    config = json.loads((out / "config.json").read_text())
    if field == "variant" and main is value_main:
        value = "rgl"
    (out / "config.json").write_text(json.dumps({**config, field: value}))
    with pytest.raises(ValueError, match=rf"not the run its config\.json describes.*{says}"):
        ship_module.ship(out, records=tmp_path / "records")
    assert list(checkpoint_folder.iterdir()) == [] and not (tmp_path / "records").exists()
    (out / "config.json").write_text(json.dumps(config))
    assert ship_module.ship(out, records=tmp_path / "records")["deploy_rung"] == "holonomic"


def test_a_sweep_restarts_a_start_that_died_before_its_first_checkpoint(tmp_path):
    """The sweep checks each run's config itself, so a run directory with only the config and logs of
    the same config starts again (``--overwrite``); one with a best.pt but no latest.pt is refused."""
    import dataclasses

    from training.sweep import _check_run_dir, make_train_sweep

    (run,) = make_train_sweep({"train": {"n_humans": 2, "rl_episodes": 2}, "grid": {"seed": [0]}}, tmp_path).runs
    out = Path(run.config.out)
    out.mkdir(parents=True)
    assert _check_run_dir(run) == "start"
    (out / "config.json").write_text(json.dumps(dataclasses.asdict(run.config)))
    (out / "train.csv").write_text("episodes\n0\n")
    assert _check_run_dir(run) == "restart"
    (out / "best.pt").write_bytes(b"a run's best checkpoint")
    with pytest.raises(ValueError, match="best.pt but no latest.pt"):
        _check_run_dir(run)
