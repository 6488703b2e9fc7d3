"""The env with perception in the loop (LiDAR → detection → tracks, AMCL-like
pose error) and with an observation delay."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from mjcrowd.config import DEFAULT_OBSERVATION_DELAY, EnvConfig
from mjcrowd.env import CrowdNavEnv
from mjcrowd.env.observation import (EMPTY, EMPTY_SLOT_POSITION, POS_X, POS_Y, PREV_X, PREV_Y, VEL_X, RollingHistory,
                                     ViewTimeline)
from mjcrowd.env.perceived import assign_slots
from mjcrowd.perception import LidarConfig, TrackerConfig
from mjcrowd.perception.config import PerceptionConfig
from mjcrowd.perception.metrics import TOTALS, summarise
from mjcrowd.scenarios import Scenario

pytestmark = pytest.mark.filterwarnings("ignore:.*DISPLAY:UserWarning")
PERCEPTION = PerceptionConfig()


def _run(env, seed: int, steps: int = 10, actions=None) -> list:
    actions = np.random.default_rng(seed).uniform(-0.2, 0.2, (steps, 2)) + [0.0, 0.1] if actions is None else actions
    obs, info = env.reset(seed=seed)
    trace = [(obs, info)]
    for action in actions:
        obs, _, terminated, truncated, info = env.step(action)
        trace.append((obs, info))
        if terminated or truncated:
            break
    return trace


def _same_obs(a: dict, b: dict, keys=None) -> bool:
    return all(np.array_equal(a[k], b[k]) for k in (keys or a))


@pytest.mark.parametrize("world", ["holonomic", "unicycle", "mujoco"])
def test_gymnasium_checker_with_perception_and_delay(world):
    env = CrowdNavEnv(n_humans=4, world=world, perception=PERCEPTION, observation_delay=DEFAULT_OBSERVATION_DELAY)
    check_env(env, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("world", ["holonomic", "mujoco"])
def test_perception_is_reproducible_from_the_seed_and_noisy(world):
    a = CrowdNavEnv(n_humans=5, world=world, perception=PERCEPTION)
    b = CrowdNavEnv(n_humans=5, world=world, perception=PERCEPTION)
    _run(b, 1002)  # another case first: nothing carries over
    first, second = _run(a, 1003), _run(b, 1003)
    assert len(first) == len(second)
    for (obs_a, info_a), (obs_b, info_b) in zip(first, second):
        assert _same_obs(obs_a, obs_b) and info_a["perception"] == info_b["perception"]
        assert a.observation_space.contains(obs_a)
    # The robot sees itself through the pose error, not where it is.
    truth = a.world.state.robot_position
    seen = first[-1][0]["robot"][-1, POS_X:POS_Y + 1]
    assert 1e-4 < np.linalg.norm(seen - truth) < 0.5
    a.close(), b.close()


def test_tracks_follow_the_humans_and_metrics_add_up():
    env = CrowdNavEnv(n_humans=5, perception=PERCEPTION)
    totals = dict.fromkeys(TOTALS, 0)
    for seed in (1000, 1001):
        trace = _run(env, seed, steps=12, actions=np.zeros((12, 2)))
        obs, info = trace[-1]
        assert trace[0][1]["perception"]["steps"] == 0 and info["perception"]["steps"] == 12
        assert obs["humans_mask"].all()  # five humans, all in the open
        truth = env.world.state.human_positions
        seen = obs["humans"][:, -1, POS_X:POS_Y + 1]
        nearest = np.linalg.norm(seen[:, None] - truth[None], axis=2).min(axis=1)
        assert nearest.max() < 0.4
        totals = {k: totals[k] + info["perception"][k] for k in TOTALS}
    summary = summarise(totals)
    assert summary["steps"] == 24 and summary["recall"] > 0.9 and summary["position_rmse"] < 0.25
    assert CrowdNavEnv(n_humans=5).reset(seed=1000)[1]["perception"] is None  # ground truth


def _hidden_case() -> Scenario:
    """The robot at (0, -4) facing +y; human 1 straight behind human 0 as
    seen from it; the others in the open."""
    starts = np.array([[0.0, -2.5], [0.0, -1.0], [3.0, 1.0], [-3.0, 1.0], [3.5, -3.5]])
    return Scenario(seed=7, robot_start=np.array([0.0, -4.0]), robot_goal=np.array([0.0, 4.0]),
                    robot_heading=np.pi / 2, human_starts=starts, human_goals=-starts)


@pytest.mark.parametrize("world", ["holonomic", "mujoco"])
def test_a_human_hidden_behind_another_is_masked(world):
    env = CrowdNavEnv(n_humans=5, world=world, perception=PERCEPTION)
    obs, _ = env.reset(options={"scenario": _hidden_case()})
    mask = obs["humans_mask"]
    assert mask.sum() == 4
    seen = obs["humans"][mask, -1, POS_X:POS_Y + 1]
    assert np.linalg.norm(seen - [0.0, -1.0], axis=1).min() > 1.0  # nobody where the hidden one stands
    assert np.linalg.norm(seen - [0.0, -2.5], axis=1).min() < 0.3  # the one in front is there
    # The empty slot holds a far human at rest.
    empty = obs["humans"][~mask][0]
    np.testing.assert_array_equal(empty[:, [POS_X, POS_Y]], np.broadcast_to(EMPTY_SLOT_POSITION, (3, 2)))
    np.testing.assert_array_equal(empty[:, [PREV_X, PREV_Y]], empty[:, [POS_X, POS_Y]])
    env.close()


@pytest.mark.parametrize("perception", [None, PERCEPTION], ids=["truth", "perception"])
def test_a_delay_of_one_step_returns_the_previous_steps_view(perception):
    plain = _run(CrowdNavEnv(n_humans=5, perception=perception), 1004)
    late = _run(CrowdNavEnv(n_humans=5, perception=perception, observation_delay=0.25), 1004)
    assert len(plain) == len(late)
    keys = ("robot", "humans", "humans_mask", "heading", "yaw_rate")
    assert _same_obs(late[0][0], plain[0][0], keys) and _same_obs(late[1][0], plain[0][0], keys)
    for k in range(2, len(plain)):
        assert _same_obs(late[k][0], plain[k - 1][0], keys), k
        assert not _same_obs(late[k][0], plain[k][0], keys)


def test_a_delay_of_two_scans_sees_the_world_a_tenth_of_a_second_ago():
    plain = _run(CrowdNavEnv(n_humans=5), 1005)
    late = _run(CrowdNavEnv(n_humans=5, observation_delay=0.1), 1005)
    for k in range(1, len(plain)):
        before, after = plain[k - 1][0], plain[k][0]
        expected = before["humans"][:, -1, POS_X:] + 0.6 * (after["humans"][:, -1, POS_X:] - before["humans"][:, -1, POS_X:])
        np.testing.assert_allclose(late[k][0]["humans"][:, -1, POS_X:], expected, atol=1e-12)
        robot = before["robot"][-1, POS_X:] + 0.6 * (after["robot"][-1, POS_X:] - before["robot"][-1, POS_X:])
        np.testing.assert_allclose(late[k][0]["robot"][-1, POS_X:], robot, atol=1e-12)


def test_another_mujoco_frame_hook_leaves_the_lidars_alone_and_removing_the_lidars_is_caught():
    env = CrowdNavEnv(n_humans=3, world="mujoco", perception=PERCEPTION)
    env.reset(seed=1000)
    env.world.set_frame_hook(lambda _time: None, 0.04)  # another hook of its own: both run
    env.step(np.array([0.0, 0.2]))
    env.world.set_frame_hook(None)
    env.world.remove_frame_hook(env.world.frame_hooks[0])  # the LiDAR's
    with pytest.raises(RuntimeError, match="frame hook"):
        env.step(np.array([0.0, 0.2]))
    env.close()


# -- the parts ------------------------------------------------------------------------


def test_slots_keep_their_tracks_drop_the_farthest_and_fill_nearest_first():
    robot = np.zeros(2)
    slots = np.array([4, EMPTY, 2])
    ids = np.array([2, 4, 7, 8, 9])
    positions = np.array([[5.0, 0], [1.0, 0], [9.0, 0], [2.0, 0], [0.5, 0]])
    # Nearest three: 9 (0.5 m), 4 (1 m), 8 (2 m); 2 is dropped, 9 takes the lowest free slot.
    np.testing.assert_array_equal(assign_slots(slots, ids, positions, robot), [4, 9, 8])
    np.testing.assert_array_equal(assign_slots(slots, ids[:0], positions[:0], robot), [EMPTY] * 3)


def test_a_slot_history_never_mixes_two_tracks():
    timeline = ViewTimeline(n_humans=1, history_len=3, samples_per_step=1, delay_samples=0, dt=0.25,
                            radii=np.array([0.3, 0.3]))
    robot = (np.zeros(2), np.zeros(2), 0.0)
    for time, identity in enumerate([5, 5, 6]):  # track 5, then track 6 takes the slot
        timeline.record(*robot, np.array([[time, 0.0]]), np.array([[1.0, 0.0]]), np.array([identity]))
    vectors, mask, _ = timeline.vectors()
    human = vectors[1]
    assert mask.all()
    # Track 6 was born at the newest sample: P_{t-1} back-extrapolated, older vectors repeat it.
    np.testing.assert_allclose(human[-1], [1.75, 0.0, 1.0, 0.0, 0.3, 2.0, 0.0])
    np.testing.assert_array_equal(human[0], human[-1])
    np.testing.assert_array_equal(human[1], human[-1])
    timeline.record(*robot, np.array([[3.0, 0.0]]), np.array([[1.0, 0.0]]), np.array([6]))
    human = timeline.vectors()[0][1]
    np.testing.assert_allclose(human[-1, [PREV_X, POS_X, VEL_X]], [2.0, 3.0, 1.0])
    np.testing.assert_allclose(human[0, [PREV_X, POS_X]], [1.75, 2.0])


@pytest.mark.parametrize("history_len", [1, 2, 3, 5])
def test_the_rolling_history_is_the_ground_truth_timeline_bit_for_bit(history_len):
    # The protocol's fast path (ground truth, one sample per step, no delay)
    # against the general timeline, from the first sample (history at rest) on.
    n, rng = 4, np.random.default_rng(history_len)
    radii = np.concatenate([[0.3], np.full(n, 0.3)])
    general = ViewTimeline(n, history_len, samples_per_step=1, delay_samples=0, dt=0.25, radii=radii,
                           fixed_identities=True)
    rolling = RollingHistory(n, history_len, radii, dt=0.25)
    for episode in range(2):
        general.reset()
        rolling.reset()
        for _ in range(history_len + 3):
            sample = (rng.normal(size=2), rng.normal(size=2), float(rng.uniform(-4, 4)), rng.normal(size=(n, 2)),
                      rng.normal(size=(n, 2)), np.arange(n))
            general.record(*sample)
            rolling.record(*sample)
            (want, want_mask, want_heading), (got, got_mask, got_heading) = general.vectors(), rolling.vectors()
            assert got.tobytes() == want.tobytes() and got.shape == want.shape
            np.testing.assert_array_equal(got_mask, want_mask)
            assert got_heading == want_heading
            assert rolling.yaw_rate() == general.yaw_rate()
    got[:] = 0.0  # fresh arrays: a caller's edits do not reach the history
    assert rolling.vectors()[0].tobytes() == want.tobytes()


def test_the_yaw_rate_is_the_heading_change_over_the_step_before_the_view():
    n, radii = 1, np.full(2, 0.3)
    delayed = ViewTimeline(n, 3, samples_per_step=5, delay_samples=5, dt=0.25, radii=radii, fixed_identities=True)
    rolling = RollingHistory(n, 3, radii, dt=0.25)
    zero = np.zeros(2)
    # Headings 3.0, then across the ±pi cut to -3.0: a turn of +0.283 rad, not -6 rad.
    headings = [3.0] * 5 + [-3.0] * 6
    for k, heading in enumerate(headings):
        delayed.record(zero, zero, heading, np.zeros((n, 2)), np.zeros((n, 2)), np.arange(n))
        if k < 10:  # the view (a step behind the newest) has no whole step before it yet
            assert delayed.yaw_rate() == 0.0
    # The view is sample 5 (heading -3.0); a step before it, sample 0 (3.0).
    assert delayed.yaw_rate() == pytest.approx((2 * np.pi - 6.0) / 0.25)
    rolling.record(zero, zero, 3.0, np.zeros((n, 2)), np.zeros((n, 2)))
    assert rolling.yaw_rate() == 0.0  # the first sample: at rest
    rolling.record(zero, zero, -3.0, np.zeros((n, 2)), np.zeros((n, 2)))
    assert rolling.yaw_rate() == pytest.approx((2 * np.pi - 6.0) / 0.25)
    rolling.reset()
    rolling.record(zero, zero, 1.0, np.zeros((n, 2)), np.zeros((n, 2)))
    assert rolling.yaw_rate() == 0.0  # a new episode starts at rest


def test_the_observation_yaw_rate_follows_the_heading():
    env = CrowdNavEnv(world="unicycle", n_humans=1)
    obs, _ = env.reset(options={"case_seed": 0})
    assert obs["yaw_rate"][0] == 0.0
    for _ in range(3):
        before = obs["heading"][0]
        obs, *_ = env.step(np.array([0.2, 0.0]))  # a point to the right: the base turns towards it
        want = (obs["heading"][0] - before + np.pi) % (2 * np.pi) - np.pi
        assert obs["yaw_rate"][0] == pytest.approx(want / 0.25)
        assert env.observation_space["yaw_rate"].contains(obs["yaw_rate"])
    assert obs["yaw_rate"][0] < 0  # facing +y, turning to +x is clockwise


def test_the_protocol_observation_takes_the_rolling_history_and_the_others_the_timeline():
    assert isinstance(CrowdNavEnv()._sensing.timeline, RollingHistory)
    assert isinstance(CrowdNavEnv(observation_delay=0.25)._sensing.timeline, ViewTimeline)
    assert isinstance(CrowdNavEnv(perception=PERCEPTION)._sensing.timeline, ViewTimeline)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"observation_delay": 0.12}, "observation_delay must be a whole number of 0.05 s"),
        ({"observation_delay": -0.05}, "observation_delay must be a non-negative"),
        ({"perception": LidarConfig()}, "perception must be None or a mjcrowd.perception.PerceptionConfig"),
        ({"perception": PerceptionConfig(lidar=LidarConfig(scan_rate=10.0, azimuth_step_deg=0.2),
                                         tracker=TrackerConfig(scan_period=0.1)), "dt": 0.25}, "2.5 scans per"),
    ],
)
def test_bad_perception_config_names_the_problem(kwargs, message):
    with pytest.raises(ValueError, match=message):
        EnvConfig(**kwargs)
    with pytest.raises(ValueError, match="tracker.scan_period"):
        PerceptionConfig(tracker=TrackerConfig(scan_period=0.1))


@pytest.mark.parametrize("robot_model, scenario", [("scout_mini", "circle_crossing"), ("kobuki", "corridor")])
def test_scanning_the_solid_groups_equals_scanning_every_group_but_the_floor(robot_model, scenario):
    """The default ``LIDAR_GROUPS`` (obstacles and collision geoms) against
    every group but the floor's (the scan before it), at every scan of
    ``real`` episodes among 10 humans: the same ranges and geom ids."""
    from mjcrowd.perception import MujocoLidar
    from mjcrowd.policies import make_policy
    from mjcrowd.rungs import RUNGS
    from mjcrowd.worlds.scene import FLOOR_GROUP

    env = CrowdNavEnv(n_humans=10, robot_model=robot_model, scenario=scenario, **RUNGS["real"].env_kwargs())
    scene = env.world.scene
    every = tuple(g for g in range(6) if g != FLOOR_GROUP)
    solid = MujocoLidar(scene.model, scene.data, LidarConfig(), scene.robot_body_id, robot=scene.robot)
    full = MujocoLidar(scene.model, scene.data, LidarConfig(), scene.robot_body_id, geom_groups=every,
                       robot=scene.robot)
    hit_geoms = set()

    def compare(_time: float) -> None:
        ranges = solid.scan(None)
        np.testing.assert_array_equal(ranges, full.scan(None))
        np.testing.assert_array_equal(solid.geom_ids, full.geom_ids)
        hit_geoms.update(solid.geom_ids[np.isfinite(ranges)].tolist())

    env.world.add_frame_hook(compare, period=0.05)
    policy = make_policy("orca")
    for seed in (1000, 1001):
        obs, _ = env.reset(seed=seed)
        policy.reset(np.random.default_rng(seed))
        for _ in range(40):
            obs, _, terminated, truncated, _ = env.step(policy.act(obs))
            if terminated or truncated:
                break
    env.close()
    humans = {scene.model.geom(f"human_{i}/body_collision").id for i in range(10)}
    assert len(hit_geoms & humans) >= 5  # the beams met the crowd (and, in the corridor, its walls)
    if scenario == "corridor":
        assert hit_geoms - humans


def test_the_culled_mujoco_scan_equals_casting_every_beam():
    from mjcrowd.perception import MujocoLidar
    from mjcrowd.scenarios import circle_crossing
    from mjcrowd.worlds.scene import CrowdScene

    scene = CrowdScene(10)
    rng = np.random.default_rng(0)
    culled_somewhere = False
    for seed in range(1000, 1006):
        case = circle_crossing(seed, 10)
        scene.reset(case.robot_start + rng.uniform(-2, 2, 2), rng.uniform(-3, 3), case.human_starts * rng.uniform(0.3, 1))
        full = MujocoLidar(scene.model, scene.data, LidarConfig(), scene.robot_body_id, cull=False)
        culled = MujocoLidar(scene.model, scene.data, LidarConfig(), scene.robot_body_id)
        np.testing.assert_array_equal(culled.scan(None), full.scan(None))
        np.testing.assert_array_equal(culled.geom_ids, full.geom_ids)
        beams = culled._beams_to_cast(scene.data.xmat[scene.robot_body_id].reshape(3, 3))
        culled_somewhere |= beams is not None and len(beams) < LidarConfig().n_beams / 2
    assert culled_somewhere
