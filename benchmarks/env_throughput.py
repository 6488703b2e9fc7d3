"""Env steps per second: ORCA humans, straight-to-goal robot, one process.

Prints two rates per crowd size: env.step alone and the whole loop (reset +
policy + step).

``--against REV`` measures the code of another commit the same way, in a
``git worktree`` of it run under this venv (``PYTHONPATH`` pointing at it):
one warm process of each code, alternating short bursts (``--seconds``,
``--rounds`` of them; the order swaps every round), so a drift of the
machine's speed weighs on both. It prints the ratio of the medians and the
spread of the rounds' ratios: a comparison anyone can rerun on their own
machine, e.g.
``--against e0ff9c8`` for the step before the masks, events and delay
buffers. (The CrowdNav figures once hard-coded here did not reproduce on
another machine, so they are gone.)

``MJCROWD_JIT=1`` unless set otherwise: the steady state of a long run, with
the protocol step's compiled kernels (``mjcrowd.jit``; a run of a few
seconds never reaches their ``WARM_STEPS``); ``MJCROWD_JIT=0`` measures the
numpy step.

    python benchmarks/env_throughput.py [--seconds 5]
    python benchmarks/env_throughput.py --against e0ff9c8 [--rounds 20 --seconds 0.5] [--clock cpu]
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


class Stepper:
    """The measured loop, resumable: ORCA humans, the straight robot, episodes
    from seed 2000 on, carried across ``run`` calls."""

    def __init__(self, n_humans: int, clock_name: str = "wall") -> None:
        from mjcrowd.env import CrowdNavEnv
        from mjcrowd.policies import make_policy

        self.clock = CLOCKS[clock_name]
        self.env = CrowdNavEnv(n_humans=n_humans)
        self.policy = make_policy("straight")
        self.episodes = 0
        self.obs = None

    def run(self, seconds: float) -> tuple[float, float, int]:
        """Steps for about ``seconds``: env.step rate, whole-loop rate (with
        resets and the policy) and the number of steps."""
        clock, env, policy = self.clock, self.env, self.policy
        steps, step_time = 0, 0.0
        start = clock()
        while clock() - start < seconds:
            if self.obs is None:
                self.obs, _ = env.reset(seed=2000 + self.episodes)
                self.episodes += 1
            action = policy.act(self.obs)
            t0 = clock()
            self.obs, _, terminated, truncated, _ = env.step(action)
            step_time += clock() - t0
            steps += 1
            if terminated or truncated:
                self.obs = None
        return steps / step_time, steps / (clock() - start), steps


def measure(n_humans: int, seconds: float, clock_name: str = "wall") -> tuple[float, float, int]:
    return Stepper(n_humans, clock_name).run(seconds)


class _Worker:
    """A process whose ``mjcrowd`` is the one under ``code_root``, holding a
    warm ``Stepper`` and running bursts on request (a line with the seconds
    in, a JSON line out): two of them alternate bursts a fraction of a second
    long, so the machine's drift weighs on both alike."""

    SCRIPT = ("import json, sys; sys.path.insert(0, {bench!r}); from env_throughput import Stepper; "
              "stepper = Stepper({n}, {clock!r}); stepper.run(1.0); print('ready', flush=True)\n"
              "for line in sys.stdin: print(json.dumps(stepper.run(float(line))), flush=True)")

    def __init__(self, code_root: Path, n_humans: int, clock_name: str) -> None:
        script = self.SCRIPT.format(bench=str(REPO / "benchmarks"), n=n_humans, clock=clock_name)
        self.process = subprocess.Popen([sys.executable, "-c", script], cwd=code_root, text=True,
                                        env={**os.environ, "PYTHONPATH": str(code_root)},
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        if self.process.stdout.readline().strip() != "ready":
            raise RuntimeError(f"the benchmark worker under {code_root} did not start")

    def burst(self, seconds: float) -> tuple[float, float, int]:
        self.process.stdin.write(f"{seconds}\n")
        self.process.stdin.flush()
        return tuple(json.loads(self.process.stdout.readline()))

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait()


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
            print(f"per crowd size, a warm process of each, {rounds} rounds of a {seconds:g} s burst in each "
                  f"({clock_name} clock; the order swaps every round); medians; ratio = here / there "
                  f"(> 1: this checkout is faster)")
            print(f"{'humans':>6}  {'here step/s':>11}  {'there step/s':>12}  {'ratio':>6}  "
                  f"{'here loop/s':>11}  {'there loop/s':>12}  {'ratio':>6}")
            rounds_ratios = []
            for n in (5, 10):
                workers = {"here": _Worker(REPO, n, clock_name), "there": _Worker(other, n, clock_name)}
                bursts: dict[str, list] = {"here": [], "there": []}
                try:
                    for k in range(rounds):
                        for name in ("here", "there") if k % 2 == 0 else ("there", "here"):
                            bursts[name].append(workers[name].burst(seconds))
                finally:
                    for worker in workers.values():
                        worker.close()
                here, there = bursts["here"], bursts["there"]
                h_step, t_step = (statistics.median(r[0] for r in rs) for rs in (here, there))
                h_loop, t_loop = (statistics.median(r[1] for r in rs) for rs in (here, there))
                print(f"{n:>6}  {h_step:>11.0f}  {t_step:>12.0f}  {h_step / t_step:>5.2f}x  "
                      f"{h_loop:>11.0f}  {t_loop:>12.0f}  {h_loop / t_loop:>5.2f}x")
                rounds_ratios.append((n, [h[0] / t[0] for h, t in zip(here, there)]))
            # Each round's two bursts ran back to back: the spread of their ratios is the machine's drift.
            for n, ratios in rounds_ratios:
                quartiles = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else ratios * 3
                print(f"step ratio per round, {n} humans: median {statistics.median(ratios):.2f}, "
                      f"quartiles {quartiles[0]:.2f}-{quartiles[2]:.2f}, range {min(ratios):.2f}-{max(ratios):.2f}")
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
    parser.add_argument("--seconds", type=float, default=5.0,
                        help="measuring time per crowd size (with --against: per burst)")
    parser.add_argument("--against", default=None, metavar="REV",
                        help="also measure commit REV through a git worktree, interleaved, and print the ratios")
    parser.add_argument("--rounds", type=int, default=20, help="bursts of each code with --against")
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
