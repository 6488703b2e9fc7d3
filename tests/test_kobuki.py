"""The second robot, a Kobuki-like differential drive, through the benchmark:
its drive's maths, a MuJoCo episode, the rungs' robot-specific parts, the CLI's
--robot, a video, and the footprint shapes. (Its constants against its MJCF:
tests/test_assets.py; determinism and the spec in every world: tests/test_suite.py.)"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjcrowd.config import EnvConfig, RandomisationConfig
from mjcrowd.env import CrowdNavEnv
from mjcrowd.evaluation.rollout import run_episode
from mjcrowd.policies import make_policy
from mjcrowd.robots import robot_spec
from mjcrowd.robots.footprint import Circle, OrientedBox
from mjcrowd.robots.kobuki import constants as kobuki
from mjcrowd.robots.kobuki.drive import DifferentialDriveController, differential_drive_wheel_speeds
from mjcrowd.rungs import RUNGS

pytestmark = pytest.mark.filterwarnings("ignore:.*DISPLAY:UserWarning")  # dm_control probes GLFW


def test_the_twist_becomes_two_wheel_speeds_of_a_differential_drive():
    v, omega = 0.3, 1.2
    left, right = differential_drive_wheel_speeds(v, omega)
    r, b = kobuki.WHEEL_RADIUS, kobuki.TRACK
    assert (left, right) == pytest.approx(((v - omega * b / 2) / r, (v + omega * b / 2) / r))
    # At the wheel-speed limit the turn is kept and forward speed gives way.
    left, right = differential_drive_wheel_speeds(kobuki.V_MAX, kobuki.OMEGA_MAX)
    assert max(abs(left), abs(right)) == pytest.approx(kobuki.WHEEL_SPEED_MAX)
    assert (right - left) * r / b == pytest.approx(kobuki.OMEGA_MAX)


def test_the_drive_controller_gives_the_two_actuator_targets_within_limits():
    controller = DifferentialDriveController()
    targets = controller.actuator_targets((0.0, 0.0, 0.0), (0.0, 0.0), (0.0, 1.0))
    assert targets.shape == (2,) and np.all(np.abs(targets) <= kobuki.WHEEL_SPEED_MAX)
    assert targets[1] > targets[0]  # a point to the left: the right wheel leads
    assert controller.config.v_max == controller.config.robot_v_max == kobuki.V_MAX
    assert controller.config.omega_max == pytest.approx(math.radians(180))


def test_a_mujoco_episode_on_the_kobuki_reaches_the_goal():
    env = CrowdNavEnv(world="mujoco", n_humans=5, robot_model="kobuki")
    record = run_episode(env, make_policy("orca"), seed=1000)
    model = env.unwrapped.world.model
    assert {"kobuki/left_wheel", "kobuki/right_wheel"} <= {model.actuator(i).name for i in range(model.nu)}
    assert record.outcome == "success"
    # 8 m at no more than 0.7 m/s: no faster than the base can go.
    assert record.nav_time >= 8.0 / kobuki.V_MAX - 1.0
    assert run_episode(env, make_policy("orca"), seed=1000) == record  # the same case, the same episode
    env.close()


def test_randomised_physics_uses_the_robots_rated_payload():
    kobuki_rung = RUNGS["+randomised"].for_robot(robot_spec("kobuki"))
    assert kobuki_rung.randomisation.payload_mass == (0.0, kobuki.PAYLOAD_MAX)
    assert RUNGS["+randomised"].for_robot(robot_spec("scout_mini")) == RUNGS["+randomised"]  # unchanged
    custom = RUNGS["+randomised"].with_factors(randomisation=RandomisationConfig(payload_mass=(1.0, 2.0)))
    assert custom.for_robot(robot_spec("kobuki")) == custom  # a user's ranges stay theirs
    env = CrowdNavEnv(n_humans=2, robot_model="kobuki", **kobuki_rung.env_kwargs())
    payloads = []
    for seed in range(1000, 1040):
        env.reset(seed=seed)
        payloads.append(env.unwrapped.world.last_randomisation["payload_mass"])
    assert 0.0 <= min(payloads) and max(payloads) <= kobuki.PAYLOAD_MAX and max(payloads) > 4.0
    env.close()


def test_the_lidar_sits_at_the_robots_mount_height():
    from mjcrowd.perception.config import PerceptionConfig

    env = CrowdNavEnv(n_humans=2, world="mujoco", robot_model="kobuki", perception=PerceptionConfig())
    env.reset(seed=1000)
    assert env.unwrapped._sensing._lidar.mount_height == robot_spec("kobuki").sensor_mount_height
    env.close()


def test_cli_takes_robot_as_the_issue_spells_it():
    from mjcrowd.cli.parser import build_parser
    from mjcrowd.evaluation.request import env_kwargs

    for command in ("eval", "gap", "ladder", "video"):
        extra = ["--out", "x"] if command in ("video",) else []
        args = build_parser().parse_args([command, "--policy", "orca", "--robot", "kobuki", *extra])
        assert args.robot_model == "kobuki", command
    args = build_parser().parse_args(["eval", "--policy", "orca", "--robot", "kobuki", "--rung", "+randomised"])
    kwargs = env_kwargs(args)
    assert kwargs["robot_model"] == "kobuki" and kwargs["randomisation"].payload_mass == (0.0, kobuki.PAYLOAD_MAX)


def test_ladder_records_the_robot_and_the_v_pref_it_was_told():
    from mjcrowd.evaluation.ladder import robot_record

    assert robot_record({"robot_model": "kobuki"}) == {"name": "kobuki", "model": "kobuki",
                                                       "top_speed": kobuki.V_MAX, "v_pref": kobuki.V_MAX}
    assert robot_record({})["v_pref"] == 1.0  # the SCOUT MINI keeps the protocol's


def test_video_of_the_kobuki(tmp_path):
    from mjcrowd.viz import gl

    try:
        gl.check_rendering()
    except RuntimeError as error:
        pytest.skip(f"no off-screen GL backend works on this machine: {error}")
    from mjcrowd.viz.render import record_episode

    env = CrowdNavEnv(world="mujoco", n_humans=2, robot_model="kobuki", time_limit=2.0)
    recording = record_episode(env, make_policy("straight"), seed=1000, path=tmp_path / "k.mp4", width=96,
                               height=72)
    assert (tmp_path / "k.mp4").stat().st_size > 1000 and recording.frames > 10
    env.close()


def test_footprint_shapes_give_the_gap_to_a_human_disc():
    box = OrientedBox(half_length=0.3, half_width=0.2)
    poses = np.zeros(1), np.zeros(1), np.zeros(1)
    centres = np.array([[[1.0, 0.0], [0.0, 1.0], [0.6, 0.5], [0.0, 0.0]]])
    gaps = box.gaps(*poses, centres, np.full(4, 0.3))
    np.testing.assert_allclose(gaps[0], [0.4, 0.5, math.hypot(0.3, 0.3) - 0.3, -0.2 - 0.3])
    turned = box.gaps(np.zeros(1), np.zeros(1), np.full(1, math.pi / 2), centres, np.full(4, 0.3))
    np.testing.assert_allclose(turned[0, :2], [0.5, 0.4])  # the long side now along y
    assert box.circumscribed_radius == pytest.approx(math.hypot(0.3, 0.2))
    circle = Circle(radius=0.2)
    np.testing.assert_allclose(circle.gaps(*poses, centres, np.full(4, 0.3))[0, :2], [0.5, 0.5])
    assert robot_spec("kobuki").footprint == Circle(kobuki.RADIUS)
    scout = robot_spec("scout_mini")
    assert scout.footprint.circumscribed_radius == pytest.approx(scout.footprint_radius)


def _world_gaps(world_name, robot, shape, steps=12):
    """Each step's per-human gaps of a kinematic world on test case 0, the
    robot heading at a fixed point sequence, the humans walking straight."""
    from mjcrowd.scenarios import make_scenario
    from mjcrowd.worlds import make_world

    config = EnvConfig(world=world_name, robot_model=robot, footprint=True, footprint_shape=shape, n_humans=5)
    world = make_world(world_name, config)
    scenario = make_scenario(1000, config.scenario_config(), config.robot, config.human)
    state = world.reset(scenario)
    rng = np.random.default_rng(7)
    gaps = []
    for _ in range(steps):
        point = state.robot_position + rng.uniform(-0.15, 0.15, 2)
        velocities = (np.array([0.0, -4.0]) - state.human_positions) * 0.2
        gaps.append(world.step(point, velocities).min_gap)
        state = world.state
    return np.array(gaps)


@pytest.mark.parametrize("world", ["holonomic", "unicycle"])
def test_the_shape_check_never_sees_less_room_than_the_disc_and_the_box_sees_more(world):
    disc, box = _world_gaps(world, "scout_mini", False), _world_gaps(world, "scout_mini", True)
    assert np.all(box >= disc - 1e-9)  # the box lies inside its circumscribed disc
    assert np.any(box > disc + 0.05)  # and is narrower than it at the sides
    circle_disc, circle = _world_gaps(world, "kobuki", False), _world_gaps(world, "kobuki", True)
    np.testing.assert_allclose(circle, circle_disc, atol=0.02)  # a round base: the disc, sampled


def test_footprint_shape_is_a_named_option_for_kinematic_worlds():
    assert EnvConfig().footprint_shape is False
    with pytest.raises(ValueError, match="footprint_shape needs footprint"):
        EnvConfig(footprint_shape=True)
    with pytest.raises(ValueError, match="footprint_shape needs footprint"):
        EnvConfig(world="mujoco", footprint=True, footprint_shape=True)
