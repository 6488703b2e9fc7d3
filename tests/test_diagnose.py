"""training.diagnose: checkpoints with swapped parts, and the actor's actions on replayed states."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mjcrowd.policies.checkpoint import load_checkpoint, network_config_to_dict, save_checkpoint
from mjcrowd.policies.networks import NetworkConfig, SacgnnModel
from tests.test_decision_rules import TINY_NETWORK
from training.diagnose import action_statistics, main, mix_checkpoint

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _write(path, seed: int, **network):
    torch.manual_seed(seed)
    model = SacgnnModel(NetworkConfig(**{**TINY_NETWORK, **network}))
    save_checkpoint(path, {"network": network_config_to_dict(model.config), "env": {"n_humans": 5},
                           "model": model.state_dict()})
    return path


def test_mix_takes_each_part_from_the_checkpoint_asked(tmp_path):
    base, tuned = _write(tmp_path / "base.pt", 0), _write(tmp_path / "tuned.pt", 1)
    taken = mix_checkpoint(base, tuned, ("actor",), tmp_path / "mixed.pt")
    mixed = load_checkpoint(tmp_path / "mixed.pt")["model"]
    assert not any(name.startswith("critic.") for name in mixed)
    assert taken["tuned"] == sum(name.startswith("actor.") for name in mixed) > 0
    for name, value in mixed.items():
        source = tuned if name.startswith("actor.") else base
        assert torch.equal(value, load_checkpoint(source)["model"][name]), name


def test_mix_refuses_unknown_parts_and_other_networks(tmp_path, capsys):
    base = _write(tmp_path / "base.pt", 0)
    other = _write(tmp_path / "other.pt", 0, attention_dim=8)
    with pytest.raises(ValueError, match="parts must be some of"):
        mix_checkpoint(base, base, ("critic",), tmp_path / "x.pt")
    assert main(["mix", "--base", str(base), "--tuned", str(other), "--parts", "actor", "--out",
                 str(tmp_path / "x.pt")]) == 2
    assert "different network configs" in capsys.readouterr().err
    assert not (tmp_path / "x.pt").exists()


def test_action_statistics_see_a_stalled_actor(tmp_path):
    path = _write(tmp_path / "base.pt", 0)
    rng = np.random.default_rng(0)
    replay = {"agents": rng.normal(size=(64, 6, 3, 7)).astype(np.float32),
              "hidden": rng.normal(size=(64, 3)).astype(np.float32)}
    index = np.arange(64)
    moving = action_statistics(path, replay, index)
    # An actor whose mean output is zero asks for no displacement at all.
    payload = load_checkpoint(path)
    payload["model"] = {k: (torch.zeros_like(v) if k.startswith("actor.mean") else v)
                        for k, v in payload["model"].items()}
    save_checkpoint(tmp_path / "still.pt", {k: v for k, v in payload.items() if k != "format"})
    still = action_statistics(tmp_path / "still.pt", replay, index)
    assert moving["mean_action_m"] > 0.01 and still["mean_action_m"] == 0.0
    assert still["still_share"] == 1.0 and moving["std"] == pytest.approx(still["std"])
