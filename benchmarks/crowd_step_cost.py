"""What a crowd model and a family's walls cost per env step, as ratios.

    python benchmarks/crowd_step_cost.py [--rounds 15] [--steps 20]

Holonomic world, the straight-line robot. Every configuration has its own
env, built up front; the rounds visit them in turn (``--steps`` env steps
each per round), so a load on the shared machine falls on all of them
alike, and only ratios measured in this one run are printed. Per step, the
median CPU time (``time.process_time``) of:
- the whole env step (``env.step``), and
- the crowd's share of it (``crowd.velocities``, timed inside the step).

Rows: social force against ORCA at 5, 10 and 20 humans on CrowdNav's open
floor (circle_crossing), then each crowd in the ``corridor`` family (two
walls) against the same crowd on the open floor, at 10 humans, with the
crowd's share of both. The corridor is played twice: with the walls'
compiled kernels (the social-force wall terms and the robot's swept check,
``mjcrowd.humans.wall_kernels`` and ``mjcrowd.few_capsules``; what a long
run uses, ``MJCROWD_JIT=1``) and with their plain-Python twins (the same
doubles; what a process runs before ``mjcrowd.jit.WARM_STEPS``, or with
``MJCROWD_JIT=0``). The issue's target: both crowds under 1.5x ORCA's
open-floor step at 10 humans.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from mjcrowd import jit

from mjcrowd.env.crowdnav import CrowdNavEnv
from mjcrowd.policies import make_policy

CROWDS = ("orca", "social-force")
SIZES = (5, 10, 20)
WALLS_AT = 10  # humans in the with/without walls rows


class TimedRun:
    """One configuration's env, played on across rounds, with its step times."""

    def __init__(self, crowd: str, n_humans: int, scenario: str, kernels: str = "1") -> None:
        self.kernels = kernels  # MJCROWD_JIT while this configuration plays
        self.env = CrowdNavEnv(world="holonomic", crowd=crowd, n_humans=n_humans, scenario=scenario)
        self.policy = make_policy("straight")
        self.step_times: list[float] = []
        self.crowd_times: list[float] = []
        velocities = self.env.crowd.velocities

        def timed_velocities(*args):
            start = time.process_time()
            result = velocities(*args)
            self.crowd_times.append(time.process_time() - start)
            return result

        self.env.crowd.velocities = timed_velocities
        self.seed = 999
        self.skipped: list[int] = []
        self._next_case()

    def _next_case(self) -> None:
        # 20 humans do not always fit on circle_crossing's 4 m circle: such a case is skipped, and said.
        while True:
            self.seed += 1
            try:
                self.observation, _ = self.env.reset(seed=self.seed)
                return
            except ValueError:
                self.skipped.append(self.seed)

    def play(self, steps: int) -> None:
        os.environ[jit.ENV_VAR] = self.kernels
        for _ in range(steps):
            action = self.policy.act(self.observation)
            start = time.process_time()
            self.observation, _, terminated, truncated, _ = self.env.step(action)
            self.step_times.append(time.process_time() - start)
            if terminated or truncated:
                self._next_case()

    def medians_ms(self) -> tuple[float, float]:
        return 1e3 * statistics.median(self.step_times), 1e3 * statistics.median(self.crowd_times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--steps", type=int, default=20, help="env steps per configuration per round")
    args = parser.parse_args()
    runs = {(crowd, n, "circle_crossing", "1"): TimedRun(crowd, n, "circle_crossing")
            for n in SIZES for crowd in CROWDS}
    runs.update({(crowd, WALLS_AT, "corridor", kernels): TimedRun(crowd, WALLS_AT, "corridor", kernels)
                 for crowd in CROWDS for kernels in ("1", "0")})
    for run in runs.values():  # warm up (imports, caches) outside the timings
        run.play(5)
        run.step_times.clear()
        run.crowd_times.clear()
    for _ in range(args.rounds):
        for run in runs.values():
            run.play(args.steps)
    ms = {key: run.medians_ms() for key, run in runs.items()}
    print(f"holonomic world, straight robot; medians of {args.rounds * args.steps} steps per row, CPU time")
    print("social force against ORCA, open floor (circle_crossing):")
    print("  humans   ORCA step   SF step   ratio   |  ORCA crowd   SF crowd   ratio")
    for n in SIZES:
        o_step, o_crowd = ms["orca", n, "circle_crossing", "1"]
        s_step, s_crowd = ms["social-force", n, "circle_crossing", "1"]
        print(f"  {n:6d}  {o_step:7.3f} ms  {s_step:6.3f} ms  {s_step / o_step:5.2f}x  |  {o_crowd:7.3f} ms  "
              f"{s_crowd:7.3f} ms  {s_crowd / o_crowd:5.2f}x")
    print(f"walls (corridor, 2 capsules) against none (circle_crossing), {WALLS_AT} humans:")
    print("  crowd          walls' kernels   open step   corridor step   ratio   | vs ORCA open step  |  "
          "open crowd   corridor crowd")
    orca_open = ms["orca", WALLS_AT, "circle_crossing", "1"][0]
    for crowd in CROWDS:
        for kernels, name in (("1", "compiled"), ("0", "Python")):
            (open_step, open_crowd), (walls_step, walls_crowd) = (ms[crowd, WALLS_AT, "circle_crossing", "1"],
                                                                  ms[crowd, WALLS_AT, "corridor", kernels])
            print(f"  {crowd:13s}  {name:14s}  {open_step:7.3f} ms   {walls_step:9.3f} ms   "
                  f"{walls_step / open_step:5.2f}x  |  {walls_step / orca_open:5.2f}x            |  "
                  f"{open_crowd:7.3f} ms   {walls_crowd:7.3f} ms")
    for key, run in runs.items():
        if run.skipped:
            print(f"{key}: skipped cases that cannot be placed: {run.skipped}")
        run.env.close()


if __name__ == "__main__":
    main()
