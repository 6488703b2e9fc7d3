"""The social-force walls' two per-step terms as loops over (human, wall) pairs.

A corridor's wall term in numpy was ~25 calls on (N, K) complex arrays, and
numpy's per-call overhead was most of its cost (0.056 ms of the crowd's
0.143 ms at 10 humans, docs/social-metrics.md). Here the same model is two loops: ``wall_terms``
(each wall's push from its nearest surface point, Helbing & Molnár 1995,
and the unit vectors the keep-out reuses) and ``keep_out`` (a step's
velocity loses its component into any wall its disc would end inside).
See ``mjcrowd.humans.social_force`` for the model.

One source, two ways to run it, the same doubles either way:
- compiled with ``mjcrowd.jit.njit`` (numba, no fastmath), with CPython's
  ``math.hypot`` algorithm (``mjcrowd.jit_math.python_hypot``); ``math.exp``
  is the C library's in both;
- as plain Python over lists of Python complex numbers, with ``math.hypot``
  (``MJCROWD_JIT=0``, no numba, or before the process's warm-up,
  ``mjcrowd.jit.WARM_STEPS["walls"]`` calls).
Every operation is one IEEE operation on doubles, in the same order, so the
two agree bit for bit (``tests/test_social_force.py``). They do not agree
with the numpy code they replace in the last bits (numpy's complex loops
round differently from scalar arithmetic, and differently from one another).

Arguments are indexable by ``[i]`` and ``[i][k]``: numpy arrays when
compiled, lists when not. Positions and velocities are complex (x + iy).
"""

from __future__ import annotations

import math

TINY = 1e-9  # below this a distance has no direction (social_force._TINY)


def _make(hypot):
    """The two kernels, with ``hypot`` bound (numba freezes it as a constant)."""

    def wall_terms(z, radius, a, ab, inverse_length2, normal, wall_radius, strength, sigma, outward, force):
        """Fills ``force[i]`` with Σ_w A exp(−gap / σ) n_iw and ``outward[i][k]``
        with n_ik, the unit vector from wall k's nearest axis point to human i
        (its left normal ``normal[k]`` when the human is on the axis)."""
        for i in range(len(z)):
            x, y = z[i].real, z[i].imag
            fx, fy = 0.0, 0.0
            row = outward[i]
            for k in range(len(a)):
                ax, ay, abx, aby = a[k].real, a[k].imag, ab[k].real, ab[k].imag
                sx, sy = x - ax, y - ay
                along = min(max((sx * abx + sy * aby) * inverse_length2[k], 0.0), 1.0)
                awayx, awayy = sx - along * abx, sy - along * aby
                distance = hypot(awayx, awayy)
                if distance <= TINY:
                    ux, uy = normal[k].real, normal[k].imag
                else:
                    ux, uy = awayx / distance, awayy / distance
                row[k] = complex(ux, uy)
                gap = max(distance - radius - wall_radius[k], 0.0)
                amount = strength * math.exp(gap / -sigma)
                fx += amount * ux
                fy += amount * uy
            force[i] = complex(fx, fy)

    def keep_out(z, zv, step, radius, a, ab, inverse_length2, wall_radius, outward, velocity):
        """Fills ``velocity[i]`` with ``zv[i]`` less its component into each
        wall (in order) that the step ``z + step·zv`` brings the disc inside,
        along ``outward[i][k]``; returns how many (human, wall) pairs it clamped."""
        clamped = 0
        for i in range(len(z)):
            vx, vy = zv[i].real, zv[i].imag
            ex, ey = z[i].real + step * vx, z[i].imag + step * vy  # the end of the uncorrected step
            row = outward[i]
            for k in range(len(a)):
                ax, ay, abx, aby = a[k].real, a[k].imag, ab[k].real, ab[k].imag
                sx, sy = ex - ax, ey - ay
                along = min(max((sx * abx + sy * aby) * inverse_length2[k], 0.0), 1.0)
                if hypot(sx - along * abx, sy - along * aby) < radius + wall_radius[k]:
                    ux, uy = row[k].real, row[k].imag
                    inward = min(vx * ux + vy * uy, 0.0)
                    vx, vy = vx - inward * ux, vy - inward * uy
                    clamped += 1
            velocity[i] = complex(vx, vy)
        return clamped

    return wall_terms, keep_out


PYTHON = _make(math.hypot)


def _load():
    from mjcrowd import jit, jit_math

    if not jit_math.self_check():
        return None
    return tuple(jit.njit(kernel) for kernel in _make(jit_math.python_hypot))


def compiled():
    """The numba-compiled kernels once this process has made
    ``mjcrowd.jit.WARM_STEPS["walls"]`` calls (at once with ``MJCROWD_JIT=1``),
    else None: the plain Python runs (``PYTHON``), the same doubles."""
    from mjcrowd import jit

    return jit.loaded_after_warm_up("walls", _load)


__all__ = ["PYTHON", "TINY", "compiled"]
