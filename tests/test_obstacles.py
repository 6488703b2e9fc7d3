"""Static obstacles: their geometry, collisions in every world, ORCA and the observation."""

import math

import numpy as np
import pytest

from mjcrowd.env.crowdnav import CrowdNavEnv
from mjcrowd.evaluation.metrics import EpisodeRecord
from mjcrowd.few_capsules import FEW_CAPSULES
from mjcrowd.obstacles import Circle, ObstacleMap, Polygon, Segment
from mjcrowd.policies import make_policy
from mjcrowd.scenarios import Scenario, circle_crossing

WALL = Segment((-5.0, 0.0), (5.0, 0.0), thickness=0.1)


def test_swept_check_catches_a_step_that_jumps_over_a_thin_wall():
    walls = ObstacleMap((WALL,))
    # Neither end is near the wall; the motion crosses it.
    assert walls.clearance([(0.0, -0.5), (0.0, 0.5)]).min() == pytest.approx(0.45)
    assert walls.swept_clearance((0.0, -0.5), (0.0, 0.5)) == pytest.approx(-0.05)
    assert walls.swept_clearance((0.0, -1.0), (0.0, -0.5)) == pytest.approx(0.45)
    # Past the wall's end: the gap to its rounded cap.
    assert walls.swept_clearance((6.0, -1.0), (6.0, 1.0)) == pytest.approx(0.95)
    pillar = ObstacleMap((Circle((1.0, 1.0), 0.5),))
    assert pillar.swept_clearance((-1.0, 1.0), (3.0, 1.0)) == pytest.approx(-0.5)
    assert ObstacleMap(()).swept_clearance((0, 0), (1, 1)) == math.inf


def test_one_piece_swept_check_is_the_polylines_bit_for_bit():
    """The holonomic world's one-piece fast path gives what the general
    polyline check gives on the same two points, bit for bit."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        capsules = rng.normal(size=(int(rng.integers(1, 9)), 5)) * 3
        capsules[:, 4] = np.abs(capsules[:, 4]) * 0.1
        pillars = rng.random(len(capsules)) < 0.3
        capsules[pillars, 2:4] = capsules[pillars, 0:2]
        obstacles = ObstacleMap.from_capsules(capsules)
        for _ in range(10):
            p = rng.normal(size=2) * 4
            q = p + rng.normal(size=2) * rng.choice([0.0, 0.05, 0.3, 3.0])
            assert obstacles.swept_clearance(p, q) == obstacles._polyline_clearance(np.stack([p, q]))


def test_few_capsules_float_path_is_the_numpy_paths_bit_for_bit():
    """The Python-float check of a few capsules (mjcrowd.few_capsules) gives
    what both numpy checks give, bit for bit: random maps up to FEW_CAPSULES
    capsules, pillars, standing still, tiny and long steps, steps across axes,
    and on a half-metre grid the exact ties (an end on an axis, parallel
    axes) that random floats never hit."""
    rng = np.random.default_rng(11)
    crossings = 0
    for case in range(400):
        grid = case % 3 == 0
        snap = (lambda x: np.round(2.0 * x) / 2.0) if grid else (lambda x: x)
        capsules = snap(rng.normal(size=(int(rng.integers(1, FEW_CAPSULES + 1)), 5)) * rng.choice([0.5, 3.0]))
        capsules[:, 4] = np.abs(capsules[:, 4]) * 0.1
        pillars = rng.random(len(capsules)) < 0.3
        capsules[pillars, 2:4] = capsules[pillars, 0:2]
        obstacles = ObstacleMap.from_capsules(capsules)
        assert obstacles._few is not None
        for _ in range(20):
            p = snap(rng.normal(size=2) * 3)
            q = p + snap(rng.normal(size=2) * rng.choice([0.0, 1e-9, 0.05, 0.3, 3.0]))
            fast = obstacles._few.piece_clearance(*p.tolist(), *q.tolist())
            assert type(fast) is float
            assert fast == obstacles._piece_clearance(p, q) == obstacles._polyline_clearance(np.stack([p, q]))
            assert obstacles.swept_clearance(p, q) == fast == obstacles.swept_clearance_path(np.stack([p, q]))
            crossings += bool((fast == -capsules[:, 4]).any())  # 0 - r: a step across an axis
    assert crossings > 100  # the crossing branch was taken, not only end distances
    assert ObstacleMap.from_capsules(rng.normal(size=(FEW_CAPSULES + 1, 5)))._few is None  # numpy beyond


def test_ray_ranges_are_exact_on_walls_and_pillars():
    walls = ObstacleMap((WALL, Circle((0.0, -3.0), 0.5)))
    directions = np.array([[0.0, 1.0], [0.0, -1.0], [1.0, 0.0], [math.sqrt(0.5), math.sqrt(0.5)]])
    ranges = walls.ray_ranges((0.0, -1.0), directions)
    np.testing.assert_allclose(ranges[:2], [0.95, 1.5])  # the wall's face, the pillar's
    assert ranges[2] == math.inf
    assert ranges[3] == pytest.approx(0.95 * math.sqrt(2.0))


def test_rvo_polygons_are_counter_clockwise_and_cover_the_capsules():
    walls = ObstacleMap((WALL, Circle((2.0, 2.0), 0.3), Polygon(((0, 0), (0, 1), (1, 1)))))
    for polygon in walls.rvo_polygons():
        p = np.array(polygon)
        area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
        assert area > 0.0
    rectangle = np.array(walls.rvo_polygons()[0])
    assert rectangle[:, 0].min() == pytest.approx(-5.05) and rectangle[:, 1].max() == pytest.approx(0.05)


def test_crowdnav_cases_carry_no_obstacles():
    scenario = circle_crossing(1000, 5)
    assert scenario.obstacles == () and len(scenario.obstacle_map) == 0


def _through_the_wall(world: str) -> dict:
    env = CrowdNavEnv(world=world, scenario="doorway", n_humans=5)
    # The robot drives straight north at x = -3, where the doorway's wall is solid.
    scenario = Scenario.from_positions((-3.0, -3.0), (-3.0, 3.0), [(5, -5), (5.5, -4), (5, 4), (5.5, 5), (-5, 5)],
                                       obstacles=_doorway_walls())
    observation, _ = env.reset(options={"scenario": scenario})
    straight = make_policy("straight")
    try:
        for _ in range(40):
            observation, _, terminated, truncated, info = env.step(straight.act(observation))
            if terminated or truncated:
                return info
    finally:
        env.close()
    return info


def _doorway_walls():
    from mjcrowd.scenes import draw_case, load_family

    return draw_case(load_family("doorway"), 1000, 5).obstacles


@pytest.mark.parametrize("world", ["holonomic", "unicycle", "mujoco"])
def test_a_straight_robot_into_a_wall_is_an_obstacle_collision(world):
    info = _through_the_wall(world)
    assert info["event"] == "collision"
    assert info["collision_with"] == "obstacle"
    assert not info["disc_collision"] and not info["contact"]  # no human involved
    assert info["obstacle_gap"] < 0.05


def test_mujoco_wall_stops_the_robot_by_contact():
    """The pool's geoms are real walls: with the disc rule off, contact ends it."""
    env = CrowdNavEnv(world="mujoco", scenario="doorway", n_humans=5, collision_source="contact")
    scenario = Scenario.from_positions((-3.0, -2.0), (-3.0, 3.0), [(5, -5), (5.5, -4), (5, 4), (5.5, 5), (-5, 5)],
                                       obstacles=_doorway_walls())
    observation, _ = env.reset(options={"scenario": scenario})
    straight = make_policy("straight")
    for _ in range(40):
        observation, _, terminated, _, info = env.step(straight.act(observation))
        if terminated:
            break
    assert info["collision_with"] == "obstacle"
    # The chassis touched the wall's face (y = -0.05), within its half-length.
    assert -0.5 < env.unwrapped.world.state.robot_position[1] < -0.2
    env.close()


def test_no_obstacles_means_no_obstacle_entries_and_no_collisions_with_them():
    env = CrowdNavEnv()
    observation, info = env.reset(seed=1000)
    assert observation["obstacles"].shape == (0, 5) and observation["obstacles_mask"].shape == (0,)
    assert env.observation_space["obstacles"].shape == (0, 5) and env.observation_space.contains(observation)
    assert info["obstacle_gap"] == math.inf and info["collision_with"] is None
    env.close()


def test_the_observation_carries_the_obstacles_in_its_space():
    env = CrowdNavEnv(scenario="intersection")
    observation, _ = env.reset(seed=1000)
    assert observation["obstacles"].shape == (8, 5)
    assert observation["obstacles_mask"].all()
    assert env.observation_space.contains(observation)
    np.testing.assert_array_equal(observation["obstacles"], env.unwrapped.scenario.obstacle_map.capsules)
    env.close()


def test_orca_humans_never_walk_into_the_doorway_wall():
    env = CrowdNavEnv(scenario="doorway", n_humans=10)
    walls = None
    for seed in (1000, 1001):
        observation, _ = env.reset(seed=seed)
        walls = env.unwrapped.scenario.obstacle_map
        policy = make_policy("orca")
        passed = 0
        while True:
            observation, _, terminated, truncated, _ = env.step(policy.act(observation))
            humans = env.unwrapped.world.state.human_positions
            assert walls.clearance(humans).min() > 0.3 - 0.02  # a human's disc stays outside
            passed = max(passed, int((np.sign(humans[:, 1]) != np.sign(env.unwrapped.scenario.human_starts[:, 1])).sum()))
            if terminated or truncated:
                break
        assert passed >= 1  # and they do get through the door
    env.close()


def test_the_orca_robot_reads_walls_from_the_observation():
    """Straight at a wall with no human near: ORCA with the map does not hit it."""
    env = CrowdNavEnv(scenario="doorway", n_humans=5)
    scenario = Scenario.from_positions((-3.0, -3.0), (-3.0, 3.0), [(5, -5), (5.5, -4), (5, 4), (5.5, 5), (-5, 5)],
                                       obstacles=_doorway_walls())
    observation, _ = env.reset(options={"scenario": scenario})
    policy = make_policy("orca")
    for _ in range(60):
        observation, _, terminated, truncated, info = env.step(policy.act(observation))
        if terminated or truncated:
            break
    assert info["collision_with"] is None
    assert env.unwrapped.world.state.robot_position[1] < -0.3
    env.close()


def test_the_orca_robot_rebuilds_its_polygons_only_when_the_map_changes(monkeypatch):
    """The policy keeps the polygons of the map it last saw: the same actions
    as building them at every decision, and a new map (another layout, or a
    row masked out) is read again."""
    import mjcrowd.policies.orca as orca

    built = []
    original = orca._observed_polygons
    monkeypatch.setattr(orca, "_observed_polygons", lambda observation: built.append(1) or original(observation))
    env = CrowdNavEnv(scenario="doorway", n_humans=5)
    kept, fresh = make_policy("orca"), make_policy("orca")
    decisions = 0
    for seed in (1000, 1001):
        observation, _ = env.reset(seed=seed)
        for _ in range(15):
            action = kept.act(observation)
            np.testing.assert_array_equal(action, orca.OrcaPolicy().act(observation))
            decisions += 1
            observation, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    assert decisions > 15
    assert 1 <= len(built) - decisions <= 2  # a new policy per decision builds every time; `kept`, once per layout
    masked = dict(observation, obstacles_mask=np.r_[False, observation["obstacles_mask"][1:]])
    before = len(built)
    np.testing.assert_array_equal(kept.act(masked), fresh.act(masked))
    assert len(built) == before + 2
    env.close()


def test_episode_records_say_what_was_hit_and_old_rows_still_load():
    row = EpisodeRecord(0, 1000, "collision", 1.0, 4, 0, 0.0, 0.1, 1.0, 0, -0.4, [[0, 0]],
                        collision_with="obstacle").to_json()
    assert row["collision_with"] == "obstacle"
    old = dict(row)
    del old["collision_with"]
    assert EpisodeRecord.from_json(old).collision_with is None
    assert "collision_with" not in EpisodeRecord.from_json(old).to_json()


def test_mujoco_lidar_sees_the_placed_walls_as_the_exact_caster_does():
    from mjcrowd.perception.lidar import LidarConfig, MujocoLidar, beam_directions
    from mjcrowd.worlds.scene import CrowdScene

    walls = _doorway_walls()
    capsules = ObstacleMap(walls)
    scene = CrowdScene(1, obstacle_slots=len(capsules))
    scene.place_obstacles(capsules.capsules)
    scene.reset((1.0, -1.0), 0.3, [(30.0, 30.0)])  # the one human far out of the way
    config = LidarConfig(range_sigma=0.0, max_range=20.0)
    culled = MujocoLidar(scene.model, scene.data, config, scene.robot_body_id).scan().copy()
    full = MujocoLidar(scene.model, scene.data, config, scene.robot_body_id, cull=False).scan().copy()
    np.testing.assert_array_equal(culled, full)
    lidar = MujocoLidar(scene.model, scene.data, config, scene.robot_body_id)
    lidar.scan()
    exact = capsules.ray_ranges(lidar.origin, beam_directions(lidar.heading, config))
    exact[exact > config.max_range] = np.inf
    hit = np.isfinite(exact)
    assert hit.sum() > 100 and (np.isfinite(culled) == hit).all()
    np.testing.assert_allclose(culled[hit], exact[hit], atol=1e-6)


def test_detection_drops_hits_on_the_map_but_keeps_a_human_beside_a_wall():
    from mjcrowd.perception.detection import DetectionConfig, detect, drop_map_hits
    from mjcrowd.perception.lidar import LidarConfig, beam_points, scan_discs

    walls = ObstacleMap((Segment((-6.0, 1.4), (6.0, 1.4)), Segment((-6.0, -1.4), (6.0, -1.4))))
    config = LidarConfig(range_sigma=0.0)
    human = np.array([[2.0, 0.7]])  # 0.35 m from the wall's face
    ranges = scan_discs(np.zeros(2), 0.0, human, np.array([0.3]), config, None, walls)
    points = beam_points(ranges, np.zeros(2), 0.0, config)
    detection = DetectionConfig()
    assert len(detect(points, np.zeros(2), detection)) > 1  # the walls become "humans"
    kept = drop_map_hits(points, walls, detection.map_filter_distance, np.zeros(2), detection.map_filter_per_metre)
    found = detect(kept, np.zeros(2), detection)
    assert len(found) == 1
    np.testing.assert_allclose(found.centres[0], human[0], atol=0.1)


def test_figures_draw_the_walls_at_their_thickness(tmp_path):
    from matplotlib.figure import Figure

    from mjcrowd.viz.plots import OBSTACLE_COLOR, _draw_obstacles, plot_trajectory

    walls = ObstacleMap((WALL, Circle((1.0, 2.0), 0.4)))
    ax = Figure().add_subplot()
    _draw_obstacles(ax, walls)
    coloured = [p for p in ax.patches if p.get_facecolor()[:3] == pytest.approx(
        tuple(int(OBSTACLE_COLOR[i:i + 2], 16) / 255 for i in (1, 3, 5)))]
    assert len(coloured) == 4  # the wall's two caps and side, the pillar
    side = next(p for p in coloured if hasattr(p, "get_xy"))
    assert np.ptp(side.get_xy()[:, 1]) == pytest.approx(0.1)
    env = CrowdNavEnv(scenario="doorway")
    trajectory = []
    from mjcrowd.evaluation.rollout import run_episode

    run_episode(env, make_policy("straight"), 1000, trajectory=trajectory)
    assert plot_trajectory(trajectory, tmp_path / "t.png", obstacles=env.unwrapped.scenario.obstacle_map).is_file()
    env.close()


def test_the_compiled_swept_check_is_the_float_paths_bit_for_bit(monkeypatch):
    """``mjcrowd.few_capsules``'s compiled check (numba, the C library's
    hypot) against its Python-float twin: the same doubles on random maps,
    pillars, standing still, steps across axes and the half-metre grid's ties."""
    from mjcrowd import few_capsules, jit

    monkeypatch.setenv(jit.ENV_VAR, "1")
    if jit.loaded_after_warm_up("swept", few_capsules._load_kernel) is None:
        pytest.skip("numba may not run here (mjcrowd.jit.enabled)")
    kernel = few_capsules._load_kernel()
    rng = np.random.default_rng(12)
    crossings = 0
    for case in range(300):
        snap = (lambda x: np.round(2.0 * x) / 2.0) if case % 3 == 0 else (lambda x: x)
        capsules = snap(rng.normal(size=(int(rng.integers(1, FEW_CAPSULES + 1)), 5)) * rng.choice([0.5, 3.0]))
        capsules[:, 4] = np.abs(capsules[:, 4]) * 0.1
        pillars = rng.random(len(capsules)) < 0.3
        capsules[pillars, 2:4] = capsules[pillars, 0:2]
        few = ObstacleMap.from_capsules(capsules)._few
        for _ in range(20):
            p = snap(rng.normal(size=2) * 3)
            q = p + snap(rng.normal(size=2) * rng.choice([0.0, 1e-9, 0.05, 0.3, 3.0]))
            compiled = kernel(few._axes_array, *p.tolist(), *q.tolist())
            assert compiled == few.piece_clearance(*p.tolist(), *q.tolist()) == few.clearance(p, q)
            crossings += bool((compiled == -capsules[:, 4]).any())
    assert crossings > 100
