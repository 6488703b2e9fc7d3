import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mjcrowd  # noqa: F401  (registers the env id)
from mjcrowd.env import CrowdNavEnv
from mjcrowd.env.observation import POS_X, POS_Y, PREV_X, PREV_Y, RADIUS, VEL_X, VEL_Y
from mjcrowd.policies import make_policy
from mjcrowd.scenarios import Scenario


# Every world x scenario x reward is in test_suite.py; these are the other options.
@pytest.mark.parametrize("kwargs", [{"n_humans": 10, "robot_visible": True}, {"history_len": 1}])
def test_check_env(kwargs):
    check_env(CrowdNavEnv(**kwargs), skip_render_check=True)


def test_registered_id():
    env = gym.make("mjcrowd/CrowdNav-v0", n_humans=3, history_len=2)
    obs, _ = env.reset(seed=1000)
    assert obs["humans"].shape == (3, 2, 7)
    assert obs["robot"].shape == (2, 7)


def test_reset_randomises_across_seeds():
    env = CrowdNavEnv(n_humans=5)
    starts = {tuple(np.round(env.reset(seed=s)[0]["humans"][:, -1, POS_X], 6)) for s in range(10)}
    assert len(starts) == 10
    # Resets without a seed draw new training cases from the env's generator.
    env.reset(seed=7)
    seeds = {env.reset()[1]["case_seed"] for _ in range(5)}
    assert len(seeds) == 5 and min(seeds) >= 2000


@pytest.mark.parametrize("reward", ["paper", "crowdnav"])
def test_reward_equals_sum_of_terms(reward):
    env = CrowdNavEnv(n_humans=10, reward=reward)
    rng = np.random.default_rng(0)
    seen = set()
    for seed in range(1000, 1010):
        env.reset(seed=seed)
        while True:
            _, r, terminated, truncated, info = env.step(rng.uniform(-0.25, 0.25, 2) + [0, 0.1])
            assert r == pytest.approx(sum(info["reward_terms"].values()))
            seen.update(k for k, v in info["reward_terms"].items() if v != 0)
            if terminated or truncated:
                break
    assert "collision" in seen and "discomfort" in seen


def test_robot_on_goal_is_success():
    env = CrowdNavEnv(n_humans=2)
    env.reset(options={"scenario": Scenario.from_positions([0, 3.8], [0, 4], [[-3, -3], [3, -3]])})
    _, reward, terminated, truncated, info = env.step([0.0, 0.2])
    assert info["event"] == "success" and terminated and not truncated
    assert reward == pytest.approx(2.0)


def test_robot_overlapping_human_is_collision():
    env = CrowdNavEnv(n_humans=2, reward="crowdnav")
    env.reset(options={"scenario": Scenario.from_positions([0, -4], [0, 4], [[0.0, -3.55], [3, 3]])})
    _, reward, terminated, _, info = env.step([0.0, 0.0])
    assert info["event"] == "collision" and terminated
    assert info["d_min"] < 0
    assert reward == pytest.approx(-0.25)


def test_collision_during_the_step_is_caught():
    # The robot passes straight through a human within one step: both ends of
    # the step are clear, the middle is not.
    env = CrowdNavEnv(n_humans=1)
    env.reset(options={"scenario": Scenario.from_positions([0, -4], [0, 4], [[0.55, -3.875]])})
    _, _, terminated, _, info = env.step([0.25, 0.0])
    assert terminated and info["event"] == "collision"


def test_standing_still_until_time_limit_truncates():
    env = CrowdNavEnv(n_humans=2, time_limit=5.0)
    env.reset(options={"scenario": Scenario.from_positions([0, -4], [0, 4], [[-3, 3], [3, 3]])})
    for step in range(1, 100):
        _, _, terminated, truncated, info = env.step([0.0, 0.0])
        if terminated or truncated:
            break
    assert truncated and not terminated
    assert info["event"] == "timeout" and step == 20 and info["time"] == pytest.approx(5.0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0.0, 0.0])


def test_history_vectors_and_holonomic_motion():
    env = CrowdNavEnv(n_humans=3)
    obs0, _ = env.reset(seed=1000)
    start = obs0["robot"][-1, POS_X:POS_Y + 1].copy()
    np.testing.assert_array_equal(obs0["robot"][:, VEL_X:VEL_Y + 1], 0.0)
    obs1, *_ = env.step([0.1, 0.2])
    newest = obs1["robot"][-1]
    np.testing.assert_allclose(newest[PREV_X:PREV_Y + 1], start)
    np.testing.assert_allclose(newest[POS_X:POS_Y + 1], start + [0.1, 0.2])
    np.testing.assert_allclose(newest[VEL_X:VEL_Y + 1], np.array([0.1, 0.2]) / 0.25)
    assert newest[RADIUS] == pytest.approx(0.3)
    # The older entry moved down the history.
    np.testing.assert_allclose(obs1["robot"][-2], obs0["robot"][-1])
    humans = obs1["humans"][:, -1]
    np.testing.assert_allclose(
        humans[:, POS_X:POS_Y + 1] - humans[:, PREV_X:PREV_Y + 1], humans[:, VEL_X:VEL_Y + 1] * 0.25
    )


def test_long_actions_are_scaled_to_the_bound():
    env = CrowdNavEnv(n_humans=1)
    env.reset(options={"scenario": Scenario.from_positions([0, -4], [0, 4], [[3, 3]])})
    obs, *_ = env.step([1.0, 1.0])
    moved = obs["robot"][-1, POS_X:POS_Y + 1] - obs["robot"][-1, PREV_X:PREV_Y + 1]
    assert np.linalg.norm(moved) == pytest.approx(0.25)
    np.testing.assert_allclose(moved[0], moved[1])


def _orca_robot_episode(env, seed):
    policy = make_policy("orca")
    obs, _ = env.reset(seed=seed)
    policy.reset(np.random.default_rng(0))
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        if terminated or truncated:
            return info["event"], info["time"]


def test_crowdnav_collision_check_lags_one_step_in_a_known_case():
    # Test case 19 (seed 1019): the ORCA robot walks into a human. The
    # continuous check sees it during step 23; CrowdNav's check moves the
    # human with its previous velocity and only sees it a step later.
    continuous = _orca_robot_episode(CrowdNavEnv(n_humans=5), 1019)
    crowdnav = _orca_robot_episode(CrowdNavEnv(n_humans=5, collision_check="crowdnav"), 1019)
    assert continuous == ("collision", pytest.approx(23 * 0.25))
    assert crowdnav == ("collision", pytest.approx(24 * 0.25))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"world": "gazebo"}, "world"),
        ({"reward": "sparse"}, "reward"),
        ({"history_len": 0}, "history_len"),
        ({"time_limit": -1.0}, "time_limit"),
        ({"scenario": "spiral"}, "scenario"),
    ],
)
def test_bad_env_config_names_the_problem(kwargs, message):
    with pytest.raises(ValueError, match=message):
        CrowdNavEnv(**kwargs)


def test_bad_inputs():
    with pytest.raises(ValueError, match="unknown policy 'dwa'"):
        make_policy("dwa")
    from mjcrowd.config import AgentConfig

    with pytest.raises(ValueError, match="radius"):
        CrowdNavEnv(robot=AgentConfig(radius=-0.3))
    env = CrowdNavEnv(n_humans=60)
    with pytest.raises(ValueError, match="cannot place"):
        env.reset(seed=1000)
    env = CrowdNavEnv(n_humans=5)
    env.reset(seed=1000)
    with pytest.raises(ValueError, match="finite"):
        env.step([np.nan, 0.0])
    with pytest.raises(ValueError, match="shape"):
        env.step([0.1, 0.0, 0.0])
