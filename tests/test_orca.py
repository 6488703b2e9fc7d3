"""The crowd's single RVO2 simulator against CrowdNav's per-human construction."""

import numpy as np
import pytest

from mjcrowd.config import OrcaConfig
from mjcrowd.humans.orca import OrcaCrowd, crowdnav_orca_velocity


def _random_scene(rng, n):
    positions = rng.uniform(-4, 4, size=(n, 2))
    velocities = rng.uniform(-1, 1, size=(n, 2)) * 0.7
    goals = rng.uniform(-4, 4, size=(n, 2))
    return positions, velocities, goals


@pytest.mark.parametrize("robot_visible", [False, True])
@pytest.mark.parametrize("n", [2, 5, 10])
def test_crowd_velocities_equal_per_human_rvo2(n, robot_visible):
    rng = np.random.default_rng(n + 100 * robot_visible)
    config = OrcaConfig()
    crowd = OrcaCrowd(n, 0.3, 1.0, 0.3, robot_visible, config, 0.25)
    for _ in range(25):
        pos, vel, goals = _random_scene(rng, n)
        robot_pos, robot_vel = rng.uniform(-4, 4, 2), rng.uniform(-1, 1, 2)
        got = crowd.velocities(pos, vel, goals, robot_pos, robot_vel)
        for i in range(n):
            others = [j for j in range(n) if j != i]
            other_pos, other_vel = list(pos[others]), list(vel[others])
            if robot_visible:
                other_pos.append(robot_pos)
                other_vel.append(robot_vel)
            expected = crowdnav_orca_velocity(
                pos[i], vel[i], goals[i], 0.3, 1.0, other_pos, other_vel, [0.3] * len(other_pos), config, 0.25
            )
            np.testing.assert_allclose(got[i], expected, atol=1e-6)


def test_invisible_robot_is_ignored():
    crowd = OrcaCrowd(1, 0.3, 1.0, 0.3, robot_visible=False)
    pos, goal = np.array([[0.0, 0.0]]), np.array([[4.0, 0.0]])
    far = crowd.velocities(pos, np.zeros((1, 2)), goal, np.array([9.0, 9.0]), np.zeros(2))
    near = crowd.velocities(pos, np.zeros((1, 2)), goal, np.array([0.7, 0.0]), np.zeros(2))
    np.testing.assert_allclose(far, near)
    visible = OrcaCrowd(1, 0.3, 1.0, 0.3, robot_visible=True)
    dodged = visible.velocities(pos, np.zeros((1, 2)), goal, np.array([0.7, 0.0]), np.zeros(2))
    assert not np.allclose(dodged, far)


def test_two_humans_crossing_do_not_collide():
    crowd = OrcaCrowd(2, 0.3, 1.0, 0.3, robot_visible=False)
    # Perpendicular crossing through the origin, slightly offset to avoid the
    # exact symmetry that deadlocks RVO2.
    pos = np.array([[-4.0, 0.01], [0.0, -4.0]])
    goals = np.array([[4.0, 0.01], [0.0, 4.0]])
    vel = np.zeros((2, 2))
    closest = np.inf
    for _ in range(60):
        vel = crowd.velocities(pos, vel, goals, np.zeros(2), np.zeros(2))
        assert np.all(np.linalg.norm(vel, axis=1) <= 1.0 + 1e-6)
        pos = pos + vel * 0.25
        closest = min(closest, np.linalg.norm(pos[0] - pos[1]))
    assert closest >= 0.6 - 1e-3
    np.testing.assert_allclose(pos, goals, atol=0.05)


@pytest.mark.parametrize("robot_visible", [False, True])
def test_velocity_setters_are_skipped_only_where_rvo2_holds_those_velocities(robot_visible):
    """Passing back the array a call returned (what a kinematic world does)
    skips the humans' velocity setters and gives the same floats as setting
    them; a copy, or the array changed in place, sets them again."""
    n, rng = 6, np.random.default_rng(7)
    pos, vel, goals = _random_scene(rng, n)
    held, fresh = (OrcaCrowd(n, 0.3, 1.0, 0.3, robot_visible, OrcaConfig(), 0.25) for _ in range(2))
    calls = []
    position_setter, velocity_setter, pref_setter = held._solver._setters
    held._solver._setters = (position_setter, lambda i, v: (calls.append(i), velocity_setter(i, v)), pref_setter)
    robot_pos, robot_vel = np.array([0.5, -3.0]), np.array([0.0, 0.6])
    held_vel, fresh_vel = vel, vel.copy()
    for step in range(30):
        if step == 20:  # a world that edits the velocities in place
            held_vel[0] *= 0.5
            fresh_vel[0] *= 0.5
        calls.clear()
        held_vel = held.velocities(pos, held_vel, goals, robot_pos, robot_vel)
        fresh_vel = fresh.velocities(pos, fresh_vel.copy(), goals, robot_pos, robot_vel)
        np.testing.assert_array_equal(held_vel, fresh_vel)
        robot_slot = [n] if robot_visible else []
        assert calls == (list(range(n)) + robot_slot if step in (0, 20) else robot_slot), step
        pos = pos + held_vel * 0.25
        robot_pos = robot_pos + robot_vel * 0.25
