"""The MuJoCo world's drive controller per tick, compiled (``mjcrowd.jit``).

``controller_tick`` is one tick of ``MujocoWorld.step``'s loop before
``mj_step``: the robot's pose and twist read from its free joint (``yaw_from_quat``,
the forward speed), the reference on the point's line (a new line when the
point reaches the tracking layer), ``PointTracker.command`` and
``TwistTracker.wheel_speeds`` (``tracking_kernels``), written straight into
the wheels' ``ctrl``. The physics stays ``mujoco.mj_step``, called from
Python between ticks. The floats are the Python controller's bit for bit
(tests/test_mujoco_world.py).

``constants`` is the tracker's numbers, the inner loop's, then the world's
(``W_*``); ``io`` the controller's state (``tracking_kernels``' state
layout), then the point's line (``IO_*``), kept from step to step (the
carried segment of a delayed point).
"""

from __future__ import annotations

import math

from mjcrowd.jit import njit
from mjcrowd.jit_math import python_hypot
from mjcrowd.robots.scout_mini.tracking_kernels import (
    CONTROLLER_STATE,
    TRACKER_CONSTANTS,
    TWIST_CONSTANTS,
    point_command,
    twist_wheel_speeds,
)

W_TICKS, W_DELAY, W_DT, W_FEEDFORWARD = range(TRACKER_CONSTANTS + TWIST_CONSTANTS,
                                              TRACKER_CONSTANTS + TWIST_CONSTANTS + 4)
CONSTANTS = TRACKER_CONSTANTS + TWIST_CONSTANTS + 4
# The point's line: whether there is one yet, the point it runs to, its start and step, its speed and offset
# (tick 1 of the line is step tick offset + 1); then this step's point.
IO_SEGMENT, IO_TRACKED_X, IO_TRACKED_Y, IO_START_X, IO_START_Y, IO_STEP_X, IO_STEP_Y, IO_SPEED, IO_OFFSET, \
    IO_TARGET_X, IO_TARGET_Y = range(CONTROLLER_STATE, CONTROLLER_STATE + 11)
IO = CONTROLLER_STATE + 11


@njit
def controller_tick(c, io, robot_qpos, robot_qvel, wheel_ctrl, tick):
    """Tick ``tick`` (1-based) of the step: the wheels' ``ctrl`` for the robot as the physics has it now."""
    x, y = robot_qpos[0], robot_qpos[1]
    qw, qx, qy, qz = robot_qpos[3], robot_qpos[4], robot_qpos[5], robot_qpos[6]
    vx, vy, yaw_rate = robot_qvel[0], robot_qvel[1], robot_qvel[5]
    if tick == int(c[W_DELAY]) + 1:  # the new point reaches the tracking layer
        io[IO_SEGMENT] = 1.0
        io[IO_TRACKED_X] = io[IO_TARGET_X]
        io[IO_TRACKED_Y] = io[IO_TARGET_Y]
        io[IO_START_X] = x
        io[IO_START_Y] = y
        io[IO_OFFSET] = c[W_DELAY]
        step_x = io[IO_TARGET_X] - x
        step_y = io[IO_TARGET_Y] - y
        io[IO_STEP_X] = step_x
        io[IO_STEP_Y] = step_y
        io[IO_SPEED] = python_hypot(step_x, step_y) / c[W_DT] if c[W_FEEDFORWARD] != 0.0 else 0.0
    if io[IO_SEGMENT] == 0.0:  # no command yet: the wheels hold still
        for i in range(wheel_ctrl.shape[0]):
            wheel_ctrl[i] = 0.0
        return
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))  # geometry.yaw_from_quat
    forward = vx * math.cos(yaw) + vy * math.sin(yaw)
    has_reference = c[W_FEEDFORWARD] != 0.0
    reference_x = reference_y = 0.0
    if has_reference:
        fraction = (tick - int(io[IO_OFFSET])) / int(c[W_TICKS])
        reference_x = io[IO_START_X] + fraction * io[IO_STEP_X]
        reference_y = io[IO_START_Y] + fraction * io[IO_STEP_Y]
    v, omega = point_command(c, io, x, y, yaw, forward, yaw_rate, io[IO_TRACKED_X], io[IO_TRACKED_Y], has_reference,
                             reference_x, reference_y, io[IO_SPEED])
    twist_wheel_speeds(c, io, v, omega, forward, yaw_rate, wheel_ctrl)
