"""Robustness of the MuJoCo world: random next points through a crowd of 10 ORCA humans.

Each episode plays a circle-crossing case (seed 3000 + episode) for up to
``--steps`` control steps. The robot gets random next points, biased towards
its goal so it crosses the crowd; the humans walk by ORCA with the robot
invisible, so they do run into it. Collisions do not end an episode here:
the point is to exercise contacts. Fails (exit 1) on a NaN, a MuJoCo warning
(the world raises RuntimeError) or an explosion (a speed above the bounds).

    python benchmarks/mujoco_robustness.py [--episodes 1000] [--steps 96] [--seed 0]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from mjcrowd.config import EnvConfig
from mjcrowd.humans.orca import OrcaCrowd
from mjcrowd.scenarios import make_scenario
from mjcrowd.worlds.mujoco import MujocoWorld

# Far above anything a sane step produces (humans are commanded <= 1 m/s,
# the robot <= 1 m/s), far below an explosion.
HUMAN_SPEED_BOUND = 3.0  # m/s
ROBOT_SPEED_BOUND = 3.0  # m/s


def random_next_point(rng: np.random.Generator, position, goal, step: float) -> np.ndarray:
    """A point at most ``step`` away: a random direction, biased towards the goal."""
    to_goal = np.asarray(goal) - position
    direction = to_goal / max(np.linalg.norm(to_goal), 1e-9) + 0.5 * rng.standard_normal(2)
    direction /= max(np.linalg.norm(direction), 1e-9)
    return position + direction * rng.uniform(0.0, step)


def run(episodes: int, steps: int, seed: int, n_humans: int = 10) -> dict:
    config = EnvConfig(world="mujoco", n_humans=n_humans)
    world = MujocoWorld(config)
    crowd = OrcaCrowd(n_humans, config.human.radius, config.human.v_pref, config.robot.radius,
                      robot_visible=False, config=config.orca, dt=config.dt)
    rng = np.random.default_rng(seed)
    totals = dict(episodes=0, steps=0, contact_steps=0, disc_steps=0, episodes_with_contact=0,
                  human_speed_max=0.0, robot_speed_max=0.0, tracking_error_max=0.0)
    for episode in range(episodes):
        scenario = make_scenario(3000 + episode, config.scenario_config(), config.robot, config.human)
        state = world.reset(scenario)
        touched = False
        for _ in range(steps):
            velocities = crowd.velocities(state.human_positions, state.human_velocities, scenario.human_goals,
                                          state.robot_position, state.robot_velocity)
            target = random_next_point(rng, state.robot_position, scenario.robot_goal, config.max_step_length)
            report = world.step(target, velocities)
            state = world.state
            stats = world.last_step_stats
            totals["steps"] += 1
            totals["contact_steps"] += report.contact
            totals["disc_steps"] += bool(report.min_gap.min() < 0.0)
            touched |= report.contact
            for key, value in (("human_speed_max", stats["human_speed_max"]),
                               ("robot_speed_max", stats["speed_max"]),
                               ("tracking_error_max", stats["tracking_error"])):
                totals[key] = max(totals[key], value)
        totals["episodes"] += 1
        totals["episodes_with_contact"] += touched
    world.close()
    return totals


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=96, help="control steps per episode (96 = 24 s)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random next points")
    args = parser.parse_args()
    start = time.perf_counter()
    try:
        t = run(args.episodes, args.steps, args.seed)
    except RuntimeError as error:  # NaN or MuJoCo warning, named by the world
        print(f"FAILED: {error}")
        sys.exit(1)
    wall = time.perf_counter() - start
    print(f"{t['episodes']} episodes, {t['steps']} control steps, 10 humans, {wall:.1f} s")
    print("NaN: 0, MuJoCo warnings: 0 (the world raises on either)")
    print(f"steps with robot-human contact: {t['contact_steps']} "
          f"({t['episodes_with_contact']} episodes); steps with disc overlap: {t['disc_steps']}")
    print(f"max human speed {t['human_speed_max']:.3f} m/s (bound {HUMAN_SPEED_BOUND}), "
          f"max robot speed {t['robot_speed_max']:.3f} m/s (bound {ROBOT_SPEED_BOUND}), "
          f"max end-of-step tracking error {t['tracking_error_max']:.3f} m")
    if t["human_speed_max"] > HUMAN_SPEED_BOUND or t["robot_speed_max"] > ROBOT_SPEED_BOUND:
        print("FAILED: explosion (speed above its bound)")
        sys.exit(1)
    print("ok")


if __name__ == "__main__":
    main()
