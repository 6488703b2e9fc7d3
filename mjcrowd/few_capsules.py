"""The one-piece swept clearance against a few capsules, in Python floats.

``ObstacleMap._piece_clearance`` (the holonomic world's check every step)
spends its time in numpy's per-call overhead: about 25 calls on arrays of a
handful of elements, ~50 µs for a corridor's two walls. Here the same
arithmetic runs on Python floats, operation for operation, so the result is
the same bit for bit; only the distances go through ``np.hypot`` (one call
for all of them), because ``math.hypot`` rounds differently from the libm
``hypot`` that numpy uses. ``tests/test_obstacles.py`` checks it against the
general path on random maps.

The same arithmetic also runs compiled (``_piece_clearance_kernel``, numba
through ``mjcrowd.jit``, no fastmath), once the process has made
``mjcrowd.jit.WARM_STEPS["swept"]`` checks (at once with ``MJCROWD_JIT=1``):
≈ 1 µs a check. Its distances go through the C library's ``hypot``, which
is what ``np.hypot`` calls, so it too gives the same doubles.

numpy, math and ``mjcrowd.jit`` only (the bottom of the package, as ``mjcrowd.obstacles``).
"""

from __future__ import annotations

import math

import numpy as np

from mjcrowd import jit

# Up to this many capsules the float path is taken. It costs ~3 µs a capsule,
# numpy ~45 µs plus ~2 µs a capsule; it still wins at 24
# (benchmarks/swept_clearance_cost.py).
FEW_CAPSULES = 16
# The smallest squared length a division by it sees (as in mjcrowd.obstacles).
_LENGTH_SQ_FLOOR = 1e-300


class FewCapsules:
    """Capsule axes as Python floats, with what each step reuses precomputed.

    ``rows``: (x1, y1, x2, y2, r) per capsule; ``length_sq``: each axis's
    squared length as ``ObstacleMap`` computed it (so the divisions match).
    """

    def __init__(self, rows, length_sq) -> None:
        self._axes = tuple(
            (x1, y1, x2, y2, x2 - x1, y2 - y1, max(ll, _LENGTH_SQ_FLOOR), r)
            for (x1, y1, x2, y2, r), ll in zip(rows, length_sq)
        )
        self._axes_array = np.array(self._axes, dtype=float).reshape(-1, 8)  # the kernel's

    def clearance(self, start, end) -> float:
        """``piece_clearance`` of start → end, points (2,): compiled once warm."""
        kernel = jit.loaded_after_warm_up("swept", _load_kernel)
        if kernel is not None:
            return kernel(self._axes_array, float(start[0]), float(start[1]), float(end[0]), float(end[1]))
        (px, py), (qx, qy) = np.asarray(start, dtype=float).tolist(), np.asarray(end, dtype=float).tolist()
        return self.piece_clearance(px, py, qx, qy)

    def piece_clearance(self, px: float, py: float, qx: float, qy: float) -> float:
        """``ObstacleMap._piece_clearance`` of the piece (px, py) → (qx, qy)."""
        dx, dy = qx - px, qy - py
        piece_sq = max(dx * dx + dy * dy, _LENGTH_SQ_FLOOR)
        xs, ys, sides = [], [], []  # the closest-point offsets, four per capsule
        for ax, ay, bx, by, abx, aby, axis_sq, _ in self._axes:
            # The piece's ends against the axis: p - a, q - a.
            ox, oy = px - ax, py - ay
            u = min(max((ox * abx + oy * aby) / axis_sq, 0.0), 1.0)
            xs.append(ox - u * abx)
            ys.append(oy - u * aby)
            side_p = abx * oy - aby * ox
            ox, oy = qx - ax, qy - ay
            u = min(max((ox * abx + oy * aby) / axis_sq, 0.0), 1.0)
            xs.append(ox - u * abx)
            ys.append(oy - u * aby)
            side_q = abx * oy - aby * ox
            # The axis's ends against the piece: a - p, b - p.
            ox, oy = ax - px, ay - py
            u = min(max((ox * dx + oy * dy) / piece_sq, 0.0), 1.0)
            xs.append(ox - u * dx)
            ys.append(oy - u * dy)
            side_a = dx * oy - dy * ox
            ox, oy = bx - px, by - py
            u = min(max((ox * dx + oy * dy) / piece_sq, 0.0), 1.0)
            xs.append(ox - u * dx)
            ys.append(oy - u * dy)
            side_b = dx * oy - dy * ox
            sides.append(side_a * side_b < 0.0 and side_p * side_q < 0.0)  # the piece crosses the axis
        distance = np.hypot(xs, ys).tolist()
        return float(min((0.0 if crossing else min(distance[4 * k:4 * k + 4])) - axis[7]
                         for k, (crossing, axis) in enumerate(zip(sides, self._axes))))


def _piece_clearance(axes, px, py, qx, qy):
    """``FewCapsules.piece_clearance`` over ``axes`` (K, 8) rows as
    ``FewCapsules._axes``, operation for operation (compiled by ``_load_kernel``)."""
    dx, dy = qx - px, qy - py
    piece_sq = max(dx * dx + dy * dy, _LENGTH_SQ_FLOOR)
    best = math.inf
    for k in range(axes.shape[0]):
        ax, ay, bx, by, abx, aby, axis_sq, r = (axes[k, 0], axes[k, 1], axes[k, 2], axes[k, 3], axes[k, 4],
                                                axes[k, 5], axes[k, 6], axes[k, 7])
        ox, oy = px - ax, py - ay
        u = min(max((ox * abx + oy * aby) / axis_sq, 0.0), 1.0)
        d = math.hypot(ox - u * abx, oy - u * aby)
        side_p = abx * oy - aby * ox
        ox, oy = qx - ax, qy - ay
        u = min(max((ox * abx + oy * aby) / axis_sq, 0.0), 1.0)
        d = min(d, math.hypot(ox - u * abx, oy - u * aby))
        side_q = abx * oy - aby * ox
        ox, oy = ax - px, ay - py
        u = min(max((ox * dx + oy * dy) / piece_sq, 0.0), 1.0)
        d = min(d, math.hypot(ox - u * dx, oy - u * dy))
        side_a = dx * oy - dy * ox
        ox, oy = bx - px, by - py
        u = min(max((ox * dx + oy * dy) / piece_sq, 0.0), 1.0)
        d = min(d, math.hypot(ox - u * dx, oy - u * dy))
        side_b = dx * oy - dy * ox
        if side_a * side_b < 0.0 and side_p * side_q < 0.0:  # the piece crosses the axis
            d = 0.0
        best = min(best, d - r)
    return best


def _load_kernel():
    # numba's math.hypot is the C library's, as np.hypot's: not CPython's (mjcrowd.jit_math).
    return jit.njit(_piece_clearance)


__all__ = ["FEW_CAPSULES", "FewCapsules"]
