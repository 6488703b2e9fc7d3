"""Kobuki-like differential-drive base: the one place for its constants.

Geometry and limits follow Yujin Robot's Kobuki spec sheet and kobuki_driver's
parameters (see assets/kobuki/README.md, with each assumption and its
reason); names are those of assets/kobuki/*.xml, and tests/test_assets.py
checks that the two agree.
"""

from __future__ import annotations

import math

from mjcrowd.resources import ASSETS_DIR as _ASSETS_DIR

ASSETS_DIR = _ASSETS_DIR / "kobuki"
XML_PATH = ASSETS_DIR / "kobuki.xml"
SCENE_XML_PATH = ASSETS_DIR / "scene.xml"

# Geometry (m) and mass (kg).
DIAMETER = 0.3515
RADIUS = DIAMETER / 2  # the round base: its footprint is this disc (≈ 0.176 m)
HEIGHT = 0.1248  # top of the base above the floor
GROUND_CLEARANCE = 0.015
WHEEL_RADIUS = 0.035
WHEEL_WIDTH = 0.021
TRACK = 0.23  # between the wheel centres
CASTER_OFFSET = 0.115  # front and rear casters, ahead of and behind the axle
MASS = 2.35  # the bare base (a TurtleBot 2 with its plates is ≈ 6.3 kg)
PAYLOAD_MAX = 5.0  # kg, rated on a hard floor

# Casters roll and the wheels barely slip: open-loop turning in scene.xml
# reaches 99 % of the no-slip rate (README.md), so the feedforward track is
# the geometric one and the (v, ω) loop only trims.
EFFECTIVE_TRACK = TRACK

# Limits: the spec sheet's top speed and turn rate; the wheel speed is the
# top speed at the rim (the actuators' ctrlrange).
V_MAX = 0.7  # m/s
OMEGA_MAX = math.pi  # rad/s, 180 °/s
WHEEL_SPEED_MAX = V_MAX / WHEEL_RADIUS  # 20 rad/s
WHEEL_TORQUE_MAX = 1.0  # N·m at the wheel, the actuators' forcerange (assumed, README.md)
# Body accelerations the tracking layer asks for (assumed, README.md).
ACCEL_MAX = 1.0  # m/s²
ANGULAR_ACCEL_MAX = 6.0  # rad/s²

# MJCF names (dm_control.mjcf prefixes them with "<model>/" when attached).
ROOT_BODY = "base_link"
ROOT_JOINT = "root"
CHASSIS_SITE = "chassis"
BODY_GEOM = "body_collision"
# Actuator order = wheel order = the order of mjcrowd.robots.kobuki.drive's wheel speeds.
WHEELS = ("left_wheel", "right_wheel")
WHEEL_JOINTS = WHEELS
WHEEL_ACTUATORS = WHEELS
CASTERS = ("front_caster_collision", "rear_caster_collision")
POS_SENSOR = "chassis_pos"
QUAT_SENSOR = "chassis_quat"
LINVEL_SENSOR = "chassis_linvel"  # body frame: v = [0]
ANGVEL_SENSOR = "chassis_angvel"  # body frame: ω = [2]
CHASE_CAMERA = "chase"
TOP_DOWN_CAMERA = "top_down"  # in scene.xml
HOME_KEYFRAME = "home"
