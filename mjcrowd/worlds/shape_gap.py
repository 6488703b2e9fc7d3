"""The robot's footprint shape in the kinematic worlds' collision check
(``EnvConfig.footprint_shape``, a named option; the default is the disc).

The disc check is exact over the step (closest approach of two straight
motions). A box turns as it moves, so its gap is taken at samples of the
step instead: the world's poses at ``SAMPLES_PER_STEP`` evenly spaced
moments (the unicycle world's tracking ticks; the holonomic world's straight
jump, heading along it), with the humans moving straight meanwhile. At a
relative speed of 2 m/s that is 2 cm between samples, under the 0.2 m
discomfort distance.
"""

from __future__ import annotations

import numpy as np

# Samples per 0.25 s control step in the holonomic world: the unicycle
# world's 100 Hz control ticks.
SAMPLES_PER_STEP = 25


def min_gaps(shape, poses: np.ndarray, humans: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """The smallest gap of each human over the samples, shape (N,): the
    robot's ``shape`` at ``poses`` (T, 3) rows (x, y, yaw) and the humans at
    ``humans`` (T, N, 2), discs of ``radii`` (N,)."""
    gaps = shape.gaps(poses[:, 0], poses[:, 1], poses[:, 2], humans, radii)
    return gaps.min(axis=0)


def holonomic_step_gaps(shape, start: np.ndarray, end: np.ndarray, heading: float, humans_start: np.ndarray,
                        humans_end: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """The holonomic world's step: the robot jumps straight from ``start``
    to ``end`` facing ``heading`` (its direction of motion), the humans move
    straight from their start to their end."""
    fractions = np.arange(SAMPLES_PER_STEP + 1) / SAMPLES_PER_STEP
    path = start + fractions[:, None] * (end - start)
    poses = np.column_stack((path, np.full(len(fractions), heading)))
    humans = humans_start + fractions[:, None, None] * (humans_end - humans_start)
    return min_gaps(shape, poses, humans, radii)


def robot_shape(config):
    """The shape the option uses: the robot's ``RobotSpec.footprint`` (its
    footprint disc where a spec gives none)."""
    from mjcrowd.robots.footprint import Circle

    spec = config.robot_spec
    return spec.footprint if spec.footprint is not None else Circle(spec.footprint_radius)


__all__ = ["SAMPLES_PER_STEP", "holonomic_step_gaps", "min_gaps", "robot_shape"]
