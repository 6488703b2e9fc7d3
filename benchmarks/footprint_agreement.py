"""Which robot body agrees with MuJoCo's contacts: the circumscribed disc or
the footprint shape (``RobotSpec.footprint``)?

Plays a policy in the MuJoCo world with episodes ending only on a real
contact (``collision_source="contact"``) and, at every 10 ms control tick,
checks the robot's footprint disc and its shape against the humans' discs.
Per case: did the geoms touch, did the disc overlap, did the shape overlap.
Prints the 2x2 agreement of each check with the contacts.

    python benchmarks/footprint_agreement.py [--robot scout_mini] [--policy orca] [--cases 100] [--humans 5]
"""

from __future__ import annotations

import argparse

import numpy as np

from mjcrowd.config import SPLIT_SEED_START
from mjcrowd.env import CrowdNavEnv
from mjcrowd.evaluation.rollout import run_episode
from mjcrowd.geometry import yaw_from_quat
from mjcrowd.policies import make_policy
from mjcrowd.worlds.shape_gap import robot_shape


def case_checks(env: CrowdNavEnv, policy, seed: int) -> tuple[bool, bool, bool]:
    """(contact, disc overlap, shape overlap) over one episode, every tick."""
    world = env.unwrapped.world
    scene, config = world.scene, env.config
    shape, disc = robot_shape(config), config.robot_body_radius
    radii = np.full(config.n_humans, config.human.radius)
    seen = {"contact": False, "disc": False, "shape": False}

    def check(_time: float) -> None:
        x, y = scene.robot_qpos[:2]
        yaw = yaw_from_quat(scene.robot_qpos[3:7])
        humans = scene.human_qpos[None]  # (1, N, 2), scene frame = world frame
        gap_disc = np.hypot(humans[0, :, 0] - x, humans[0, :, 1] - y) - disc - radii
        gap_shape = shape.gaps(np.array([x]), np.array([y]), np.array([yaw]), humans, radii)[0]
        seen["disc"] |= bool((gap_disc < 0).any())
        seen["shape"] |= bool((gap_shape < 0).any())
        seen["contact"] |= bool((scene.human_contacts > 0).any())

    world.set_frame_hook(check, world.tick_dt)
    try:
        run_episode(env, policy, seed=seed)
    finally:
        world.set_frame_hook(None)
    return seen["contact"], seen["disc"], seen["shape"]


def agreement(contacts: np.ndarray, flags: np.ndarray) -> dict[str, int]:
    return {"both": int((contacts & flags).sum()), "check only": int((~contacts & flags).sum()),
            "contact only": int((contacts & ~flags).sum()), "neither": int((~contacts & ~flags).sum())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="scout_mini")
    parser.add_argument("--policy", default="orca")
    parser.add_argument("--cases", type=int, default=100)
    parser.add_argument("--humans", type=int, default=5)
    args = parser.parse_args()
    env = CrowdNavEnv(world="mujoco", n_humans=args.humans, robot_model=args.robot, footprint=True,
                      collision_source="contact")
    policy = make_policy(args.policy)
    start = SPLIT_SEED_START["test"]
    rows = np.array([case_checks(env, policy, start + i) for i in range(args.cases)])
    env.close()
    contacts, disc, shape = rows.T
    print(f"{args.policy} on {args.robot} in MuJoCo, {args.humans} humans, {args.cases} test cases "
          f"(seeds {start}-{start + args.cases - 1}), episodes ending on contact only; per case, any tick:")
    print(f"contact in {contacts.sum()} cases")
    for name, flags in (("disc", disc), ("shape", shape)):
        a = agreement(contacts, flags)
        agree = a["both"] + a["neither"]
        print(f"{name:5s}: {a}  agrees with contacts in {agree}/{args.cases}")


if __name__ == "__main__":
    main()
