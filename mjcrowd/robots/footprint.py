"""A robot's footprint: its shape seen from above, in its own frame (x forward).

``RobotSpec.footprint`` is one of these. Both give the surface gap to human
discs for the robot at a pose (``gaps``), vectorised over humans, and their
circumscribed radius (the disc the benchmark uses by default). The
kinematic worlds use the shape with ``EnvConfig.footprint_shape``
(``mjcrowd.worlds.shape_gap``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mjcrowd.validation import positive


@dataclasses.dataclass(frozen=True)
class Circle:
    """A round base centred on the robot's origin."""

    radius: float

    def __post_init__(self) -> None:
        positive("footprint radius", self.radius)

    @property
    def circumscribed_radius(self) -> float:
        return self.radius

    def gaps(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, centres: np.ndarray,
             radii: np.ndarray) -> np.ndarray:
        """Surface gaps (negative: overlap) between the robot at poses
        (x, y, yaw), arrays of shape (T,), and discs at ``centres`` (T, N, 2)
        of ``radii`` (N,): shape (T, N)."""
        dx = centres[..., 0] - np.asarray(x)[:, None]
        dy = centres[..., 1] - np.asarray(y)[:, None]
        return np.hypot(dx, dy) - self.radius - radii

    def outline(self, points: int = 32) -> np.ndarray:
        """(points, 2) vertices in the robot frame, for drawing."""
        angle = np.linspace(0.0, 2.0 * math.pi, points, endpoint=False)
        return self.radius * np.stack((np.cos(angle), np.sin(angle)), axis=1)


@dataclasses.dataclass(frozen=True)
class OrientedBox:
    """A rectangular base centred on the robot's origin, long side along x."""

    half_length: float
    half_width: float

    def __post_init__(self) -> None:
        positive("footprint half_length", self.half_length)
        positive("footprint half_width", self.half_width)

    @property
    def circumscribed_radius(self) -> float:
        return math.hypot(self.half_length, self.half_width)

    def gaps(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, centres: np.ndarray,
             radii: np.ndarray) -> np.ndarray:
        """As ``Circle.gaps``: the signed distance from each disc centre to
        the box (negative inside), less the disc's radius."""
        cos, sin = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        dx = centres[..., 0] - np.asarray(x)[:, None]
        dy = centres[..., 1] - np.asarray(y)[:, None]
        # The centre in the robot's frame, folded into the first quadrant.
        along = np.abs(cos * dx + sin * dy) - self.half_length
        across = np.abs(-sin * dx + cos * dy) - self.half_width
        outside = np.hypot(np.maximum(along, 0.0), np.maximum(across, 0.0))
        inside = np.minimum(np.maximum(along, across), 0.0)
        return outside + inside - radii

    def outline(self, points: int = 4) -> np.ndarray:
        l, w = self.half_length, self.half_width
        return np.array([(l, w), (-l, w), (-l, -w), (l, -w)])


__all__ = ["Circle", "OrientedBox"]
