"""A user's own policy through every command, with no change to mjcrowd.

``examples/custom_policy`` is installed (as pip installs it: a wheel with its
entry points) into a temporary directory put on the path. ``keep-right`` is
then a name from its entry point, and ``GoStraight`` an import path.
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjcrowd.cli import main
from mjcrowd.evaluation.run_dir import read_episodes
from mjcrowd.policies import POLICY_REGISTRY, make_policy, policy_source
from mjcrowd.resources import CHECKPOINT_DIR

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "examples" / "custom_policy"
ENTRY_POINT = "keep-right"
IMPORT_PATH = "mjcrowd_example_policies.go_straight:GoStraight"


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """The example package, built and installed into a target directory."""
    source = tmp_path_factory.mktemp("src") / "custom_policy"
    shutil.copytree(EXAMPLE, source)  # the build writes build/ and egg-info next to the sources
    target = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                    "--target", str(target), str(source)], check=True, capture_output=True, timeout=300)
    return target


@pytest.fixture
def on_path(installed, monkeypatch) -> Path:
    monkeypatch.syspath_prepend(str(installed))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(installed), os.environ.get("PYTHONPATH")])))
    return installed


def test_the_three_ways_a_name_resolves(on_path):
    assert POLICY_REGISTRY.source("orca") == "builtin"
    assert POLICY_REGISTRY.source(ENTRY_POINT) == "entry-point"
    assert ENTRY_POINT in POLICY_REGISTRY.names()
    assert POLICY_REGISTRY.source(IMPORT_PATH) == "import"
    assert make_policy(ENTRY_POINT).name == "keep-right"
    assert make_policy(IMPORT_PATH, speed=0.5).speed == 0.5
    source = policy_source(ENTRY_POINT)
    assert source["import"] == "mjcrowd_example_policies.keep_right:KeepRight"
    assert source["distribution"] == "mjcrowd-example-policies" and source["version"] == "0.1.0"
    with pytest.raises(ValueError, match="unknown policy 'no-such'.*package.module:attr"):
        make_policy("no-such")
    with pytest.raises(ValueError, match="cannot be built with"):
        make_policy(IMPORT_PATH, no_such_argument=1)
    with pytest.raises(ValueError, match="has no attribute"):
        make_policy("mjcrowd_example_policies.go_straight:Nothing")


def test_eval_gap_ladder_and_report_take_a_user_policy(on_path, tmp_path, capsys):
    out = tmp_path / "runs"
    assert main(["eval", "--policy", ENTRY_POINT, "--cases", "3", "--workers", "2", "--quiet",
                 "--out", str(out / "eval")]) == 0
    spec = json.loads((out / "eval" / "spec.json").read_text())
    assert spec["policy"] == ENTRY_POINT
    assert spec["identity"]["policy"]["distribution"] == "mjcrowd-example-policies"
    assert len(read_episodes(out / "eval" / "episodes.jsonl")) == 3

    assert main(["gap", "--policy", IMPORT_PATH, "--policy-arg", "speed=0.8", "--cases", "3", "--workers", "1",
                 "--quiet", "--out", str(out / "gap")]) == 0
    gap = json.loads((out / "gap" / "holonomic" / "spec.json").read_text())
    assert gap["policy_kwargs"] == {"speed": 0.8}
    # The same request through --policy-kwargs is the same run: it resumes.
    assert main(["gap", "--policy", IMPORT_PATH, "--policy-kwargs", '{"speed": 0.8}', "--cases", "3",
                 "--workers", "1", "--quiet", "--out", str(out / "gap")]) == 0

    assert main(["ladder", "--policy", ENTRY_POINT, "--factors", "delay", "--cases", "3", "--workers", "1",
                 "--quiet", "--out", str(out / "ladder")]) == 0
    ladder = json.loads((out / "ladder" / "ladder.json").read_text())
    assert [row["name"] for row in ladder["rungs"]] == ["bare-mujoco", "mujoco+delay"]
    assert ladder["footprint"]["uses_true_radius"]  # it declares no trained radius
    capsys.readouterr()

    assert main(["report", "--dir", str(out)]) == 0
    report = (out / "report.md").read_text()
    assert IMPORT_PATH in report and ENTRY_POINT in report


def test_bad_policy_arguments_are_refused_in_one_line(on_path, capsys):
    cases = [
        (["--policy", IMPORT_PATH, "--policy-kwargs", "{speed: 1}"], "--policy-kwargs is not JSON"),
        (["--policy", IMPORT_PATH, "--policy-kwargs", "[1]"], "must be a JSON object"),
        (["--policy", IMPORT_PATH, "--policy-arg", "speed"], "--policy-arg takes k=v"),
        (["--policy", IMPORT_PATH, "--policy-arg", "speed=3"], "speed is a fraction"),
        (["--policy", IMPORT_PATH, "--checkpoint", "x.pt"], "take a checkpoint argument"),
        (["--policy", ENTRY_POINT, "--safety-space", "0.2"], "--safety-space is ORCA's"),
        (["--policy", ENTRY_POINT, "--rule", "mean"], "--rule is for"),
    ]
    for argv, message in cases:
        assert main(["eval", *argv, "--cases", "1", "--quiet"]) == 2, argv
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, (argv, err)


def test_a_two_cell_sweep_of_user_policies_on_local_ray(on_path, tmp_path):
    spec = tmp_path / "user.toml"
    spec.write_text('chunk = 2\n[eval]\ncases = 3\nhumans = 5\n'
                    f'[grid]\npolicy = ["{ENTRY_POINT}", "{IMPORT_PATH}"]\n')
    done = subprocess.run([sys.executable, "-m", "mjcrowd.cli", "sweep", str(spec), "--cpus", "2", "--quiet",
                           "--out", str(tmp_path / "sweep")], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    cells = sorted(p.name for p in (tmp_path / "sweep").iterdir() if (p / "summary.json").exists())
    # Cell names are slugs of the import path (a ':' cannot name a directory).
    assert cells == ["keep-right", "mjcrowd_example_policies.go_straight-GoStraight"], cells
    for cell in cells:
        assert len(read_episodes(tmp_path / "sweep" / cell / "episodes.jsonl")) == 3


def test_video_renders_a_user_policy(on_path, tmp_path):
    from mjcrowd.viz import gl

    try:
        gl.check_rendering()
    except RuntimeError as error:
        pytest.skip(f"no off-screen GL backend works on this machine: {error}")
    video = tmp_path / "keep-right.mp4"
    done = subprocess.run([sys.executable, "-m", "mjcrowd.cli", "video", "--policy", ENTRY_POINT, "--fps", "4",
                           "--width", "160", "--height", "120", "--out", str(video)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert video.stat().st_size > 0


def test_a_checkpoint_replaced_under_an_existing_out_is_refused(tmp_path, capsys):
    """Run identity: the file's sha256 is in spec.json, so a checkpoint replaced
    under the same name (as sh-sacgnn_h10_mujoco.pt was, J then O) is another run."""
    checkpoint = tmp_path / "sacgnn.pt"
    shutil.copy(CHECKPOINT_DIR / "sacgnn_h5.pt", checkpoint)
    argv = ["eval", "--policy", "sacgnn", "--checkpoint", str(checkpoint), "--cases", "1", "--workers", "1",
            "--quiet", "--out", str(tmp_path / "run")]
    assert main(argv) == 0
    spec = json.loads((tmp_path / "run" / "spec.json").read_text())
    from mjcrowd.identity import file_sha256

    assert spec["identity"]["checkpoint_sha256"] == file_sha256(CHECKPOINT_DIR / "sacgnn_h5.pt")
    assert main(argv) == 0  # the same file: resumes
    shutil.copy(CHECKPOINT_DIR / "sacgnn_h5_holonomic+footprint.pt", checkpoint)
    capsys.readouterr()
    assert main(argv) == 2
    assert "identity.checkpoint_sha256" in capsys.readouterr().err


ENSEMBLE = "mjcrowd_example_policies.selection_ensemble:SelectionEnsemble"


def test_a_one_member_ensemble_plays_the_built_in_selection_rule(monkeypatch):
    """The example ensemble, from mjcrowd's public pieces: with one member it
    decides as ``sh-sacgnn`` with the selection rule; with two it plays a
    whole episode; bad arguments are refused by name."""
    from mjcrowd.env import CrowdNavEnv

    monkeypatch.syspath_prepend(str(EXAMPLE))
    h5, h5_unicycle = (str(CHECKPOINT_DIR / name) for name in ("sh-sacgnn_h5.pt", "sh-sacgnn_h5_unicycle.pt"))
    env = CrowdNavEnv(n_humans=5)
    single = make_policy(ENSEMBLE, checkpoints=[h5])
    built_in = make_policy("sh-sacgnn", checkpoint=h5, rule="selection")
    obs, _ = env.reset(seed=1000)
    single.reset(np.random.default_rng(3))
    built_in.reset(np.random.default_rng(3))
    for _ in range(10):
        action = single.act(obs)
        np.testing.assert_array_equal(action, built_in.act(obs))
        obs, *_ = env.step(action)
    pair = make_policy(ENSEMBLE, checkpoints=[h5, h5_unicycle], combine="min")
    obs, _ = env.reset(seed=1001)
    pair.reset(np.random.default_rng(4))
    for steps in range(1, 200):
        obs, _, terminated, truncated, info = env.step(pair.act(obs))
        if terminated or truncated:
            break
    assert info["event"] != "running" and steps > 5
    with pytest.raises(ValueError, match="combine"):
        make_policy(ENSEMBLE, checkpoints=[h5], combine="max")
    with pytest.raises(ValueError, match="SH-SACGNN"):
        make_policy(ENSEMBLE, checkpoints=[h5, str(CHECKPOINT_DIR / "sacgnn_h5.pt")])
