"""humans_mask: every policy ignores masked humans, and an all-True mask (ground
truth, the default) changes nothing, bit for bit."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
import torch

from mjcrowd.env import CrowdNavEnv
from mjcrowd.env.observation import POS_X, POS_Y, PREV_X, PREV_Y, VEL_X, VEL_Y
from mjcrowd.policies import make_policy
from mjcrowd.policies.features import agent_mask, network_inputs, stack_observations
from mjcrowd.policies.networks import NetworkConfig, SacgnnModel
from mjcrowd.policies.orca import OrcaPolicy
from mjcrowd.policies.straight import StraightToGoalPolicy


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _observation(seed: int = 1000, steps: int = 6, n_humans: int = 5) -> dict:
    env = CrowdNavEnv(n_humans=n_humans)
    obs, _ = env.reset(seed=seed)
    for _ in range(steps):
        obs, *_ = env.step(np.array([0.0, 0.2]))
    return obs


def _masked(obs: dict, slot: int, fill: float | None = None) -> dict:
    out = {k: v.copy() for k, v in obs.items()}
    out["humans_mask"][slot] = False
    if fill is not None:
        out["humans"][slot] = fill
    return out


def _without(obs: dict, slot: int) -> dict:
    out = {k: v.copy() for k, v in obs.items()}
    out["humans"] = np.delete(obs["humans"], slot, axis=0)
    out["humans_mask"] = np.delete(obs["humans_mask"], slot)
    return out


# -- networks -------------------------------------------------------------------


def _model(dtype) -> SacgnnModel:
    torch.manual_seed(0)
    return SacgnnModel(NetworkConfig(variant="sh-sacgnn", n_humans=5)).to(dtype).eval()


def _inputs(obs_list, dtype):
    batch = stack_observations(obs_list)
    agents, hidden = network_inputs(batch, 3)
    mask = agent_mask(batch)
    return {"agents": torch.from_numpy(agents).to(dtype), "hidden": torch.from_numpy(hidden).to(dtype),
            "mask": torch.from_numpy(mask)}


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_all_true_mask_is_bit_identical_to_no_mask(dtype):
    model = _model(dtype)
    inputs = _inputs([_observation(s) for s in (1000, 1001, 1002)], dtype)
    agents, hidden, mask = inputs["agents"], inputs["hidden"], inputs["mask"]
    assert mask.all()
    for deterministic in (True, False):
        plain = model.decide(agents, hidden, deterministic, torch.Generator().manual_seed(3))
        masked = model.decide(agents, hidden, deterministic, torch.Generator().manual_seed(3), mask=mask)
        assert plain.keys() == masked.keys()
        for key in plain:
            assert torch.equal(plain[key], masked[key]), key


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_a_masked_human_does_not_change_the_decision(dtype):
    model = _model(dtype)
    obs = _observation()
    slot = int(np.argmin(np.hypot(*(obs["humans"][:, -1, POS_X:POS_Y + 1] - obs["robot"][-1, POS_X:POS_Y + 1]).T)))
    # Whatever the masked slot holds, the decision is the same bits.
    a = model.decide(**_inputs([_masked(obs, slot, fill=0.0)], dtype), deterministic=True)
    b = model.decide(**_inputs([_masked(obs, slot, fill=7.0)], dtype), deterministic=True)
    assert torch.equal(a["action"], b["action"]) and torch.equal(a["attention"], b["attention"])
    assert a["attention"][0, 1 + slot] == 0.0
    # And it is the decision without that human (up to summation order).
    c = model.decide(**_inputs([_without(obs, slot)], dtype), deterministic=True)
    torch.testing.assert_close(a["action"], c["action"], rtol=0, atol=1e-5 if dtype == torch.float32 else 1e-12)
    # The human mattered: unmasked, the decision differs.
    d = model.decide(**_inputs([obs], dtype), deterministic=True)
    assert not torch.equal(a["action"], d["action"])


def test_agent_mask_puts_the_robot_first_and_is_none_without_a_mask():
    obs = _masked(_observation(), 2)
    mask = agent_mask(stack_observations([obs, obs]))
    assert mask.shape == (2, 6) and mask[:, 0].all() and not mask[:, 3].any() and mask.sum() == 10
    legacy = {k: v for k, v in obs.items() if k != "humans_mask"}
    assert agent_mask(stack_observations([legacy])) is None


def test_sacgnn_policy_ignores_the_masked_slot():
    policy = make_policy("sh-sacgnn", n_humans=5)
    obs = _observation()
    actions = []
    for fill in (0.0, -3.0):
        policy.reset(np.random.default_rng(0))
        actions.append(policy.act(_masked(obs, 1, fill)))
    np.testing.assert_array_equal(actions[0], actions[1])
    assert policy.last_decision["attention"][2] == 0.0


# -- ORCA and straight ------------------------------------------------------------


def _blocked() -> dict:
    """Robot at the origin heading for (0, 4); slot 0 a human right in its way."""
    obs = _observation(steps=0)
    humans = obs["humans"]
    humans[:, :, [PREV_X, POS_X]] = np.arange(5)[:, None, None] * 3.0 + 3.0  # far to the right
    humans[:, :, [PREV_Y, POS_Y]] = 0.0
    humans[0, :, [PREV_X, POS_X]] = 0.0
    humans[0, :, [PREV_Y, POS_Y]] = 0.7
    humans[:, :, [VEL_X, VEL_Y]] = 0.0
    obs["robot"][:, [PREV_X, POS_X, PREV_Y, POS_Y]] = 0.0
    obs["goal"][:] = (0.0, 4.0)
    return obs


def test_orca_ignores_a_masked_human():
    obs = _blocked()
    seen = OrcaPolicy().act(obs)
    masked = OrcaPolicy().act(_masked(obs, 0))
    removed = OrcaPolicy().act(_without(obs, 0))
    np.testing.assert_array_equal(masked, removed)
    np.testing.assert_allclose(masked, [0.0, 0.25], atol=1e-9)  # straight on, full speed
    assert np.linalg.norm(seen - masked) > 0.05  # the human in the way bends the seen path


@pytest.mark.parametrize("policy", [OrcaPolicy, StraightToGoalPolicy])
def test_orca_and_straight_with_an_all_true_mask_are_unchanged(policy):
    obs = _blocked()
    legacy = {k: v for k, v in obs.items() if k != "humans_mask"}
    np.testing.assert_array_equal(policy().act(obs), policy().act(legacy))
    np.testing.assert_array_equal(StraightToGoalPolicy().act(_masked(obs, 0)), StraightToGoalPolicy().act(obs))


# -- shipped checkpoints, perception off: today's episodes, bit for bit -------------------

# Recorded at cca8d1e, before humans_mask existed: (outcome, steps, sha256 of the
# float64 actions, sha256 of every observation's robot/humans/goal/v_pref/heading)[:16].
REFERENCE = {
    ("sh-sacgnn", "holonomic", "holonomic", 1000): ("success", 51, "0f52f01a82bed14e", "b6a94e5bf2c7c66a"),
    ("sh-sacgnn", "holonomic", "holonomic", 1001): ("success", 47, "a0a7393d190a20eb", "8d5f4c6d1c300dcd"),
    ("h-sacgnn", "holonomic", "holonomic", 1000): ("success", 45, "24026420c067607b", "dd22b2e28aee7f74"),
    ("h-sacgnn", "holonomic", "holonomic", 1001): ("success", 38, "42eda290f0f099d9", "3794cf1b4bfed200"),
    ("sh-sacgnn", "mujoco", "holonomic", 1001): ("success", 71, "336d797077f45eb9", "6ed588ac27166836"),
    ("h-sacgnn", "mujoco", "holonomic", 1000): ("success", 49, "576f674a2dc7875b", "5b799d67d7822ebf"),
    ("sh-sacgnn", "mujoco", "mujoco", 1002): ("success", 65, "de660b31f8311c20", "4a83487ecc6a5c8e"),
    ("orca", "holonomic", None, 1000): ("collision", 24, "04888f2362e7b5fe", "5b01085ff83cc3c2"),
    ("straight", "holonomic", None, 1000): ("collision", 18, "97f9abc82dae11c7", "5380edca4f248054"),
    ("orca", "mujoco", None, 1000): ("collision", 25, "a002e8a51c15dc7c", "b4dec80565074e79"),
}
OLD_KEYS = ("robot", "humans", "goal", "v_pref", "heading")


def _fingerprint(env, policy, seed: int) -> tuple:
    obs, _ = env.reset(seed=seed)
    policy.reset(np.random.default_rng(seed))
    actions, seen = [], hashlib.sha256()
    while True:
        assert obs["humans_mask"].all()
        for key in OLD_KEYS:
            seen.update(np.ascontiguousarray(obs[key]).tobytes())
        actions.append(np.asarray(policy.act(obs), dtype=np.float64))
        obs, _, terminated, truncated, info = env.step(actions[-1])
        if terminated or truncated:
            break
    digest = hashlib.sha256(np.array(actions).tobytes()).hexdigest()[:16]
    return info["event"], len(actions), digest, seen.hexdigest()[:16]


@pytest.mark.parametrize("world", ["holonomic", "mujoco"])
def test_perception_off_plays_todays_episodes_bit_for_bit(world):
    env = CrowdNavEnv(n_humans=5, world=world)
    for (name, case_world, trained, seed), expected in REFERENCE.items():
        if case_world != world:
            continue
        # The rule these episodes were recorded with (the variant's default; a
        # manifest's deploy_rule may since have changed it).
        rule = {"sh-sacgnn": "selection", "h-sacgnn": "mean"}.get(name)
        kwargs = {"n_humans": 5, "trained_world": trained, "rule": rule} if trained else {}
        policy = make_policy(name, **kwargs)
        assert _fingerprint(env, policy, seed) == expected, (name, trained, seed)
    env.close()
