"""Cost of an env step on every rung of the ladder, as a ratio to a base rung
(``mujoco`` by default), measured in one process with the rungs interleaved
(the machine's speed drifts, so only same-run ratios are compared).

    python benchmarks/rung_speed.py [--humans 5 10] [--rounds 3] [--steps 120]
    python benchmarks/rung_speed.py --rungs holonomic unicycle --base holonomic
    python benchmarks/rung_speed.py --rungs holonomic unicycle --base holonomic --against REV --clock cpu
    python benchmarks/rung_speed.py --rungs mujoco real --scenario corridor --crowd social-force

The ORCA robot drives; each round plays the same cases on every rung, one
step of each rung in turn (the machine's speed drifts within seconds). Targets:
``real`` at most 1.5x ``mujoco`` at 10 humans (issue 10); ``unicycle`` at
most 1.5x ``holonomic`` at 5 and 10 humans (issue 26), printed on its own
line whenever both rungs are measured.

``--against REV`` measures the code of another commit too, in a ``git
worktree`` of it run under this venv (``PYTHONPATH`` pointing at it, as
``env_throughput.py --against`` does): each round runs this checkout's
measurement, then REV's, each in a fresh process (the median of its own
interleaved rounds), and the medians of both are printed side by side, with
each process's ratio to show the machine's noise.

The compiled ticks (``mjcrowd.jit``) run from the first step
(``MJCROWD_JIT=1`` unless set otherwise: ``MJCROWD_JIT=0`` measures the
Python ticks); a commit without them ignores the variable.

``--clock cpu`` reads the process's CPU time instead of the wall clock: on a
machine shared with other jobs the wall clock also counts the time the
process waited for a core: on the project's loaded 2-core machine
(2026-12-17) it put one code's unicycle/holonomic ratio anywhere from 1.4 to
2.4, while CPU time held it within 1.68-1.72.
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
# What a step's time is read from (--clock).
CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}
INNER_ROUNDS = 3  # with --against: interleaved rounds inside each process (its median counts)
TARGETS = {("unicycle", "holonomic"): 1.5, ("real", "mujoco"): 1.5}  # (rung, base): most times the base


def seconds_per_step(env, steps: int, first_seed: int, clock=time.perf_counter) -> float:
    """Mean env.step time over ``steps`` steps of ORCA-robot episodes, by ``clock``."""
    return interleaved_seconds_per_step({"env": env}, steps, first_seed, clock)["env"]


def interleaved_seconds_per_step(envs: dict, steps: int, first_seed: int, clock=time.perf_counter) -> dict[str, float]:
    """Mean env.step time of every env over ``steps`` steps of ORCA-robot
    episodes, each env playing its own from ``first_seed`` on, one step of
    each in turn: the machine's speed drifts within seconds, and a drift
    then weighs on every rung alike."""
    from mjcrowd.policies import make_policy

    players = {}
    for name, env in envs.items():
        policy = make_policy("orca")
        obs, _ = env.reset(seed=first_seed)
        policy.reset(np.random.default_rng(first_seed))
        players[name] = [policy, obs, first_seed]
    spent = dict.fromkeys(envs, 0.0)
    for _ in range(steps):
        for name, env in envs.items():
            player = players[name]
            policy, obs, seed = player
            action = policy.act(obs)
            start = clock()
            obs, _, terminated, truncated, _ = env.step(action)
            spent[name] += clock() - start
            if terminated or truncated:
                seed += 1
                obs, _ = env.reset(seed=seed)
                policy.reset(np.random.default_rng(seed))
            player[1:] = obs, seed
    return {name: total / steps for name, total in spent.items()}


def measure(rungs: list[str], humans: int, rounds: int, steps: int, clock: str = "wall",
            scene: dict | None = None) -> dict[str, list[float]]:
    """Seconds per env.step of each rung, one value per interleaved round;
    ``scene``: EnvConfig fields for every rung (``scenario``, ``crowd``)."""
    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.rungs import RUNGS

    envs = {name: CrowdNavEnv(n_humans=humans, **(scene or {}), **RUNGS[name].env_kwargs()) for name in rungs}
    for env in envs.values():  # warm up: first resets, imports and caches are not a step's cost
        seconds_per_step(env, 20, 900)
    timer = CLOCKS[clock]
    times: dict[str, list[float]] = {name: [] for name in envs}
    for round_ in range(rounds):
        for name, seconds in interleaved_seconds_per_step(envs, steps, 1000 + 50 * round_, timer).items():
            times[name].append(seconds)
    for env in envs.values():
        env.close()
    return times


def _measure_in(code_root: Path, rungs: list[str], humans: int, rounds: int, steps: int,
                clock: str, scene: dict | None = None) -> dict[str, list[float]]:
    """``measure`` in a fresh process whose ``mjcrowd`` is the one under ``code_root``
    (this checkout's measure(), so a commit from before ``scene`` takes it too)."""
    script = (f"import json, sys; sys.path.insert(0, {str(REPO / 'benchmarks')!r}); "
              f"from rung_speed import measure; "
              f"print(json.dumps(measure({rungs!r}, {humans}, {rounds}, {steps}, {clock!r}, {scene!r})))")
    env = {**os.environ, "PYTHONPATH": str(code_root)}
    done = subprocess.run([sys.executable, "-c", script], cwd=code_root, env=env, capture_output=True, text=True,
                          check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def _target_lines(medians: dict[str, float], label: str = "") -> list[str]:
    return [f"{label}{rung} / {base}: {medians[rung] / medians[base]:.2f}x (target <= {most:g}x)"
            for (rung, base), most in TARGETS.items() if rung in medians and base in medians]


def print_table(humans: int, rounds: int, times: dict[str, list[float]], base: str) -> None:
    medians = {name: statistics.median(values) for name, values in times.items()}
    print(f"\n{humans} humans: median ms per env.step over {rounds} interleaved rounds")
    print(f"{'rung':<22}{'ms/step':>10}{'x ' + base:>16}")
    for name, median in medians.items():
        print(f"{name:<22}{median * 1e3:>10.3f}{median / medians[base]:>16.2f}")
    for line in _target_lines(medians):
        print(line)


def compare(rev: str, rungs: list[str], humans_list: list[int], rounds: int, steps: int, clock: str,
            scene: dict | None = None) -> None:
    """This checkout against commit ``rev``: per round one process each, alternating."""
    with tempfile.TemporaryDirectory() as tmp:
        other = Path(tmp) / "other"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(other), rev], check=True,
                       capture_output=True)
        try:
            print(f"this checkout vs {rev} (a git worktree): {rounds} rounds, each a process of this checkout "
                  f"then one of {rev}; in each, the median of {INNER_ROUNDS} interleaved rounds of {steps} steps "
                  f"per rung; medians over the rounds")
            for humans in humans_list:
                here: dict[str, list[float]] = {name: [] for name in rungs}
                there: dict[str, list[float]] = {name: [] for name in rungs}
                for _ in range(rounds):
                    for times, root in ((here, REPO), (there, other)):
                        measured = _measure_in(root, rungs, humans, INNER_ROUNDS, steps, clock, scene)
                        for name, values in measured.items():
                            times[name].append(statistics.median(values))
                print(f"\n{humans} humans: median ms per env.step")
                print(f"{'rung':<22}{'here':>10}{rev:>12}{'here / ' + rev:>18}")
                m_here = {name: statistics.median(v) for name, v in here.items()}
                m_there = {name: statistics.median(v) for name, v in there.items()}
                for name in rungs:
                    print(f"{name:<22}{m_here[name] * 1e3:>10.3f}{m_there[name] * 1e3:>12.3f}"
                          f"{m_here[name] / m_there[name]:>18.2f}")
                for line in _target_lines(m_here, "here:  ") + _target_lines(m_there, f"{rev}: "):
                    print(line)
                # The same ratio per process: its spread shows the machine's noise.
                for rung_base in TARGETS:
                    rung, base = rung_base
                    if rung in here and base in here:
                        per_round = [f"{a / b:.2f}/{c / d:.2f}" for a, b, c, d in
                                     zip(here[rung], here[base], there[rung], there[base])]
                        print(f"{rung} / {base} per process (here/{rev}): {' '.join(per_round)}")
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(other)], capture_output=True)


def main(argv=None) -> int:
    from mjcrowd.rungs import RUNGS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, nargs="+", default=[5, 10])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=120, help="env steps per rung per round")
    parser.add_argument("--rungs", nargs="+", default=list(RUNGS), choices=list(RUNGS), help="the rungs to measure")
    parser.add_argument("--base", default=None, help="the rung the others are divided by (default: mujoco if "
                                                     "measured, else the first of --rungs)")
    parser.add_argument("--clock", choices=list(CLOCKS), default="wall",
                        help="wall: time.perf_counter; cpu: the process's CPU time (time.process_time), "
                             "which a machine shared with other jobs disturbs less")
    parser.add_argument("--scenario", default=None,
                        help="a scenario family or file for every rung (default: the env's, circle_crossing)")
    parser.add_argument("--crowd", default=None, help="the humans' model for every rung (default: the env's, orca)")
    parser.add_argument("--against", default=None, metavar="REV",
                        help="also measure commit REV through a git worktree, a process per round each, alternating")
    args = parser.parse_args(argv)
    # The steady state: the compiled ticks from the first step (mjcrowd.jit;
    # by default a process switches to them after jit.WARM_STEPS steps).
    os.environ.setdefault("MJCROWD_JIT", "1")
    base = args.base or ("mujoco" if "mujoco" in args.rungs else args.rungs[0])
    if base not in args.rungs:
        parser.error(f"--base {base} is not one of --rungs")
    scene = {key: value for key, value in (("scenario", args.scenario), ("crowd", args.crowd)) if value is not None}
    print(f"machine: {platform.machine()}, python {platform.python_version()}, ORCA robot, "
          f"{time.strftime('%Y-%m-%d')}, {args.clock} clock, MJCROWD_JIT={os.environ['MJCROWD_JIT']}"
          + "".join(f", {key} {value}" for key, value in scene.items()))
    if args.against:
        compare(args.against, args.rungs, args.humans, args.rounds, args.steps, args.clock, scene)
        return 0
    print("one process, the rungs interleaved")
    for humans in args.humans:
        print_table(humans, args.rounds, measure(args.rungs, humans, args.rounds, args.steps, args.clock, scene),
                    base)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
