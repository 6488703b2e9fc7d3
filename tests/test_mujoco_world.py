"""The MuJoCo world behind the World interface (issue 3).

dm_control-style suite checks (the env passes gymnasium's checker, every
scene steps under noisy controls with no MuJoCo warning, same seed → same
run), scenario tests (a human on the robot's disc, a human walking into the
robot, a far human, reaching the goal) and a short robustness run.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from physics_checks import step_under_noisy_controls, warnings
from mjcrowd.config import EnvConfig
from mjcrowd.robots.scout_mini.tracking import TrackingConfig
from mjcrowd.env import CrowdNavEnv
from mjcrowd.humans.orca import OrcaCrowd
from mjcrowd.policies import make_policy
from mjcrowd.scenarios import Scenario, make_scenario
from mjcrowd.worlds.mujoco import MujocoWorld
from mjcrowd.worlds.scene import ARENA_HALF_WIDTH, FLOOR_FRICTION, CrowdScene

pytestmark = pytest.mark.filterwarnings("ignore:.*DISPLAY:UserWarning")  # dm_control probes GLFW

ROBOT_START = (0.0, 0.0)
# Facing +y, the chassis' front face is 0.29 m ahead of the robot centre.
CHASSIS_HALF_LENGTH = 0.29


def scenario(human_starts, human_goals=None, robot_start=ROBOT_START, robot_goal=(0.0, 4.0)) -> Scenario:
    return Scenario.from_positions(robot_start, robot_goal, human_starts, human_goals)



# -- suite checks ------------------------------------------------------------


@pytest.mark.parametrize("n_humans", [0, 5, 10])
def test_scene_steps_one_second_under_noisy_controls(n_humans):
    scene = CrowdScene(n_humans)
    angles = np.linspace(0.0, 2 * np.pi, n_humans, endpoint=False)
    scene.reset((0.0, 0.0), math.pi / 2, 2.0 * np.column_stack([np.cos(angles), np.sin(angles)]))
    model, data = scene.model, scene.data
    step_under_noisy_controls(model, data, np.random.default_rng(n_humans))


def test_scene_is_composed_as_specified():
    scene = CrowdScene(3)
    model = scene.model
    assert model.opt.timestep == pytest.approx(0.002)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.geom("floor").friction[0] == pytest.approx(FLOOR_FRICTION)
    top = model.camera(scene.top_down_camera)
    assert model.cam_projection[top.id] == mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC
    assert model.cam_fovy[top.id] == pytest.approx(2 * ARENA_HALF_WIDTH)  # view height: ±6 m
    np.testing.assert_allclose(top.pos[:2], 0.0)
    # Looking straight down: the camera's -z axis (its view direction) is world -z.
    xmat = np.empty(9)
    mujoco.mju_quat2Mat(xmat, top.quat)
    np.testing.assert_allclose(-xmat.reshape(3, 3)[:, 2], [0.0, 0.0, -1.0], atol=1e-12)
    assert set(scene.camera_names) == {model.camera(i).name for i in range(model.ncam)}
    assert "scout_mini/chase" in scene.camera_names
    # Named views share MjData's memory.
    scene.human_qpos[1] = (1.5, -2.5)
    scene.wheel_ctrl[:] = 3.0
    assert scene.data.qpos[model.joint("human_1/slide_x").qposadr[0]] == 1.5
    assert scene.data.ctrl[model.actuator("scout_mini/rear_right_wheel").id] == 3.0


def test_reset_puts_everyone_at_the_start_at_rest_on_the_ground():
    world = MujocoWorld(EnvConfig(world="mujoco", n_humans=2))
    case = scenario([(2.0, 1.0), (-3.0, 0.5)], robot_start=(0.5, -4.0))
    state = world.reset(case)
    np.testing.assert_array_equal(state.robot_position, [0.5, -4.0])
    np.testing.assert_array_equal(state.human_positions, case.human_starts)
    assert state.robot_heading == pytest.approx(math.pi / 2)
    assert not state.robot_velocity.any() and not state.human_velocities.any() and state.time == 0.0
    height = world.scene.robot_qpos[2]
    # Standing still for a second: it has settled already (sinks < 1 mm, no drift).
    for _ in range(4):
        world.step(np.array([0.5, -4.0]), np.zeros((2, 2)))
    assert abs(world.scene.robot_qpos[2] - height) < 1e-3
    np.testing.assert_allclose(world.state.robot_position, [0.5, -4.0], atol=1e-3)
    assert world.state.time == 1.0
    assert world.control_ticks == 25 and world.substeps == 5


def test_a_control_step_that_is_not_whole_physics_steps_is_refused():
    with pytest.raises(ValueError, match="whole number"):
        MujocoWorld(EnvConfig(world="mujoco", n_humans=1, tracking=TrackingConfig(control_rate_hz=60.0)))


# Determinism and reuse of the MuJoCo env are in test_suite.py, with the other worlds.


# -- scenario tests ----------------------------------------------------------


def _one_human_env(**kwargs) -> CrowdNavEnv:
    return CrowdNavEnv(world="mujoco", n_humans=1, **kwargs)


def test_human_overlapping_the_disc_is_a_disc_collision_without_contact():
    # 0.595 m ahead: the discs overlap by 5 mm, the chassis front is 5 mm short of the human.
    env = _one_human_env()
    env.reset(options={"scenario": scenario([(0.0, 0.595)])})
    _, _, terminated, _, info = env.step(np.zeros(2))
    assert info["disc_collision"] and not info["contact"]
    assert terminated and info["event"] == "collision"  # the disc ends episodes by default
    assert info["d_min"] == pytest.approx(-0.005, abs=1e-3)


def test_human_driven_into_the_robot_is_a_contact():
    # The robot is invisible to ORCA: the human walks straight through its position.
    env = _one_human_env(collision_source="contact")
    env.reset(options={"scenario": scenario([(0.0, 2.0)], human_goals=[(0.0, -4.0)])})
    disc_seen = False
    for _ in range(12):
        _, _, terminated, _, info = env.step(np.zeros(2))
        disc_seen |= info["disc_collision"]
        if terminated:
            break
    assert info["contact"] and info["event"] == "collision"
    assert disc_seen  # head-on, the discs overlap first (or in the same step)
    world = env.unwrapped.world
    # Soft contact: at most a centimetre into the chassis, never through it.
    gap = world.state.human_positions[0, 1] - world.state.robot_position[1] - CHASSIS_HALF_LENGTH - 0.3
    assert gap > -0.01
    assert warnings(world.data) == {}


def world_gap(env) -> float:
    state = env.unwrapped.world.state
    return float(np.linalg.norm(state.human_positions[0] - state.robot_position) - 0.6)


def test_far_human_is_neither():
    env = _one_human_env(collision_source="either")
    obs, _ = env.reset(options={"scenario": scenario([(4.0, 4.0)], human_goals=[(4.0, -4.0)])})
    policy = make_policy("straight")
    for _ in range(12):
        obs, _, terminated, _, info = env.step(policy.act(obs))
        assert not info["disc_collision"] and not info["contact"] and not terminated
        assert world_gap(env) > 2.0



def test_straight_policy_reaches_the_goal():
    env = _one_human_env()
    obs, _ = env.reset(options={"scenario": scenario([(5.0, 0.0)], robot_start=(0.0, -4.0))})
    policy = make_policy("straight")
    stats = []
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        stats.append(env.unwrapped.world.last_step_stats)
        if terminated or truncated:
            break
    assert info["event"] == "success"
    # 7.7 m; the holonomic world takes 8 s. With the feedforward the base
    # cruises at v_pref (8.0 s measured); one step more for the start-up.
    assert info["time"] <= 8.5
    cruising = stats[5:-6]
    assert max(s["tracking_error"] for s in cruising) < 0.02
    assert max(s["omega_max"] for s in cruising) < 0.2  # no weaving on a straight line
    assert max(s["speed_max"] for s in stats) < 1.05
    assert all(s["wheel_speed_max"] <= 37.5 for s in stats)


def test_physics_failure_raises_a_named_error():
    world = MujocoWorld(EnvConfig(world="mujoco", n_humans=1))
    world.reset(scenario([(3.0, 0.0)]))
    with pytest.raises(RuntimeError, match="mjWARN_BADCTRL"):
        world.step(np.zeros(2), np.array([[np.nan, 0.0]]))
    with pytest.raises(RuntimeError, match="before reset"):
        world.step(np.zeros(2), np.zeros((1, 2)))


# -- robustness ----------------------------------------------------------------


def test_random_next_points_through_ten_humans_stay_sane():
    """20 short episodes, random next points biased to the goal, ORCA humans
    that cannot see the robot (so they run into it); collisions do not stop
    the episode. The world raises on any NaN or MuJoCo warning."""
    config = EnvConfig(world="mujoco", n_humans=10)
    world = MujocoWorld(config)
    crowd = OrcaCrowd(10, 0.3, 1.0, 0.3, robot_visible=False, config=config.orca, dt=config.dt)
    rng = np.random.default_rng(0)
    human_speed = robot_speed = 0.0
    contacts = 0
    for episode in range(20):
        case = make_scenario(3000 + episode, config.scenario_config())
        state = world.reset(case)
        for _ in range(30):
            to_goal = case.robot_goal - state.robot_position
            direction = to_goal / np.linalg.norm(to_goal) + 0.5 * rng.standard_normal(2)
            target = state.robot_position + direction / np.linalg.norm(direction) * rng.uniform(0.0, 0.25)
            velocities = crowd.velocities(state.human_positions, state.human_velocities, case.human_goals,
                                          state.robot_position, state.robot_velocity)
            report = world.step(target, velocities)
            state = world.state
            contacts += report.contact
            human_speed = max(human_speed, world.last_step_stats["human_speed_max"])
            robot_speed = max(robot_speed, world.last_step_stats["speed_max"])
    assert contacts > 0  # the contacts were exercised
    assert human_speed < 1.5 and robot_speed < 1.5
    assert np.all(np.isfinite(world.data.qpos))


# -- the compiled controller tick (mjcrowd.jit) --------------------------------


@pytest.mark.parametrize("robot, delay, feedforward", [
    ("scout_mini", 0.0, True), ("scout_mini", 0.0, False), ("scout_mini", 0.05, True),
    ("kobuki", 0.0, True), ("kobuki", 0.05, False),
])
def test_compiled_controller_ticks_are_the_python_ones_bit_for_bit(robot, delay, feedforward, monkeypatch):
    """The MuJoCo world with the compiled controller tick and with the Python
    one (its ``_kernels`` None) on the same random next points among humans
    who walk into the robot: the same physics, bit for bit, every tick
    (the logs), every report and the controller's state; a probe on the
    controller still sees every call (the Python ticks run for it)."""
    from mjcrowd import jit

    monkeypatch.setenv(jit.ENV_VAR, "1")  # the kernels at once (by default after jit.WARM_STEPS steps)
    if not jit.enabled():
        pytest.skip("the compiled ticks are off here (mjcrowd.jit.enabled)")
    import dataclasses

    base = EnvConfig(n_humans=3, world="mujoco", robot_model=robot)
    config = dataclasses.replace(base, tracking=dataclasses.replace(base.tracking, feedforward=feedforward),
                                 actuation_delay=delay)
    compiled, python = MujocoWorld(config), MujocoWorld(config)
    python._kernels, python._compilable = None, False
    assert compiled._kernels is not None and compiled.delay_ticks == round(delay / compiled.tick_dt)
    rng = np.random.default_rng(17 + 5 * (robot == "kobuki") + 3 * bool(delay) + feedforward)
    for episode in range(2):
        humans = [tuple(rng.uniform(-1.2, 1.2, 2)) for _ in range(3)]
        case = Scenario.from_positions((0.0, 0.0), (0.0, 4.0), humans)
        for world in (compiled, python):
            world.reset(case)
        here = np.zeros(2)
        for step in range(25):
            here = here + rng.uniform(-0.3, 0.3, 2) * (3.0 if step % 7 == 0 else 1.0)
            velocities = -0.8 * np.array(humans) + rng.normal(0.0, 0.3, (3, 2))  # towards the robot's start
            got = compiled.step(here.copy(), velocities)
            want = python.step(here.copy(), velocities)
            assert compiled._qpos_log.tobytes() == python._qpos_log.tobytes(), (episode, step)
            assert compiled._qvel_log.tobytes() == python._qvel_log.tobytes(), (episode, step)
            assert compiled.data.ctrl.tobytes() == python.data.ctrl.tobytes()
            assert got.min_gap.tobytes() == want.min_gap.tobytes() and got.contact == want.contact
            cp, pp = compiled.controller, python.controller
            assert (cp.point.last_command, cp.point._distance_integral, cp.point._heading_integral,
                    cp.point.direction, cp.twist._v_integral, cp.twist._omega_integral) == (
                pp.point.last_command, pp.point._distance_integral, pp.point._heading_integral,
                pp.point.direction, pp.twist._v_integral, pp.twist._omega_integral)
            assert compiled.last_step_targets.tobytes() == python.last_step_targets.tobytes()
            if step == 20:  # a probe on the controller: the Python ticks, the same run
                calls = []
                probe = compiled.controller.wheel_speeds
                compiled.controller.wheel_speeds = lambda *args: calls.append(args) or probe(*args)
        assert len(calls) == 4 * compiled.control_ticks
        del compiled.controller.wheel_speeds
