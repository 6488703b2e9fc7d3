"""The holonomic world's control step, compiled (``mjcrowd.jit``).

``motion`` is ``HolonomicWorld.step``'s arithmetic in one call: the robot's
velocity ΔP/Δt, the humans' new positions, and each human's smallest gap
over the step (``geometry.closest_approach`` of the relative motion, minus
the robot's radius, then minus the human's, in that order; the distance
is ``geometry_kernels.segment_distance``). The same operations in the same
order as the numpy code, no fastmath: the same doubles bit for bit
(tests/test_holonomic_kernel.py). The numpy version's ~15
calls on arrays of a handful of elements are its cost; this is one.
"""

from __future__ import annotations

import numpy as np

from mjcrowd.geometry_kernels import segment_distance
from mjcrowd.jit import njit


@njit
def motion(robot_position, next_point, human_positions, human_velocities, human_radii, robot_radius, dt):
    """(robot velocity (2,), new human positions (N, 2), gaps (N,)) of one step."""
    px, py = robot_position[0], robot_position[1]
    qx, qy = next_point[0], next_point[1]
    robot_velocity = np.empty(2)
    robot_velocity[0] = (qx - px) / dt
    robot_velocity[1] = (qy - py) / dt
    n = human_positions.shape[0]
    positions = np.empty((n, 2))
    gaps = np.empty(n)
    for i in range(n):
        hx, hy = human_positions[i, 0], human_positions[i, 1]
        x = hx + human_velocities[i, 0] * dt
        y = hy + human_velocities[i, 1] * dt
        positions[i, 0], positions[i, 1] = x, y
        centre = segment_distance(hx - px, hy - py, x - qx, y - qy)
        gaps[i] = (centre - robot_radius) - human_radii[i]
    return robot_velocity, positions, gaps
