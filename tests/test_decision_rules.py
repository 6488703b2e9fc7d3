"""Decision rules of the SACGNN family (selection, mean, turn-aware) and the
manifest's deploy defaults, on tiny untrained checkpoints and the real manifest."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import torch

from mjcrowd.env import CrowdNavEnv
from mjcrowd.policies import SACGNN_FAMILY, make_policy, shipped
from mjcrowd.policies.checkpoint import FORMAT, network_config_to_dict, save_checkpoint
from mjcrowd.policies.decision_rules import (
    DECISION_RULES,
    DEFAULT_TURN_COST,
    MIN_HEADING_SPEED,
    DecisionRule,
    robot_velocity,
    turn_angles,
    turn_aware_scores,
)
from mjcrowd.policies.networks import NetworkConfig, SacgnnModel
from mjcrowd.policies.sacgnn import SacgnnPolicy
from training import ship as ship_module

# Small enough to build in milliseconds, the real shapes otherwise.
TINY_NETWORK = dict(n_humans=5, subgraph_hidden=8, attention_dim=16, actor_hidden=(16,), critic_hidden=(16,),
                    selection_hidden=(16,))


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def write_checkpoint(path, variant: str = "sh-sacgnn"):
    torch.manual_seed(0)
    model = SacgnnModel(NetworkConfig(variant=variant, **TINY_NETWORK))
    save_checkpoint(path, {"network": network_config_to_dict(model.config), "env": {"n_humans": 5},
                           "model": model.state_dict()})
    return path


@pytest.fixture(scope="module")
def checkpoints(tmp_path_factory):
    folder = tmp_path_factory.mktemp("checkpoints")
    return {variant: write_checkpoint(folder / f"{variant}.pt", variant) for variant in SACGNN_FAMILY}


def _observations(action=(0.0, 0.2), steps: int = 8) -> list[dict]:
    """A still start, then a robot moving by ``action`` per step (0.8 m/s along +y)."""
    env = CrowdNavEnv(n_humans=5)
    obs, _ = env.reset(seed=1000)
    observations = [obs]
    for _ in range(steps):
        obs, *_ = env.step(np.array(action))
        observations.append(obs)
    return observations


def _actions(policy, observations) -> np.ndarray:
    out = []
    for i, obs in enumerate(observations):
        policy.reset(np.random.default_rng(i))
        out.append(policy.act(obs))
    return np.array(out)


# -- the rules ----------------------------------------------------------------------


@pytest.mark.parametrize("numerics", ["portable", "fast"])
def test_turn_aware_with_no_turn_cost_is_selection_bit_for_bit(checkpoints, numerics):
    observations = _observations()
    selection = SacgnnPolicy(checkpoints["sh-sacgnn"], rule="selection", numerics=numerics)
    turn_aware = SacgnnPolicy(checkpoints["sh-sacgnn"], rule="turn-aware", turn_cost=0.0, numerics=numerics)
    assert np.array_equal(_actions(selection, observations), _actions(turn_aware, observations))
    assert np.array_equal(turn_aware.last_decision["turn_aware_scores"], turn_aware.last_decision["scores"])
    # The default policy of an SH-SACGNN checkpoint is selection.
    assert np.array_equal(_actions(SacgnnPolicy(checkpoints["sh-sacgnn"], numerics=numerics), observations),
                          _actions(selection, observations))


def test_a_huge_turn_cost_picks_the_sample_closest_to_the_velocity(checkpoints):
    policy = SacgnnPolicy(checkpoints["sh-sacgnn"], rule="turn-aware", turn_cost=1e6)
    moving = _observations()[1:]
    picked_other_than_selection = 0
    for i, obs in enumerate(moving):
        velocity = robot_velocity(obs)
        assert np.hypot(*velocity) > MIN_HEADING_SPEED and velocity[1] > 0
        policy.reset(np.random.default_rng(i))
        action = policy.act(obs)
        samples, scores = policy.last_decision["samples"], policy.last_decision["scores"]
        cosines = samples @ velocity / (np.linalg.norm(samples, axis=1) * np.linalg.norm(velocity))
        closest = int(np.argmax(cosines))
        np.testing.assert_allclose(action, samples[closest], atol=1e-4)  # the 0.1 mm grid
        np.testing.assert_allclose(turn_angles(samples, velocity), np.arccos(np.clip(cosines, -1, 1)), atol=1e-7)
        picked_other_than_selection += closest != int(np.argmax(scores))
    assert picked_other_than_selection > 0  # the rule changed some decision


def test_a_still_robot_has_no_heading_and_no_penalty(checkpoints):
    still = _observations()[0]
    assert np.array_equal(robot_velocity(still), [0.0, 0.0])
    selection = SacgnnPolicy(checkpoints["sh-sacgnn"], rule="selection")
    turn_aware = SacgnnPolicy(checkpoints["sh-sacgnn"], rule="turn-aware", turn_cost=1e6)
    assert np.array_equal(_actions(selection, [still]), _actions(turn_aware, [still]))
    samples = np.array([[0.1, 0.0], [-0.1, 0.0], [0.0, 0.2]])
    slow = np.array([0.0, MIN_HEADING_SPEED * 0.99])
    assert np.array_equal(turn_aware_scores(samples, np.ones(3), slow, 1e6), np.ones(3))
    np.testing.assert_allclose(turn_angles(samples, [1.0, 0.0]), [0.0, np.pi, np.pi / 2])


@pytest.mark.parametrize("variant", SACGNN_FAMILY)
def test_the_mean_rule_is_deterministic_true(checkpoints, variant):
    observations = _observations(steps=3)
    mean = SacgnnPolicy(checkpoints[variant], rule="mean")
    legacy = SacgnnPolicy(checkpoints[variant], deterministic=True)
    assert mean.rule == legacy.rule == "mean" and legacy.deterministic
    assert np.array_equal(_actions(mean, observations), _actions(legacy, observations))
    # SACGNN and H-SACGNN default to it; SH-SACGNN and its variants to selection.
    assert SacgnnPolicy(checkpoints[variant]).rule == ("selection" if variant.startswith("sh-") else "mean")


def test_bad_rules_are_refused_clearly(checkpoints):
    with pytest.raises(ValueError, match="unknown decision rule 'best'; choose one of selection, mean, turn-aware"):
        SacgnnPolicy(checkpoints["sh-sacgnn"], rule="best")
    for variant in ("sacgnn", "h-sacgnn"):
        for rule in ("selection", "turn-aware"):
            with pytest.raises(ValueError, match=f"the {rule} rule scores samples with the selection network, "
                                                 f"which the {variant} checkpoint .* has none"):
                SacgnnPolicy(checkpoints[variant], rule=rule)
        with pytest.raises(ValueError, match="selection network"):
            SacgnnPolicy(checkpoints[variant], deterministic=False)
    with pytest.raises(ValueError, match="deterministic=True is the mean rule, not 'selection'"):
        SacgnnPolicy(checkpoints["sh-sacgnn"], rule="selection", deterministic=True)
    with pytest.raises(ValueError, match="turn_cost is for the turn-aware rule, not 'selection'"):
        SacgnnPolicy(checkpoints["sh-sacgnn"], rule="selection", turn_cost=0.5)
    with pytest.raises(ValueError, match="turn_cost must be a non-negative finite number"):
        DecisionRule("turn-aware", -1.0)
    assert DecisionRule("turn-aware").turn_cost == DEFAULT_TURN_COST
    assert DECISION_RULES == ("selection", "mean", "turn-aware")


def test_value_based_policies_take_no_rule():
    for variant in ("sarl", "rgl"):
        with pytest.raises(ValueError, match=f"{variant} takes no decision rule"):
            make_policy(variant, n_humans=5, rule="mean")
        with pytest.raises(ValueError, match="takes no decision rule"):
            make_policy(variant, n_humans=5, turn_cost=0.1)


# -- the manifest's deploy defaults --------------------------------------------------


def test_shipped_checkpoints_decide_by_their_manifest_deploy_rule():
    entries = shipped.manifest()
    for entry in entries:
        assert entry["deploy_rung"] == entry["world"]
        if entry["variant"] not in SACGNN_FAMILY:
            assert "deploy_rule" not in entry  # SARL and RGL: the planner's argmax, no rule
            continue
        assert ("deploy_turn_cost" in entry) == (entry["deploy_rule"] == "turn-aware")
        policy = make_policy(entry["variant"], n_humans=entry["humans"], trained_world=entry["world"])
        assert (policy.rule, policy.turn_cost) == (entry["deploy_rule"], entry.get("deploy_turn_cost"))


def test_a_run_records_a_deploy_rule_that_is_not_the_variants_default():
    """Output directories are keyed by the policy kwargs: a shipped checkpoint
    that deploys by another rule than its variant's default is another run."""
    from mjcrowd.cli import build_parser
    from mjcrowd.evaluation.request import policy_kwargs as _policy_kwargs
    from mjcrowd.policies.decision_rules import default_rule

    for entry in shipped.manifest():
        if entry["variant"] not in SACGNN_FAMILY:
            continue
        args = build_parser().parse_args(["eval", "--policy", entry["variant"], "--humans", str(entry["humans"]),
                                          "--trained-world", entry["world"]])
        kwargs = _policy_kwargs(args)
        is_default = entry["deploy_rule"] == default_rule(entry["variant"] == "sh-sacgnn")
        assert kwargs.get("rule") == (None if is_default else entry["deploy_rule"]), entry["file"]
        told = _policy_kwargs(build_parser().parse_args(["eval", "--policy", entry["variant"], "--humans",
                                                         str(entry["humans"]), "--trained-world", entry["world"],
                                                         "--deterministic"]))
        assert "rule" not in told and told["deterministic"]


def _fake_manifest(monkeypatch, folder, entries) -> None:
    for module in (ship_module, shipped):
        monkeypatch.setattr(module, "CHECKPOINT_DIR", folder)
        monkeypatch.setattr(module, "MANIFEST", folder / "manifest.json")
    (folder / "manifest.json").write_text(json.dumps({"checkpoints": entries}))


def test_make_policy_takes_a_shipped_turn_aware_entry_unless_told(tmp_path, monkeypatch):
    write_checkpoint(tmp_path / "sh-sacgnn_h5.pt")
    entry = {"file": "sh-sacgnn_h5.pt", "variant": "sh-sacgnn", "humans": 5, "world": "holonomic",
             "deploy_rung": "holonomic", "deploy_rule": "turn-aware", "deploy_turn_cost": 0.3}
    _fake_manifest(monkeypatch, tmp_path, [entry])
    policy = make_policy("sh-sacgnn", n_humans=5)
    assert (policy.rule, policy.turn_cost) == ("turn-aware", 0.3)
    assert make_policy("sh-sacgnn", n_humans=5, turn_cost=0.7).turn_cost == 0.7
    assert make_policy("sh-sacgnn", n_humans=5, rule="turn-aware").turn_cost == 0.3
    assert make_policy("sh-sacgnn", n_humans=5, rule="selection").rule == "selection"
    assert make_policy("sh-sacgnn", n_humans=5, deterministic=True).rule == "mean"
    # By path the entry is not consulted: the variant's default.
    assert make_policy("sh-sacgnn", checkpoint=tmp_path / "sh-sacgnn_h5.pt").rule == "selection"
    # An entry from before the deploy fields: the variant's default.
    _fake_manifest(monkeypatch, tmp_path, [{k: v for k, v in entry.items() if not k.startswith("deploy")}])
    assert make_policy("sh-sacgnn", n_humans=5).rule == "selection"


def _fake_run(folder, variant: str = "sh-sacgnn", **config):
    """What ``training.ship`` reads of a finished run, without training it."""
    folder.mkdir()
    write_checkpoint(folder / "best.pt", variant)
    payload = torch.load(folder / "best.pt", weights_only=True)
    save_checkpoint(folder / "latest.pt", {**{k: v for k, v in payload.items() if k != "format"},
                                           "training": {"state": {"episodes": 12, "wall_time": 36.0}}}, FORMAT)
    (folder / "config.json").write_text(json.dumps({"seed": 0, "il_episodes": 6, "rl_episodes": 12,
                                                    "updates_per_step": 0.25, **config}))
    with open(folder / "validation.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, ["episodes", "success", "collision", "timeout"])
        writer.writeheader()
        writer.writerow({"episodes": 12, "success": 0.5, "collision": 0.5, "timeout": 0.0})
    return folder


def test_ship_writes_the_deploy_fields(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    _fake_manifest(monkeypatch, folder, [])
    records = tmp_path / "records"
    entry = ship_module.ship(_fake_run(tmp_path / "run"), records=records)
    assert (entry["deploy_rung"], entry["deploy_rule"]) == ("holonomic", "selection")
    assert "deploy_turn_cost" not in entry
    argv = [str(tmp_path / "run"), "--records", str(records), "--replace", "--deploy-rule", "turn-aware",
            "--turn-cost", "0.25"]
    assert ship_module.main(argv) == 0
    [written] = shipped.manifest()
    assert (written["deploy_rule"], written["deploy_turn_cost"]) == ("turn-aware", 0.25)
    assert (make_policy("sh-sacgnn", n_humans=5).rule, make_policy("sh-sacgnn", n_humans=5).turn_cost) == (
        "turn-aware", 0.25)
    # SACGNN deploys with its mean; a rule it cannot take is refused before anything is written.
    assert ship_module.ship(_fake_run(tmp_path / "sacgnn", "sacgnn"), records=records)["deploy_rule"] == "mean"
    capsys.readouterr()
    assert ship_module.main([str(tmp_path / "sacgnn"), "--records", str(records), "--replace",
                             "--deploy-rule", "selection"]) == 2
    assert "selection network" in capsys.readouterr().err
    assert ship_module.main([str(tmp_path / "run"), "--records", str(records), "--replace",
                             "--turn-cost", "0.25"]) == 2
    assert "turn_cost is for the turn-aware rule" in capsys.readouterr().err
    assert [e["deploy_rule"] for e in shipped.manifest()] == ["mean", "turn-aware"]


def test_ship_deploys_a_run_with_the_rule_it_was_validated_by(tmp_path, monkeypatch):
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    _fake_manifest(monkeypatch, folder, [])
    run = _fake_run(tmp_path / "run", val_rule="mean")
    assert ship_module.ship(run, records=tmp_path / "records")["deploy_rule"] == "mean"
    # Told otherwise, the flag wins.
    entry = ship_module.ship(run, records=tmp_path / "records", replace=True, deploy_rule="selection")
    assert entry["deploy_rule"] == "selection"
