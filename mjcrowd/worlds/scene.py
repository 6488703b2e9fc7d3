"""The physical scene: arena, a robot (a ``RobotSpec``; the SCOUT MINI by default) and N humans.

Composed with ``dm_control.mjcf`` from the Menagerie-style assets
(``assets/arena/arena.xml``, ``assets/scout_mini/scout_mini.xml``,
``assets/human/human.xml``):

- arena: ``arena.xml``, the same file ``assets/scout_mini/scene.xml``
  includes: floor (friction 0.5; wheels bring their own 0.8 and MuJoCo takes
  the larger), a directional light, a skybox and a ``top_down`` camera looking
  straight down at the arena centre (orthographic, 12 m view height: ±6 m).
  This module adds the physics options (``TIMESTEP``, implicitfast) and frames
  the whole arena (``<statistic>``);
- robot: ``<robot>/`` (``scout_mini/``), its model's free joint replaced by
  one on the attachment frame (the dm_control recipe), so every robot has the
  same free-joint layout; its cameras are kept (``scout_mini/chase``);
- humans: ``human_<i>/``, attached at the origin, so their slide joints read
  world x and y; one contact sensor per human counts the contacts between
  that human and any geom of the robot.

- obstacles: a pool of ``obstacle_slots`` static slots in the body
  ``obstacles`` (none by default: the scene is then the one it always was),
  each a box (a wall's straight side) and two upright cylinders (its rounded
  ends, or a pillar), ``WALL_HEIGHT`` tall, geom group ``OBSTACLE_GROUP``;
  they touch the robot and the humans, not the floor. ``place_obstacles``
  moves and sizes them at reset from the scenario's capsules; one contact
  sensor (``obstacle_contact``) counts the robot's contacts with them.
  Each geom has a static body of its own, which the placement moves.

  Why a pool repositioned at reset rather than one compiled scene per
  layout: composing and compiling a scene costs ~0.25 s of CPU
  (``benchmarks/obstacle_scene.py``: 234-278 ms for the intersection's 8
  capsules, two runs) while repositioning the pool costs 0.25-0.4 ms, the same pool
  serves every case of a family (random pillars included), and the
  world's ``model``/``data`` stay the same objects, which the LiDAR, the
  renderer and the randomisation's nominal copy hold. Sizes are model
  edits, so each placement also rewrites the bounds MuJoCo compiled from
  them: the geoms' bounding spheres and boxes (``geom_rbound``,
  ``geom_aabb``) and their bodies' one-node trees (``bvh_aabb``, which
  ``mj_multiRay`` culls with); the midphase is off in such a scene, so no
  other compiled tree is consulted.

The model is built once per world (N is fixed); ``CrowdScene.reset`` only
restores the ``home`` keyframe (qpos/qvel/ctrl/act; it also clears time,
warnings and the solver's warm start), places the bodies and calls
``mj_forward``. Every id and address is
looked up by name once, here, and exposed as named numpy views into
``MjData`` (dm_control's named-physics habit) so the world never does index
arithmetic of its own.
"""

from __future__ import annotations

import functools
import math
import warnings

import mujoco
import numpy as np

from mjcrowd.geometry import yaw_from_quat
from mjcrowd.palette import HUMAN_COLOURS
from mjcrowd.humans import constants as human
from mjcrowd.resources import ASSETS_DIR
from mjcrowd.robots import RobotSpec, robot_spec

TIMESTEP = 0.002  # s; 0.005 under-predicts skid-steer turning (DESIGN.md)
ARENA_XML_PATH = ASSETS_DIR / "arena" / "arena.xml"
# Facts of arena.xml, for code and tests (tests/test_assets.py checks them against the XML).
FLOOR_FRICTION = 0.5
FLOOR_GEOM = "floor"
ARENA_HALF_WIDTH = 6.0  # m, what the top_down camera covers around the centre
TOP_DOWN_CAMERA = "top_down"  # arena.xml's
HOME_KEYFRAME = "home"  # the scene's keyframe (every robot model has one of this name too)
ROBOT_ROOT_JOINT = "root"  # the free joint on the attachment frame
FLOOR_GROUP = 0  # arena.xml's floor: the only geom of group 0 (the LiDAR skips it by group)
# Static obstacles (the pool of build_mjcf):
OBSTACLES_BODY = "obstacles"
OBSTACLE_GROUP = 1  # drawn by default (groups 0-2), seen by the LiDAR
# The bodies' MJCF (human.xml, the robots'): collision geoms in group 3, seen by
# the LiDAR; visual geoms in group 2, drawn and never scanned. Every human
# visual lies strictly inside its collision cylinder (tests/test_assets.py), so a
# beam meets the cylinder first and scanning the visuals too changes no hit; it
# only costs mj_multiRay a test per geom and beam.
VISUAL_GROUP = 2
COLLISION_GROUP = 3
LIDAR_GROUPS = (OBSTACLE_GROUP, COLLISION_GROUP)  # what a LiDAR's beams can hit by default
WALL_HEIGHT = 2.0  # m, above the humans (1.7 m) and the LiDAR slice
# contype/conaffinity 2/2: meets the chassis (4/2), the wheels (1/3) and the
# humans (2/4), never the floor (1/1); static-static pairs MuJoCo skips itself.
OBSTACLE_CONTYPE = OBSTACLE_CONAFFINITY = 2
OBSTACLE_RGBA = (0.55, 0.52, 0.48, 1.0)
OBSTACLE_CONTACT_SENSOR = "obstacle_contact"
# Where a slot's unused box goes: under the floor, no size, no contacts.
_PARKED_SIZE = 1e-4

# The default robot's names, kept importable (code uses the scene's ``robot``).
_DEFAULT = robot_spec()
ROBOT_MODEL = _DEFAULT.name
CHASE_CAMERA = _DEFAULT.attached("chase")


def human_model_name(index: int) -> str:
    return f"human_{index}"


def _mjcf():
    """dm_control.mjcf, imported on first use (it takes ~0.5 s; importing it
    probes GLFW, which warns on a machine without a display)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*DISPLAY")
        from dm_control import mjcf
    return mjcf


def robot_home_height(robot: RobotSpec = _DEFAULT) -> float:
    """Root height of the robot resting on the floor (its home keyframe)."""
    key = _mjcf().from_path(str(robot.mjcf)).find("key", robot.home_keyframe)
    return float(key.qpos[2])


def _arena():
    """The arena of ``assets/arena/arena.xml`` (floor, light, skybox, top_down
    camera: the one shared with ``assets/scout_mini/scene.xml``), with the
    crowd scene's physics options and framing."""
    arena = _mjcf().from_path(str(ARENA_XML_PATH))
    arena.model = "mjcrowd"
    arena.option.timestep = TIMESTEP
    arena.option.integrator = "implicitfast"
    # The free camera frames, and the clipping planes scale with, the whole arena.
    arena.statistic.center = (0.0, 0.0, 0.5)
    arena.statistic.extent = 2 * ARENA_HALF_WIDTH
    return arena


def _robot(spec: RobotSpec):
    robot = _mjcf().from_path(str(spec.mjcf))
    if robot.model != spec.name:
        raise ValueError(f"{spec.mjcf} is model {robot.model!r}, its RobotSpec says {spec.name!r}")
    # dm_control recipe: the free joint goes on the attachment frame; the
    # model's own keyframe would no longer match its qpos, the scene has one.
    robot.find("joint", spec.root_joint).remove()
    robot.find("key", spec.home_keyframe).remove()
    # The frame's free joint then reads the root body's pose itself: its
    # position is the robot centre, its height the home keyframe's.
    robot.find("body", spec.root_body).pos = (0.0, 0.0, 0.0)
    return robot


def _human(index: int):
    body = _mjcf().from_path(str(human.XML_PATH))
    body.model = human_model_name(index)
    body.find("key", "home").remove()
    body.find("material", "clothes").rgba = HUMAN_COLOURS[index % len(HUMAN_COLOURS)]
    return body


def obstacle_geom_names(slot: int) -> tuple[str, str, str]:
    """The box (side) and the two cylinders (ends) of obstacle slot ``slot``."""
    return f"obstacle_{slot}_side", f"obstacle_{slot}_start", f"obstacle_{slot}_end"


def _add_obstacle_pool(arena, slots: int, robot_body) -> None:
    # One static body per geom, the geom at its origin: a placement moves the
    # body, and the body's one-node bounding tree (bvh_aabb, which ray casts
    # and collisions cull with) is the geom's box, rewritten with its size.
    pool = arena.worldbody.add("body", name=OBSTACLES_BODY)
    common = dict(contype=OBSTACLE_CONTYPE, conaffinity=OBSTACLE_CONAFFINITY, group=OBSTACLE_GROUP,
                  rgba=OBSTACLE_RGBA, condim=3)
    half_height = 0.5 * WALL_HEIGHT
    for slot in range(slots):
        side, start, end = obstacle_geom_names(slot)
        # Placeholder sizes: place_obstacles sets the real ones at every reset.
        pool.add("body", name=side, pos=(0, 0, -10)).add(
            "geom", name=side, type="box", size=(0.5, 0.05, half_height), **common)
        for name in (start, end):
            pool.add("body", name=name, pos=(0, 0, -10)).add(
                "geom", name=name, type="cylinder", size=(0.05, half_height), **common)
    arena.sensor.add("contact", name=OBSTACLE_CONTACT_SENSOR, subtree1=robot_body, subtree2=pool, data="found")
    # Sizes change at reset; the midphase's per-body trees would not follow.
    arena.option.flag.midphase = "disable"


def build_mjcf(n_humans: int, robot: RobotSpec = _DEFAULT, obstacle_slots: int = 0):
    """The scene as a dm_control ``mjcf.RootElement`` (edit it, then compile)."""
    if not isinstance(n_humans, int) or n_humans < 0:
        raise ValueError(f"n_humans must be a non-negative integer, got {n_humans!r}")
    if not isinstance(obstacle_slots, int) or obstacle_slots < 0:
        raise ValueError(f"obstacle_slots must be a non-negative integer, got {obstacle_slots!r}")
    arena = _arena()
    model = _robot(robot)
    arena.worldbody.attach(model).add("freejoint", name=ROBOT_ROOT_JOINT)
    robot_body = model.find("body", robot.root_body)
    # The free joint's 7 values, then the robot's other joints at rest.
    other_joints = sum(1 for joint in model.find_all("joint") if joint.tag != "freejoint")
    home_qpos = [0.0, 0.0, robot_home_height(robot), 1.0, 0.0, 0.0, 0.0] + [0.0] * other_joints
    for index in range(n_humans):
        body = _human(index)
        arena.worldbody.attach(body)
        arena.sensor.add(
            "contact", name=f"{human_model_name(index)}_contact", subtree1=robot_body,
            body2=body.find("body", human.BODY), data="found",
        )
        home_qpos += [0.0, 0.0]
    if obstacle_slots:
        _add_obstacle_pool(arena, obstacle_slots, robot_body)
    arena.keyframe.add("key", name=HOME_KEYFRAME, qpos=home_qpos)
    return arena


@functools.lru_cache(maxsize=None)
def _compiled_xml(n_humans: int, robot: RobotSpec, obstacle_slots: int = 0) -> tuple[str, tuple]:
    """Composing with mjcf costs ~50 ms; the XML is cached per crowd size, robot and obstacle pool."""
    arena = build_mjcf(n_humans, robot, obstacle_slots)
    return arena.to_xml_string(), tuple(arena.get_assets().items())


def build_model(n_humans: int, robot: RobotSpec = _DEFAULT, obstacle_slots: int = 0) -> mujoco.MjModel:
    xml, assets = _compiled_xml(n_humans, robot, obstacle_slots)
    return mujoco.MjModel.from_xml_string(xml, dict(assets))


def _contiguous(addresses: list[int], what: str) -> slice:
    """The slice covering ``addresses``; they must be consecutive."""
    start = addresses[0] if addresses else 0
    if list(addresses) != list(range(start, start + len(addresses))):
        raise RuntimeError(f"{what} addresses are not contiguous: {addresses}")
    return slice(start, start + len(addresses))


class CrowdScene:
    """A compiled scene with named views into its ``MjData``.

    Views (numpy arrays sharing ``data``'s memory, valid for its lifetime):
    ``robot_qpos`` (7: x, y, z, qw, qx, qy, qz), ``robot_qvel`` (6: world
    linear velocity, body-frame angular velocity), ``wheel_qvel`` and
    ``wheel_ctrl`` (one per drive actuator of the robot: the SCOUT MINI's 4
    wheels), ``human_qpos``/``human_qvel``/``human_ctrl`` (N, 2),
    ``human_contacts`` (N,: contacts found between human i and the robot,
    as of the latest physics step).
    """

    def __init__(self, n_humans: int, robot: RobotSpec = _DEFAULT, obstacle_slots: int = 0) -> None:
        self.n_humans = n_humans
        self.robot = robot
        self.obstacle_slots = obstacle_slots
        self.model = model = build_model(n_humans, robot, obstacle_slots)
        self.data = data = mujoco.MjData(model)
        self.timestep = float(model.opt.timestep)
        self.home_key = model.key(HOME_KEYFRAME).id
        self.robot_home_height = float(model.key_qpos[self.home_key][2])
        self.camera_names = (TOP_DOWN_CAMERA, *(robot.attached(name) for name in robot.cameras))
        self.top_down_camera = TOP_DOWN_CAMERA
        # The robot's first camera follows it (the SCOUT MINI's "chase").
        self.chase_camera = robot.attached(robot.cameras[0]) if robot.cameras else None

        # The attachment frame compiles to a body ("scout_mini/") holding the
        # free joint, with the robot's root body at its origin; find the joint
        # through the root body rather than by dm_control's naming of it.
        root_body = robot.attached(robot.root_body)
        self.robot_body_id = model.body(root_body).id
        frame_body = int(model.body_rootid[self.robot_body_id])
        free = model.jnt_type[model.body_jntadr[frame_body]] == mujoco.mjtJoint.mjJNT_FREE
        if model.body_jntnum[frame_body] != 1 or not free:
            raise RuntimeError(f"{root_body} is not carried by a single free joint")
        body_pos, body_quat = model.body_pos[self.robot_body_id], model.body_quat[self.robot_body_id]
        if np.any(body_pos) or np.any(body_quat != (1.0, 0.0, 0.0, 0.0)):
            raise RuntimeError(f"{root_body} must sit at its free joint's origin")
        root = model.joint(int(model.body_jntadr[frame_body]))
        qpos0, dof0 = int(root.qposadr[0]), int(root.dofadr[0])
        # The drive joints and actuators ("wheel": the SCOUT MINI's), in the spec's order.
        wheels = [model.joint(robot.attached(name)) for name in robot.drive_joints]
        wheel_dofs = _contiguous([int(j.dofadr[0]) for j in wheels], "wheel dof")
        wheel_qpos = _contiguous([int(j.qposadr[0]) for j in wheels], "wheel qpos")
        wheel_act = _contiguous(
            [model.actuator(robot.attached(name)).id for name in robot.actuators], "wheel actuator"
        )
        self.robot_geom_ids = np.flatnonzero(model.body_rootid[model.geom_bodyid] == frame_body)

        names = [human_model_name(i) for i in range(n_humans)]
        joint_names = [f"{n}/{j}" for n in names for j in human.JOINTS]
        human_qpos = _contiguous([int(model.joint(j).qposadr[0]) for j in joint_names], "human qpos")
        human_dofs = _contiguous([int(model.joint(j).dofadr[0]) for j in joint_names], "human dof")
        human_act = _contiguous(
            [model.actuator(f"{n}/{a}").id for n in names for a in human.ACTUATORS], "human actuator"
        )
        contacts = _contiguous(
            [int(model.sensor(f"{n}_contact").adr[0]) for n in names], "human contact sensor"
        )
        self.human_body_ids = np.array([model.body(f"{n}/{human.BODY}").id for n in names], dtype=int)
        self.human_geom_ids = np.array([model.geom(f"{n}/{human.COLLISION_GEOM}").id for n in names], dtype=int)
        # Ids for edits of the model (mjcrowd.worlds.randomisation).
        self.floor_geom_id = model.geom(FLOOR_GEOM).id
        self.wheel_geom_ids = np.array([model.geom(robot.attached(name)).id for name in robot.floor_geoms], dtype=int)
        self.wheel_actuator_ids = np.arange(wheel_act.start, wheel_act.stop)
        self.human_actuator_ids = np.arange(human_act.start, human_act.stop).reshape(n_humans, 2)

        # Address blocks, for logs of whole qpos/qvel rows.
        self.robot_xy_adr = slice(qpos0, qpos0 + 2)
        self.robot_linvel_adr = slice(dof0, dof0 + 3)
        self.robot_yaw_rate_adr = dof0 + 5
        self.wheel_dof_adr = wheel_dofs
        self.human_qpos_adr = human_qpos
        self.human_dof_adr = human_dofs

        self.robot_qpos = data.qpos[qpos0:qpos0 + 7]
        self.robot_qvel = data.qvel[dof0:dof0 + 6]
        self.wheel_qpos = data.qpos[wheel_qpos]
        self.wheel_qvel = data.qvel[wheel_dofs]
        self.wheel_ctrl = data.ctrl[wheel_act]
        self.human_qpos = data.qpos[human_qpos].reshape(n_humans, 2)
        self.human_qvel = data.qvel[human_dofs].reshape(n_humans, 2)
        self.human_ctrl = data.ctrl[human_act].reshape(n_humans, 2)
        self.human_contacts = data.sensordata[contacts]
        # The obstacle pool: (slots, 3) geom ids (side box, start and end cylinders).
        self.obstacle_geom_ids = np.array(
            [[model.geom(name).id for name in obstacle_geom_names(k)] for k in range(obstacle_slots)],
            dtype=int).reshape(obstacle_slots, 3)
        if obstacle_slots:
            adr = int(model.sensor(OBSTACLE_CONTACT_SENSOR).adr[0])
            self.obstacle_contact = data.sensordata[adr:adr + 1]
        else:
            self.obstacle_contact = np.zeros(1)

    # -- named physics queries ----------------------------------------------

    def reset(self, robot_xy, robot_heading: float, human_xy) -> None:
        """Everything at rest: the robot on the floor at ``robot_xy`` facing
        ``robot_heading``, the humans at ``human_xy`` (N, 2)."""
        model, data = self.model, self.data
        # The home keyframe: qvel, ctrl and act all zero. Resetting clears
        # time, warnings and the solver's warm start too, so an episode does
        # not depend on the one before it (eval workers reuse their world).
        mujoco.mj_resetDataKeyframe(model, data, self.home_key)
        half = 0.5 * float(robot_heading)
        x, y = robot_xy
        self.robot_qpos[:] = (x, y, self.robot_home_height, math.cos(half), 0.0, 0.0, math.sin(half))
        self.human_qpos[:] = human_xy
        mujoco.mj_forward(model, data)

    def place_obstacles(self, capsules: np.ndarray) -> None:
        """Move and size the pool to ``capsules`` (K, 5) [x1, y1, x2, y2, r]
        (``ObstacleMap.capsules``), K <= ``obstacle_slots``; the slots left
        over are parked under the floor without contacts. Call before
        ``reset`` (which runs ``mj_forward``)."""
        capsules = np.asarray(capsules, dtype=float).reshape(-1, 5)
        if len(capsules) > self.obstacle_slots:
            raise ValueError(f"the scenario has {len(capsules)} obstacle capsules, this scene "
                             f"{self.obstacle_slots} slots")
        h = 0.5 * WALL_HEIGHT
        for slot, (side, start, end) in enumerate(self.obstacle_geom_ids.tolist()):
            if slot < len(capsules):
                x1, y1, x2, y2, r = capsules[slot].tolist()
                length = math.hypot(x2 - x1, y2 - y1)
                self._set_geom(start, (x1, y1, h), (1.0, 0.0, 0.0, 0.0), (r, h, 0.0), (r, r, h), True)
                self._set_geom(end, (x2, y2, h), (1.0, 0.0, 0.0, 0.0), (r, h, 0.0), (r, r, h), length > 0.0)
                if length > 0.0:
                    half = 0.5 * math.atan2(y2 - y1, x2 - x1)
                    size = (0.5 * length, r, h)
                    self._set_geom(side, (0.5 * (x1 + x2), 0.5 * (y1 + y2), h),
                                   (math.cos(half), 0.0, 0.0, math.sin(half)), size, size, True)
                    continue
                parked = (side,)
            else:
                parked = (side, start, end)
            for geom in parked:
                tiny = (_PARKED_SIZE,) * 3
                self._set_geom(geom, (0.0, 0.0, -10.0), (1.0, 0.0, 0.0, 0.0), tiny, tiny, False)

    def _set_geom(self, geom: int, pos, quat, size, half_box, active: bool) -> None:
        model = self.model
        body = model.geom_bodyid[geom]
        model.body_pos[body] = pos
        model.body_quat[body] = quat
        model.geom_size[geom] = size
        # The bounds MuJoCo culls with (compiled once; kept true to the new size).
        model.geom_aabb[geom] = (0.0, 0.0, 0.0, *half_box)
        model.bvh_aabb[model.body_bvhadr[body]] = (0.0, 0.0, 0.0, *half_box)
        model.geom_rbound[geom] = math.sqrt(sum(s * s for s in half_box)) if model.geom_type[geom] == \
            mujoco.mjtGeom.mjGEOM_BOX else math.hypot(size[0], size[1])
        model.geom_contype[geom] = OBSTACLE_CONTYPE if active else 0
        model.geom_conaffinity[geom] = OBSTACLE_CONAFFINITY if active else 0
        model.geom_rgba[geom, 3] = OBSTACLE_RGBA[3] if active else 0.0

    def robot_position(self) -> np.ndarray:
        return self.robot_qpos[:2].copy()

    def robot_velocity(self) -> np.ndarray:
        """World-frame planar velocity of the robot's origin."""
        return self.robot_qvel[:2].copy()

    def robot_heading(self) -> float:
        return yaw_from_quat(self.robot_qpos[3:7].tolist())

    def human_positions(self) -> np.ndarray:
        return self.human_qpos.copy()

    def human_velocities(self) -> np.ndarray:
        return self.human_qvel.copy()

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised since the last reset, by name."""
        counts = self.data.warning.number
        return {mujoco.mjtWarning(i).name: int(c) for i, c in enumerate(counts) if c}
