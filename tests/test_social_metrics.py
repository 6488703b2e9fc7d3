"""Social metrics and who-hit-whom on hand-computed trajectories."""

import json
import math

import numpy as np
import pytest

from mjcrowd.env import CrowdNavEnv
from mjcrowd.evaluation.metrics import EpisodeRecord, summarize
from mjcrowd.evaluation.rollout import run_episode
from mjcrowd.evaluation.social import (
    PERSON_INTO_ROBOT,
    ROBOT_INTO_PERSON,
    SOCIAL_METRICS,
    TTC_CAP,
    social_metrics,
    who_hit_whom,
)
from mjcrowd.policies.straight import StraightToGoalPolicy
from mjcrowd.scenarios import Scenario


def _standing_robot_and_walker(human_x, human_vx=-1.0, dt=1.0, obstacles=np.zeros((0, 4))):
    """The robot stands at the origin (0.3 m), one 0.3 m human walks along x."""
    steps = len(human_x)
    humans = np.array([[[x, 0.0]] for x in human_x])
    return social_metrics(np.zeros((steps, 2)), np.zeros((steps, 2)), np.zeros(steps), 0.3, humans,
                          np.tile([[[human_vx, 0.0]]], (steps, 1, 1)), np.array([0.3]), np.array([0.0, 4.0]),
                          dt, obstacles)


def test_zones_compliance_and_time_to_collision_by_hand():
    # Gaps after each step: 3.0 (social), 2.0 (social), 1.0 (personal), 0.3 (intimate).
    m = _standing_robot_and_walker([4.6, 3.6, 2.6, 1.6, 0.9])
    assert m["intimate_fraction"] == 0.25 and m["personal_fraction"] == 0.25 and m["social_fraction"] == 0.5
    assert m["personal_space_compliance"] == 0.75
    # Closing at 1 m/s: TTC 3, 2, 1, 0.3 s.
    assert m["min_time_to_collision"] == pytest.approx(0.3)
    # A standing robot: no path, not moving for all 4 s, no jerk; no obstacles.
    assert m["path_irregularity"] is None and m["path_length_ratio"] == 0.0
    assert m["time_not_moving"] == 4.0 and m["jerk"] == 0.0 and m["obstacle_clearance"] is None
    assert set(m) == set(SOCIAL_METRICS)


def test_time_to_collision_saturates_and_is_zero_in_contact():
    receding = _standing_robot_and_walker([1.0, 1.5, 2.0], human_vx=0.5)
    assert receding["min_time_to_collision"] == TTC_CAP
    far = _standing_robot_and_walker([20.0, 19.0], human_vx=-1.0)  # 18.4 s away
    assert far["min_time_to_collision"] == TTC_CAP and far["social_fraction"] == 0.0
    touching = _standing_robot_and_walker([1.0, 0.5])
    assert touching["min_time_to_collision"] == 0.0


def test_path_irregularity_jerk_and_ratio_by_hand():
    # (0,0) -> (1,0) -> (1,1) -> (2,1), headings 0, 0, π/2, 0: Σ|Δheading| = π over 3 m.
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0]])
    velocity = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0], [2.0, 0.0]])
    far_human = np.full((4, 1, 2), 50.0)
    m = social_metrics(xy, velocity, [0.0, 0.0, math.pi / 2, 0.0], 0.3, far_human, np.zeros((4, 1, 2)),
                       np.array([0.3]), np.array([2.0, 1.0]), 0.5)
    assert m["path_irregularity"] == pytest.approx(math.pi / 3)
    # Third difference (2, -2) m over dt³ = 0.125 s³: 2√2 / 0.125.
    assert m["jerk"] == pytest.approx(2 * math.sqrt(2) / 0.125)
    assert m["path_length_ratio"] == pytest.approx(3 / math.sqrt(5))
    assert m["time_not_moving"] == 0.0


def test_heading_wraps_and_not_moving_needs_both_thresholds():
    xy = np.zeros((4, 2))
    velocity = np.array([[0.0, 0.0], [0.005, 0.0], [0.005, 0.0], [0.0, 0.0]])
    # Turns of 0.005 rad (0.01 rad/s: still), 0.02 rad (0.04 rad/s: turning on the spot), then across ±π.
    heading = [0.0, 0.005, 0.025, 0.025]
    m = social_metrics(xy, velocity, heading, 0.3, np.full((4, 1, 2), 50.0), np.zeros((4, 1, 2)),
                       np.array([0.3]), np.array([0.0, 1.0]), 0.5)
    assert m["time_not_moving"] == 1.0  # steps 1 and 3 of 0.5 s
    xy = np.array([[0.0, 0.0], [-1.0, 0.0], [-2.0, 0.0]])
    m = social_metrics(xy, np.zeros((3, 2)), [3.1, -3.1, 3.1], 0.3, np.full((3, 1, 2), 50.0), np.zeros((3, 1, 2)),
                       np.array([0.3]), np.array([-2.0, 0.0]), 0.5)
    assert m["path_irregularity"] == pytest.approx(2 * (2 * math.pi - 6.2) / 2)


def test_obstacle_clearance_from_segments():
    wall = np.array([[-1.0, 2.0, 1.0, 2.0], [5.0, -1.0, 5.0, 1.0]])
    # The robot stands at the origin: 2 m below the first wall, its body 1.7 m clear.
    m = _standing_robot_and_walker([4.6, 3.6], obstacles=wall)
    assert m["obstacle_clearance"] == pytest.approx(1.7)
    # As capsules: the first wall 0.2 m thick (r 0.1), its surface 1.6 m from the body.
    capsules = np.column_stack((wall, [0.1, 0.0]))
    assert _standing_robot_and_walker([4.6, 3.6], obstacles=capsules)["obstacle_clearance"] == pytest.approx(1.6)


def test_evaluated_episodes_record_the_clearance_of_the_familys_walls():
    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.evaluation.rollout import run_episode
    from mjcrowd.policies import make_policy

    env = CrowdNavEnv(scenario="corridor")
    record = run_episode(env, make_policy("straight"), 1000)
    walls = env.scenario.obstacle_map
    clearance = record.social["obstacle_clearance"]
    assert clearance is not None and 0.0 < clearance < walls.clearance(env.scenario.robot_start)[0]
    assert run_episode(CrowdNavEnv(), make_policy("straight"), 1000).social["obstacle_clearance"] is None


def test_who_hit_whom_from_relative_velocity():
    assert who_hit_whom([1.0, 0.0], [0.0, 0.0], [0.5, 0.0]) == ROBOT_INTO_PERSON
    assert who_hit_whom([0.5, 0.0], [-1.0, 0.0], [0.5, 0.0]) == PERSON_INTO_ROBOT
    # A human walking across in front of a robot standing still: the person's fault only if it closes in.
    assert who_hit_whom([0.0, 0.0], [1.0, -0.2], [0.0, 0.6]) == PERSON_INTO_ROBOT
    assert who_hit_whom([0.3, 0.0], [0.0, 1.0], [1.0, 0.0]) == ROBOT_INTO_PERSON


def _record(outcome="success", social=None, who=None):
    return EpisodeRecord(case=0, seed=1000, outcome=outcome, nav_time=10.0, steps=40, discomfort_steps=0,
                         discomfort_gap_sum=0.0, min_gap=0.5, path_length=8.0, human_collisions=0, return_=1.0,
                         human_starts=[], social=social, who_hit_whom=who)


def test_old_records_load_and_new_fields_only_add_keys():
    old = _record().to_json()
    assert "social" not in old and "who_hit_whom" not in old
    assert EpisodeRecord.from_json(json.loads(json.dumps(old))).social is None
    social = dict.fromkeys(SOCIAL_METRICS, 0.5) | {"obstacle_clearance": None}
    new = _record(social=social, who={ROBOT_INTO_PERSON: 1, PERSON_INTO_ROBOT: 0}).to_json()
    assert set(new) - set(old) == {"social", "who_hit_whom"}
    assert EpisodeRecord.from_json(new).social == social
    assert "social" not in summarize([_record()])


def test_summary_means_path_ratio_over_successes():
    records = [_record(social=dict.fromkeys(SOCIAL_METRICS, v) | {"obstacle_clearance": None}, outcome=o,
                       who={ROBOT_INTO_PERSON: h, PERSON_INTO_ROBOT: 1 - h})
               for v, o, h in ((1.0, "success", 1), (0.0, "collision", 0))]
    summary = summarize(records)
    assert summary["social"]["jerk"] == 0.5
    assert summary["social"]["path_length_ratio"] == 1.0
    assert summary["social"]["obstacle_clearance"] is None
    assert summary["who_hit_whom"] == {ROBOT_INTO_PERSON: 1, PERSON_INTO_ROBOT: 1}


class _Stand:
    def reset(self, rng):
        pass

    def act(self, observation):
        return np.zeros(2)


def _scenario(human_start, human_goal):
    return Scenario(seed=1000, robot_start=np.array([0.0, -1.0]), robot_goal=np.array([0.0, 4.0]),
                    robot_heading=math.pi / 2, human_starts=np.array([human_start]), human_goals=np.array([human_goal]))


@pytest.mark.parametrize("policy, human_start, human_goal, expected", [
    (_Stand(), [0.05, 3.0], [0.0, -4.0], PERSON_INTO_ROBOT),  # a blind ORCA human walks into a standing robot
    (StraightToGoalPolicy(), [0.0, 1.5], [0.0, 1.5], ROBOT_INTO_PERSON),  # the robot drives into one who stands
])
def test_mujoco_episode_records_who_hit_whom(policy, human_start, human_goal, expected, monkeypatch):
    env = CrowdNavEnv(world="mujoco", n_humans=1)
    scenario = _scenario(human_start, human_goal)
    monkeypatch.setattr(env, "reset", lambda seed=None: CrowdNavEnv.reset(env, options={"scenario": scenario}))
    record = run_episode(env, policy, seed=1000)
    env.close()
    assert record.outcome == "collision" and record.contact
    assert record.who_hit_whom == {expected: 1, ({ROBOT_INTO_PERSON, PERSON_INTO_ROBOT} - {expected}).pop(): 0}
    assert record.social["intimate_fraction"] > 0


def test_kinematic_episode_has_social_metrics_and_no_contacts():
    env = CrowdNavEnv()
    record = run_episode(env, StraightToGoalPolicy(), seed=1000)
    assert record.who_hit_whom is None and set(record.social) == set(SOCIAL_METRICS)
    assert record.social["path_length_ratio"] == pytest.approx(record.path_length / 8.0)
