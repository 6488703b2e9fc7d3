"""The Makefile's fine-tuning recipes train what their shipped run records say."""

from __future__ import annotations

import dataclasses
import json
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest

from training.sac.config import parse_args

REPO = Path(__file__).resolve().parents[1]
# What a recipe may leave to the machine or the log, not to the learning.
NOT_THE_RECIPE = {"out", "resume", "log_interval", "device"}


def _recipe(target: str, *variables: str):
    """The TrainConfig that ``make TARGET VARIABLES`` would train."""
    dry = subprocess.run(["make", "-n", "--no-print-directory", "-C", str(REPO), target, *variables],
                         capture_output=True, text=True, check=True).stdout
    commands = dry.replace("\\\n", " ").splitlines()
    (train,) = [line for line in commands if "-m training.train" in line]
    return parse_args(shlex.split(train.split("-m training.train", 1)[1]))


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
@pytest.mark.parametrize("target, variables, record, planned", [
    ("finetune-footprint", ("VARIANT=sacgnn", "HUMANS=5"), "sacgnn_h5_holonomic+footprint", None),
    ("finetune-footprint", ("VARIANT=sacgnn", "HUMANS=10"), "sacgnn_h10_holonomic+footprint", None),
    # Run M planned 3,000 episodes and was stopped at 2,000, the recipe's budget.
    ("finetune-footprint", ("VARIANT=sh-sacgnn", "HUMANS=10"), "sh-sacgnn_h10_holonomic+footprint", 3000),
    ("finetune-mujoco-h10", (), "sh-sacgnn_h10_mujoco", None),
    ("train-unicycle-h10", (), "sh-sacgnn_h10_unicycle", None),
    ("train-unicycle-h5", (), "sh-sacgnn_h5_unicycle", None),
    # finetune-real-h5's record predates --values-only, which it wrote as an endless critic warm-up.
])
def test_a_make_recipe_is_its_shipped_runs_config(target, variables, record, planned):
    recorded = json.loads((REPO / "docs" / "runs" / record / "config.json").read_text())
    # JSON writes the config's tuples (e.g. scenarios) as lists.
    recorded = {name: tuple(value) if isinstance(value, list) else value for name, value in recorded.items()}
    recipe = dataclasses.asdict(_recipe(target, *variables))
    if planned is not None:
        recipe["rl_episodes"] = planned
    differ = {name: (value, recorded.get(name)) for name, value in recipe.items()
              if name not in NOT_THE_RECIPE and recorded.get(name, value) != value}
    assert differ == {}, f"make {target} {' '.join(variables)} differs from docs/runs/{record}: {differ}"
