"""``geometry.closest_approach`` for one segment, compiled (``mjcrowd.jit``).

The kernels that judge robot–human gaps (the holonomic world's
``holonomic_kernels.motion``, the unicycle world's per-tick
``unicycle_kernels.min_gaps``) call this for each human: numpy's
operations in numpy's order, no fastmath, and the C library's ``hypot``,
which is what ``np.hypot`` calls, so the distance is numpy's bit for bit.
"""

from __future__ import annotations

import math

from mjcrowd.jit import njit


@njit
def segment_distance(start_x, start_y, end_x, end_y):
    """Distance from the origin to the segment (start_x, start_y) → (end_x, end_y)."""
    dx, dy = end_x - start_x, end_y - start_y
    length_sq = dx * dx + dy * dy
    u = -(start_x * dx + start_y * dy)
    # np.maximum and np.minimum: a NaN goes through.
    u = u / (1e-300 if length_sq < 1e-300 else length_sq)
    u = 0.0 if u < 0.0 else u
    u = 1.0 if u > 1.0 else u
    return math.hypot(u * dx + start_x, u * dy + start_y)  # np.hypot: libm's hypot
