"""Issue 23's probes that once passed silently or with a traceback: each is
now refused in one line (or, for Ctrl-C, stopped in one line), and nothing
on disk is lost or mislabelled."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mjcrowd.cli import main
from mjcrowd.resources import CHECKPOINT_DIR


def _refused(capsys, argv: list[str], message: str) -> str:
    assert main(argv) == 2, argv
    err = capsys.readouterr().err
    assert err.startswith("mjcrowd: error:") and err.count("\n") == 1, err
    assert message in err, err
    return err


@pytest.mark.parametrize("argv, message", [
    # Item 9: flags that did nothing for the chosen policy.
    (["--policy", "orca", "--trained-world", "mujoco"], "--trained-world is for the trained built-in policies"),
    (["--policy", "orca", "--numerics", "fast"], "--numerics is for the trained built-in policies"),
    (["--policy", "straight", "--safety-space", "0.5"], "--safety-space is ORCA's"),
    (["--policy", "straight", "--deterministic"], "--deterministic is for the trained built-in policies"),
    # Item 6: the file is used, so a trained world would only mislabel the run.
    (["--policy", "sh-sacgnn", "--trained-world", "mujoco", "--checkpoint",
      str(CHECKPOINT_DIR / "sh-sacgnn_h5.pt")], "--trained-world picks a shipped checkpoint"),
    # Item 11.
    (["--policy", "sacgnn", "--checkpoint", str(CHECKPOINT_DIR)], "is a directory"),
    (["--policy", "orca", "--seed-start", str(2 ** 32)], "--seed-start 4294967296"),
])
def test_a_flag_that_does_not_apply_is_refused(capsys, argv, message):
    for command in ("eval", "gap"):
        _refused(capsys, [command, *argv, "--cases", "1", "--quiet"], message)


def test_a_corrupt_checkpoint_gets_a_reason_a_person_can_read(tmp_path, capsys):
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes((CHECKPOINT_DIR / "sacgnn_h5.pt").read_bytes()[:1000])
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00" * 10)
    for path in (truncated, garbage):
        err = _refused(capsys, ["eval", "--policy", "sacgnn", "--checkpoint", str(path), "--cases", "1", "--quiet"],
                       "is corrupt or not an mjcrowd checkpoint")
        reason = err.rsplit("loaded): ", 1)[1]
        assert reason.startswith("not a torch checkpoint file, or one cut short"), reason


def test_a_ladder_out_holding_another_ladder_is_refused(tmp_path, capsys):
    """Item 4: `--factors delay --out L` then `--factors randomised --out L`
    (or the full ladder) replaced ladder.json, .txt and .png silently."""
    out = str(tmp_path / "L1")
    base = ["ladder", "--policy", "straight", "--cases", "1", "--workers", "1", "--quiet", "--out", out]
    assert main([*base, "--factors", "delay"]) == 0
    before = (tmp_path / "L1" / "ladder.json").read_text()
    capsys.readouterr()
    _refused(capsys, [*base, "--factors", "randomised"], "holds another run, another ladder (rungs: ")
    assert (tmp_path / "L1" / "ladder.json").read_text() == before
    assert main([*base, "--factors", "delay"]) == 0  # the same ladder resumes
    (tmp_path / "L1" / "ladder.json").write_text("{")  # a ladder.json it cannot read is not replaced either
    _refused(capsys, [*base, "--factors", "delay"], "not a ladder this version can read")
    assert main([*base, "--factors", "randomised", "--overwrite"]) == 0
    assert json.loads((tmp_path / "L1" / "ladder.json").read_text())["rungs"][1]["name"] == "mujoco+randomised"


def _interrupt(argv: list[str], wait_for: Path, tmp_path: Path) -> subprocess.CompletedProcess:
    """Run the CLI in its own process group and press Ctrl-C once ``wait_for`` has a line."""
    process = subprocess.Popen([sys.executable, "-m", "mjcrowd.cli", *argv], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if wait_for.exists() and wait_for.read_text().count("\n") >= 1:
            break
        time.sleep(0.2)
    os.killpg(process.pid, signal.SIGINT)  # a terminal's Ctrl-C reaches the whole group
    out, err = process.communicate(timeout=120)
    return subprocess.CompletedProcess(argv, process.returncode, out, err)


@pytest.mark.parametrize("command", ["eval", "ladder"])
def test_ctrl_c_prints_one_line_and_the_rerun_resumes(tmp_path, command):
    """Item 10: a 32-line KeyboardInterrupt traceback, rc 130; now one line."""
    out = tmp_path / "run"
    argv = [command, "--policy", "orca", "--cases", "60", "--workers", "2", "--quiet", "--out", str(out)]
    if command == "eval":
        argv += ["--world", "mujoco"]
        episodes = out / "episodes.jsonl"
    else:
        argv += ["--factors", "delay"]
        episodes = out / "bare-mujoco" / "episodes.jsonl"
    done = _interrupt(argv, episodes, tmp_path)
    assert done.returncode == 130, done.stderr[-2000:]
    assert "Traceback" not in done.stderr, done.stderr[-2000:]
    assert done.stderr.strip().splitlines()[-1] == "mjcrowd: interrupted; rerun the same command to resume"
    kept = episodes.read_text().splitlines()
    assert kept and all(json.loads(line)["seed"] >= 1000 for line in kept)
