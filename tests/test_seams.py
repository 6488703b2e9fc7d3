"""The seams other parts plug into: RobotSpec and the robot registry, the Crowd
protocol and the crowd registry, the world registry."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from mjcrowd.config import WORLDS as WORLD_NAMES
from mjcrowd.config import EnvConfig
from mjcrowd.env import CrowdNavEnv
from mjcrowd.humans.base import CROWDS, Crowd, crowd_rng, has_tick_hook, make_crowd
from mjcrowd.humans.orca import OrcaCrowd
from mjcrowd.registry import RegistryError
from mjcrowd.robots import DEFAULT_ROBOT, ROBOTS, DriveController, PointTracker, RobotSpec, robot_spec
from mjcrowd.robots.scout_mini import constants as scout
from mjcrowd.robots.scout_mini.spec import SCOUT_MINI
from mjcrowd.worlds import WORLDS, make_world
from mjcrowd.worlds.holonomic import HolonomicWorld

# -- robots ---------------------------------------------------------------------------


def test_the_scout_mini_is_the_default_of_the_builtin_robots():
    assert ROBOTS.builtin_names() == ("kobuki", "scout_mini") and DEFAULT_ROBOT == "scout_mini"
    assert robot_spec() is SCOUT_MINI and EnvConfig().robot_spec is SCOUT_MINI
    assert EnvConfig().tracking == SCOUT_MINI.tracking
    assert EnvConfig(footprint=True).robot_body_radius == SCOUT_MINI.footprint_radius


def test_the_spec_names_what_the_asset_has():
    spec = SCOUT_MINI
    model = mujoco.MjModel.from_xml_path(str(spec.mjcf))
    assert model.body(spec.root_body).id == 1  # the root body, right under the world
    assert model.jnt_type[model.joint(spec.root_joint).id] == mujoco.mjtJoint.mjJNT_FREE
    assert [model.actuator(i).name for i in range(model.nu)] == list(spec.actuators)
    assert [model.joint(model.actuator(name).trnid[0]).name for name in spec.actuators] == list(spec.drive_joints)
    for name in spec.floor_geoms:
        model.geom(name)
    for name in spec.cameras:
        model.camera(name)
    model.key(spec.home_keyframe)


def test_the_footprint_radius_holds_the_base():
    """The circumscribed radius of the manual's footprint (612 x 580 mm) holds
    the asset's chassis box and wheel spheres, and the wheels reach within
    1 cm of it (the manual's envelope includes the tyres' width)."""
    model = mujoco.MjModel.from_xml_path(str(SCOUT_MINI.mjcf))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    root = data.xpos[model.body(SCOUT_MINI.root_body).id][:2]
    chassis = model.geom(scout.CHASSIS_GEOM)
    corner = math.hypot(*(abs(data.geom_xpos[chassis.id][:2] - root) + chassis.size[:2]))
    wheels = [math.hypot(*(data.geom_xpos[model.geom(name).id][:2] - root)) + model.geom(name).size[0]
              for name in SCOUT_MINI.floor_geoms]
    assert SCOUT_MINI.footprint_radius == math.hypot(scout.FOOTPRINT[0] / 2, scout.FOOTPRINT[1] / 2)
    assert corner < SCOUT_MINI.footprint_radius
    assert SCOUT_MINI.footprint_radius - 0.01 < max(wheels) <= SCOUT_MINI.footprint_radius


def test_the_heights_fit_the_asset():
    model = mujoco.MjModel.from_xml_path(str(SCOUT_MINI.mjcf))
    root = model.body(SCOUT_MINI.root_body)
    chassis = model.geom(scout.CHASSIS_GEOM)
    plate_top = chassis.pos[2] + chassis.size[2]
    assert SCOUT_MINI.payload_height == pytest.approx(plate_top, abs=1e-9)
    assert SCOUT_MINI.height == pytest.approx(root.pos[2] + plate_top, abs=1e-3)
    assert SCOUT_MINI.sensor_mount_height > SCOUT_MINI.height - root.pos[2]  # above every robot geom


def test_the_spec_factories_give_its_tracking_layer():
    controller = SCOUT_MINI.drive_controller(SCOUT_MINI.tracking)
    tracker = SCOUT_MINI.point_tracker(SCOUT_MINI.tracking)
    assert isinstance(controller, DriveController) and isinstance(tracker, PointTracker)
    targets = controller.actuator_targets((0.0, 0.0, 0.0), (0.0, 0.0), (1.0, 0.0))
    assert targets.shape == (len(SCOUT_MINI.actuators),) and (targets > 0).all()


def test_a_robot_by_import_path_and_bad_robots_are_refused():
    assert EnvConfig(robot_model="mjcrowd.robots.scout_mini.spec:scout_mini").robot_spec is SCOUT_MINI
    with pytest.raises(ValueError, match="unknown robot 'turtlebot'; choose one of kobuki, scout_mini"):
        EnvConfig(robot_model="turtlebot")
    with pytest.raises(RegistryError, match="not a mjcrowd.robots.base.RobotSpec"):
        EnvConfig(robot_model="mjcrowd.humans.base:CROWDS.builtin_names")
    with pytest.raises(ValueError, match="tracking must be a mjcrowd.robots.scout_mini.tracking.TrackingConfig"):
        EnvConfig(tracking="fast")


def test_a_spec_checks_itself():
    import dataclasses

    with pytest.raises(ValueError, match="one drive joint per actuator"):
        dataclasses.replace(SCOUT_MINI, drive_joints=SCOUT_MINI.drive_joints[:2])
    with pytest.raises(ValueError, match="footprint_radius"):
        dataclasses.replace(SCOUT_MINI, footprint_radius=0.0)
    assert isinstance(SCOUT_MINI, RobotSpec) and SCOUT_MINI.attached("chase") == "scout_mini/chase"


# -- crowds ---------------------------------------------------------------------------


def test_orca_is_the_default_crowd_and_a_crowd_by_name():
    assert CROWDS.builtin_names() == ("orca", "social-force") and EnvConfig().crowd == "orca"
    crowd = make_crowd(EnvConfig(n_humans=3))
    assert isinstance(crowd, OrcaCrowd) and isinstance(crowd, Crowd) and not has_tick_hook(crowd)
    with pytest.raises(ValueError, match="unknown crowd 'social_force'; choose one of orca, social-force"):
        EnvConfig(crowd="social_force")


class StandStill(Crowd):
    """A user's crowd: nobody moves; counts its calls."""

    def __init__(self, config) -> None:
        self.n, self.resets, self.ticks = config.n_humans, [], 0

    def reset(self, scenario, rng) -> None:
        self.resets.append((scenario.seed, float(rng.random())))

    def velocities(self, human_pos, human_vel, human_goals, robot_pos, robot_vel):
        return np.zeros((self.n, 2))


class StandStillTicking(StandStill):
    def tick_velocities(self, time, human_pos, human_vel, human_goals, robot_pos, robot_vel):
        self.ticks += 1
        return np.zeros((self.n, 2))


def test_a_user_crowd_by_import_path_gets_a_per_case_generator():
    env = CrowdNavEnv(n_humans=2, crowd=f"{__name__}:StandStill")
    assert isinstance(env.crowd, StandStill) and not has_tick_hook(env.crowd)
    start, _ = env.reset(seed=1000)
    obs, *_ = env.step(np.zeros(2))
    np.testing.assert_array_equal(obs["humans"][:, -1, 5:7], start["humans"][:, -1, 5:7])
    env.reset(seed=1000)
    env.reset(seed=1001)
    first, again, other = env.crowd.resets
    assert first == again and first[0] == 1000 and other[0] == 1001 and other[1] != first[1]
    assert first[1] == crowd_rng(1000).random()


def test_the_mujoco_world_asks_a_ticking_crowd_every_tick():
    still = CrowdNavEnv(n_humans=2, world="mujoco", crowd=f"{__name__}:StandStill")
    ticking = CrowdNavEnv(n_humans=2, world="mujoco", crowd=f"{__name__}:StandStillTicking")
    assert still.world.human_tick is None and ticking.world.human_tick is not None
    for env in (still, ticking):
        env.reset(seed=1000)
        env.step(np.array([0.0, 0.25]))
    assert ticking.crowd.ticks == ticking.world.control_ticks
    # Same zero velocities each tick: the same physics, bit for bit.
    np.testing.assert_array_equal(still.world.data.qpos, ticking.world.data.qpos)
    # A kinematic world has no ticks to offer: the hook is never called.
    kinematic = CrowdNavEnv(n_humans=2, crowd=f"{__name__}:StandStillTicking")
    kinematic.reset(seed=1000)
    kinematic.step(np.zeros(2))
    assert kinematic.crowd.ticks == 0


# -- worlds ---------------------------------------------------------------------------


def test_the_world_registry_builds_todays_worlds():
    assert WORLDS.builtin_names() == tuple(sorted(WORLD_NAMES))
    assert isinstance(make_world("holonomic", EnvConfig()), HolonomicWorld)
    assert isinstance(make_world("mjcrowd.worlds.holonomic:HolonomicWorld", EnvConfig()), HolonomicWorld)
    with pytest.raises(ValueError, match="unknown world 'gazebo'"):
        make_world("gazebo", EnvConfig())
    with pytest.raises(ValueError, match="unknown world 'gazebo'"):
        EnvConfig(world="gazebo")


def test_a_user_world_by_import_path():
    env = CrowdNavEnv(n_humans=2, world="mjcrowd.worlds.holonomic:HolonomicWorld")
    assert isinstance(env.world, HolonomicWorld)
    plain = CrowdNavEnv(n_humans=2)
    for e in (env, plain):
        e.reset(seed=1000)
    a, b = env.step(np.array([0.1, 0.2]))[0], plain.step(np.array([0.1, 0.2]))[0]
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
