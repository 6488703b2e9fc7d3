"""Cost of an env step on every rung of the ladder, as a ratio to the ``mujoco``
rung, measured in one process with the rungs interleaved (the machine's
speed drifts, so only same-run ratios are compared).

    python benchmarks/rung_speed.py [--humans 5 10] [--rounds 3] [--steps 120] [--rungs mujoco real]
    python benchmarks/rung_speed.py --humans 10 --rungs mujoco real --against REV

The ORCA robot drives; each round plays the same cases on every rung. Targets
(issue 10, issue 26): ``real`` at most 1.5x ``mujoco`` at 10 humans;
``unicycle`` about ``holonomic``. The last line gives real / mujoco.

``--against REV`` also measures the code of commit REV (e.g. ``main``, the
code before a change) in a ``git worktree`` of it, run under this venv with
``PYTHONPATH`` pointing at it, as ``env_throughput.py --against`` does: each
round runs this checkout and then REV, each in a fresh process, and the
table gives both, so before and after come from the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}


def seconds_per_step(env, steps: int, first_seed: int, clock=time.perf_counter) -> float:
    """Mean env.step time over ``steps`` steps of ORCA-robot episodes."""
    from mjcrowd.policies import make_policy

    policy = make_policy("orca")
    seed, spent, done = first_seed, 0.0, 0
    obs, _ = env.reset(seed=seed)
    policy.reset(np.random.default_rng(seed))
    while done < steps:
        action = policy.act(obs)
        start = clock()
        obs, _, terminated, truncated, _ = env.step(action)
        spent += clock() - start
        done += 1
        if terminated or truncated:
            seed += 1
            obs, _ = env.reset(seed=seed)
            policy.reset(np.random.default_rng(seed))
    return spent / steps


def measure(humans: int, rungs: list[str], rounds: int, steps: int, clock: str = "wall") -> dict[str, list[float]]:
    """Seconds per env.step of each rung, one value per round, the rungs
    interleaved within each round; ``clock`` "cpu" counts this process's CPU
    time only, which other jobs on a loaded machine disturb less."""
    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.rungs import RUNGS

    envs = {name: CrowdNavEnv(n_humans=humans, **RUNGS[name].env_kwargs()) for name in rungs}
    times: dict[str, list[float]] = {name: [] for name in envs}
    for round_ in range(rounds):
        for name, env in envs.items():
            times[name].append(seconds_per_step(env, steps, 1000 + 50 * round_, CLOCKS[clock]))
    for env in envs.values():
        env.close()
    return times


def _measure_in(code_root: Path, humans: int, rungs: list[str], steps: int, clock: str) -> dict[str, list[float]]:
    """One round of ``measure`` in a fresh process whose ``mjcrowd`` is the one under ``code_root``."""
    script = (f"import json, sys; sys.path.insert(0, {str(REPO / 'benchmarks')!r}); from rung_speed import measure; "
              f"print(json.dumps(measure({humans}, {rungs!r}, 1, {steps}, {clock!r})))")
    env = {**os.environ, "PYTHONPATH": str(code_root)}
    done = subprocess.run([sys.executable, "-c", script], cwd=code_root, env=env, capture_output=True, text=True,
                          check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def _table(times: dict[str, list[float]]) -> dict[str, float]:
    """Median ms per step of each rung."""
    return {name: 1e3 * statistics.median(values) for name, values in times.items()}


def compare(rev: str, humans: int, rungs: list[str], rounds: int, steps: int, clock: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        other = Path(tmp) / "other"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(other), rev], check=True,
                       capture_output=True)
        try:
            here: dict[str, list[float]] = {name: [] for name in rungs}
            there: dict[str, list[float]] = {name: [] for name in rungs}
            for _ in range(rounds):
                for times, root in ((here, REPO), (there, other)):
                    for name, values in _measure_in(root, humans, rungs, steps, clock).items():
                        times[name] += values
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(other)], capture_output=True)
    new, old = _table(here), _table(there)
    print(f"\n{humans} humans: this checkout vs {rev} (a git worktree), median {clock} ms per env.step over "
          f"{rounds} interleaved rounds of {steps} steps, each rung and code in turn")
    print(f"{'rung':<22}{rev + ' ms':>12}{'x mujoco':>10}{'here ms':>12}{'x mujoco':>10}{'here/' + rev:>14}")
    for name in rungs:
        print(f"{name:<22}{old[name]:>12.3f}{old[name] / old['mujoco']:>10.2f}{new[name]:>12.3f}"
              f"{new[name] / new['mujoco']:>10.2f}{new[name] / old[name]:>14.2f}")
    if "real" in rungs:
        print(f"real / mujoco at {humans} humans: {old['real'] / old['mujoco']:.2f} ({rev}) -> "
              f"{new['real'] / new['mujoco']:.2f} (this checkout); target <= 1.5")


def main(argv=None) -> int:
    from mjcrowd.rungs import RUNGS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, nargs="+", default=[5, 10])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=120, help="env steps per rung per round")
    parser.add_argument("--rungs", nargs="+", default=list(RUNGS), choices=list(RUNGS), metavar="RUNG",
                        help="the rungs to time (mujoco is always among them: the ratios are to it)")
    parser.add_argument("--clock", choices=list(CLOCKS), default="wall",
                        help="wall time, or this process's CPU time (steadier on a machine shared with other jobs)")
    parser.add_argument("--against", default=None, metavar="REV",
                        help="also measure commit REV through a git worktree, interleaved, and print both")
    args = parser.parse_args(argv)
    rungs = args.rungs if "mujoco" in args.rungs else ["mujoco", *args.rungs]
    print(f"machine: {platform.machine()}, python {platform.python_version()}, {os.cpu_count()} cores, "
          f"one process per measurement, ORCA robot, {time.strftime('%Y-%m-%d')}")
    for humans in args.humans:
        if args.against:
            compare(args.against, humans, rungs, args.rounds, args.steps, args.clock)
            continue
        medians = _table(measure(humans, rungs, args.rounds, args.steps, args.clock))
        base = medians["mujoco"]
        print(f"\n{humans} humans: median {args.clock} ms per env.step over {args.rounds} interleaved rounds")
        print(f"{'rung':<22}{'ms/step':>10}{'x mujoco':>10}")
        for name, median in medians.items():
            print(f"{name:<22}{median:>10.3f}{median / base:>10.2f}")
        if "real" in medians:
            print(f"real / mujoco at {humans} humans: {medians['real'] / base:.2f} (target <= 1.5)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
