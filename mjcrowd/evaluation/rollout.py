"""Run one episode of a policy in an env and record it."""

from __future__ import annotations

import math

import numpy as np

from mjcrowd.evaluation.metrics import EpisodeRecord
from mjcrowd.evaluation.social import PERSON_INTO_ROBOT, ROBOT_INTO_PERSON, episode_social_metrics, who_hit_whom
from mjcrowd.policies.base import Policy


def run_episode(env, policy: Policy, seed: int, case: int = 0, trajectory: list | None = None) -> EpisodeRecord:
    """Play the case drawn from ``seed`` to its end.

    The policy's random stream is seeded from the case seed, so an episode's
    result does not depend on which worker ran it or in what order. When
    ``trajectory`` is a list, each step's world state is appended to it.
    """
    observation, _ = env.reset(seed=seed)
    policy.reset(np.random.default_rng(seed))
    world = env.unwrapped.world
    if trajectory is not None:
        trajectory.append((world.state, None))
    human_starts = env.unwrapped.scenario.human_starts.tolist()
    steps = discomfort_steps = human_collisions = 0
    gap_sum = path = total_reward = 0.0
    min_gap = math.inf
    disc_overlap = contact = False
    tracking = _TrackingStats() if hasattr(world, "last_step_stats") else None
    states = [world.state]  # every step's, for the social metrics
    hits = {ROBOT_INTO_PERSON: 0, PERSON_INTO_ROBOT: 0} if hasattr(world, "last_step_contact_onsets") else None
    # The path the robot really drove: with pose error or an observation
    # delay the observation's position is not where it is.
    position = world.state.robot_position.copy()
    while True:
        action = policy.act(observation)
        observation, reward, terminated, truncated, info = env.step(action)
        steps += 1
        total_reward += reward
        new_position = world.state.robot_position
        path += math.hypot(*(new_position - position))
        position = new_position.copy()
        min_gap = min(min_gap, info["d_min"])
        human_collisions += info["human_collisions"]
        disc_overlap |= info["disc_collision"]
        contact |= info["contact"]
        if tracking is not None:
            tracking.add(world.last_step_stats)
        if hits is not None:
            for onset in world.last_step_contact_onsets:
                hits[who_hit_whom(onset["robot_velocity"], onset["human_velocity"], onset["robot_to_human"])] += 1
        states.append(world.state)
        if info["discomfort"]:
            discomfort_steps += 1
            gap_sum += info["d_min"]
        if trajectory is not None:
            trajectory.append((world.state, np.asarray(action, dtype=float)))
        if terminated or truncated:
            break
    return EpisodeRecord(
        case=case,
        seed=seed,
        outcome=info["event"],
        nav_time=info["time"],
        steps=steps,
        discomfort_steps=discomfort_steps,
        discomfort_gap_sum=gap_sum,
        min_gap=min_gap,
        path_length=path,
        human_collisions=human_collisions,
        return_=total_reward,
        human_starts=human_starts,
        disc_overlap=disc_overlap,
        contact=contact,
        tracking=tracking.summary() if tracking is not None else None,
        perception=info.get("perception"),
        collision_with=info.get("collision_with"),
        social=episode_social_metrics(states, env.unwrapped.scenario.robot_goal, env.unwrapped.config.dt,
                                      env.unwrapped.scenario.obstacle_map.capsules),
        who_hit_whom=hits,
    )


class _TrackingStats:
    """Per-step tracking diagnostics of a physical world, over an episode."""

    def __init__(self) -> None:
        self.steps = 0
        self.sums = {"tracking_error": 0.0, "omega_mean": 0.0, "wheel_speed_mean": 0.0,
                     "commanded_length": 0.0, "path_length": 0.0}
        self.maxima = {"tracking_error": 0.0, "omega_max": 0.0, "wheel_speed_max": 0.0,
                       "speed_max": 0.0, "human_speed_max": 0.0}

    def add(self, stats: dict) -> None:
        self.steps += 1
        for key in self.sums:
            self.sums[key] += stats[key]
        for key in self.maxima:
            self.maxima[key] = max(self.maxima[key], stats[key])

    def summary(self) -> dict:
        n = max(self.steps, 1)
        return {
            "tracking_error_mean": self.sums["tracking_error"] / n,
            "tracking_error_max": self.maxima["tracking_error"],
            "omega_mean": self.sums["omega_mean"] / n,
            "omega_max": self.maxima["omega_max"],
            "wheel_speed_mean": self.sums["wheel_speed_mean"] / n,
            "wheel_speed_max": self.maxima["wheel_speed_max"],
            "robot_speed_max": self.maxima["speed_max"],
            "human_speed_max": self.maxima["human_speed_max"],
            "commanded_length": self.sums["commanded_length"],
        }
