"""What the worlds, perception and rendering need to know about a robot: ``RobotSpec``.

A robot is an MJCF model plus a few facts about it and two factories for
its tracking layer. The scene attaches the model under its own free joint
(``mjcrowd.worlds.scene``), so a robot's MJCF has one free joint on its root
body (the scene removes it) and a ``home`` keyframe whose root height rests
the robot on the floor. Names are those of the MJCF, without the
``"<name>/"`` prefix attachment gives them.

A new robot is a ``RobotSpec`` returned by a factory that the robot registry
(``mjcrowd.robots.ROBOTS``) can find: ``EnvConfig(robot_model="mypkg.robots:my_base")``
or an entry point in the group ``mjcrowd.robots``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from mjcrowd.validation import non_negative, positive, require


@runtime_checkable
class DriveController(Protocol):
    """The per-tick layer of a physical world: next point -> actuator targets.

    The MuJoCo world calls ``actuator_targets`` once per control tick
    (``TrackingConfig.control_rate_hz``) and writes the result into the
    robot's actuators (``RobotSpec.actuators``, in that order)."""

    def reset(self) -> None:
        """Forget all loop state (integrators, the last command): the robot is at rest."""

    def actuator_targets(self, pose: Sequence[float], twist: Sequence[float], target: Sequence[float],
                         reference: Sequence[float] | None = None, speed_feedforward: float = 0.0) -> np.ndarray:
        """Targets of the drive actuators for the robot at ``pose`` (x, y, yaw)
        moving at ``twist`` (forward speed, yaw rate), heading for ``target``
        (x, y); ``reference`` and ``speed_feedforward``: where on its line to
        the target the robot should be now, and that line's speed
        (trajectory mode; None and 0 in point mode)."""


@runtime_checkable
class PointTracker(Protocol):
    """The outer loop alone, for kinematic worlds: next point -> twist (v, ω)."""

    def reset(self, command: tuple[float, float] = (0.0, 0.0)) -> None:
        """Forget the loop state; ``command`` is the twist already being driven."""

    def command(self, pose: Sequence[float], twist: Sequence[float], target: Sequence[float],
                reference: Sequence[float] | None = None, speed_feedforward: float = 0.0) -> tuple[float, float]:
        """The (v, ω) command for the robot at ``pose`` moving at ``twist`` (as ``DriveController``)."""


@dataclasses.dataclass(frozen=True)
class RobotSpec:
    """One robot: its asset, the names the worlds look up, and its tracking layer.

    Heights are metres above the root body's origin unless said otherwise.
    """

    name: str  # the MJCF model's name: the prefix of its elements once attached
    mjcf: Path  # the robot's MJCF file
    root_body: str  # the body the scene's free joint carries; its origin is the robot's position
    root_joint: str  # the model's own free joint (the scene replaces it)
    actuators: tuple[str, ...]  # drive actuators, in the order of the controller's targets
    drive_joints: tuple[str, ...]  # the joints they drive, same order
    floor_geoms: tuple[str, ...]  # geoms that touch the floor (friction randomisation)
    cameras: tuple[str, ...]  # cameras of the model (a renderer finds them by suffix)
    home_keyframe: str  # the keyframe resting the robot on the floor (its home pose)
    # m, the smallest disc around the root that holds the whole base: the
    # robot's body with EnvConfig.footprint (tests check it against the asset).
    footprint_radius: float
    sensor_mount_height: float  # m, the LiDAR's scan plane
    payload_height: float  # m, the top plate a payload rests on
    height: float  # m, the top of the base above the floor
    # The tracking layer's gains and limits (EnvConfig.tracking's default)
    # and the factories of its two forms: the per-tick drive controller of a
    # physical world, and the outer loop of the kinematic worlds.
    tracking: Any
    drive_controller: Callable[[Any], DriveController]
    point_tracker: Callable[[Any], PointTracker]
    # m/s, the fastest the base drives (its tracking layer's v limit): the
    # protocol's v_pref (1 m/s) is capped at it (EnvConfig.robot's default),
    # so a slower base is told its own top speed rather than asked for more.
    top_speed: float = math.inf
    # kg, the rated payload: the +randomised rung draws up to it
    # (RandomisationConfig.payload_mass's default).
    payload_mass_max: float = 0.0
    # The base's shape seen from above, in the root body's frame (x forward):
    # mjcrowd.robots.footprint.Circle or OrientedBox. None: the disc of
    # footprint_radius. EnvConfig.footprint_shape uses it.
    footprint: Any = None

    def __post_init__(self) -> None:
        require(isinstance(self.name, str) and self.name and "/" not in self.name,
                f"a robot's name must be a non-empty MJCF model name without '/', got {self.name!r}")
        require(isinstance(self.mjcf, Path), f"robot {self.name}: mjcf must be a pathlib.Path, got {self.mjcf!r}")
        require(len(self.actuators) == len(self.drive_joints) >= 1,
                f"robot {self.name}: one drive joint per actuator, at least one")
        positive(f"robot {self.name}: footprint_radius", self.footprint_radius)
        non_negative(f"robot {self.name}: sensor_mount_height", self.sensor_mount_height)
        non_negative(f"robot {self.name}: payload_height", self.payload_height)
        positive(f"robot {self.name}: height", self.height)
        require(callable(self.drive_controller) and callable(self.point_tracker),
                f"robot {self.name}: drive_controller and point_tracker must be factories")
        require(isinstance(self.top_speed, (int, float)) and self.top_speed > 0,
                f"robot {self.name}: top_speed must be a positive number (inf: no cap), got {self.top_speed!r}")
        non_negative(f"robot {self.name}: payload_mass_max", self.payload_mass_max)

    def attached(self, element: str) -> str:
        """An element's name once the scene has attached the model: ``"<name>/<element>"``."""
        return f"{self.name}/{element}"
