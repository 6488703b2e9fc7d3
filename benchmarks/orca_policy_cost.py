"""The ORCA robot's decision cost per scenario family, with its map's RVO2
polygons kept between decisions (``OrcaPolicy``) and rebuilt at every one
(what it did before), alternating in one process on the same observations.

    python benchmarks/orca_policy_cost.py [--humans 10] [--families circle_crossing corridor doorway intersection]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np


def _observations(family: str, humans: int, steps: int) -> list[dict]:
    """Observations along ORCA-robot episodes of ``family`` (holonomic world)."""
    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.policies import make_policy

    env = CrowdNavEnv(n_humans=humans, scenario=family)
    policy = make_policy("orca")
    seed = 1000
    observation, _ = env.reset(seed=seed)
    out = []
    while len(out) < steps:
        out.append(observation)
        observation, _, terminated, truncated, _ = env.step(policy.act(observation))
        if terminated or truncated:
            seed += 1
            observation, _ = env.reset(seed=seed)
    env.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, default=10)
    parser.add_argument("--families", nargs="+", default=["circle_crossing", "corridor", "doorway", "intersection"])
    parser.add_argument("--steps", type=int, default=200, help="observations per family")
    parser.add_argument("--rounds", type=int, default=10)
    args = parser.parse_args()
    from mjcrowd.policies.orca import OrcaPolicy, _observed_polygons

    print(f"machine: {platform.machine()}, python {platform.python_version()}, {time.strftime('%Y-%m-%d')}, "
          f"{args.humans} humans, {args.steps} observations per family, {args.rounds} alternating rounds, "
          f"process CPU time, medians")
    print(f"{'family':<18}{'kept µs':>10}{'rebuilt µs':>12}{'rebuilt / kept':>16}")
    for family in args.families:
        observations = _observations(family, args.humans, args.steps)
        kept, rebuilt = OrcaPolicy(), OrcaPolicy()
        rebuilt._polygons = _observed_polygons  # every decision builds the map's polygons anew
        times = {"kept": [], "rebuilt": []}
        for _ in range(args.rounds):
            for name, policy in (("kept", kept), ("rebuilt", rebuilt)):
                start = time.process_time()
                actions = [policy.act(o) for o in observations]
                times[name].append((time.process_time() - start) / len(observations))
                if name == "kept":
                    reference = actions
            if any((a != b).any() for a, b in zip(reference, actions)):
                raise SystemExit(f"{family}: the two policies decided differently")
        k, r = (statistics.median(times[name]) for name in ("kept", "rebuilt"))
        print(f"{family:<18}{k * 1e6:>10.1f}{r * 1e6:>12.1f}{r / k:>15.2f}x")


if __name__ == "__main__":
    main()
