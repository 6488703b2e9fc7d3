"""SCOUT-MINI-like skid-steer base: the one place for its constants.

Geometry and limits follow AgileX's SCOUT MINI manual (see
assets/scout_mini/README.md); names are those of assets/scout_mini/*.xml, and
tests/test_assets.py checks that the two agree.
"""

from __future__ import annotations

import math

from mjcrowd.resources import ASSETS_DIR as _ASSETS_DIR

ASSETS_DIR = _ASSETS_DIR / "scout_mini"
XML_PATH = ASSETS_DIR / "scout_mini.xml"
SCENE_XML_PATH = ASSETS_DIR / "scene.xml"

# Geometry (m) and mass (kg).
WHEEL_RADIUS = 0.08
TRACK = 0.49  # lateral distance between left and right wheel centres
WHEELBASE = 0.451  # longitudinal distance between front and rear axles
FOOTPRINT = (0.612, 0.58)  # overall length, width
HEIGHT = 0.245
# Centre to a chassis corner: the smallest disc that holds the footprint (≈ 0.42 m).
CIRCUMSCRIBED_RADIUS = math.hypot(FOOTPRINT[0] / 2, FOOTPRINT[1] / 2)
MASS = 23.0

# Skid-steer turning slips: measured in scene.xml, (v, ω) in 0..1 m/s x
# 0.5..2 rad/s, the no-slip track over-predicts the turn rate 2.2 .. 2.8x
# (40 % of it is reached). This is the feedforward track; the (v, ω) loop in
# mjcrowd.robots.scout_mini.tracking removes what is left.
EFFECTIVE_TRACK = 1.2

# Limits. Wheel speed = the manual's 3 m/s top speed at the wheel rim; it is
# the actuators' ctrlrange. Body limits are AgileX's Gazebo controller.
TOP_SPEED = 3.0  # m/s
WHEEL_SPEED_MAX = TOP_SPEED / WHEEL_RADIUS  # 37.5 rad/s
WHEEL_TORQUE_MAX = 8.0  # N·m, the actuators' forcerange
V_MAX = 2.0  # m/s
OMEGA_MAX = 2.0  # rad/s
ACCEL_MAX = 3.0  # m/s²
ANGULAR_ACCEL_MAX = 6.0  # rad/s²

# MJCF names (dm_control.mjcf prefixes them with "<model>/" when attached).
ROOT_BODY = "base_link"
ROOT_JOINT = "root"
CHASSIS_SITE = "chassis"
CHASSIS_GEOM = "chassis_collision"
# Actuator order = wheel order = the order of mjcrowd.robots.scout_mini.tracking's wheel speeds.
WHEELS = ("front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel")
LEFT_WHEELS = ("front_left_wheel", "rear_left_wheel")
RIGHT_WHEELS = ("front_right_wheel", "rear_right_wheel")
WHEEL_JOINTS = WHEELS
WHEEL_ACTUATORS = WHEELS
POS_SENSOR = "chassis_pos"
QUAT_SENSOR = "chassis_quat"
LINVEL_SENSOR = "chassis_linvel"  # body frame: v = [0]
ANGVEL_SENSOR = "chassis_angvel"  # body frame: ω = [2]
CHASE_CAMERA = "chase"
TOP_DOWN_CAMERA = "top_down"  # in scene.xml
HOME_KEYFRAME = "home"
