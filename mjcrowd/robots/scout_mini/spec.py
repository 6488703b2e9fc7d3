"""The SCOUT MINI as a ``RobotSpec``: the first robot, and the default one."""

from __future__ import annotations

from mjcrowd.robots.base import RobotSpec
from mjcrowd.robots.footprint import OrientedBox
from mjcrowd.robots.scout_mini import constants as scout
from mjcrowd.robots.scout_mini.tracking import PointTracker, TrackingConfig, TrackingController

# The payload (mjcrowd.worlds.randomisation) rests on the top plate, 0.165 m
# above base_link's origin (chassis collision box: centre 0.096, half height
# 0.069; assets/scout_mini).
TOP_PLATE_HEIGHT = 0.165
# Not found for the SCOUT MINI (DESIGN.md): 0.45 m above base_link puts the
# LiDAR's slice above every robot geom and through the humans' torsos.
LIDAR_MOUNT_HEIGHT = 0.45
# The SCOUT MINI's rated payload (AgileX's figure as quoted in the ladder
# issue; not re-checked here): the +randomised rung's payload range.
PAYLOAD_MASS_MAX = 10.0

SCOUT_MINI = RobotSpec(
    name="scout_mini",
    mjcf=scout.XML_PATH,
    root_body=scout.ROOT_BODY,
    root_joint=scout.ROOT_JOINT,
    actuators=scout.WHEEL_ACTUATORS,
    drive_joints=scout.WHEEL_JOINTS,
    floor_geoms=tuple(f"{wheel}_collision" for wheel in scout.WHEELS),
    cameras=(scout.CHASE_CAMERA,),
    home_keyframe=scout.HOME_KEYFRAME,
    footprint_radius=scout.CIRCUMSCRIBED_RADIUS,
    sensor_mount_height=LIDAR_MOUNT_HEIGHT,
    payload_height=TOP_PLATE_HEIGHT,
    height=scout.HEIGHT,
    tracking=TrackingConfig(),
    drive_controller=TrackingController,
    point_tracker=PointTracker,
    top_speed=TrackingConfig().robot_v_max,
    payload_mass_max=PAYLOAD_MASS_MAX,
    footprint=OrientedBox(half_length=scout.FOOTPRINT[0] / 2, half_width=scout.FOOTPRINT[1] / 2),
)


def scout_mini() -> RobotSpec:
    """The robot registry's factory for ``"scout_mini"``."""
    return SCOUT_MINI
