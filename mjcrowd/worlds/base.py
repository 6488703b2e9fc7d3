"""The World interface: how one control step advances the robot and the humans.

A world owns the state of every body. Each control step the env hands it the
robot's next position point and the humans' ORCA velocities; the world moves
everything for ``dt`` seconds and reports the closest robot–human approach
during the step. How the robot gets to the point is the world's business: the
holonomic world jumps there, a physical world tracks it with a controller.
"""

from __future__ import annotations

import abc
import dataclasses
import math

import numpy as np

from mjcrowd.scenarios import Scenario


@dataclasses.dataclass(frozen=True)
class WorldState:
    """What a world reports after a reset or a step (world frame, SI units)."""

    time: float
    robot_position: np.ndarray  # (2,)
    robot_velocity: np.ndarray  # (2,)
    robot_heading: float  # rad, CCW from +x
    robot_radius: float
    human_positions: np.ndarray  # (N, 2)
    human_velocities: np.ndarray  # (N, 2)
    human_radii: np.ndarray  # (N,)


@dataclasses.dataclass(frozen=True)
class StepReport:
    """Robot–human proximity during the step just taken.

    min_gap[i]: smallest surface distance (centre distance minus both radii)
    between the robot disc and human i over the step; negative is an overlap.
    contact: True when the bodies physically touched (always False in worlds
    without contact physics).
    obstacle_gap: smallest surface distance between the robot disc and any
    static obstacle over the step (``inf`` without obstacles; negative: the
    disc entered one). obstacle_contact: the robot's geoms touched an
    obstacle's (physical worlds).
    """

    min_gap: np.ndarray
    contact: bool = False
    obstacle_gap: float = math.inf
    obstacle_contact: bool = False


class World(abc.ABC):
    dt: float

    @abc.abstractmethod
    def reset(self, scenario: Scenario) -> WorldState:
        """Put every body at its start, at rest."""

    @abc.abstractmethod
    def step(self, next_point: np.ndarray, human_velocities: np.ndarray) -> StepReport:
        """Advance one control step: the robot towards ``next_point`` (2,),
        human i with velocity ``human_velocities[i]``."""

    @property
    @abc.abstractmethod
    def state(self) -> WorldState:
        """The current state."""

    def close(self) -> None:
        """Free resources (renderers, physics)."""
