"""One suite test over every world × scenario × reward, in the manner of
dm_control's ``suite/suite_test.py``: the gymnasium checker passes, a seed
fixes the run, observations are fresh arrays each step, a reused env
behaves like a fresh one, reset info has the step info's keys."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from mjcrowd.config import REWARDS, SCENARIOS, WORLDS
from mjcrowd.env import CrowdNavEnv
from mjcrowd.robots import BUILT_IN_ROBOTS, DEFAULT_ROBOT, robot_spec

pytestmark = pytest.mark.filterwarnings("ignore:.*DISPLAY:UserWarning")  # dm_control probes GLFW

SUITE = [
    pytest.param({"world": w, "scenario": s, "reward": r}, id=f"{w}-{s}-{r}")
    for w, s, r in itertools.product(WORLDS, SCENARIOS, REWARDS)
] + [
    # Every robot on every world (the default robot's are the entries above).
    pytest.param({"world": w, "robot_model": robot}, id=f"{w}-{robot}")
    for w, robot in itertools.product(WORLDS, BUILT_IN_ROBOTS) if robot != DEFAULT_ROBOT
]
STEPS = 12  # a few seconds of motion: enough for the crowd to interact
N_HUMANS = 4


def _make(kwargs) -> CrowdNavEnv:
    return CrowdNavEnv(n_humans=N_HUMANS, **kwargs)


def _rollout(env: CrowdNavEnv, seed: int, steps: int = STEPS) -> list:
    """Observations, rewards and infos of ``steps`` steps of a fixed action
    sequence (drawn from ``seed``, so it is the same for every env)."""
    actions = np.random.default_rng(seed).uniform(-0.25, 0.25, size=(steps, 2)) + [0.0, 0.1]
    obs, info = env.reset(seed=seed)
    trace = [(obs, 0.0, info)]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs, reward, info))
        if terminated or truncated:
            break
    return trace


def _assert_same(a: list, b: list) -> None:
    assert len(a) == len(b)
    for (obs_a, reward_a, info_a), (obs_b, reward_b, info_b) in zip(a, b):
        assert reward_a == reward_b
        assert info_a == info_b
        for key in obs_a:
            np.testing.assert_array_equal(obs_a[key], obs_b[key])


@pytest.fixture(scope="module")
def envs():
    """One env per suite entry, shared by the tests so each MuJoCo scene is
    compiled once; a test that needs a fresh one builds it."""
    made: dict = {}
    yield lambda kwargs: made.setdefault(tuple(sorted(kwargs.items())), _make(kwargs))
    for env in made.values():
        env.close()


@pytest.mark.parametrize("kwargs", SUITE)
class TestSuite:
    def test_gymnasium_checker(self, kwargs):
        env = _make(kwargs)
        check_env(env, skip_render_check=True)
        env.close()

    def test_observations_in_spec_and_finite(self, kwargs, envs):
        env = envs(kwargs)
        for obs, reward, _ in _rollout(env, 1001):
            assert env.observation_space.contains(obs)
            assert all(np.isfinite(v).all() for v in obs.values())
            assert np.isfinite(reward)

    def test_same_seed_same_run_and_reused_env_is_like_fresh(self, kwargs, envs):
        reused = envs(kwargs)
        _rollout(reused, 1002)  # leave state behind: another case first
        fresh = _make(kwargs)
        _assert_same(_rollout(reused, 1003), _rollout(fresh, 1003))
        fresh.close()

    def test_observation_arrays_are_not_shared_between_steps(self, kwargs, envs):
        env = envs(kwargs)
        first, _ = env.reset(seed=1004)
        kept = {k: v.copy() for k, v in first.items()}
        second, *_ = env.step(np.array([0.0, 0.2]))
        for key in first:
            np.testing.assert_array_equal(first[key], kept[key])  # the step wrote into new arrays
            assert not np.shares_memory(first[key], second[key])
        second["robot"][:] = np.nan  # a caller scribbling on its copy changes nothing inside
        third, *_ = env.step(np.array([0.0, 0.2]))
        assert np.isfinite(third["robot"]).all()

    def test_reset_randomises_and_reset_info_has_step_info_keys(self, kwargs, envs):
        env = envs(kwargs)
        starts = {tuple(env.reset(seed=s)[0]["humans"][:, -1, -2].round(6)) for s in range(1000, 1004)}
        assert len(starts) == 4
        _, reset_info = env.reset(seed=1005)
        _, _, _, _, step_info = env.step(np.array([0.0, 0.2]))
        assert reset_info.keys() == step_info.keys()
        assert reset_info["event"] == "running" and reset_info["time"] == 0.0
        assert reset_info["reward_terms"].keys() == step_info["reward_terms"].keys()


@pytest.mark.parametrize("robot", BUILT_IN_ROBOTS)
@pytest.mark.parametrize("world", WORLDS)
def test_the_robot_spec_holds_in_every_world(robot, world):
    """The env drives the robot it names: v_pref capped at its top speed (and
    so the action bound), its footprint radius with footprint=True, its
    tracking layer's limits, and in MuJoCo its own actuators."""
    spec = robot_spec(robot)
    env = CrowdNavEnv(n_humans=2, world=world, robot_model=robot, footprint=True)
    obs, _ = env.reset(seed=1000)
    v_pref = min(1.0, spec.top_speed)
    assert env.config.robot.v_pref == v_pref and obs["v_pref"][0] == v_pref
    np.testing.assert_allclose(env.action_space.high, v_pref * env.config.dt)
    assert env.config.robot_body_radius == spec.footprint_radius
    assert env.config.tracking == spec.tracking
    speeds = []
    for _ in range(8):  # ahead at the action bound: no world drives faster than the robot can
        before = env.world.state.robot_position.copy()
        obs, *_ = env.step(np.array([0.0, 1.0]) * env.action_space.high)
        speeds.append(np.hypot(*(env.world.state.robot_position - before)) / env.config.dt)
    assert max(speeds) <= spec.top_speed * 1.02
    if world == "mujoco":
        model = env.world.model
        assert [model.actuator(i).name for i in range(model.nu) if model.actuator(i).name.startswith(spec.name + "/")] \
            == [spec.attached(a) for a in spec.actuators]
    env.close()
