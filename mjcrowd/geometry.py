"""Plane geometry shared by the env, the worlds and the tracking layer.

At the bottom of the package (numpy and math only), so that anything may
import it without pulling in a world or a policy.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np


def wrap_angle(angle: float) -> float:
    """Angle in [-π, π)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def yaw_from_quat(quat: Sequence[float]) -> float:
    """Heading of a (w, x, y, z) quaternion (MuJoCo's order)."""
    w, x, y, z = quat
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def distance(a: Sequence[float], b: Sequence[float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def closest_approach(rel_start: np.ndarray, rel_end: np.ndarray) -> np.ndarray:
    """Distance from the origin to each segment rel_start[i] → rel_end[i].

    With relative positions (human minus robot) at both ends of a step of
    straight-line motion, this is the closest centre distance during the step
    (CrowdNav's ``point_to_segment_dist``).
    """
    # For a handful of agents numpy's per-call overhead, not the arithmetic,
    # is the cost: (N, 2) products summed by column, in place where possible,
    # keep the calls few (the same floating-point operations as per column).
    d = rel_end - rel_start
    squares = d * d
    length_sq = squares[:, 0] + squares[:, 1]
    products = rel_start * d
    u = products[:, 0] + products[:, 1]
    np.negative(u, out=u)
    # A zero-length segment gives u = 0 (the start point) via the clip.
    np.divide(u, np.maximum(length_sq, 1e-300), out=u)
    # Clipped to [0, 1] by two ufuncs (np.clip's wrapper costs more than both;
    # they differ from it only in the sign of a zero, which the hypot drops).
    np.maximum(u, 0.0, out=u)
    np.minimum(u, 1.0, out=u)
    closest = u[:, None] * d
    closest += rel_start
    return np.hypot(closest[:, 0], closest[:, 1])
