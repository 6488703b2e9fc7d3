"""What happened in one control step: collision, success, discomfort.

Pure functions of world states, so the env's ``step`` only sequences them.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mjcrowd import jit
from mjcrowd.config import DISCOMFORT_DIST
from mjcrowd.geometry import closest_approach, distance
from mjcrowd.worlds.base import StepReport, WorldState

EVENTS = ("success", "collision", "timeout", "running")
# What a collision was with (info["collision_with"], EpisodeRecord.collision_with).
COLLISION_PARTNERS = ("human", "obstacle")


@dataclasses.dataclass(frozen=True)
class StepEvents:
    """The robot's encounters during one step (or at a reset)."""

    gap: float  # smallest robot–human surface distance, m (negative: overlap)
    disc_collision: bool  # the benchmark discs overlapped
    contact: bool  # the bodies touched (physical worlds only)
    collided: bool  # what ends the episode as a collision, by collision_source
    succeeded: bool  # the robot ended the step within its radius of the goal
    # The collision's partner: "human" (wins when both happen in one step),
    # "obstacle", or None without a collision.
    collision_with: str | None = None

    @property
    def terminated(self) -> bool:
        return self.collided or self.succeeded


def _collides(disc: bool, contact: bool, collision_source: str) -> bool:
    if collision_source == "disc":
        return disc
    if collision_source == "contact":
        return contact
    return disc or contact  # "either"


def judge(gap: float, contact: bool, collision_source: str, robot_position, robot_radius: float, goal,
          obstacle_gap: float = math.inf, obstacle_contact: bool = False) -> StepEvents:
    """The step's events. A wall ends the episode by the same rule as a human
    (``collision_source``: its disc gap, its contact, or either)."""
    disc_collision = gap < 0.0
    with_human = _collides(disc_collision, contact, collision_source)
    with_obstacle = _collides(obstacle_gap < 0.0, obstacle_contact, collision_source)
    succeeded = distance(robot_position, goal) < robot_radius
    partner = "human" if with_human else "obstacle" if with_obstacle else None
    return StepEvents(gap, disc_collision, contact, with_human or with_obstacle, succeeded, partner)


def step_gap(report: StepReport, collision_check: str, before: WorldState, displacement: np.ndarray,
             dt: float) -> float:
    """The step's smallest surface gap: over the motion the world reports, or
    by CrowdNav's check, which moves the humans with their previous step's
    velocity instead of the one they take (kept to reproduce its numbers)."""
    if collision_check != "crowdnav":
        return float(report.min_gap.min())
    rel_start = before.human_positions - before.robot_position
    rel_end = rel_start + (before.human_velocities * dt - displacement)
    centre = closest_approach(rel_start, rel_end)
    return float((centre - before.robot_radius - before.human_radii).min())


def current_gap(state: WorldState) -> float:
    """Smallest robot–human surface distance now (used at a reset)."""
    d = state.human_positions - state.robot_position
    return float((np.hypot(d[:, 0], d[:, 1]) - state.robot_radius - state.human_radii).min())


def event_name(events: StepEvents, truncated: bool) -> str:
    if events.collided:
        return "collision"
    if events.succeeded:
        return "success"
    return "timeout" if truncated else "running"


def is_discomfort(events: StepEvents) -> bool:
    return not events.terminated and events.gap < DISCOMFORT_DIST


def _numpy_overlaps(positions, first, second, reach) -> int:
    d = positions[first] - positions[second]
    return int(np.count_nonzero(np.hypot(d[:, 0], d[:, 1]) < reach))


def _load_overlaps():
    """The compiled count, or None where it does not count as numpy does on a fixed crowd."""
    from mjcrowd.env.overlap_kernel import count_overlaps

    positions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(12, 2))
    first, second = np.triu_indices(12, k=1)
    reach = np.full(len(first), 0.6)
    return count_overlaps if count_overlaps(positions, first, second, reach) == _numpy_overlaps(
        positions, first, second, reach) else None


class HumanOverlapCounter:
    """Human pairs whose discs overlap (counted only, as CrowdNav does);
    compiled from the episode after the process has counted
    ``mjcrowd.jit.WARM_STEPS["overlaps"]`` times."""

    def __init__(self, n_humans: int) -> None:
        self._i, self._j = np.triu_indices(n_humans, k=1)
        self.reset()

    def reset(self) -> None:
        """A new episode: the radii are read again (a world may change them in place between episodes),
        and the compiled count is taken once warm."""
        self._radii = self._reach = None
        self._compiled = jit.loaded_after_warm_up("overlaps", _load_overlaps)

    def __call__(self, state: WorldState) -> int:
        i, j = self._i, self._j
        radii = state.human_radii
        if radii is not self._radii:  # one radii array per episode in every world: each pair's reach once
            self._radii, self._reach = radii, radii[i] + radii[j]
        count = self._compiled
        if count is None:
            count = _numpy_overlaps
            jit.STEPS["overlaps"] += 1
        return int(count(state.human_positions, i, j, self._reach))
