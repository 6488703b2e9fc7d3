"""Robots: ``RobotSpec`` (``base``), the robot registry, and one package per robot.

``robot_spec(name)`` resolves a name as every registry does
(``mjcrowd.registry``): a built-in (``"scout_mini"``, ``"kobuki"``), ``"package.module:attr"``
or an entry point in the group ``mjcrowd.robots``. The name stands for a
factory called without arguments that returns a ``RobotSpec``.
"""

from __future__ import annotations

from mjcrowd.registry import Registry, RegistryError
from mjcrowd.robots.base import DriveController, PointTracker, RobotSpec

DEFAULT_ROBOT = "scout_mini"
ROBOTS = Registry("robot", "mjcrowd.robots", {
    "scout_mini": "mjcrowd.robots.scout_mini.spec:scout_mini",
    "kobuki": "mjcrowd.robots.kobuki.spec:kobuki_base",
})
BUILT_IN_ROBOTS = ROBOTS.builtin_names()  # what the suite test iterates


def robot_spec(name: str = DEFAULT_ROBOT) -> RobotSpec:
    """The ``RobotSpec`` a robot name stands for (raises ``RegistryError``, a ValueError)."""
    spec = ROBOTS.resolve(name)()
    if not isinstance(spec, RobotSpec):
        raise RegistryError(f"robot {name!r} gives {type(spec).__name__}, not a mjcrowd.robots.base.RobotSpec")
    return spec


__all__ = ["BUILT_IN_ROBOTS", "DEFAULT_ROBOT", "ROBOTS", "DriveController", "PointTracker", "RobotSpec", "robot_spec"]
