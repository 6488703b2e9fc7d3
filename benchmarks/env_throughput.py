"""Env steps per second: ORCA humans, straight-to-goal robot, one process.

Prints two rates per crowd size: env.step alone and the whole loop (reset +
policy + step).

``--against REV`` measures the code of another commit the same way, in a
``git worktree`` of it run under this venv (``PYTHONPATH`` pointing at it),
interleaved with this checkout round by round, and prints the ratio of the
medians: a comparison anyone can rerun on their own machine, e.g.
``--against e0ff9c8`` for the step before the masks, events and delay
buffers. (The CrowdNav figures once hard-coded here did not reproduce on
another machine, so they are gone.)

``MJCROWD_JIT=1`` unless set otherwise: the steady state of a long run, with
the protocol step's compiled kernels (``mjcrowd.jit``; a run of a few
seconds never reaches their ``WARM_STEPS``); ``MJCROWD_JIT=0`` measures the
numpy step.

    python benchmarks/env_throughput.py [--seconds 5]
    python benchmarks/env_throughput.py --against e0ff9c8 --rounds 3 --seconds 3 [--clock cpu]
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

REPO = Path(__file__).resolve().parents[1]


# What --clock times: wall time, or this process's CPU time (steadier on a
# machine shared with other jobs, which wall time counts while they run).
CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}


def measure(n_humans: int, seconds: float, clock_name: str = "wall") -> tuple[float, float, int]:
    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.policies import make_policy

    clock = CLOCKS[clock_name]
    env = CrowdNavEnv(n_humans=n_humans)
    policy = make_policy("straight")
    steps = episodes = 0
    step_time = 0.0
    start = clock()
    while clock() - start < seconds:
        obs, _ = env.reset(seed=2000 + episodes)
        episodes += 1
        while True:
            action = policy.act(obs)
            t0 = clock()
            obs, _, terminated, truncated, _ = env.step(action)
            step_time += clock() - t0
            steps += 1
            if terminated or truncated:
                break
    total = clock() - start
    return steps / step_time, steps / total, steps


def _measure_in(code_root: Path, n_humans: int, seconds: float, clock_name: str) -> tuple[float, float, int]:
    """``measure`` in a fresh process whose ``mjcrowd`` is the one under ``code_root``."""
    script = (f"import json, sys; sys.path.insert(0, {str(REPO / 'benchmarks')!r}); from env_throughput import "
              f"measure; print(json.dumps(measure({n_humans}, {seconds}, {clock_name!r})))")
    env = {**os.environ, "PYTHONPATH": str(code_root)}
    done = subprocess.run([sys.executable, "-c", script], cwd=code_root, env=env, capture_output=True, text=True,
                          check=True)
    return tuple(json.loads(done.stdout.strip().splitlines()[-1]))


def _describe(rev: str) -> str:
    """``rev`` as a short commit and subject (and, for this checkout, whether it has uncommitted changes)."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True).stdout.strip()

    text = git("log", "-1", "--format=%h %s", rev)[:72]
    if rev == "HEAD" and git("status", "--porcelain", "--untracked-files=no"):
        text += " + uncommitted changes"
    return text


def compare(rev: str, rounds: int, seconds: float, clock_name: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        other = Path(tmp) / "other"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(other), rev], check=True,
                       capture_output=True)
        try:
            print(f"here:  this checkout, {_describe('HEAD')}")
            print(f"there: {rev} through a git worktree, {_describe(rev)}")
            print(f"{rounds} interleaved rounds of {seconds:g} s ({clock_name} clock) per crowd size, medians; "
                  f"ratio = here / there (> 1: this checkout is faster)")
            print(f"{'humans':>6}  {'here step/s':>11}  {'there step/s':>12}  {'ratio':>6}  "
                  f"{'here loop/s':>11}  {'there loop/s':>12}  {'ratio':>6}")
            rounds_ratios = []
            for n in (5, 10):
                here, there = [], []
                for _ in range(rounds):
                    here.append(_measure_in(REPO, n, seconds, clock_name))
                    there.append(_measure_in(other, n, seconds, clock_name))
                h_step, t_step = (statistics.median(r[0] for r in rs) for rs in (here, there))
                h_loop, t_loop = (statistics.median(r[1] for r in rs) for rs in (here, there))
                print(f"{n:>6}  {h_step:>11.0f}  {t_step:>12.0f}  {h_step / t_step:>5.2f}x  "
                      f"{h_loop:>11.0f}  {t_loop:>12.0f}  {h_loop / t_loop:>5.2f}x")
                rounds_ratios.append((n, [h[0] / t[0] for h, t in zip(here, there)]))
            # Each round's two processes ran back to back: their ratio shows how far the machine's drift reaches.
            for n, ratios in rounds_ratios:
                print(f"step ratio per round, {n} humans: " + " ".join(f"{r:.2f}" for r in ratios)
                      + f" (median {statistics.median(ratios):.2f})")
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(other)], capture_output=True)


def cpu_name() -> str:
    """The CPU's model name (Linux), else what platform knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="measuring time per crowd size (and round)")
    parser.add_argument("--against", default=None, metavar="REV",
                        help="also measure commit REV through a git worktree, interleaved, and print the ratios")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds with --against")
    parser.add_argument("--clock", choices=tuple(CLOCKS), default="wall",
                        help="time with the wall clock or this process's CPU time (steadier on a loaded machine)")
    args = parser.parse_args()
    os.environ.setdefault("MJCROWD_JIT", "1")  # read by this process and by the measured ones
    print(f"machine: {platform.machine()} ({cpu_name()}, {os.cpu_count()} cores), "
          f"python {platform.python_version()}, single process, {time.strftime('%Y-%m-%d')}, "
          f"MJCROWD_JIT={os.environ['MJCROWD_JIT']}")
    if args.against:
        compare(args.against, args.rounds, args.seconds, args.clock)
        return
    print(f"{'humans':>6}  {'env.step/s':>10}  {'loop steps/s':>12}  {'steps':>7}")
    for n in (5, 10):
        step_rate, loop_rate, steps = measure(n, args.seconds, args.clock)
        print(f"{n:>6}  {step_rate:>10.0f}  {loop_rate:>12.0f}  {steps:>7}")


if __name__ == "__main__":
    main()
