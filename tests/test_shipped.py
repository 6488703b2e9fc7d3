"""Every shipped checkpoint loads, matches its manifest entry, and plays in both worlds."""

import hashlib
from pathlib import Path

import numpy as np
import pytest

from mjcrowd.env import CrowdNavEnv
from mjcrowd.policies import make_policy
from mjcrowd.policies.shipped import CHECKPOINT_DIR, manifest, shipped_checkpoint
from mjcrowd.evaluation.rollout import run_episode

ENTRIES = manifest()
REPO = Path(__file__).resolve().parents[1]  # run records live in the checkout, not the wheel
REQUIRED = {"file", "variant", "humans", "world", "validation_success", "rl_episodes_trained", "sha256", "record"}


def test_manifest_lists_files_that_exist():
    assert ENTRIES, "no shipped checkpoints listed in training/checkpoints/manifest.json"
    for entry in ENTRIES:
        assert REQUIRED <= set(entry), entry
        path = CHECKPOINT_DIR / entry["file"]
        assert path.stat().st_size < 3_000_000  # weights only, small
        assert hashlib.sha256(path.read_bytes()).hexdigest() == entry["sha256"]
        assert shipped_checkpoint(entry["variant"], entry["humans"], entry["world"]) == path
        # The run behind it is on record: its config and validation curve.
        record = REPO / entry["record"]
        assert (record / "config.json").exists() and (record / "validation.csv").exists()


@pytest.fixture(scope="module", params=ENTRIES, ids=[e["file"] for e in ENTRIES])
def shipped(request):
    entry = request.param
    return entry, make_policy(entry["variant"], n_humans=entry["humans"], trained_world=entry["world"])


def test_shipped_checkpoint_navigates_in_the_holonomic_world(shipped):
    entry, policy = shipped
    assert policy.config.variant == entry["variant"] and policy.config.n_humans == entry["humans"]
    env = CrowdNavEnv(n_humans=entry["humans"])
    # Every shipped policy scored >= 0.87 on the 100 validation cases; an
    # untrained or mis-loaded network reaches the goal in none of these.
    outcomes = [run_episode(env, policy, seed).outcome for seed in range(6)]
    assert outcomes.count("success") >= 5, outcomes


def test_shipped_checkpoint_reaches_the_goal_in_the_mujoco_world(shipped):
    entry, policy = shipped
    env = CrowdNavEnv(n_humans=entry["humans"], world="mujoco")
    records = [run_episode(env, policy, seed) for seed in range(3)]
    env.close()
    # The physical world costs some successes (the gap table), not all.
    assert sum(r.outcome == "success" for r in records) >= 1, [r.outcome for r in records]
    # A policy that never moves would not succeed; an early collision (a human
    # walking into a robot that waits, as SARL's does at 10 humans) is allowed.
    assert all(r.path_length > 2.0 for r in records if r.outcome != "collision")


def test_unknown_crowd_size_names_the_alternatives():
    with pytest.raises(ValueError, match="no shipped sh-sacgnn checkpoint for 7 humans"):
        make_policy("sh-sacgnn", n_humans=7)
