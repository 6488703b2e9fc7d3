"""Env steps per second: ORCA humans, straight-to-goal robot, one process.

Prints two rates per crowd size: env.step alone (what the CrowdNav anchor
measures) and the whole loop (reset + policy + step). The CrowdNav anchors
were measured with CrowdNav's own env and its stock RVO2 build on a machine of
this kind; the ratio column divides by them.

    python benchmarks/env_throughput.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import platform
import time

from mjcrowd.env import CrowdNavEnv
from mjcrowd.policies import make_policy

CROWDNAV_STEPS_PER_S = {5: 7283, 10: 1450}


def measure(n_humans: int, seconds: float) -> tuple[float, float, int]:
    env = CrowdNavEnv(n_humans=n_humans)
    policy = make_policy("straight")
    steps = episodes = 0
    step_time = 0.0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        obs, _ = env.reset(seed=2000 + episodes)
        episodes += 1
        while True:
            action = policy.act(obs)
            t0 = time.perf_counter()
            obs, _, terminated, truncated, _ = env.step(action)
            step_time += time.perf_counter() - t0
            steps += 1
            if terminated or truncated:
                break
    total = time.perf_counter() - start
    return steps / step_time, steps / total, steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="measuring time per crowd size")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, python {platform.python_version()}, single process")
    print(f"{'humans':>6}  {'env.step/s':>10}  {'vs CrowdNav':>11}  {'loop steps/s':>12}  {'vs CrowdNav':>11}  {'steps':>7}")
    for n in (5, 10):
        step_rate, loop_rate, steps = measure(n, args.seconds)
        anchor = CROWDNAV_STEPS_PER_S[n]
        print(f"{n:>6}  {step_rate:>10.0f}  {step_rate / anchor:>10.2f}x  {loop_rate:>12.0f}  {loop_rate / anchor:>10.2f}x  {steps:>7}")


if __name__ == "__main__":
    main()
