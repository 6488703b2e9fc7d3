"""The physical world: a robot (``EnvConfig.robot_model``; the SCOUT-MINI-like
skid-steer base by default) among MJCF humans.

Behind the same ``World`` interface as the holonomic world. One control step
(``EnvConfig.dt`` = 0.25 s) is 125 physics steps of 2 ms (implicitfast):

- the humans' velocity servos get their ORCA velocity once, at the start of
  the step (each is a 70 kg body on two slide joints; contacts can stop it);
- the robot runs its drive controller (``RobotSpec.drive_controller``; the
  SCOUT MINI's PID tracking layer, ``mjcrowd.robots.scout_mini.tracking``) at
  ``TrackingConfig.control_rate_hz`` (100 Hz: 25 ticks of 5 physics steps):
  each tick turns (pose, measured twist, target = next point) into its
  actuator targets (the SCOUT MINI's four wheel speeds), then
  ``mujoco.mj_step(model, data, 5)``;
- a crowd with a per-tick hook (``mjcrowd.humans.base.Crowd.tick_velocities``,
  set as ``human_tick`` by the env) re-sets the humans' servos at every tick
  before the physics advances; ORCA has none.

State is read from the physics: robot position and world-frame planar
velocity from its free joint, heading = yaw of its orientation; humans from
their slide joints.

Collisions. ``StepReport.min_gap[i]`` is the smallest gap between the robot
disc and human i's disc (benchmark radii, 0.3 m each, from the config),
sampled at every control tick including the start of the step (every 10 ms).
``StepReport.contact`` is True when any robot geom touched any human geom at
any tick (MuJoCo contact sensors). Static obstacles (a scenario family's
walls and pillars: the scene's pool of static geoms, ``CrowdScene.place_obstacles``
at reset) give ``obstacle_contact`` the same way (one sensor for all of
them) and ``obstacle_gap`` from the disc swept along the ticks' positions. **By default an episode in this world ends
on either of them** (``EnvConfig.collision_source="auto"``): a human walking
into the robot is stopped by the chassis, often before the discs overlap, so
the disc alone misses most real collisions (ORCA, 5 humans, 500 test cases:
contact in 75 % of the episodes, disc overlap in 18 %). ``collision_source=
"disc"`` scores like the holonomic world; both flags are in ``info`` either
way. The chassis (0.58 x 0.38 m plus wheels) does not fill
the disc exactly: a human can touch a wheel from the side just before the
discs overlap, or overlap the disc just ahead of the bumper untouched.

Frames from inside a step: ``add_frame_hook(callback, period)`` makes
the world call ``callback(time)`` at reset and every ``period`` seconds of
simulated time (a whole number of control ticks), between two ticks: a video
at 25 frames per second (every 4 ticks) although a step lasts 0.25 s, the
LiDAR of ``mjcrowd.env.perceived`` at 20 Hz. Several hooks coexist, each
with its own period; at a time that is due for several they run in the
order they were added (the env's perception hook, added when the env is
built, runs before a video recorder's, which then draws the fresh scan).
Hooks only read the physics: a run is bit-identical with or without them.

Diagnostics of the latest step (``MujocoWorld.last_step_stats``, computed on
first access): tracking error at the end of the step, path length, turn rate
and wheel speed statistics, peak robot and human speeds. The contacts that
began in it (``last_step_contact_onsets``), with the velocities they met at.

Ladder factors (both off by default; off, an episode is bit-identical to a
world without them):

- ``EnvConfig.actuation_delay`` (``mjcrowd.worlds.delay``): the step's next
  point reaches the tracking layer ``delay_ticks`` ticks into the step; the
  previous point's line runs until then. ``last_step_targets`` gives the
  point tracked at each tick.
- ``EnvConfig.randomisation`` (``mjcrowd.worlds.randomisation``): at every
  reset the physics (wheel-floor friction, payload, wheel torque limit,
  human masses and servo forces) is drawn from the case seed and written
  into ``model``; with it off (``randomisation`` attribute None, read at each
  reset) a reset after a randomised episode restores the compiled model bit
  for bit. ``last_randomisation`` holds the episode's draw (for ``info``).

A MuJoCo warning (``data.warning``) or a non-finite state after a step
raises ``RuntimeError`` naming it: the physics became unreliable and the
episode must not be scored.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable

import mujoco
import numpy as np

from mjcrowd import jit
from mjcrowd.geometry import yaw_from_quat
from mjcrowd.robots.scout_mini.tracking import PointTracker, TrackingController
from mjcrowd.scenarios import Scenario
from mjcrowd.scenes import obstacle_slots
from mjcrowd.worlds.base import StepReport, World, WorldState
from mjcrowd.worlds.delay import actuation_delay_ticks, tracked_points
from mjcrowd.worlds.randomisation import NominalPhysics, domain_randomize, randomisation_rng
from mjcrowd.worlds.scene import CrowdScene


@dataclasses.dataclass(frozen=True, eq=False)
class FrameHook:
    """A hook of ``MujocoWorld.add_frame_hook`` (its handle): ``callback(time)``
    every ``every`` control ticks."""

    callback: Callable[[float], None]
    every: int


def _compiled_wheels(twist) -> int | None:
    """How many wheels the compiled tick may write for this inner loop: the
    ``compiled_wheels`` of the class that defines its mix (None: its own Python)."""
    for klass in type(twist).__mro__:
        if "mix" in vars(klass) or "wheel_speeds" in vars(klass):
            return vars(klass).get("compiled_wheels")
    return None


def _whole(value: float, what: str) -> int:
    count = round(value)
    if count < 1 or abs(value - count) > 1e-9 * max(1.0, value):
        raise ValueError(f"{what} must be a whole number, got {value:g}")
    return count


class MujocoWorld(World):
    """MuJoCo world for an ``mjcrowd.config.EnvConfig``.

    Attributes for renderers and diagnostics: ``model`` and ``data`` (the
    ``mujoco.MjModel``/``MjData``), ``scene`` (named views, see
    ``mjcrowd.worlds.scene.CrowdScene``), ``camera_names``,
    ``top_down_camera``, ``chase_camera``, ``robot`` (the ``RobotSpec``),
    ``controller`` (its drive controller), ``human_tick`` (the crowd's per-tick
    hook or None), ``tick_dt`` (s, one
    control tick), ``target`` (the point being tracked), ``delay_ticks``
    (actuation delay in ticks), ``randomisation`` (the
    ``RandomisationConfig`` applied at each reset, or None; settable).
    """

    def __init__(self, config) -> None:
        self.config = config
        self.dt = float(config.dt)
        self.n_humans = n = config.n_humans
        self.robot = robot = config.robot_spec
        self.scene = scene = CrowdScene(n, robot, obstacle_slots(config))
        self.model, self.data = scene.model, scene.data
        self.camera_names = scene.camera_names
        self.top_down_camera = scene.top_down_camera
        self.chase_camera = scene.chase_camera
        tracking = config.tracking
        self.tick_dt = float(tracking.dt)
        self.control_ticks = _whole(self.dt / tracking.dt, "control step / control tick (dt * control_rate_hz)")
        self.substeps = _whole(tracking.dt / scene.timestep, "control tick / physics timestep")
        self.controller = robot.drive_controller(tracking)
        # Per-tick human velocities: human_tick(time, human_pos, human_vel,
        # robot_pos, robot_vel) -> (N, 2) or None (keep the step's); None = no hook.
        self.human_tick: Callable | None = None
        self._robot_radius = float(config.robot_body_radius)
        self._human_radii = np.full(n, float(config.human.radius))
        self._reach = self._robot_radius + self._human_radii
        # Per-tick logs of the current step: row 0 = its start, row k = after tick k.
        rows = self.control_ticks + 1
        self._qpos_log = np.zeros((rows, self.model.nq))
        self._qvel_log = np.zeros((rows, self.model.nv))
        self._contact_log = np.zeros((rows, n))
        self._obstacle_contact_log = np.zeros(rows)
        self._obstacles = None  # the episode's ObstacleMap where the scene has slots
        self._target: tuple[float, float] | None = None
        self._previous_target: tuple[float, float] | None = None
        # Ladder factors. Actuation delay (mjcrowd.worlds.delay): whole ticks,
        # and the segment of the previous point still to run (None: none yet).
        self.delay_ticks = actuation_delay_ticks(config.actuation_delay, self.tick_dt, self.control_ticks)
        self._carried: tuple | None = None
        # Randomised physics (mjcrowd.worlds.randomisation): the nominal model,
        # restored at every reset after a randomised episode.
        self.randomisation = config.randomisation
        self._nominal = NominalPhysics(scene)
        self._randomised = False
        self._draw = None  # the current episode's PhysicsDraw, None when nominal
        self._frame_hooks: tuple[FrameHook, ...] = ()  # in the order they run
        self._set_hook: FrameHook | None = None  # the one set_frame_hook manages
        self._steps = 0
        self._was_reset = False  # state is readable
        self._ready = False  # step may run: reset, and no physics failure since
        self._state: WorldState | None = None
        self._stats: dict | None = None
        # The compiled controller tick (mjcrowd.jit, mjcrowd.worlds.mujoco_kernels):
        # for the built-in tracking layer only (a robot's own controller, or
        # one with a probe set on it, runs its own Python), and not while a
        # crowd re-sets the humans at every tick (human_tick). Loaded here
        # with MJCROWD_JIT=1, else at an episode's start once the process
        # has run enough steps (jit.worth_compiling).
        self._kernels = None
        controller = self.controller
        self._compilable = (isinstance(controller, TrackingController)
                            and type(controller).wheel_speeds is TrackingController.wheel_speeds
                            and type(controller).actuator_targets is TrackingController.actuator_targets
                            and type(controller.point) is PointTracker
                            and _compiled_wheels(controller.twist) == len(scene.wheel_ctrl)
                            and jit.enabled())
        if self._compilable and jit.worth_compiling("mujoco"):
            self._load_kernels()

    def _load_kernels(self) -> None:
        """Switch to the compiled controller tick (imports numba, loads or compiles the kernel)."""
        from mjcrowd import jit_math

        self._compilable = False  # decided once
        if not jit_math.self_check():
            return
        from mjcrowd.robots.scout_mini import tracking_kernels
        from mjcrowd.worlds import mujoco_kernels

        controller = self.controller
        self._tracking_kernels = tracking_kernels
        self._constants = np.concatenate([
            tracking_kernels.tracker_constants(controller.point),
            tracking_kernels.twist_constants(controller.twist),
            [self.control_ticks, self.delay_ticks, self.dt, float(controller.config.feedforward)]])
        self._io = np.zeros(mujoco_kernels.IO)
        self._kernels = mujoco_kernels

    # -- World interface ---------------------------------------------------

    def reset(self, scenario: Scenario) -> WorldState:
        if scenario.n_humans != self.n_humans:
            raise ValueError(
                f"this world was built for {self.n_humans} humans, the scenario has {scenario.n_humans}"
            )
        if self.randomisation is not None:
            rng = randomisation_rng(scenario.seed)
            self._draw = domain_randomize(self.model, self._nominal, self.randomisation, rng)
            self._randomised = True
        elif self._randomised:  # back to the nominal physics after a randomised episode
            self._nominal.restore(self.model)
            self._randomised, self._draw = False, None
        if self.scene.obstacle_slots:
            self._obstacles = scenario.obstacle_map
            self.scene.place_obstacles(self._obstacles.capsules)
        elif len(scenario.obstacle_map):
            raise ValueError("this world was built without obstacle slots (a CrowdNav family); the scenario has "
                             f"{len(scenario.obstacle_map)} obstacle capsules")
        self.scene.reset(scenario.robot_start, float(scenario.robot_heading), scenario.human_starts)
        self.controller.reset()
        if self._compilable and jit.worth_compiling("mujoco"):
            self._load_kernels()
        self._steps = 0
        self._target = self._previous_target = None
        self._carried = None
        self._state = self._stats = None
        self._was_reset = self._ready = True
        for hook in self._frame_hooks:
            self._call_frame_hook(hook.callback, 0.0)
        return self.state

    def step(self, next_point: np.ndarray, human_velocities: np.ndarray) -> StepReport:
        if not self._ready:
            raise RuntimeError("MujocoWorld.step called before reset (or after a physics failure)")
        target = (float(next_point[0]), float(next_point[1]))
        if not (math.isfinite(target[0]) and math.isfinite(target[1])):
            raise ValueError(f"next_point must be finite, got {target}")
        scene, model, data = self.scene, self.model, self.data
        if np.shape(human_velocities) != (self.n_humans, 2):
            raise ValueError(
                f"human_velocities must have shape ({self.n_humans}, 2), got {np.shape(human_velocities)}"
            )
        scene.human_ctrl[:] = human_velocities  # once per control step

        qpos, qvel, contacts = data.qpos, data.qvel, scene.human_contacts
        qpos_log, qvel_log, contact_log = self._qpos_log, self._qvel_log, self._contact_log
        qpos_log[0] = qpos
        qvel_log[0] = qvel
        contact_log[0] = contacts
        # Without obstacle slots there is no sensor to log (its log stays 0).
        obstacle_contact = scene.obstacle_contact if scene.obstacle_slots else None
        obstacle_log = self._obstacle_contact_log
        if obstacle_contact is not None:
            obstacle_log[0] = obstacle_contact[0]
        robot_qpos, robot_qvel, wheel_ctrl = scene.robot_qpos, scene.robot_qvel, scene.wheel_ctrl
        wheel_speeds = self.controller.actuator_targets
        human_tick, human_ctrl = self.human_tick, scene.human_ctrl
        mj_step, substeps = mujoco.mj_step, self.substeps
        cos, sin = math.cos, math.sin
        ticks = self.control_ticks
        # Trajectory mode: the reference slides along the straight line from
        # where the robot is when the point arrives to the point, reaching it
        # one control step later (at the end of this step without delay).
        # With an actuation delay of k ticks (mjcrowd.worlds.delay) the point
        # arrives at tick k; ticks 1..k run the carried segment of the
        # previous point (None before the episode's first: hold still).
        feedforward = self.controller.config.feedforward
        dt, delay = self.dt, self.delay_ticks
        segment = self._carried
        if segment is not None:
            tracked, x0, y0, step_x, step_y, speed, offset = segment
        reference = None
        self._previous_target, self._target = self._target, target
        hooks, ticks_before = self._frame_hooks, self._steps * ticks  # added during the step: from the next
        controller = self.controller
        if (self._kernels is not None and human_tick is None and "wheel_speeds" not in vars(controller)
                and "actuator_targets" not in vars(controller)):
            self._compiled_ticks(target, qpos, qvel, contacts, obstacle_contact, hooks, ticks_before)
        else:
            if self._compilable:
                jit.STEPS["mujoco"] += 1
            for tick in range(1, ticks + 1):
                x, y, _, qw, qx, qy, qz = robot_qpos.tolist()
                vx, vy, _, _, _, yaw_rate = robot_qvel.tolist()
                if tick == delay + 1:  # the new point reaches the tracking layer
                    tracked, x0, y0, offset = target, x, y, delay
                    step_x, step_y = target[0] - x0, target[1] - y0
                    speed = math.hypot(step_x, step_y) / dt if feedforward else 0.0
                    segment = True
                if segment is None:  # no command yet: the wheels hold still
                    wheel_ctrl[:] = 0.0
                else:
                    yaw = yaw_from_quat((qw, qx, qy, qz))
                    forward = vx * cos(yaw) + vy * sin(yaw)
                    if feedforward:
                        fraction = (tick - offset) / ticks
                        reference = (x0 + fraction * step_x, y0 + fraction * step_y)
                    wheel_ctrl[:] = wheel_speeds((x, y, yaw), (forward, yaw_rate), tracked, reference, speed)
                if human_tick is not None:
                    velocities = human_tick((self._steps * ticks + tick - 1) * self.tick_dt, scene.human_positions(),
                                            scene.human_velocities(), np.array([x, y]), np.array([vx, vy]))
                    if velocities is not None:
                        human_ctrl[:] = velocities
                mj_step(model, data, substeps)
                qpos_log[tick] = qpos
                qvel_log[tick] = qvel
                contact_log[tick] = contacts
                if obstacle_contact is not None:
                    obstacle_log[tick] = obstacle_contact[0]
                if hooks:
                    now = ticks_before + tick
                    for hook in hooks:
                        if now % hook.every == 0:
                            self._call_frame_hook(hook.callback, now * self.tick_dt)

            if delay:  # the rest of this point's line runs in the next step's first ticks
                self._carried = (target, x0, y0, step_x, step_y, speed, delay - ticks)
        self._steps += 1
        self._state = self._stats = None
        self._check_physics()

        # Planar positions as complex numbers (x + iy views of the log): one
        # |difference| per tick and human, the cheapest numpy form.
        robot_xy = qpos_log[:, scene.robot_xy_adr].view(np.complex128)  # (ticks + 1, 1)
        human_xy = qpos_log[:, scene.human_qpos_adr].view(np.complex128)  # (ticks + 1, N)
        centre = np.abs(human_xy - robot_xy).min(axis=0)
        if not self.scene.obstacle_slots:
            return StepReport(min_gap=centre - self._reach, contact=bool(contact_log.any()))
        # The disc swept along the tick-to-tick chords, as in the unicycle world.
        obstacle_gap = self._obstacles.swept_clearance_path(qpos_log[:, scene.robot_xy_adr]) - self._robot_radius
        return StepReport(min_gap=centre - self._reach, contact=bool(contact_log.any()),
                          obstacle_gap=obstacle_gap, obstacle_contact=bool(obstacle_log.any()))

    def _compiled_ticks(self, target, qpos, qvel, contacts, obstacle_contact, hooks, ticks_before) -> None:
        """The step's ticks with the compiled controller (``mujoco_kernels``):
        the Python loop of ``step`` with ``controller_tick`` in place of the
        pose, reference and controller lines, the same floats."""
        kernels, tracking_kernels = self._kernels, self._tracking_kernels
        scene, model, data, io, constants = self.scene, self.model, self.data, self._io, self._constants
        point, twist = self.controller.point, self.controller.twist
        ticks, delay = self.control_ticks, self.delay_ticks
        # The controller's state in, this step's point, and the carried line of a delayed point (self._carried).
        io[:tracking_kernels.CONTROLLER_STATE] = (*point._command, point._distance_integral,
                                                  point._heading_integral, point._direction,
                                                  twist._v_integral, twist._omega_integral)
        carried = self._carried
        if carried is None:
            io[kernels.IO_SEGMENT] = 0.0
            io[kernels.IO_TARGET_X:kernels.IO_TARGET_Y + 1] = target
        else:
            tracked, x0, y0, step_x, step_y, speed, offset = carried
            io[kernels.IO_SEGMENT:kernels.IO_TARGET_Y + 1] = (1.0, *tracked, x0, y0, step_x, step_y, speed, offset,
                                                            *target)
        tick_kernel, mj_step, substeps = kernels.controller_tick, mujoco.mj_step, self.substeps
        robot_qpos, robot_qvel, wheel_ctrl = scene.robot_qpos, scene.robot_qvel, scene.wheel_ctrl
        qpos_log, qvel_log, contact_log, obstacle_log = (self._qpos_log, self._qvel_log, self._contact_log,
                                                         self._obstacle_contact_log)
        for tick in range(1, ticks + 1):
            tick_kernel(constants, io, robot_qpos, robot_qvel, wheel_ctrl, tick)
            mj_step(model, data, substeps)
            qpos_log[tick] = qpos
            qvel_log[tick] = qvel
            contact_log[tick] = contacts
            if obstacle_contact is not None:
                obstacle_log[tick] = obstacle_contact[0]
            if hooks:
                now = ticks_before + tick
                for hook in hooks:
                    if now % hook.every == 0:
                        self._call_frame_hook(hook.callback, now * self.tick_dt)
        if delay:  # the rest of this point's line runs in the next step's first ticks
            tracked_x, tracked_y, x0, y0, step_x, step_y, speed = io[kernels.IO_TRACKED_X:kernels.IO_OFFSET].tolist()
            self._carried = ((tracked_x, tracked_y), x0, y0, step_x, step_y, speed, delay - ticks)
        (v, omega, point._distance_integral, point._heading_integral, direction, twist._v_integral,
         twist._omega_integral) = io[:tracking_kernels.CONTROLLER_STATE].tolist()
        point._command, point._direction = (v, omega), int(direction)

    @property
    def state(self) -> WorldState:
        if not self._was_reset:
            raise RuntimeError("world has not been reset")
        if self._state is None:
            scene = self.scene
            self._state = WorldState(
                time=self._steps * self.dt,
                robot_position=scene.robot_position(),
                robot_velocity=scene.robot_velocity(),
                robot_heading=scene.robot_heading(),
                robot_radius=self._robot_radius,
                human_positions=scene.human_positions(),
                human_velocities=scene.human_velocities(),
                human_radii=self._human_radii,
            )
        return self._state

    def close(self) -> None:
        self._ready = False

    # -- frames inside a step --------------------------------------------------

    @property
    def target(self) -> tuple[float, float] | None:
        """The next point the robot tracks: that of the step running or just
        taken (None before the first step since reset)."""
        return self._target

    @property
    def last_step_targets(self) -> np.ndarray:
        """The point the tracking layer tracked at each tick of the latest
        step, shape (ticks, 2): row j-1 is tick j. With an actuation delay of
        k ticks the first k rows are the previous step's point (NaN before the
        episode's first point: the base held still). Empty (0, 2) before the
        first step since reset."""
        if self._steps == 0:
            return np.zeros((0, 2))
        return tracked_points(self.control_ticks, self.delay_ticks, self._previous_target, self._target)

    @property
    def last_randomisation(self) -> dict:
        """The physics drawn for the current episode
        (``mjcrowd.worlds.randomisation.PhysicsDraw.as_dict``: plain floats
        and lists, ready for an env's ``info``); empty when randomisation is off."""
        return {} if self._draw is None else self._draw.as_dict()

    def add_frame_hook(self, callback: Callable[[float], None], period: float) -> FrameHook:
        """Call ``callback(time)`` at every reset (time 0) and inside ``step``
        every ``period`` seconds of simulated time from then on (a whole
        number of control ticks, ``tick_dt``), after the hooks added before
        it; returns the handle for ``remove_frame_hook``. A hook added during
        a step is called from the next step on.

        While it runs, the physics (``data``, the ``scene`` views) is at
        ``time``; ``state`` is not updated until the step ends. It must only
        read: anything it writes would change the episode.
        """
        every = _whole(period / self.tick_dt, f"frame period / control tick ({self.tick_dt:g} s)")
        hook = FrameHook(callback, every)
        self._frame_hooks = self._frame_hooks + (hook,)
        return hook

    def remove_frame_hook(self, hook: FrameHook) -> None:
        """Stop calling the hook ``add_frame_hook`` returned (removing it twice is a no-op)."""
        self._frame_hooks = tuple(h for h in self._frame_hooks if h is not hook)

    @property
    def frame_hooks(self) -> tuple[FrameHook, ...]:
        """The hooks, in the order they run."""
        return self._frame_hooks

    def set_frame_hook(self, callback: Callable[[float], None] | None, period: float | None = None) -> None:
        """One hook of one's own: replaces the hook the previous
        ``set_frame_hook`` call set (``callback=None`` removes it) and leaves
        those of ``add_frame_hook`` alone; see there."""
        if callback is not None and period is None:
            raise ValueError("set_frame_hook needs the period (s) between two calls")
        new = None if callback is None else self.add_frame_hook(callback, period)
        if self._set_hook is not None:
            self.remove_frame_hook(self._set_hook)
        self._set_hook = new

    def _call_frame_hook(self, hook: Callable[[float], None], time: float) -> None:
        try:
            hook(time)
        except BaseException:
            self._ready = False  # the step is left half done
            raise

    # -- diagnostics ---------------------------------------------------------

    @property
    def last_step_contact_onsets(self) -> list[dict]:
        """Robot–human contacts that began in the latest step, by human:
        ``human`` (index), ``time`` (s), and the planar ``robot_velocity`` and
        ``human_velocity`` at the tick before (as they met, before the contact
        acted) and ``robot_to_human`` (centre to centre, at the onset), for
        who-hit-whom (``mjcrowd.evaluation.social.who_hit_whom``). At most one
        per human, its first tick, and none for a human already touching at
        the start of the step: bodies pressed together make and break contact
        from tick to tick, and that is one collision. Read from the step's
        logs only; empty before the first step."""
        if self._steps == 0:
            return []
        scene, touching = self.scene, self._contact_log > 0
        began = touching[1:].any(axis=0) & ~touching[0]
        onsets = [(int(np.argmax(touching[1:, i])), int(i)) for i in np.flatnonzero(began)]  # (tick - 1, human)
        if not onsets:
            return []
        n = self.n_humans
        human_xy = self._qpos_log[:, scene.human_qpos_adr].reshape(-1, n, 2)
        human_v = self._qvel_log[:, scene.human_dof_adr].reshape(-1, n, 2)
        robot_xy = self._qpos_log[:, scene.robot_xy_adr]
        robot_v = self._qvel_log[:, scene.robot_linvel_adr][:, :2]
        start = (self._steps - 1) * self.control_ticks
        return [{"human": int(i), "time": (start + k + 1) * self.tick_dt,
                 "robot_velocity": robot_v[k].tolist(), "human_velocity": human_v[k, i].tolist(),
                 "robot_to_human": (human_xy[k + 1, i] - robot_xy[k + 1]).tolist()}
                for k, i in onsets]

    @property
    def last_step_stats(self) -> dict[str, float]:
        """Tracking diagnostics of the latest step (empty before the first).

        ``target`` the step's commanded point (with an actuation delay it is
        tracked from tick ``delay_ticks`` on); ``tracking_error`` its distance from
        the robot at the end of the step (m); ``commanded_length`` start of
        step to the point and ``path_length`` the distance actually driven,
        over the ticks (m); ``omega_mean``/``omega_max`` of |yaw rate|
        (rad/s) and ``wheel_speed_mean``/``wheel_speed_max`` of |measured
        wheel speed| (rad/s) over the ticks; ``speed_max`` and
        ``human_speed_max`` peak planar speeds (m/s); ``contact_ticks`` the
        samples with a robot–human contact.
        """
        if self._steps == 0:
            return {}
        if self._stats is None:
            scene = self.scene
            xy = self._qpos_log[:, scene.robot_xy_adr]
            ticks = self._qvel_log[1:]
            tx, ty = self._target
            omega = np.abs(ticks[:, scene.robot_yaw_rate_adr])
            wheels = np.abs(ticks[:, scene.wheel_dof_adr])
            linear = ticks[:, scene.robot_linvel_adr]
            human = ticks[:, scene.human_dof_adr].reshape(len(ticks), self.n_humans, 2)
            self._stats = {
                "target": (tx, ty),
                "tracking_error": math.hypot(tx - xy[-1, 0], ty - xy[-1, 1]),
                "commanded_length": math.hypot(tx - xy[0, 0], ty - xy[0, 1]),
                "path_length": float(np.sum(np.hypot(*np.diff(xy, axis=0).T))),
                "omega_mean": float(omega.mean()),
                "omega_max": float(omega.max()),
                "wheel_speed_mean": float(wheels.mean()),
                "wheel_speed_max": float(wheels.max()),
                "speed_max": float(np.hypot(linear[:, 0], linear[:, 1]).max()),
                "human_speed_max": float(np.hypot(human[..., 0], human[..., 1]).max(initial=0.0)),
                "contact_ticks": int(np.count_nonzero(self._contact_log.any(axis=1))),
            }
        return self._stats

    def _check_physics(self) -> None:
        # MuJoCo flags NaN/huge qpos, qvel, qacc itself (mjWARN_BAD*, and
        # resets the state); the sum also catches anything it let through.
        finite = math.isfinite(self._qpos_log.sum() + self._qvel_log.sum())
        if finite and not self.data.warning.number.any():
            return
        warnings = self.scene.warnings()
        if warnings or not finite:
            self._ready = False
            time = self._steps * self.dt
            problem = (
                "MuJoCo warning(s) " + ", ".join(f"{name} (x{count})" for name, count in warnings.items())
                if warnings
                else "non-finite qpos/qvel"
            )
            raise RuntimeError(
                f"MujocoWorld: {problem} in the control step ending at t = {time:.2f} s; "
                "the physics is unreliable, reset the world before stepping again"
            )
