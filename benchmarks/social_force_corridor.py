"""Why social-force humans run into the robot in the kinematic corridor: the model's parts switched off one at a time.

    python benchmarks/social_force_corridor.py [--family corridor] [--humans 5] [--cases 100] [--policy orca]
                                               [--set '{"obstacle_sigma": 0.1}'] [--forces]
    python benchmarks/social_force_corridor.py --single

Plays ``--cases`` test cases (seeds 1000...) of a family in the holonomic
world with the social force crowd as shipped and with scratch variants of
it that exist only here (docs/social-metrics.md, "Social-force humans in a
corridor"):

- ``no wall force``: the walls' repulsion off (the keep-out clamp kept, so
  nobody walks through a wall);
- ``10 substeps``: the model integrated at dt/10 inside each control step,
  the robot moved on at its last velocity, and the mean velocity held for
  the step (the shipped crowd takes one Euler step of dt);
- both; and, for comparison, ORCA humans who see the robot.

It prints success, collision and timeout rates, the human-human overlaps
(pair-steps) and how many human-steps the keep-out clamp changed.
``--set JSON`` changes ``SocialForceConfig`` fields for every row.
``--forces`` plays the shipped crowd and, at the step that ends each
episode in a collision with a human, splits the forces on the human
nearest the robot at the start of that step along the line from it to
the robot: the walls' and the other humans' push towards the robot, and
the robot's push away from it (m/s², medians and counts).
``--single`` plays one human against the straight robot going +x from
(-5.5, 0) instead: oncoming on the corridor's centreline from lateral
starts 0.1-0.9 m, with and without the walls (the smallest robot-human
gap, and the human's |y| when the robot comes within 1 m of it along x),
and crossing the robot's line on the open floor at 30-150 degrees.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np

from mjcrowd.config import SocialForceConfig
from mjcrowd.env.crowdnav import CrowdNavEnv
from mjcrowd.evaluation.rollout import run_episode
from mjcrowd.geometry import closest_approach
from mjcrowd.humans import social_force
from mjcrowd.humans.social_force import SocialForceCrowd, interaction_force, wall_force
from mjcrowd.policies import make_policy

SUBSTEPS = 10
CORRIDOR_WALLS = np.array([[-7.0, -1.4, 7.0, -1.4, 0.05], [-7.0, 1.4, 7.0, 1.4, 0.05]])  # corridor.toml's


class Variant(SocialForceCrowd):
    """The shipped crowd with its wall force off and/or integrated in substeps."""

    walls_push = True
    substeps = 1

    def _set_walls(self, walls) -> None:
        super()._set_walls(walls)
        if not self.walls_push:  # no push, the keep-out's unit vectors kept
            terms = self._walls.force_and_outward
            self._walls.force_and_outward = lambda z, radius, config: (np.zeros(len(z), dtype=complex),
                                                                       terms(z, radius, config)[1])

    def velocities(self, human_pos, human_vel, human_goals, robot_pos, robot_vel):
        if self.substeps == 1:
            return super().velocities(human_pos, human_vel, human_goals, robot_pos, robot_vel)
        h = self.dt / self.substeps
        start = position = np.array(human_pos, dtype=float)
        velocity = np.array(human_vel, dtype=float)
        robot_pos, robot_vel = np.asarray(robot_pos, dtype=float), np.asarray(robot_vel, dtype=float)
        for k in range(self.substeps):
            velocity = self.advance(h, position, velocity, human_goals, robot_pos + k * h * robot_vel, robot_vel)
            position = position + h * velocity
        return (position - start) / self.dt


def variant(walls_push: bool, substeps: int):
    return type("Crowd", (Variant,), {"walls_push": walls_push, "substeps": substeps})


def play(args, crowd_class=None, **env_kwargs) -> str:
    env = CrowdNavEnv(scenario=args.family, n_humans=args.humans, social_force=args.social_force, **env_kwargs)
    if crowd_class is not None:
        env.crowd = crowd_class.from_env_config(env.config)
    clamped = [0]
    keep_out = social_force.Walls.keep_out

    def counting(walls, z, zv, *rest, **kwargs):
        out = keep_out(walls, z, zv, *rest, **kwargs)
        clamped[0] += int(np.count_nonzero(out != zv))
        return out

    social_force.Walls.keep_out = counting
    outcomes, overlaps = {"success": 0, "collision": 0, "timeout": 0}, 0
    try:
        for case in range(args.cases):
            record = run_episode(env, make_policy(args.policy), 1000 + case, case)
            outcomes[record.outcome] += 1
            overlaps += record.human_collisions
    finally:
        social_force.Walls.keep_out = keep_out
        env.close()
    rates = " ".join(f"{k} {v / args.cases:.2f}" for k, v in outcomes.items())
    return f"{rates}, human-human overlaps {overlaps}, clamped human-steps {clamped[0]}"


def forces_at_collision(args) -> str:
    env = CrowdNavEnv(scenario=args.family, n_humans=args.humans, crowd="social-force", social_force=args.social_force)
    crowd, config = env.crowd, env.crowd.config
    walls, robot, others, clear = [], [], [], []
    try:
        for case in range(args.cases):
            policy = make_policy(args.policy)
            observation, _ = env.reset(seed=1000 + case)
            policy.reset(np.random.default_rng(1000 + case))
            while True:
                state = env.world.state
                observation, _, terminated, truncated, info = env.step(policy.act(observation))
                if terminated or truncated:
                    break
            if info["event"] != "collision" or info["collision_with"] != "human":
                continue
            pos, vel = state.human_positions, state.human_velocities
            k = int(np.argmin(np.hypot(*(pos - state.robot_position).T)))
            towards = (state.robot_position - pos[k]) / np.hypot(*(state.robot_position - pos[k]))
            me, my_vel = pos[k:k + 1], vel[k:k + 1]
            rest, rest_vel = np.delete(pos, k, 0), np.delete(vel, k, 0)
            if len(env.scenario.obstacle_map):
                clear.append(env.scenario.obstacle_map.clearance(pos[k]).min() - crowd.human_radius)
            walls.append(wall_force(me, crowd.human_radius, crowd.walls, config)[0] @ towards)
            others.append(interaction_force(me, my_vel, crowd.human_radius, rest, rest_vel,
                                            np.full(len(rest), crowd.human_radius), config,
                                            self_index=False)[0] @ towards)
            robot.append(-interaction_force(me, my_vel, crowd.human_radius, state.robot_position[None],
                                            state.robot_velocity[None], np.array([crowd.robot_radius]), config,
                                            self_index=False)[0] @ towards)
    finally:
        env.close()
    walls, robot, others = np.array(walls), np.array(robot), np.array(others)
    return (f"{len(robot)} collisions with a human: towards the robot, walls median {np.median(walls):.2f} "
            f"(> 0 in {np.sum(walls > 0)}), other humans median {np.median(others):.2f} (> 0 in {np.sum(others > 0)}); "
            f"away from it, the robot median {np.median(robot):.2f}; walls > robot in {np.sum(walls > robot)}, "
            f"walls + humans > robot in {np.sum(walls + others > robot)}"
            + (f"; the human's gap to the nearest wall median {np.median(clear):.2f} m" if clear else ""))


def single(start, goal, walls, dt: float = 0.25) -> tuple[float, float]:
    """One human walking from ``start`` to ``goal`` while the straight robot
    goes +x at 1 m/s from (-5.5, 0): the smallest gap, and the human's |y|
    when the robot first comes within 1 m of it along x."""
    crowd = SocialForceCrowd(1, 0.3, 1.0, 0.3, dt=dt, walls=CORRIDOR_WALLS if walls else social_force.NO_WALLS)
    p, v, goal = np.array([start], dtype=float), np.zeros((1, 2)), np.array([goal], dtype=float)
    r, rv, gap, lateral = np.array([-5.5, 0.0]), np.zeros(2), np.inf, np.nan
    for _ in range(int(12 / dt)):
        v = crowd.velocities(p, v, goal, r, rv)
        rv = np.array([1.0, 0.0])
        gap = min(gap, float(closest_approach(p - r, p + dt * v - r - dt * rv)[0]) - 0.6)
        p, r = p + dt * v, r + dt * rv
        if np.isnan(lateral) and abs(p[0, 0] - r[0]) < 1.0:
            lateral = abs(p[0, 1])
    return gap, lateral


def print_single() -> None:
    for walls in (True, False):
        runs = [(y0, *single((3.0, y0), (-8.0, y0), walls)) for y0 in np.arange(0.1, 0.95, 0.1)]
        print(f"oncoming, {'corridor walls' if walls else 'no walls'}: lateral start: smallest gap (m), |y| at 1 m")
        print("  " + "  ".join(f"{y0:.1f}: {gap:+.2f}, {lateral:.2f}" for y0, gap, lateral in runs))
    # Crossing the robot's line at the origin, open floor, both due there at t = 5.5 s (or the
    # human 0.5 s early or late); the angle is between the human's heading and the robot's.
    print("crossing, no walls: angle (deg), the human early/on time/late: smallest gap (m)")
    rows = []
    for angle in (30, 60, 90, 120, 150):
        heading = np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle))])
        gaps = [single(-(5.5 + early) * heading, 6.0 * heading, False)[0] for early in (-0.5, 0.0, 0.5)]
        rows.append(f"{angle}: " + " / ".join(f"{g:+.2f}" for g in gaps))
    print("  " + "  ".join(rows))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--family", default="corridor")
    parser.add_argument("--humans", type=int, default=5)
    parser.add_argument("--cases", type=int, default=100)
    parser.add_argument("--policy", default="orca", help="orca (safety space 0) or straight")
    parser.add_argument("--single", action="store_true", help="one oncoming human, straight robot")
    parser.add_argument("--forces", action="store_true", help="the forces at the collisions' last step")
    parser.add_argument("--set", default="{}", metavar="JSON",
                        help='SocialForceConfig fields for every row, e.g. \'{"obstacle_sigma": 0.1}\'')
    args = parser.parse_args()
    args.social_force = dataclasses.replace(SocialForceConfig(), **json.loads(args.set))
    if args.single:
        print_single()
        return
    print(f"{args.family}, holonomic world, {args.policy} robot, {args.humans} humans, {args.cases} test cases"
          + (f", social force {args.set}" if json.loads(args.set) else ""))
    if args.forces:
        print("  " + forces_at_collision(args))
        return
    rows = (("social force", None), ("no wall force", variant(False, 1)),
            (f"{SUBSTEPS} substeps", variant(True, SUBSTEPS)), ("both", variant(False, SUBSTEPS)))
    for label, crowd_class in rows:
        print(f"  {label:>26}: {play(args, crowd_class, crowd='social-force')}")
    print(f"  {'ORCA humans who see it':>26}: {play(args, robot_visible=True)}")


if __name__ == "__main__":
    main()
