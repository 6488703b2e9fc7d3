"""SARL and RGL as policies: the 81 actions, the batched lookahead against a
loop, the humans' propagation, masks, and checkpoints that cannot be used."""

import copy
import dataclasses
import math

import numpy as np
import pytest
import torch

from mjcrowd.config import CrowdNavReward
from mjcrowd.env import CrowdNavEnv
from mjcrowd.env.observation import EMPTY_SLOT_POSITION
from mjcrowd.env.rewards import crowdnav_terms
from mjcrowd.geometry import closest_approach
from mjcrowd.policies import POLICIES, TRAINED, make_policy
from mjcrowd.policies.checkpoint import FORMAT, CheckpointError, save_checkpoint
from mjcrowd.policies.lookahead import (
    N_ACTIONS, PlannerConfig, action_velocities, joint_state, propagate_humans, speed_fractions,
)
from mjcrowd.policies.value_networks import VALUE_FORMAT, ValueModel, ValueNetworkConfig
from mjcrowd.policies.value_policy import ValuePolicy, q_values

DT = 0.25


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def observation(robot_p=(0.0, -4.0), robot_v=(0.0, 0.5), humans_p=((0.3, -2.5), (-1.0, 0.0), (2.0, 1.0)),
                humans_v=((0.0, -0.8), (0.5, 0.1), (-0.3, -0.3)), goal=(0.0, 4.0), mask=None, r=0.3, v_pref=1.0):
    """A hand-made observation (history of one vector per agent); no env involved."""
    humans_p, humans_v = np.asarray(humans_p, float), np.asarray(humans_v, float)
    robot = np.array([[robot_p[0] - robot_v[0] * DT, robot_p[1] - robot_v[1] * DT, *robot_v, r, *robot_p]])
    humans = np.concatenate([humans_p - humans_v * DT, humans_v, np.full((len(humans_p), 1), 0.3), humans_p],
                            axis=1)[:, None, :]
    obs = {"robot": robot, "humans": humans, "goal": np.asarray(goal, float), "v_pref": np.array([v_pref]),
           "heading": np.array([math.pi / 2])}
    obs["humans_mask"] = np.ones(len(humans_p), bool) if mask is None else np.asarray(mask, bool)
    return obs


def model(variant: str, seed: int = 0, **planner) -> ValueModel:
    torch.manual_seed(seed)
    m = ValueModel(ValueNetworkConfig(variant=variant, n_humans=3), PlannerConfig(**planner)).double()
    if m.predictor is not None:  # a trained-looking predictor: not constant velocity
        torch.nn.init.normal_(m.predictor.head[-1].weight, std=0.05)
    return m.eval()


def write_checkpoint(path, variant="sarl", **planner):
    m = model(variant, **planner).float()
    save_checkpoint(path, {"network": m.config.to_dict(), "planner": m.planner.to_dict(), "env": {"n_humans": 3},
                           "model": m.state_dict()}, format=VALUE_FORMAT)
    return path


def batch(obs):
    """The planner's inputs for one observation: robot (1, 8), humans (1, N, 5), mask or None."""
    robot, humans, mask = joint_state(obs)
    return robot[None], humans[None], None if mask.all() else mask[None]


# -- the 81 actions ----------------------------------------------------------------


def test_actions_are_stop_plus_five_speeds_times_sixteen_headings():
    np.testing.assert_allclose(speed_fractions(), [0.129, 0.286, 0.479, 0.713, 1.0], atol=6e-4)  # DESIGN.md
    v = action_velocities(v_pref=1.5)
    assert v.shape == (N_ACTIONS, 2) == (81, 2)
    np.testing.assert_array_equal(v[0], [0.0, 0.0])
    for k in range(16):
        for i in range(5):
            speed = (math.exp((i + 1) / 5) - 1) / (math.e - 1) * 1.5
            heading = 2 * math.pi * k / 16
            np.testing.assert_allclose(v[1 + 5 * k + i], [speed * math.cos(heading), speed * math.sin(heading)],
                                       atol=1e-12)
    assert len({tuple(np.round(row, 9)) for row in v}) == 81


# -- the lookahead: one batched forward equals a loop over the actions -------------


def loop_q(m: ValueModel, robot, humans, mask):
    """Q of every action one at a time, with the env's own reward function and
    closest approach, and V on the present humans only (no mask at all)."""
    p = m.planner
    nh = (propagate_humans(humans, p.dt) if m.predictor is None
          else m.predict_humans(robot[None], humans[None], None if mask.all() else mask[None])[0])
    q, rewards, dones, states = [], [], [], []
    for v in action_velocities(robot[7]):
        nr = robot.copy()
        nr[:2] += v * p.dt
        nr[2:4] = v
        gaps = closest_approach(humans[mask, :2] - robot[:2], nh[mask, :2] - nr[:2]) - robot[4] - humans[mask, 4]
        gap = float(gaps.min()) if mask.any() else math.inf
        collided, reached = gap < 0, float(np.hypot(*(nr[5:7] - nr[:2]))) < robot[4]
        reward = sum(crowdnav_terms(collided, reached, gap, p.dt, p.reward).values())
        value = float(m.evaluate(nr[None], nh[mask][None])[0])
        done = collided or reached
        q.append(reward + p.gamma ** (p.dt * robot[7]) * (0.0 if done else value))
        rewards.append(reward)
        dones.append(done)
        states.append((nr, nh))
    return np.array(q), np.array(rewards), np.array(dones), states


@pytest.mark.parametrize("variant", ["sarl", "rgl"])
def test_batched_lookahead_equals_a_loop_over_the_81_actions(variant):
    m = model(variant)
    # A human right ahead: some actions collide, some are uncomfortable.
    obs = observation(humans_p=((0.0, -3.1), (0.9, -3.9), (2.0, 1.0)), mask=[True, True, False])
    robot, humans, mask = joint_state(obs)
    batched = q_values(m, *batch(obs))[0]
    looped, rewards, dones, _ = loop_q(m, robot, humans, mask)
    assert dones.any() and (rewards < 0).any() and not dones.all()
    np.testing.assert_allclose(batched, looped, rtol=1e-9, atol=1e-12)


def test_two_step_lookahead_equals_a_loop():
    m = model("rgl", depth=2, width=2)
    obs = observation()
    robot, humans, mask = joint_state(obs)
    batched = q_values(m, *batch(obs))[0]
    q1, rewards, dones, states = loop_q(m, robot, humans, mask)
    top = np.argsort(-q1, kind="stable")[:2]
    expected = np.full(N_ACTIONS, -np.inf)
    gamma_bar = m.planner.gamma ** (m.planner.dt * robot[7])
    for a in top:
        nr, nh = states[a]
        value = float(m.evaluate(nr[None], nh[None])[0])
        inner = loop_q(m, nr, nh, mask)[0].max()
        v2 = value / 2 + 0.5 * inner
        expected[a] = rewards[a] + gamma_bar * (0.0 if dones[a] else v2)
    np.testing.assert_allclose(batched, expected, rtol=1e-9, atol=1e-12)
    assert np.isfinite(batched).sum() == 2


def test_the_lookahead_is_one_batched_forward(monkeypatch):
    m = model("sarl")
    calls = []
    forward = type(m.network).forward

    def counting(self, robot_features, *args, **kwargs):
        calls.append(robot_features.shape[0])
        return forward(self, robot_features, *args, **kwargs)

    monkeypatch.setattr(type(m.network), "forward", counting)
    q_values(m, *batch(observation()))
    assert calls == [81]


# -- what the planner assumes about the humans -------------------------------------


def test_humans_are_propagated_at_constant_velocity():
    humans = np.array([[[1.0, 2.0, 0.4, -0.8, 0.3], [-3.0, 0.5, 0.0, 1.0, 0.35]]])
    nxt = propagate_humans(humans, 0.25)
    np.testing.assert_allclose(nxt[0, :, :2], [[1.1, 1.8], [-3.0, 0.75]])
    np.testing.assert_array_equal(nxt[..., 2:], humans[..., 2:])
    # SARL plans with it; an untrained RGL predictor starts as it; a trained one does not.
    robot, h, _ = batch(observation())
    np.testing.assert_array_equal(model("sarl").predict_humans(robot, h), propagate_humans(h, DT))
    torch.manual_seed(0)
    fresh = ValueModel(ValueNetworkConfig(variant="rgl", n_humans=3))
    np.testing.assert_allclose(fresh.predict_humans(robot, h), propagate_humans(h, DT))
    assert not np.allclose(model("rgl").predict_humans(robot, h), propagate_humans(h, DT))


def test_the_chosen_action_is_the_next_point_of_the_holonomic_world(tmp_path):
    policy = ValuePolicy(write_checkpoint(tmp_path / "sarl.pt"))
    env = CrowdNavEnv(n_humans=3, history_len=1)
    obs, _ = env.reset(seed=3)
    for _ in range(5):
        before = obs["robot"][-1, 5:7].copy()
        action = policy.act(obs)
        index = int(policy.last_decision["index"])
        np.testing.assert_allclose(action, action_velocities(1.0)[index] * DT)
        obs, *_ = env.step(action)
        np.testing.assert_allclose(obs["robot"][-1, 5:7], before + action, atol=1e-12)


def test_sarl_values_do_not_depend_on_the_frame_and_rgl_on_the_origin():
    def moved(obs, angle, shift):
        c, s_ = math.cos(angle), math.sin(angle)
        turn = np.array([[c, -s_], [s_, c]])
        out = copy.deepcopy(obs)
        for key, rows in (("robot", out["robot"]), ("humans", out["humans"].reshape(-1, 7))):
            for cols, offset in (((0, 1), shift), ((2, 3), 0.0), ((5, 6), shift)):
                rows[:, cols] = rows[:, cols] @ turn.T + offset
        out["goal"] = out["goal"] @ turn.T + shift
        return out

    obs = observation()
    values = {}
    for variant in ("sarl", "rgl"):
        m = model(variant)
        values[variant] = [float(m.evaluate(*batch(o)[:2])[0])
                           for o in (obs, moved(obs, 0.0, np.array([3.0, -2.0])), moved(obs, 1.1, 0.5))]
    assert values["sarl"][1] == pytest.approx(values["sarl"][0], abs=1e-12)
    assert values["sarl"][2] == pytest.approx(values["sarl"][0], abs=1e-12)  # goal-aligned: rotations too
    assert values["rgl"][1] == pytest.approx(values["rgl"][0], abs=1e-12)
    assert values["rgl"][2] != pytest.approx(values["rgl"][0], abs=1e-6)  # RGL's features are unrotated


# -- masks ---------------------------------------------------------------------------


@pytest.mark.parametrize("variant", ["sarl", "rgl"])
def test_a_masked_slot_changes_nothing(variant):
    m = model(variant)
    mask = [True, False, True]
    base = observation(mask=mask)
    # The masked slot moves into the robot's path: were it seen, actions would collide.
    moved = observation(mask=mask, humans_p=((0.3, -2.5), (0.0, -3.6), (2.0, 1.0)),
                        humans_v=((0.0, -0.8), (0.0, -1.0), (-0.3, -0.3)))
    empty = observation(mask=mask, humans_p=((0.3, -2.5), EMPTY_SLOT_POSITION, (2.0, 1.0)),
                        humans_v=((0.0, -0.8), (0.0, 0.0), (-0.3, -0.3)))
    q = [q_values(m, *batch(o))[0] for o in (base, moved, empty)]
    seen = q_values(m, *batch({**moved, "humans_mask": np.ones(3, bool)}))[0]
    np.testing.assert_array_equal(q[0], q[1])
    np.testing.assert_array_equal(q[0], q[2])
    assert not np.allclose(seen, q[1])  # the same slot, unmasked, does change the decision's values
    # V with the slot masked equals V with the slot removed.
    robot, humans, _ = joint_state(base)
    keep = np.array(mask)
    q_removed = loop_q(m, robot, humans[keep], np.ones(2, bool))[0]
    np.testing.assert_allclose(q[0], q_removed, rtol=1e-9, atol=1e-12)


def test_no_human_present_gives_finite_values():
    m = model("sarl")
    obs = observation(mask=[False, False, False])
    assert np.isfinite(q_values(m, *batch(obs))[0]).all()


def test_masked_humans_get_no_attention(tmp_path):
    policy = ValuePolicy(write_checkpoint(tmp_path / "rgl.pt", "rgl"))
    policy.act(observation(mask=[True, False, True]))
    attention = policy.last_decision["attention"]
    assert attention.shape == (4,) and attention[2] == 0.0 and attention.sum() == pytest.approx(1.0)


# -- the policy reads the observation and nothing else ------------------------------


def _reachable(root, max_depth: int = 5) -> set[int]:
    """Ids of the objects reachable from ``root`` through attributes, dicts and
    sequences (tensors and arrays are leaves)."""
    seen, frontier = set(), [root]
    for _ in range(max_depth):
        children = []
        for obj in frontier:
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            if isinstance(obj, dict):
                children.extend(obj.values())
            elif isinstance(obj, (list, tuple, set)):
                children.extend(obj)
            elif hasattr(obj, "__dict__") and not isinstance(obj, (torch.Tensor, np.ndarray, type)):
                children.extend(vars(obj).values())
        frontier = children
    return seen


@pytest.mark.parametrize("variant", ["sarl", "rgl"])
def test_the_policy_never_touches_the_env(tmp_path, variant):
    policy = make_policy(variant, checkpoint=write_checkpoint(tmp_path / f"{variant}.pt", variant))
    # It decides from a hand-made observation, with no env in existence...
    obs = observation()
    for array in obs.values():
        array.setflags(write=False)  # ...without writing into it...
    action = policy.act(obs)
    assert action.shape == (2,) and np.hypot(*action) <= 1.0 * DT + 1e-12
    # ...and after playing an episode it holds nothing of the env or its world.
    env = CrowdNavEnv(n_humans=3)
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        obs, *_ = env.step(policy.act(copy.deepcopy(obs)))
    forbidden = {id(env), id(env.unwrapped.world), id(env.unwrapped.crowd)}
    assert not forbidden & _reachable(policy)


# -- registry and checkpoints ---------------------------------------------------------


def test_sarl_and_rgl_are_registered_trained_policies():
    assert {"sarl", "rgl"} <= set(POLICIES) and {"sarl", "rgl"} <= set(TRAINED)


def test_a_missing_shipped_checkpoint_says_so():
    with pytest.raises(ValueError, match="no shipped sarl checkpoint for 7 humans.*--checkpoint"):
        make_policy("sarl", n_humans=7)


def test_unusable_checkpoints_give_clear_errors(tmp_path):
    with pytest.raises(CheckpointError, match="does not exist"):
        make_policy("rgl", checkpoint=tmp_path / "missing.pt")
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(b"not a checkpoint at all")
    with pytest.raises(CheckpointError, match="corrupt"):
        make_policy("sarl", checkpoint=corrupt)
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(write_checkpoint(tmp_path / "whole.pt").read_bytes()[:200])
    with pytest.raises(CheckpointError, match="corrupt"):
        make_policy("sarl", checkpoint=truncated)
    with pytest.raises(CheckpointError, match="holds sarl, not rgl"):
        make_policy("rgl", checkpoint=tmp_path / "whole.pt")
    sacgnn = tmp_path / "sacgnn.pt"
    save_checkpoint(sacgnn, {"network": {}, "model": {}}, format=FORMAT)
    with pytest.raises(CheckpointError, match="another policy family"):
        make_policy("sarl", checkpoint=sacgnn)
    with pytest.raises(CheckpointError, match="another policy family"):
        make_policy("sacgnn", checkpoint=tmp_path / "whole.pt")
    m = model("sarl").float()
    state = m.state_dict()
    state.pop("network.mlp3.0.weight")
    bad = tmp_path / "bad.pt"
    save_checkpoint(bad, {"network": m.config.to_dict(), "model": state}, format=VALUE_FORMAT)
    with pytest.raises(CheckpointError, match="does not match"):
        make_policy("sarl", checkpoint=bad)


def test_planner_settings_are_checked_and_overridable(tmp_path):
    with pytest.raises(ValueError, match="width"):
        PlannerConfig(width=0)
    with pytest.raises(ValueError, match="gamma"):
        PlannerConfig(gamma=1.5)
    assert PlannerConfig.from_dict(PlannerConfig(depth=2, reward=CrowdNavReward(collision=-1.0)).to_dict()) == \
        PlannerConfig(depth=2, reward=CrowdNavReward(collision=-1.0))
    policy = make_policy("rgl", checkpoint=write_checkpoint(tmp_path / "rgl.pt", "rgl"), depth=2, width=2)
    assert dataclasses.astuple(policy.planner)[2:4] == (2, 2)
    assert np.isfinite(policy.act(observation())).all()


@pytest.mark.parametrize("numerics", ["portable", "fast"])
def test_numerics_choose_the_networks_precision(tmp_path, numerics):
    policy = make_policy("sarl", checkpoint=write_checkpoint(tmp_path / "sarl.pt"), numerics=numerics)
    policy.act(observation())
    assert policy.last_decision["q"].shape == (81,)
    assert policy._net.network.mlp1[0].weight.dtype == (torch.float64 if numerics == "portable" else torch.float32)


@pytest.mark.parametrize("variant", ["sarl", "rgl"])
def test_portable_numerics_decide_as_a_float64_planner(tmp_path, variant, monkeypatch):
    path = write_checkpoint(tmp_path / f"{variant}.pt", variant)
    portable = make_policy(variant, checkpoint=path)
    reference = copy.deepcopy(portable.model).double()
    env = CrowdNavEnv(n_humans=3)
    obs, _ = env.reset(seed=5)
    for _ in range(8):
        expected = int(np.argmax(q_values(reference, *batch(obs))[0]))
        action = portable.act(obs)
        assert int(portable.last_decision["index"]) == expected
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    # Rescoring every action in float64 gives the float64 planner's scores.
    import mjcrowd.policies.value_policy as value_policy

    monkeypatch.setattr(value_policy, "SCREEN_MARGIN", np.inf)
    portable.act(obs)
    np.testing.assert_allclose(portable.last_decision["q"], q_values(reference, *batch(obs))[0], rtol=0, atol=1e-12)
