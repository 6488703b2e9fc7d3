"""MJCF assets: the arena, the SCOUT-MINI-like base and the human template.

Menagerie-style checks (every asset folder has README, LICENSE and CHANGELOG;
every ``scene*.xml`` loads and survives noisy controls with no MuJoCo
warning), the constants modules agree with the XML, the crowd scene and the
robot's scene.xml stand in the same arena, and the physical behaviour the
benchmark relies on: straight driving, turning in place, human velocity
tracking, and human-robot contact.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from physics_checks import step_under_noisy_controls, warnings
from mjcrowd.geometry import yaw_from_quat
from mjcrowd.humans import constants as human
from mjcrowd.resources import ASSETS_DIR
from mjcrowd.robots.scout_mini import constants as scout
from mjcrowd.worlds import scene as crowd_scene

# Contact distance along x between a human centre and the robot centre when
# the human touches the chassis box from behind (chassis half length 0.29 m).
CHASSIS_HALF_LENGTH = 0.29


def add_human(spec: mujoco.MjSpec, name: str, x: float, y: float) -> None:
    """Attach one copy of the human template at (x, y); names get prefix name/."""
    template = mujoco.MjSpec.from_file(str(human.XML_PATH))
    frame = spec.worldbody.add_frame(pos=[x, y, 0.0])
    frame.attach_body(template.body(human.BODY), f"{name}/", "")


def robot_scene(humans: dict[str, tuple[float, float]] | None = None, wall_x: float | None = None):
    """scout_mini scene.xml plus humans and, optionally, a fixed wall at x = wall_x."""
    spec = mujoco.MjSpec.from_file(str(scout.SCENE_XML_PATH))
    for name, (x, y) in (humans or {}).items():
        add_human(spec, name, x, y)
    if wall_x is not None:
        # Same masks as a human, so it stops the chassis but not the wheels on the floor.
        spec.worldbody.add_geom(
            name="wall",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.05, 1.0, 0.5],
            pos=[wall_x + 0.05, 0.0, 0.5],
            contype=2,
            conaffinity=4,
        )
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(scout.HOME_KEYFRAME).id)
    mujoco.mj_forward(model, data)
    return model, data



def robot_twist(data: mujoco.MjData) -> tuple[float, float]:
    return data.sensor(scout.LINVEL_SENSOR).data[0], data.sensor(scout.ANGVEL_SENSOR).data[2]


def human_state(model, data, name: str) -> tuple[float, float]:
    """(x, vx) of a human, x relative to the frame it was attached at."""
    joint = model.joint(f"{name}/{human.JOINTS[0]}")
    return data.qpos[joint.qposadr[0]], data.qvel[joint.dofadr[0]]


ASSET_FOLDERS = sorted(path for path in ASSETS_DIR.iterdir() if path.is_dir() and path.name != "__pycache__")
SCENE_FILES = sorted(ASSETS_DIR.glob("*/scene*.xml"))


def _name(path) -> str:
    return str(path.relative_to(ASSETS_DIR))


def test_the_globs_find_the_assets():
    assert {path.name for path in ASSET_FOLDERS} >= {"arena", "human", "scout_mini"}
    assert {_name(path) for path in SCENE_FILES} >= {"human/scene.xml", "scout_mini/scene.xml"}


@pytest.mark.parametrize("folder", ASSET_FOLDERS, ids=_name)
def test_every_asset_folder_has_readme_license_and_changelog(folder):
    for name in ("README.md", "LICENSE", "CHANGELOG.md"):
        path = folder / name
        assert path.is_file() and path.stat().st_size > 100, f"{_name(folder)} has no {name}"
    assert "Apache License" in (folder / "LICENSE").read_text() and "Version 2.0" in (folder / "LICENSE").read_text()


@pytest.mark.parametrize("path", SCENE_FILES, ids=_name)
def test_scene_steps_one_second_under_noisy_controls(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    step_under_noisy_controls(model, data, np.random.default_rng(0))


def test_robot_among_humans_steps_one_second_under_noisy_controls():
    model, data = robot_scene({"human_0": (-1.0, 0.0), "human_1": (0.0, 1.0)})
    step_under_noisy_controls(model, data, np.random.default_rng(0))


def _arena_parts(model: mujoco.MjModel) -> dict:
    """The arena's elements in a compiled model, by name."""
    floor, camera, light = model.geom("floor"), model.camera(scout.TOP_DOWN_CAMERA), model.light("sun")
    material = model.material(int(model.geom_matid[floor.id]))
    return {
        "floor": (floor.type, floor.size, floor.friction, floor.pos, floor.contype, floor.conaffinity),
        "material": (material.name, material.texrepeat, material.reflectance, material.texuniform),
        "top_down": (camera.pos, camera.quat, camera.fovy, model.cam_projection[camera.id]),
        "light": (light.pos, light.dir, model.light_type[light.id]),
        "textures": sorted(model.texture(i).name for i in range(model.ntex)),
        "headlight": (model.vis.headlight.diffuse, model.vis.headlight.ambient, model.vis.rgba.haze),
    }


def test_the_crowd_scene_and_the_robot_scene_stand_in_one_arena():
    robot = _arena_parts(mujoco.MjModel.from_xml_path(str(scout.SCENE_XML_PATH)))
    crowd = _arena_parts(crowd_scene.build_model(2))
    for part in robot:
        for a, b in zip(robot[part], crowd[part]):
            np.testing.assert_array_equal(a, b, err_msg=part)


def test_arena_constants_match_the_xml():
    model = mujoco.MjModel.from_xml_path(str(crowd_scene.ARENA_XML_PATH))
    assert model.geom("floor").friction[0] == pytest.approx(crowd_scene.FLOOR_FRICTION)
    camera = model.camera(crowd_scene.TOP_DOWN_CAMERA)
    assert model.cam_projection[camera.id] == mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC
    assert camera.fovy[0] == pytest.approx(2 * crowd_scene.ARENA_HALF_WIDTH)  # view height: ±6 m
    assert model.nbody == 1 and model.nu == 0  # floor, light, camera only: the rest is composed in


def test_constants_match_the_model():
    model = mujoco.MjModel.from_xml_path(str(scout.XML_PATH))
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.timestep == pytest.approx(0.002)
    assert model.body(scout.ROOT_BODY).subtreemass[0] == pytest.approx(scout.MASS)
    centres = np.array([model.body(name).pos[:2] for name in scout.WHEELS])
    assert np.ptp(centres[:, 0]) == pytest.approx(scout.WHEELBASE)
    assert np.ptp(centres[:, 1]) == pytest.approx(scout.TRACK)
    assert all(model.body(name).pos[1] > 0 for name in scout.LEFT_WHEELS)
    assert all(model.body(name).pos[1] < 0 for name in scout.RIGHT_WHEELS)
    for name in scout.WHEELS:
        assert model.geom(f"{name}_collision").size[0] == pytest.approx(scout.WHEEL_RADIUS)
    assert [model.actuator(i).name for i in range(model.nu)] == list(scout.WHEEL_ACTUATORS)
    assert [model.joint(model.actuator(i).trnid[0]).name for i in range(model.nu)] == list(scout.WHEEL_JOINTS)
    np.testing.assert_allclose(model.actuator_ctrlrange, [[-scout.WHEEL_SPEED_MAX, scout.WHEEL_SPEED_MAX]] * 4)
    np.testing.assert_allclose(model.actuator_forcerange, [[-scout.WHEEL_TORQUE_MAX, scout.WHEEL_TORQUE_MAX]] * 4)
    for sensor in (scout.POS_SENSOR, scout.QUAT_SENSOR, scout.LINVEL_SENSOR, scout.ANGVEL_SENSOR):
        model.sensor(sensor)  # raises KeyError when missing
    model.site(scout.CHASSIS_SITE), model.camera(scout.CHASE_CAMERA), model.joint(scout.ROOT_JOINT)
    # Overall envelope: the chassis box fits inside the manual's footprint and height.
    half = model.geom(scout.CHASSIS_GEOM).size
    top = model.body(scout.ROOT_BODY).pos[2] + model.geom(scout.CHASSIS_GEOM).pos[2] + half[2]
    assert 2 * half[0] <= scout.FOOTPRINT[0] and 2 * half[1] <= scout.FOOTPRINT[1]
    assert top == pytest.approx(scout.HEIGHT, abs=1e-3)
    mujoco.MjModel.from_xml_path(str(scout.SCENE_XML_PATH)).camera(scout.TOP_DOWN_CAMERA)


def test_human_constants_match_the_template():
    model = mujoco.MjModel.from_xml_path(str(human.XML_PATH))
    geom = model.geom(human.COLLISION_GEOM)
    assert geom.size[0] == pytest.approx(human.RADIUS)
    assert 2 * geom.size[1] == pytest.approx(human.HEIGHT)
    assert model.body(human.BODY).subtreemass[0] == pytest.approx(human.MASS)
    assert [model.actuator(i).name for i in range(model.nu)] == list(human.ACTUATORS)
    assert [model.joint(i).name for i in range(model.njnt)] == list(human.JOINTS)
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], human.VELOCITY_GAIN)
    np.testing.assert_allclose(model.actuator_forcerange, [[-human.FORCE_MAX, human.FORCE_MAX]] * 2)
    model.site(human.SITE)


def _strictly_inside_cylinder(model, geom_id, radius, half_height) -> bool:
    """Whether geom ``geom_id`` (a sphere or an upright cylinder, in its body's
    frame) lies strictly inside an upright cylinder about the body's z axis."""
    x, y, z = model.geom_pos[geom_id]
    kind, size = model.geom_type[geom_id], model.geom_size[geom_id]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        r, h = size[0], size[0]
    elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        np.testing.assert_allclose(model.geom_quat[geom_id], [1, 0, 0, 0])
        r, h = size[0], size[1]
    else:
        raise AssertionError(f"geom {geom_id}: not a sphere or a cylinder")
    return math.hypot(x, y) + r < radius and abs(z) + h < half_height


def test_human_visuals_lie_strictly_inside_the_collision_cylinder():
    """Why the LiDAR scans only the collision group (``scene.LIDAR_GROUPS``):
    a beam that could meet a visual meets the collision cylinder first."""
    model = mujoco.MjModel.from_xml_path(str(human.XML_PATH))
    collision = model.geom(human.COLLISION_GEOM)
    assert collision.group[0] == crowd_scene.COLLISION_GROUP
    visuals = [g for g in range(model.ngeom) if model.geom_group[g] == crowd_scene.VISUAL_GROUP]
    assert visuals and len(visuals) == model.ngeom - 1
    radius, half_height = collision.size[:2]
    for g in visuals:
        assert model.geom_contype[g] == model.geom_conaffinity[g] == 0
        assert _strictly_inside_cylinder(model, g, radius, half_height), model.geom(g).name
    # The check can fail: a visual as wide as the cylinder is not inside it.
    model.geom_size[visuals[0]][0] = radius
    assert not _strictly_inside_cylinder(model, visuals[0], radius, half_height)


@pytest.mark.filterwarnings("ignore:.*DISPLAY:UserWarning")  # dm_control probes GLFW on import
def test_composes_with_dm_control_mjcf():
    """The README recipe: drop the model's free joint, put one on the attachment frame."""
    from dm_control import mjcf

    arena = mjcf.from_path(str(scout.SCENE_XML_PATH))
    robot_placeholder = arena.find("joint", scout.ROOT_JOINT)
    assert robot_placeholder is not None  # the standalone scene keeps its free joint
    world = mjcf.RootElement(model="world")
    world.worldbody.add("geom", name="floor", type="plane", size=[5, 5, 0.1])
    robot = mjcf.from_path(str(scout.XML_PATH))
    robot.find("joint", scout.ROOT_JOINT).remove()
    world.worldbody.attach(robot).add("freejoint")
    physics = mjcf.Physics.from_mjcf_model(world)
    assert physics.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST  # merged from the robot
    physics.data.ctrl[:] = 12.5
    physics.step(100)
    assert physics.named.data.qvel[0] > 0.5
    assert f"{scout.XML_PATH.stem}/{scout.WHEELS[0]}" in physics.named.data.ctrl.axes.row.names


def drive_open_loop(model, data, left, right, duration, noise=0.0, rng=None) -> np.ndarray:
    """Constant wheel commands, each perturbed by `noise` (relative, Gaussian) every
    physics step. Rows (t, x, y, yaw, v, ω), one per physics step."""
    nominal = np.array([left, right, left, right])
    rows = []
    for _ in range(round(duration / model.opt.timestep)):
        data.ctrl[:4] = nominal * (1.0 + noise * rng.standard_normal(4)) if noise else nominal
        mujoco.mj_step(model, data)
        x, y = data.sensor(scout.POS_SENSOR).data[:2]
        rows.append((data.time, x, y, yaw_from_quat(data.sensor(scout.QUAT_SENSOR).data), *robot_twist(data)))
    return np.array(rows)


@pytest.mark.parametrize("noise", [0.0, 0.02], ids=["exact", "2%_wheel_noise"])
def test_straight_line_open_loop(noise):
    """1 m/s on all wheels: speed within 3 % after 1 s, drift < 2 cm per metre."""
    model, data = robot_scene()
    wheel_speed = 1.0 / scout.WHEEL_RADIUS
    rng = np.random.default_rng(0)
    log = drive_open_loop(model, data, wheel_speed, wheel_speed, duration=4.0, noise=noise, rng=rng)
    steady = log[log[:, 0] >= 1.0]
    speed = np.diff(steady[:, 1]) / np.diff(steady[:, 0])
    assert np.mean(speed) == pytest.approx(1.0, rel=0.03)
    travelled = log[-1, 1] - log[0, 1]
    assert travelled > 3.5
    assert abs(log[-1, 2]) / travelled < 0.02
    assert np.max(np.abs(log[:, 3])) < 0.02  # heading stays put
    assert warnings(data) == {}


def test_turn_in_place_open_loop():
    """Opposite wheel speeds for 1 rad/s with the effective track: the base spins on the spot."""
    model, data = robot_scene()
    omega = 1.0
    rim = 0.5 * scout.EFFECTIVE_TRACK * omega / scout.WHEEL_RADIUS
    log = drive_open_loop(model, data, -rim, rim, duration=3.0)
    steady = log[log[:, 0] >= 1.0]
    achieved = np.mean(steady[:, 5])
    # EFFECTIVE_TRACK is calibrated: open loop lands within 25 % of the command.
    assert achieved == pytest.approx(omega, rel=0.25)
    yaw_travel = np.sum(np.abs(np.diff(np.unwrap(log[:, 3]))))
    assert yaw_travel > 2.0
    assert np.max(np.hypot(log[:, 1], log[:, 2])) < 0.02
    assert warnings(data) == {}


def human_step_response(command: float, duration: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    model, data = robot_scene({"human_0": (-3.0, 3.0)})  # far from the robot
    data.ctrl[4] = command
    times, speeds = [], []
    for _ in range(round(duration / model.opt.timestep)):
        mujoco.mj_step(model, data)
        times.append(data.time)
        speeds.append(human_state(model, data, "human_0")[1])
    return np.array(times), np.array(speeds)


def test_human_tracks_small_velocity_changes_with_a_0_1_s_lag():
    """Below the force limit (700 N/(m/s) · 0.3 m/s < 300 N): first order, τ = 70 / 700."""
    times, speeds = human_step_response(0.3)
    time_constant = times[int(np.argmax(speeds >= 0.3 * (1.0 - math.exp(-1.0))))]
    assert time_constant == pytest.approx(0.1, abs=0.01)
    assert speeds[-1] == pytest.approx(0.3, abs=0.01)


def test_human_reaches_a_new_orca_velocity_within_one_control_step():
    """A 1 m/s change saturates the 300 N limit (4.3 m/s²) first: 63 % at ≈ 0.15 s, > 80 % at 0.25 s."""
    times, speeds = human_step_response(1.0)
    assert speeds[int(np.searchsorted(times, 0.25))] > 0.8
    assert speeds[-1] == pytest.approx(1.0, abs=0.02)


def push_into_robot(wall_x: float | None, duration: float = 3.0):
    """A human starting 1.5 m behind the stopped robot, commanded +1 m/s.

    Returns rows (t, human x, human vx, robot x, robot vx), the x gap between
    the human's surface and the chassis' rear face.
    """
    start = -1.5
    model, data = robot_scene({"human_0": (start, 0.0)}, wall_x=wall_x)
    data.ctrl[:4] = 0.0  # wheels held at zero speed
    data.ctrl[4] = 1.0
    rows = []
    for _ in range(round(duration / model.opt.timestep)):
        mujoco.mj_step(model, data)
        hx, hv = human_state(model, data, "human_0")
        rows.append((data.time, start + hx, hv, data.qpos[0], data.qvel[0]))
    log = np.array(rows)
    gap = (log[:, 3] - CHASSIS_HALF_LENGTH) - (log[:, 1] + human.RADIUS)
    assert warnings(data) == {}
    return log, gap


def test_human_is_stopped_by_a_blocked_robot():
    """Robot backed by a wall: the human's contact stops it, it never passes through."""
    log, gap = push_into_robot(wall_x=0.35)
    assert np.min(gap) > -0.01  # at most 1 cm of soft-contact penetration
    assert abs(log[-1, 2]) < 0.05  # the human has stopped
    assert abs(log[-1, 3]) < 0.08  # the robot did not go through the wall either


def test_human_pushes_a_free_robot_without_passing_through():
    """Free stopped robot: 300 N of human beats ≈ 180 N of wheel friction (0.8 · 23 kg · g).

    The human is stopped *relative to the robot* (no pass-through, closing speed
    ≈ 0 after contact) and shoves it along: momentum goes into the robot.
    """
    log, gap = push_into_robot(wall_x=None)
    assert np.min(gap) > -0.01
    contact = int(np.argmax(gap < 0.005))
    assert contact > 0
    after = slice(contact + 100, None)  # from 0.2 s after first contact
    assert np.max(log[after, 2]) < 0.85  # slowed by the contact
    assert np.max(gap[after]) < 0.02  # stays against the robot: they move together
    assert log[-1, 3] > 0.5  # the robot was pushed


# -- the Kobuki-like base (assets/kobuki) ---------------------------------------------

from mjcrowd.robots.kobuki import constants as kobuki  # noqa: E402
from mjcrowd.robots.kobuki.spec import KOBUKI  # noqa: E402


def test_the_globs_find_the_kobuki():
    assert "kobuki" in {path.name for path in ASSET_FOLDERS}
    assert "kobuki/scene.xml" in {_name(path) for path in SCENE_FILES}
    assert KOBUKI.mjcf == kobuki.XML_PATH and KOBUKI.mjcf.is_file()


def test_kobuki_constants_match_the_model():
    model = mujoco.MjModel.from_xml_path(str(kobuki.XML_PATH))
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.timestep == pytest.approx(0.002)
    assert model.body(kobuki.ROOT_BODY).subtreemass[0] == pytest.approx(kobuki.MASS)
    left, right = (model.body(name).pos for name in kobuki.WHEELS)
    assert left[1] - right[1] == pytest.approx(kobuki.TRACK) and left[1] > 0
    assert left[0] == right[0] == 0.0  # the axle through the root: turning in place spins about it
    for name in kobuki.WHEELS:
        assert model.geom(f"{name}_collision").size[0] == pytest.approx(kobuki.WHEEL_RADIUS)
        assert 2 * model.geom(f"{name}_visual").size[1] == pytest.approx(kobuki.WHEEL_WIDTH)
    assert [model.actuator(i).name for i in range(model.nu)] == list(kobuki.WHEEL_ACTUATORS)
    assert [model.joint(model.actuator(i).trnid[0]).name for i in range(model.nu)] == list(kobuki.WHEEL_JOINTS)
    np.testing.assert_allclose(model.actuator_ctrlrange, [[-kobuki.WHEEL_SPEED_MAX, kobuki.WHEEL_SPEED_MAX]] * 2)
    np.testing.assert_allclose(model.actuator_forcerange, [[-kobuki.WHEEL_TORQUE_MAX, kobuki.WHEEL_TORQUE_MAX]] * 2)
    for sensor in (kobuki.POS_SENSOR, kobuki.QUAT_SENSOR, kobuki.LINVEL_SENSOR, kobuki.ANGVEL_SENSOR):
        model.sensor(sensor)
    model.site(kobuki.CHASSIS_SITE), model.camera(kobuki.CHASE_CAMERA), model.joint(kobuki.ROOT_JOINT)
    # The round body: the spec sheet's diameter, clearance and height above the floor.
    body, root_z = model.geom(kobuki.BODY_GEOM), model.body(kobuki.ROOT_BODY).pos[2]
    assert body.size[0] == pytest.approx(kobuki.RADIUS) == pytest.approx(KOBUKI.footprint_radius)
    assert root_z + body.pos[2] + body.size[1] == pytest.approx(kobuki.HEIGHT)
    assert root_z + body.pos[2] - body.size[1] == pytest.approx(kobuki.GROUND_CLEARANCE)
    assert root_z == pytest.approx(kobuki.WHEEL_RADIUS)
    assert KOBUKI.payload_height == pytest.approx(body.pos[2] + body.size[1])
    # Casters fore and aft, low friction that wins over the floor's (priority), just clear of the floor.
    for name, sign in zip(kobuki.CASTERS, (1, -1)):
        caster = model.geom(name)
        assert caster.pos[0] == pytest.approx(sign * kobuki.CASTER_OFFSET)
        assert caster.priority[0] > 0 and caster.friction[0] < 0.05
        assert 0 < root_z + caster.pos[2] - caster.size[0] <= 0.001
    mujoco.MjModel.from_xml_path(str(kobuki.SCENE_XML_PATH)).camera(kobuki.TOP_DOWN_CAMERA)


def _kobuki_scene():
    model = mujoco.MjModel.from_xml_path(str(kobuki.SCENE_XML_PATH))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(kobuki.HOME_KEYFRAME).id)
    return model, data


def _kobuki_drive(left, right, seconds):
    model, data = _kobuki_scene()
    data.ctrl[:] = [left, right]
    mujoco.mj_step(model, data, round(seconds / model.opt.timestep))
    twist = data.sensor(kobuki.LINVEL_SENSOR).data[0], data.sensor(kobuki.ANGVEL_SENSOR).data[2]
    return data, twist


def test_kobuki_rests_on_its_wheels_not_its_casters():
    model, data = _kobuki_scene()
    mujoco.mj_step(model, data, 500)
    touching = {model.geom(data.contact[i].geom2).name for i in range(data.ncon)}
    touching |= {model.geom(data.contact[i].geom1).name for i in range(data.ncon)}
    assert {f"{w}_collision" for w in kobuki.WHEELS} <= touching
    assert not touching & set(kobuki.CASTERS)


def test_kobuki_drives_straight_at_top_speed():
    _, (v, omega) = _kobuki_drive(kobuki.WHEEL_SPEED_MAX, kobuki.WHEEL_SPEED_MAX, 1.0)
    assert v == pytest.approx(kobuki.V_MAX, rel=0.02) and abs(omega) < 1e-6


@pytest.mark.parametrize("omega", [1.0, kobuki.OMEGA_MAX])
def test_kobuki_turns_in_place_at_almost_the_no_slip_rate(omega):
    """The casters roll: open-loop turning with the geometric track reaches
    within 2 % of the command (the SCOUT MINI reaches 40 %)."""
    rim = 0.5 * kobuki.EFFECTIVE_TRACK * omega / kobuki.WHEEL_RADIUS
    data, (v, measured) = _kobuki_drive(-rim, rim, 1.0)
    assert measured == pytest.approx(omega, rel=0.02) and abs(v) < 1e-3
    assert np.hypot(*data.qpos[:2]) < 1e-3  # on the spot
