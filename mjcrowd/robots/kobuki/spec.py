"""The Kobuki as a ``RobotSpec``: a round differential-drive base on casters."""

from __future__ import annotations

from mjcrowd.robots.base import RobotSpec
from mjcrowd.robots.footprint import Circle
from mjcrowd.robots.kobuki import constants as kobuki
from mjcrowd.robots.kobuki.drive import DifferentialDriveController, tracking_config
from mjcrowd.robots.scout_mini.tracking import PointTracker

# The payload (mjcrowd.worlds.randomisation) rests on the top of the base,
# 0.0898 m above base_link's origin (the 0.1248 m height less the 0.035 m
# axle height; assets/kobuki).
TOP_PLATE_HEIGHT = kobuki.HEIGHT - kobuki.WHEEL_RADIUS
# A 2D LiDAR puck on the base's top deck: its scan plane 0.03 m above the
# deck (assumption: an RPLIDAR-class sensor's optical centre), 0.155 m above
# the floor, through the humans' legs (their cylinders reach the floor).
LIDAR_MOUNT_HEIGHT = TOP_PLATE_HEIGHT + 0.03

KOBUKI = RobotSpec(
    name="kobuki",
    mjcf=kobuki.XML_PATH,
    root_body=kobuki.ROOT_BODY,
    root_joint=kobuki.ROOT_JOINT,
    actuators=kobuki.WHEEL_ACTUATORS,
    drive_joints=kobuki.WHEEL_JOINTS,
    floor_geoms=tuple(f"{wheel}_collision" for wheel in kobuki.WHEELS),
    cameras=(kobuki.CHASE_CAMERA,),
    home_keyframe=kobuki.HOME_KEYFRAME,
    footprint_radius=kobuki.RADIUS,
    sensor_mount_height=LIDAR_MOUNT_HEIGHT,
    payload_height=TOP_PLATE_HEIGHT,
    height=kobuki.HEIGHT,
    tracking=tracking_config(),
    drive_controller=DifferentialDriveController,
    point_tracker=PointTracker,
    top_speed=kobuki.V_MAX,
    payload_mass_max=kobuki.PAYLOAD_MAX,
    footprint=Circle(radius=kobuki.RADIUS),
)


def kobuki_base() -> RobotSpec:
    """The robot registry's factory for ``"kobuki"``."""
    return KOBUKI
