"""Social metrics of one episode, from the per-step states the world reports
(never from inside the policy); ``docs/social-metrics.md`` defines each one
and gives its source.

Per-step quantities are taken at the states after each control step
(t = 1..T); the start, where everything is at rest, is only the origin of the
path. Surface gaps subtract both radii (the robot's body radius, the
footprint's with ``EnvConfig.footprint``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

# Proxemic zones (m of surface gap), HuNavSim's hunav_evaluator; SocNavGym and
# SEAN 2.0 use the same 0.45 m for personal space.
INTIMATE = 0.45
PERSONAL = 1.2
SOCIAL = 3.6
TTC_CAP = 5.0  # s, time to collision saturates here (SocNavBench)
STILL_SPEED = 0.01  # m/s, below it (and below STILL_TURN_RATE) the robot is not moving (HuNavSim)
STILL_TURN_RATE = 0.02  # rad/s

# The keys of EpisodeRecord.social, in the order the report prints them.
SOCIAL_METRICS = (
    "personal_space_compliance",  # fraction of steps with the closest gap >= INTIMATE
    "intimate_fraction",  # fraction of steps with the closest gap < INTIMATE
    "personal_fraction",  # INTIMATE <= gap < PERSONAL
    "social_fraction",  # PERSONAL <= gap < SOCIAL
    "min_time_to_collision",  # s, capped at TTC_CAP
    "path_irregularity",  # rad/m: Σ|Δheading| / path length (None without a path)
    "jerk",  # m/s³, mean |third difference of position| / dt³ (None under 3 steps)
    "path_length_ratio",  # path length / straight start-goal distance
    "time_not_moving",  # s
    "obstacle_clearance",  # m, smallest robot-obstacle gap (None without obstacles)
)
NO_OBSTACLES = np.zeros((0, 4))


def _wrapped(angles: np.ndarray) -> np.ndarray:
    return (angles + math.pi) % (2 * math.pi) - math.pi


def closest_gaps(robot_xy: np.ndarray, robot_radius: float, human_xy: np.ndarray, human_radii: np.ndarray) -> np.ndarray:
    """Per step (T,), the smallest robot–human surface gap; robot_xy (T, 2), human_xy (T, N, 2)."""
    centre = np.hypot(*(human_xy - robot_xy[:, None, :]).transpose(2, 0, 1))
    return (centre - robot_radius - human_radii[None, :]).min(axis=1)


def time_to_collision(robot_xy, robot_v, robot_radius, human_xy, human_v, human_radii) -> np.ndarray:
    """Per step (T,), min over humans of gap / closing speed along the line of
    sight at constant velocity, 0 when already touching, TTC_CAP when none closes
    (or later than TTC_CAP)."""
    offset = human_xy - robot_xy[:, None, :]  # (T, N, 2), robot to human
    centre = np.hypot(offset[..., 0], offset[..., 1])
    gap = centre - robot_radius - human_radii[None, :]
    relative = human_v - robot_v[:, None, :]
    closing = -(offset * relative).sum(axis=-1) / np.maximum(centre, 1e-12)
    with np.errstate(divide="ignore", invalid="ignore"):
        ttc = np.where(closing > 0, gap / closing, np.inf)
    ttc = np.where(gap <= 0, 0.0, ttc)
    return np.minimum(ttc.min(axis=1), TTC_CAP)


def segment_distances(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """(T, K) distance of each point (T, 2) to each segment (K, 4) x1, y1, x2, y2."""
    a, ab = segments[:, 0:2], segments[:, 2:4] - segments[:, 0:2]
    length2 = np.maximum(np.einsum("kj,kj->k", ab, ab), 1e-24)
    along = np.clip(np.einsum("tkj,kj->tk", points[:, None, :] - a[None], ab) / length2[None], 0.0, 1.0)
    nearest = a[None] + along[..., None] * ab[None]
    return np.hypot(*(points[:, None, :] - nearest).transpose(2, 0, 1))


def social_metrics(robot_xy, robot_v, robot_heading, robot_radius: float, human_xy, human_v, human_radii,
                   goal, dt: float, obstacles=NO_OBSTACLES) -> dict:
    """The episode's ``SOCIAL_METRICS`` from its states 0..T: robot positions
    (T+1, 2), velocities (T+1, 2), headings (T+1,); humans (T+1, N, 2) twice,
    radii (N,); the robot's goal (2,); dt the control step (s); ``obstacles``
    the walls as capsules (K, 5) x1, y1, x2, y2, r (``ObstacleMap.capsules``:
    the gap is to their surface) or segments (K, 4) of no thickness (none:
    clearance None)."""
    robot_xy, robot_v = np.asarray(robot_xy, float), np.asarray(robot_v, float)
    heading = np.asarray(robot_heading, float)
    human_xy, human_v = np.asarray(human_xy, float), np.asarray(human_v, float)
    radii = np.asarray(human_radii, float)
    obstacles = np.asarray(obstacles, float)
    obstacles = np.zeros((0, 5)) if obstacles.size == 0 else obstacles.reshape(-1, obstacles.shape[-1])
    if obstacles.shape[1] == 4:
        obstacles = np.column_stack((obstacles, np.zeros(len(obstacles))))
    steps = len(robot_xy) - 1
    if steps < 1:
        raise ValueError("social metrics need at least one step")
    gaps = closest_gaps(robot_xy[1:], robot_radius, human_xy[1:], radii)
    ttc = time_to_collision(robot_xy[1:], robot_v[1:], robot_radius, human_xy[1:], human_v[1:], radii)
    moves = np.diff(robot_xy, axis=0)
    path = float(np.hypot(moves[:, 0], moves[:, 1]).sum())
    turns = np.abs(_wrapped(np.diff(heading)))
    straight = float(np.hypot(*(np.asarray(goal, float) - robot_xy[0])))
    jerk = np.diff(robot_xy, n=3, axis=0) / dt ** 3
    speed = np.hypot(robot_v[1:, 0], robot_v[1:, 1])
    still = (speed < STILL_SPEED) & (turns / dt < STILL_TURN_RATE)
    clearance = None
    if len(obstacles):
        surface = segment_distances(robot_xy[1:], obstacles[:, :4]) - obstacles[None, :, 4]
        clearance = float((surface - robot_radius).min())
    return {
        "personal_space_compliance": float(np.mean(gaps >= INTIMATE)),
        "intimate_fraction": float(np.mean(gaps < INTIMATE)),
        "personal_fraction": float(np.mean((gaps >= INTIMATE) & (gaps < PERSONAL))),
        "social_fraction": float(np.mean((gaps >= PERSONAL) & (gaps < SOCIAL))),
        "min_time_to_collision": float(ttc.min()),
        "path_irregularity": float(turns.sum() / path) if path > 0 else None,
        "jerk": float(np.hypot(jerk[:, 0], jerk[:, 1]).mean()) if len(jerk) else None,
        "path_length_ratio": path / straight if straight > 0 else None,
        "time_not_moving": float(still.sum() * dt),
        "obstacle_clearance": clearance,
    }


def episode_social_metrics(states: Sequence, goal, dt: float, obstacles=NO_OBSTACLES) -> dict:
    """``social_metrics`` of the world states (``WorldState``) 0..T of an episode."""
    return social_metrics(
        [s.robot_position for s in states], [s.robot_velocity for s in states],
        [s.robot_heading for s in states], states[0].robot_radius,
        [s.human_positions for s in states], [s.human_velocities for s in states], states[0].human_radii,
        goal, dt, obstacles,
    )


# -- who hit whom (SEAN 2.0's robot-on-person and person-on-robot collisions) ----

ROBOT_INTO_PERSON = "robot_into_person"
PERSON_INTO_ROBOT = "person_into_robot"


def who_hit_whom(robot_velocity, human_velocity, robot_to_human) -> str:
    """Who ran into whom at a contact's onset: the robot when its speed towards
    the person along the line of centres (``robot_to_human``) is larger than
    the person's towards the robot, else the person."""
    direction = np.asarray(robot_to_human, float)
    direction = direction / max(float(np.hypot(*direction)), 1e-12)
    robot_closing = float(np.dot(robot_velocity, direction))
    human_closing = float(-np.dot(human_velocity, direction))
    return ROBOT_INTO_PERSON if robot_closing > human_closing else PERSON_INTO_ROBOT
