"""The social force crowd against the equations, hand-computed, and in the worlds."""

import math

import numpy as np
import pytest

from mjcrowd.config import EnvConfig, SocialForceConfig
from mjcrowd.env import CrowdNavEnv
from mjcrowd.geometry import closest_approach
from mjcrowd.humans.base import CROWDS, has_tick_hook, make_crowd
from mjcrowd.humans.orca import preferred_velocity
from mjcrowd.humans.social_force import (
    SocialForceCrowd, _complex, _limit, _real, group_force, interaction_force, keep_out_of_walls, wall_force)
from mjcrowd.scenarios import Scenario

A, LAMBDA, GAMMA, N, N_PRIME = 5.1, 2.0, 0.35, 2.0, 3.0  # PySocialForce's defaults


def moussaid(p_i, v_i, p_j, v_j, distance=None):
    """f_ij written out for one pair, scalar by scalar (Moussaïd et al. 2009)."""
    dx, dy = p_j[0] - p_i[0], p_j[1] - p_i[1]
    centre = math.hypot(dx, dy)
    ex, ey = dx / centre, dy / centre
    tx, ty = LAMBDA * (v_i[0] - v_j[0]) + ex, LAMBDA * (v_i[1] - v_j[1]) + ey
    t = math.hypot(tx, ty)
    tx, ty = tx / t, ty / t
    b = GAMMA * t
    theta = math.atan2(ey, ex) - math.atan2(ty, tx)  # from t̂ to e
    theta = (theta + math.pi) % (2 * math.pi) - math.pi
    d = centre - 0.6 if distance is None else distance  # the gap between two 0.3 m bodies
    slowing = -A * math.exp(-d / b - (N_PRIME * b * theta) ** 2)
    sideways = -A * math.copysign(1.0, theta) * math.exp(-d / b - (N * b * theta) ** 2) if theta else 0.0
    return np.array([slowing * tx - sideways * ty, slowing * ty + sideways * tx])


def _pair_forces(positions, velocities):
    positions, velocities = np.asarray(positions, float), np.asarray(velocities, float)
    return interaction_force(positions, velocities, 0.3, positions, velocities, np.full(len(positions), 0.3),
                             SocialForceConfig())


def test_head_on_pair_by_hand():
    # i walking +x at 1 m/s, j at rest 2 m ahead (gap 1.4 m): e = (1, 0),
    # t = (3, 0), B = 1.05, θ = 0: f = -A exp(-1.4 / 1.05) along x, no sideways force.
    forces = _pair_forces([[0, 0], [2, 0]], [[1, 0], [0, 0]])
    expected = 5.1 * math.exp(-1.4 / 1.05)
    np.testing.assert_allclose(forces, [[-expected, 0.0], [expected, 0.0]], atol=1e-12)
    assert expected == pytest.approx(1.34435, abs=1e-5)


def test_oblique_pair_by_hand():
    # i walks +y at 1 m/s, j stands at (1, 1), ahead on its right: e = (1, 1)/√2,
    # t = (0.7071, 2.7071), |t| = 2.7979, B = 0.97928, θ = 45° − 75.36° = −0.5299 rad.
    forces = _pair_forces([[0, 0], [1, 1]], [[0, 1], [0, 0]])
    t = math.hypot(0.5 ** 0.5, 2 + 0.5 ** 0.5)
    b, theta = 0.35 * t, math.atan2(1, 1) - math.atan2(2 + 0.5 ** 0.5, 0.5 ** 0.5)
    assert (t, b, theta) == pytest.approx((2.79793, 0.979276, -0.529903), abs=1e-5)
    gap = math.sqrt(2) - 0.6
    slowing = -5.1 * math.exp(-gap / b - (3 * b * theta) ** 2)
    sideways = 5.1 * math.exp(-gap / b - (2 * b * theta) ** 2)  # -sign(θ) = +1: to t̂'s left
    tx, ty = 0.5 ** 0.5 / t, (2 + 0.5 ** 0.5) / t
    np.testing.assert_allclose(forces[0], [slowing * tx - sideways * ty, slowing * ty + sideways * tx], atol=1e-12)
    assert forces[0, 0] < 0  # i steps left, away from j on its right
    np.testing.assert_allclose(forces[1], moussaid([1, 1], [0, 0], [0, 0], [0, 1]), atol=1e-12)


def test_three_bodies_superpose():
    rng = np.random.default_rng(3)
    positions, velocities = rng.uniform(-2, 2, (3, 2)), rng.uniform(-1, 1, (3, 2))
    forces = _pair_forces(positions, velocities)
    for i in range(3):
        expected = sum(moussaid(positions[i], velocities[i], positions[j], velocities[j]) for j in range(3) if j != i)
        np.testing.assert_allclose(forces[i], expected, atol=1e-12)


def test_robot_repels_from_its_surface():
    """A 0.42 m robot 2.12 m away pushes as a 0.3 m human 2 m away would: the same gap."""
    config = SocialForceConfig()
    robot = interaction_force(np.array([[0.0, 0.0]]), np.array([[1.0, 0.2]]), 0.3, np.array([[2.12, 0.0]]),
                              np.array([[0.0, 0.0]]), np.array([0.42]), config, self_index=False)
    np.testing.assert_allclose(robot[0], moussaid([0, 0], [1, 0.2], [2, 0], [0, 0]), atol=1e-12)
    np.testing.assert_allclose(robot[0], moussaid([0, 0], [1, 0.2], [2.12, 0], [0, 0], distance=1.4), atol=1e-12)


def test_wall_force_by_hand():
    config = SocialForceConfig()
    walls = np.array([[-1.0, 0.0, 1.0, 0.0]])
    # 0.5 m above the middle: 10 exp(-(0.5 - 0.3) / 0.2) = 10 / e, straight up.
    np.testing.assert_allclose(wall_force(np.array([[0.0, 0.5]]), 0.3, walls, config), [[0.0, 10 / math.e]])
    # Beyond the end (1, 0): from the end point, along (1, 0.5) / |..|.
    got = wall_force(np.array([[2.0, 0.5]]), 0.3, walls, config)[0]
    d = math.hypot(1.0, 0.5)
    np.testing.assert_allclose(got, 10 * math.exp(-(d - 0.3) / 0.2) * np.array([1.0, 0.5]) / d)
    # Two walls add up; none gives nothing.
    both = wall_force(np.array([[0.0, 0.5]]), 0.3, np.vstack([walls, [[-1.0, 1.0, 1.0, 1.0]]]), config)
    np.testing.assert_allclose(both, [[0.0, 0.0]], atol=1e-12)
    assert not wall_force(np.array([[0.0, 0.5]]), 0.3, np.zeros((0, 4)), config).any()


def test_wall_force_from_a_thick_wall_and_a_pillar_by_hand():
    config = SocialForceConfig()
    # A 0.1 m thick wall (capsule radius 0.05) along y = 0; a human 0.6 m above its
    # axis has a 0.25 m gap: 10 exp(-0.25 / 0.2), straight up.
    wall = np.array([[-1.0, 0.0, 1.0, 0.0, 0.05]])
    np.testing.assert_allclose(wall_force(np.array([[0.3, 0.6]]), 0.3, wall, config),
                               [[0.0, 10 * math.exp(-1.25)]], atol=1e-12)
    # A pillar of radius 0.2 at (1, 1), a human at (1, 2): gap 1 - 0.2 - 0.3 = 0.5, along +y;
    # the same human at (1.6, 1.8): from the centre, along (0.6, 0.8), gap 0.5 too.
    pillar = np.array([[1.0, 1.0, 1.0, 1.0, 0.2]])
    got = wall_force(np.array([[1.0, 2.0], [1.6, 1.8]]), 0.3, pillar, config)
    np.testing.assert_allclose(got, 10 * math.exp(-2.5) * np.array([[0.0, 1.0], [0.6, 0.8]]), atol=1e-12)
    # Inside the wall's body the gap counts as 0: the full strength.
    np.testing.assert_allclose(wall_force(np.array([[0.0, 0.2]]), 0.3, wall, config), [[0.0, 10.0]], atol=1e-12)


def test_keep_out_of_walls_removes_only_the_push_into_a_wall():
    wall = np.array([[-1.0, 0.0, 1.0, 0.0, 0.05]])
    at = np.array([[0.0, 0.45], [0.0, 3.0]])
    # The first would end 0.2 m from the axis (inside the disc-plus-wall 0.35): it keeps
    # its +x part only; the second is far and keeps all of it.
    v = keep_out_of_walls(at, np.array([[1.0, -1.0], [1.0, -1.0]]), 0.25, 0.3, wall)
    np.testing.assert_allclose(v, [[1.0, 0.0], [1.0, -1.0]])
    # Walking away from the wall, or along it clear of it, is never changed.
    away = np.array([[0.5, 0.5], [1.0, 0.0]])
    np.testing.assert_allclose(keep_out_of_walls(np.array([[0.0, 0.4], [0.0, 0.5]]), away, 0.25, 0.3, wall), away)


def test_the_crowd_takes_the_scenarios_obstacles_at_reset():
    crowd = make_crowd(EnvConfig(crowd="social-force", scenario="doorway", n_humans=10))
    assert len(crowd.walls) == 0
    env = CrowdNavEnv(crowd="social-force", scenario="doorway", n_humans=10)
    env.reset(seed=1000)
    np.testing.assert_array_equal(env.crowd.walls, env.scenario.obstacle_map.capsules)
    assert len(env.crowd.walls) == 2


def test_group_forces_by_hand():
    config = SocialForceConfig()
    # Humans 0, 1, 2 in group 0, human 3 alone. Centre of mass (1, 0): human 0 at
    # (-0.5, 0) is 1.5 m from it, beyond (3 - 1)/2 = 1 m, so pulled +x at 3 m/s²;
    # humans 1 and 2, 0.4 m apart (< 0.55 m), push each other apart at 1 m/s²
    # and are 0.78 m from the centre: no pull. The loner feels nothing.
    positions = np.array([[-0.5, 0.0], [1.75, 0.2], [1.75, -0.2], [1.0, 0.0]])
    forces = group_force(positions, [0, 0, 0, -1], config)
    np.testing.assert_allclose(forces, [[3.0, 0.0], [0.0, 1.0], [0.0, -1.0], [0.0, 0.0]], atol=1e-12)
    # A pair 3 m apart: each pulled towards the midpoint, 1.5 m away (> 0.5 m).
    np.testing.assert_allclose(group_force(np.array([[0.0, 0.0], [0.0, 3.0]]), [4, 4], config),
                               [[0.0, 3.0], [0.0, -3.0]], atol=1e-12)
    assert not group_force(positions, [-1, -1, -1, -1], config).any()


def _pair_walk(groups, steps=60):
    """Two humans 2.4 m apart side by side, walking to goals 2.4 m apart; a
    third crosses between them. Their largest separation."""
    scenario = Scenario(seed=0, robot_start=np.array([20.0, 20.0]), robot_goal=np.array([20.0, 24.0]),
                        robot_heading=0.0, human_starts=np.array([[-1.2, -4.0], [1.2, -4.0], [-4.0, 0.0]]),
                        human_goals=np.array([[-1.2, 4.0], [1.2, 4.0], [4.0, 0.0]]), human_groups=groups)
    crowd = _crowd(3)
    crowd.reset(scenario, np.random.default_rng(0))
    path = _walk(crowd, scenario.human_starts.copy(), scenario.human_goals, FAR, steps)
    return np.hypot(*(path[:, 0] - path[:, 1]).T)


def test_a_walking_group_keeps_together_and_nobody_is_grouped_by_default():
    alone, together = _pair_walk(None), _pair_walk(np.array([0, 0, -1]))
    # Apart they keep their 2.4 m; together they close to within (2 - 1)/2 m of their
    # midpoint, about 1 m apart, and keep near it (the pull switches on and off there).
    assert alone.min() > 2.3
    assert together[20:].mean() < 1.2 and together[20:].max() < 1.6 and together.min() > 0.6
    np.testing.assert_array_equal(_pair_walk(np.array([0, 1, 2])), alone)  # groups of one: no group force
    with pytest.raises(ValueError, match="human_groups"):
        Scenario(seed=0, robot_start=np.zeros(2), robot_goal=np.ones(2), robot_heading=0.0,
                 human_starts=np.zeros((2, 2)), human_goals=np.ones((2, 2)), human_groups=np.array([0.5, 1.0]))


def test_slower_walkers_of_a_scenario_walk_slower():
    scenario = Scenario(seed=0, robot_start=np.zeros(2), robot_goal=np.ones(2), robot_heading=0.0,
                        human_starts=np.array([[0.0, 0.0], [0.0, 5.0]]),
                        human_goals=np.array([[20.0, 0.0], [20.0, 5.0]]), human_speed_scale=np.array([1.0, 0.5]))
    crowd = _crowd(2)
    crowd.reset(scenario, np.random.default_rng(0))
    path = _walk(crowd, scenario.human_starts.copy(), scenario.human_goals, FAR, 40)
    speeds = np.hypot(*(path[-1] - path[-2]).T) / 0.25
    np.testing.assert_allclose(speeds, [1.0, 0.5], atol=1e-6)


def _crowd(n=1, robot_radius=0.3, **kwargs):
    return SocialForceCrowd(n, 0.3, 1.0, robot_radius, **kwargs)


FAR = np.array([100.0, 100.0])


def test_goal_drive_is_orcas_preferred_velocity():
    crowd = _crowd(2)
    positions, goals = np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([[3.0, 4.0], [1.3, 1.4]])
    expected = [preferred_velocity(p, g) for p, g in zip(positions, goals)]
    np.testing.assert_allclose(crowd.desired_velocities(positions, goals), expected)
    # From rest, far from all: v = dt · (v0 / τ) = 0.25 · 2 · (0.6, 0.8).
    got = crowd.velocities(positions[:1].repeat(2, 0) + [[0, 0], [50, 0]], np.zeros((2, 2)),
                           goals[:1].repeat(2, 0) + [[0, 0], [50, 0]], FAR, np.zeros(2))
    np.testing.assert_allclose(got[0], [0.3, 0.4], atol=1e-9)


def test_force_and_speed_limits():
    config = SocialForceConfig()
    # A human touching a wall, at its goal: 10 m/s² from the wall, limited to max_acceleration.
    crowd = _crowd(1, walls=[[-1.0, 0.0, 1.0, 0.0]])
    at_wall = np.array([[0.0, 0.3]])
    np.testing.assert_allclose(crowd.accelerations(at_wall, np.zeros((1, 2)), at_wall, FAR, np.zeros(2)),
                               [[0.0, config.max_acceleration]], atol=1e-12)
    crowd = _crowd(2)
    # Pushed from behind at speed: never faster than 1.3 v_pref.
    fast = crowd.velocities(np.array([[0.0, 0.0], [5.0, 0.0]]), np.array([[1.29, 0.0], [0.0, 0.0]]),
                            np.array([[10.0, 0.0], [5.0, 0.0]]), np.array([-0.45, 0.0]), np.array([1.0, 0.0]))
    assert np.hypot(*fast[0]) == pytest.approx(1.3)


def _walk(crowd, positions, goals, robot_pos, steps, dt=0.25):
    """The holonomic world's rule: each step the crowd's velocities held for dt."""
    velocities, path = np.zeros_like(positions), [positions.copy()]
    for _ in range(steps):
        velocities = crowd.velocities(positions, velocities, goals, robot_pos, np.zeros(2))
        positions = positions + dt * velocities
        path.append(positions.copy())
    return np.array(path)


def test_a_human_walks_round_a_standing_robot_and_stays_at_its_goal():
    crowd = _crowd(1, robot_radius=0.42)
    path = _walk(crowd, np.array([[0.05, -3.0]]), np.array([[0.0, 3.0]]), np.zeros(2), 120)
    gap = np.hypot(*path[:, 0].T) - 0.42 - 0.3
    assert gap.min() > 0.0
    np.testing.assert_allclose(path[-1, 0], [0.0, 3.0], atol=0.02)
    # The same human ignoring the robot (ORCA blind) would walk straight through it.
    assert np.abs(path[:, 0, 0]).max() > 0.3


# The corridor family's walls (mjcrowd/scenes/corridor.toml): axes at y = ±1.4, 0.1 m thick, 2.7 m clear.
CORRIDOR_WALLS = np.array([[-7.0, -1.4, 7.0, -1.4, 0.05], [-7.0, 1.4, 7.0, 1.4, 0.05]])


def test_in_the_corridor_the_wall_outpushes_a_moving_robot_at_close_range():
    """Why social-force humans walk into the robot in the corridor (docs/social-metrics.md).

    A human 0.6 m to the side of a 0.3 m robot on the centreline (the least
    offset at which the two discs pass) and 1 m ahead of it, walking at it
    at 1 m/s. The near wall's surface is 1.4 − 0.05 − 0.6 − 0.3 = 0.45 m
    away: 10 exp(−0.45 / 0.2) = 1.054 m/s² towards the centre, less the far
    wall's 10 exp(−1.65 / 0.2) = 0.003. The robot's push sideways is
    Moussaïd's, by hand: e = (−1, −0.6)/1.1662, gap 0.5662 m.
    - Robot at 1 m/s towards the human: t = 2·(−2, 0) + e, |t| = 4.8847,
      B = 1.7096, θ = 0.4349 rad; sideways 5.1 exp(−0.5662/B − (2Bθ)²) =
      0.401 (the slowing term adds 0.003 sideways): the wall wins 2.6 : 1.
    - Robot standing: |t| = 2.9034, B = 1.0162, θ = 0.3623 rad: 1.825, the
      robot wins. The faster the closing speed, the narrower the
      interaction's cone (its width in θ is 1/(nB)).
    """
    env = CrowdNavEnv(scenario="corridor")
    env.reset(seed=1000)
    np.testing.assert_array_equal(env.scenario.obstacle_map.capsules, CORRIDOR_WALLS)
    config = SocialForceConfig()
    human, walking = np.array([[1.0, 0.6]]), np.array([[-1.0, 0.0]])
    wall = wall_force(human, 0.3, CORRIDOR_WALLS, config)[0]
    assert wall[1] == pytest.approx(-(10 * math.exp(-2.25) - 10 * math.exp(-8.25)), abs=1e-12)
    assert wall[1] == pytest.approx(-1.0514, abs=1e-4)
    pushes = {}
    for robot_speed in (1.0, 0.0):
        force = interaction_force(human, walking, 0.3, np.zeros((1, 2)), np.array([[robot_speed, 0.0]]),
                                  np.array([0.3]), config, self_index=False)[0]
        np.testing.assert_allclose(force, moussaid([1.0, 0.6], [-1.0, 0.0], [0.0, 0.0], [robot_speed, 0.0]),
                                   atol=1e-12)
        pushes[robot_speed] = force[1]
    assert pushes[1.0] == pytest.approx(0.4017, abs=1e-4)
    assert pushes[0.0] == pytest.approx(1.8248, abs=1e-4)
    assert pushes[1.0] < -wall[1] < pushes[0.0]


def _oncoming(y0: float, walls, dt: float = 0.25) -> float:
    """The smallest gap of one social-force human walking from (3, y0) to
    (−8, y0) past a straight robot going +x at 1 m/s from (−5.5, 0), as the
    holonomic world moves them (continuous check over each step)."""
    crowd = _crowd(1, walls=walls)
    p, v, goal = np.array([[3.0, y0]]), np.zeros((1, 2)), np.array([[-8.0, y0]])
    robot, robot_vel, gap = np.array([-5.5, 0.0]), np.zeros(2), np.inf
    for _ in range(48):
        v = crowd.velocities(p, v, goal, robot, robot_vel)
        robot_vel = np.array([1.0, 0.0])
        gap = min(gap, float(closest_approach(p - robot, p + dt * v - robot - dt * robot_vel)[0]) - 0.6)
        p, robot = p + dt * v, robot + dt * robot_vel
    return gap


@pytest.mark.parametrize("y0", [0.3, 0.6, 0.9])
def test_corridor_walls_steer_an_oncoming_human_into_a_straight_robot(y0):
    """The model's behaviour, not a defect of the code (docs/social-metrics.md):
    alone on the open floor the human passes the robot; between the
    corridor's walls, from any lateral start, the walls hold it within
    ~0.5 m of the centreline, where a 0.3 m robot on it takes 0.6 m, and it
    is hit."""
    assert _oncoming(y0, CORRIDOR_WALLS) < -0.1
    assert _oncoming(y0, np.zeros((0, 5))) > 0.15


def _crosses(a, b, wall) -> bool:
    """Whether the move a -> b crosses the segment ``wall``."""
    def side(p, q, r):
        return np.sign((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))
    w1, w2 = wall[:2], wall[2:]
    return side(a, b, w1) != side(a, b, w2) and side(w1, w2, a) != side(w1, w2, b)


def test_a_crowd_of_ten_in_a_doorway_never_passes_through_the_wall():
    # A wall along y = 0 with a 1.1 m door at |x| < 0.55; five humans each way.
    walls = np.array([[-6.0, 0.0, -0.55, 0.0], [0.55, 0.0, 6.0, 0.0]])
    crowd = _crowd(10, walls=walls)
    xs = np.linspace(-1.0, 1.0, 5)
    starts = np.vstack([np.column_stack([xs, np.full(5, -3.0)]), np.column_stack([xs + 0.1, np.full(5, 3.0)])])
    goals = np.column_stack([np.zeros(10), -starts[:, 1]])  # straight through the door
    path = _walk(crowd, starts, goals, FAR, 240)
    for a, b in zip(path[:-1], path[1:]):
        for i in range(10):
            assert not any(_crosses(a[i], b[i], wall) for wall in walls), f"human {i} walked through a wall"
    through = np.sign(path[-1, :, 1]) != np.sign(starts[:, 1])
    # Two counter-flows jam a door one body wide; some get through, none through the wall.
    assert through.sum() >= 2


def _walls_crossed(before, after, walls) -> int:
    return sum(_crosses(a, b, wall[:4]) for a, b in zip(before, after) for wall in walls)


@pytest.mark.parametrize("world, seeds, steps", [("holonomic", 12, 96), ("unicycle", 3, 96), ("mujoco", 1, 40)])
def test_ten_social_force_humans_in_the_doorway_family_never_pass_through_its_wall(world, seeds, steps):
    """The family's own walls (thick capsules) reach the crowd in every world:
    no human's centre crosses a wall's axis in any step, and in the kinematic
    worlds (which do not stop bodies) no human's disc even enters a wall."""
    env = CrowdNavEnv(world=world, crowd="social-force", scenario="doorway", n_humans=10)
    radius, through = env.config.human.radius, 0
    for seed in range(seeds):
        env.reset(seed=1000 + seed)
        obstacles = env.scenario.obstacle_map
        before = env.world.state.human_positions.copy()
        start_side = np.sign(before[:, 1])
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(np.zeros(2))
            after = env.world.state.human_positions.copy()
            assert _walls_crossed(before, after, obstacles.capsules) == 0, f"seed {1000 + seed}: through a wall"
            if world != "mujoco":
                assert (obstacles.clearance(after) - radius).min() > -1e-9, f"seed {1000 + seed}: into a wall"
            before = after
            if terminated or truncated:
                break
        through += (np.sign(before[:, 1]) != start_side).sum()
    env.close()
    if world == "holonomic":
        assert through >= 1  # the door is used, not only the wall avoided


def test_registered_and_deterministic():
    assert CROWDS.is_builtin("social-force")
    env_config = EnvConfig(crowd="social-force")
    crowd = make_crowd(env_config)
    assert isinstance(crowd, SocialForceCrowd) and has_tick_hook(crowd)
    assert crowd.robot_radius == 0.3
    assert make_crowd(EnvConfig(crowd="social-force", footprint=True)).robot_radius == pytest.approx(0.4216, abs=1e-4)
    runs = []
    for _ in range(2):
        env = CrowdNavEnv(crowd="social-force")
        env.reset(seed=1003)
        runs.append([env.step(np.array([0.0, 0.25]))[0]["humans"].tobytes() for _ in range(12)])
    assert runs[0] == runs[1]


def test_mujoco_humans_react_every_tick_and_keep_off_a_standing_robot():
    """The model runs at the tick (its own velocities, the servos' targets):
    one human walking at the robot, standing still, never touches it;
    a blind ORCA human does."""
    scenario = Scenario(seed=5, robot_start=np.array([0.0, 0.0]), robot_goal=np.array([0.0, 4.0]),
                        robot_heading=math.pi / 2, human_starts=np.array([[0.1, -3.5]]),
                        human_goals=np.array([[0.0, 3.5]]))
    contacts = {}
    for crowd in ("social-force", "orca"):
        env = CrowdNavEnv(world="mujoco", n_humans=1, crowd=crowd, collision_source="contact")
        env.reset(options={"scenario": scenario})
        calls = []
        if crowd == "social-force":
            tick = env.world.human_tick
            env.world.human_tick = lambda *args: calls.append(args[0]) or tick(*args)
        touched = False
        for _ in range(40):
            _, _, terminated, _, info = env.step(np.zeros(2))
            touched |= info["contact"]
            if terminated:
                break
        contacts[crowd] = touched
        if crowd == "social-force":
            assert len(calls) == 40 * env.world.control_ticks
            np.testing.assert_allclose(np.diff(calls), env.world.tick_dt)
            assert env.world.state.human_positions[0, 1] > 2.5  # went round and on to its goal
        env.close()
    assert contacts == {"social-force": False, "orca": True}


def test_step_velocities_leave_the_tick_state_alone():
    crowd = _crowd(1)
    crowd.reset(None, np.random.default_rng(0))
    args = (np.array([[0.0, 0.0]]), np.array([[0.5, 0.0]]), np.array([[3.0, 0.0]]), FAR, np.zeros(2))
    crowd.velocities(*args)
    first = crowd.tick_velocities(0.0, *args)
    np.testing.assert_allclose(first, [[0.01 * 2.0, 0.0]], atol=1e-12)  # from rest (not from the 0.5 read), one tick


def test_a_step_with_walls_is_its_force_then_its_keep_out_bit_for_bit():
    """``advance`` finds the humans' wall offsets once for the force and the
    keep-out; it gives what the two public steps, each finding its own, give:
    accelerations, v + h·a at most the top speed, ``keep_out_of_walls``.
    Random crowds beside random walls, some humans on a wall's end, some
    steps into a wall."""
    rng = np.random.default_rng(3)
    kept_out = 0
    for case in range(60):
        walls = rng.normal(size=(int(rng.integers(1, 5)), 5)) * 2
        walls[:, 4] = np.abs(walls[:, 4]) * 0.1
        n = int(rng.integers(1, 11))
        crowd = SocialForceCrowd(n, 0.3, 1.0, 0.3, walls=walls)
        pos, vel = rng.normal(size=(n, 2)) * 2, rng.normal(size=(n, 2)) * 2
        pos[0] = walls[0, :2] if case % 3 == 0 else pos[0]
        goals, robot_pos, robot_vel = rng.normal(size=(n, 2)) * 4, rng.normal(size=2), rng.normal(size=2)
        got = crowd.advance(0.25, pos, vel, goals, robot_pos, robot_vel)
        a = crowd.accelerations(pos, vel, goals, robot_pos, robot_vel)
        v = _real(_limit(_complex(vel) + 0.25 * _complex(a), crowd.max_speed))  # the model's complex arithmetic
        expected = keep_out_of_walls(pos, v, 0.25, 0.3, walls)
        np.testing.assert_array_equal(got, expected)
        kept_out += not np.array_equal(expected, v)
    assert kept_out > 5  # the keep-out acted, not only the force


def _numpy_wall_terms(z, zv, step, radius, walls, config):
    """The wall force and the keep-out as the vectorised numpy code wrote
    them before the kernels (the reference for the model, to rounding)."""
    a, b, r = _complex(walls[:, 0:2]), _complex(walls[:, 2:4]), walls[:, 4]
    ab = b - a
    inverse = 1.0 / np.maximum(np.abs(ab) ** 2, 1e-9)
    normal = 1j * ab / np.sqrt(np.maximum(np.abs(ab) ** 2, 1e-9))

    def offsets(at):
        start = at[:, None] - a[None]
        along = ((start * ab.conjugate()).real * inverse).clip(0.0, 1.0)
        away = start - along * ab
        return np.abs(away), away

    distance, away = offsets(z)
    unit = np.where(distance <= 1e-9, normal[None], away / np.maximum(distance, 1e-9))
    force = (config.obstacle_strength * np.exp(-np.maximum(distance - radius - r, 0.0) / config.obstacle_sigma)
             * unit).sum(axis=1)
    hits = offsets(z + step * zv)[0] < radius + r
    for k in range(len(walls)):
        inward = np.minimum((zv * unit[:, k].conjugate()).real, 0.0)
        zv = np.where(hits[:, k], zv - inward * unit[:, k], zv)
    return force, zv


def test_the_wall_kernels_compiled_and_in_python_give_the_same_doubles(monkeypatch):
    """``mjcrowd.humans.wall_kernels``: the numba kernels and the same source
    run as plain Python agree bit for bit, and both give the vectorised
    model to rounding. Random crowds beside random walls, some humans on a
    wall's axis (its left normal), some steps into a wall."""
    from mjcrowd.humans import wall_kernels
    from mjcrowd.humans.social_force import Walls

    monkeypatch.setenv("MJCROWD_JIT", "1")
    if wall_kernels.compiled() is None:
        pytest.skip("numba may not run here (mjcrowd.jit.enabled)")
    rng = np.random.default_rng(7)
    config = SocialForceConfig()
    kept_out = 0
    for case in range(80):
        walls = rng.normal(size=(int(rng.integers(1, 6)), 5)) * 2
        walls[:, 4] = np.abs(walls[:, 4]) * 0.1
        if case % 5 == 0:
            walls[0, 2:4] = walls[0, 0:2]  # a pillar: a point and its radius
        n = int(rng.integers(1, 12))
        z, zv = _complex(rng.normal(size=(n, 2)) * 2), _complex(rng.normal(size=(n, 2)) * 2)
        if case % 3 == 0:
            z[0] = complex(*walls[0, :2])  # on the axis
        compiled, python = Walls(walls), Walls(walls)
        python._kernels = lambda: None
        assert compiled._kernels() is not None
        results = []
        for w in (compiled, python):
            force, outward = w.force_and_outward(z, 0.3, config)
            results.append((force, outward, w.keep_out(z, zv, 0.25, 0.3, outward)))
        for got, want in zip(*results):
            np.testing.assert_array_equal(got, want)
        force, velocity = _numpy_wall_terms(z, zv, 0.25, 0.3, walls, config)
        np.testing.assert_allclose(results[0][0], force, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(results[0][2], velocity, rtol=1e-12, atol=1e-12)
        kept_out += not np.array_equal(velocity, zv)
    assert kept_out > 5  # the keep-out acted, not only the force
