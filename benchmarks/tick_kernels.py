"""What the compiled tick loop (``mjcrowd.jit``, numba) gains and costs.

    python benchmarks/tick_kernels.py [--humans 5 10] [--rounds 5] [--steps 200] [--clock cpu] [--mujoco]

Prints, in this order:

- env.step per rung as a ratio to ``holonomic``: the ``unicycle`` rung with
  the compiled ticks and the same rung with the Python ticks (its world's
  ``_kernels`` set to None), interleaved in one process, the ORCA robot
  driving, the same cases for each (``rung_speed.seconds_per_step``); with
  ``--mujoco`` the ``mujoco`` rung too, with its compiled controller tick
  and with the Python one;
- what a process pays to start: ``import numba``; the first unicycle world
  (and MuJoCo world, with ``--mujoco``), its first and second step, with
  ``MJCROWD_JIT=1`` and an empty numba cache (the compile), with that cache
  filled (a later process), with ``MJCROWD_JIT=0`` (no numba) and unset
  (the default: the Python ticks until ``jit.WARM_STEPS`` steps); each a
  fresh process, its wall time;
- the install size of numba and llvmlite (their site-packages folders).

The step ratios run with ``MJCROWD_JIT=1`` (the kernels from the first
step; set it to 0 and there is nothing compiled to compare). ``--clock cpu``
(the process's CPU time) is the one to quote on a machine shared with
other jobs (rung_speed.py says why).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rung_speed import CLOCKS, seconds_per_step  # noqa: E402

_START = """
import sys, time
t0 = time.perf_counter()
import numpy as np
from mjcrowd.config import EnvConfig
from mjcrowd.scenarios import Scenario
from mjcrowd.worlds import make_world
t1 = time.perf_counter()
world = make_world(sys.argv[1], EnvConfig(n_humans=5, world=sys.argv[1]))
t2 = time.perf_counter()
world.reset(Scenario.from_positions((0.0, 0.0), (5.0, 5.0), [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (2.0, 2.0), (-2.0, 0.0)]))
world.step(np.array([0.2, 0.1]), np.zeros((5, 2)))
t3 = time.perf_counter()
world.step(np.array([0.4, 0.2]), np.zeros((5, 2)))
t4 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2, t4 - t3, world._kernels is not None)
"""


def step_ratios(humans: int, rounds: int, steps: int, clock: str, mujoco: bool) -> dict[str, list[float]]:
    """Seconds per env.step, one value per interleaved round: holonomic, the
    unicycle rung compiled and with the Python ticks, and with ``mujoco`` the
    MuJoCo rung compiled and with the Python controller tick."""
    from mjcrowd.env import CrowdNavEnv

    worlds = ["unicycle", "mujoco"] if mujoco else ["unicycle"]
    envs = {"holonomic": CrowdNavEnv(n_humans=humans, world="holonomic")}
    for world in worlds:
        envs[world] = CrowdNavEnv(n_humans=humans, world=world)
        envs[f"{world}, Python ticks"] = python = CrowdNavEnv(n_humans=humans, world=world)
        if envs[world].world._kernels is None:
            raise SystemExit("the compiled ticks are off here (mjcrowd.jit.enabled() is False)")
        python.world._kernels, python.world._compilable = None, False
    for env in envs.values():
        seconds_per_step(env, 20, 900)
    times: dict[str, list[float]] = {name: [] for name in envs}
    for round_ in range(rounds):
        for name, env in envs.items():
            times[name].append(seconds_per_step(env, steps, 1000 + 50 * round_, CLOCKS[clock]))
    for env in envs.values():
        env.close()
    return times


def start_up(worlds: list[str]) -> list[tuple[str, float]]:
    """Wall seconds of a fresh process's start-up steps (the module docstring lists them)."""
    rows = []
    numba = subprocess.run([sys.executable, "-c", "import time; t = time.perf_counter(); import numba; "
                                                  "print(time.perf_counter() - t)"],
                           capture_output=True, text=True, check=True)
    rows.append(("import numba", float(numba.stdout.split()[-1])))
    with tempfile.TemporaryDirectory() as cache:
        for label, extra in (("empty numba cache (compile)", {"NUMBA_CACHE_DIR": cache}),
                             ("filled numba cache (load)", {"NUMBA_CACHE_DIR": cache}),
                             ("MJCROWD_JIT=0 (Python ticks, no numba)", {"MJCROWD_JIT": "0"}),
                             ("MJCROWD_JIT unset (auto: Python ticks for the first steps)", {"MJCROWD_JIT": None})):
            for world in worlds:
                env = {**os.environ, "MJCROWD_JIT": "1", **extra}
                env = {key: value for key, value in env.items() if value is not None}
                done = subprocess.run([sys.executable, "-c", _START, world], env=env,
                                      capture_output=True, text=True, check=True)
                imports, make, first, second, compiled = done.stdout.split()
                what = "" if compiled == "True" else ", Python"
                rows.append((f"{label}: {world}: import the worlds", float(imports)))
                rows.append((f"{label}: {world}: first world", float(make)))
                rows.append((f"{label}: {world}: its first step{what}", float(first)))
                rows.append((f"{label}: {world}: its second step{what}", float(second)))
    return rows


def install_size() -> list[tuple[str, float]]:
    """MB on disk of each package's folder (found without importing it)."""
    rows = []
    for name in ("numba", "llvmlite"):
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            continue
        folder = Path(list(spec.submodule_search_locations)[0])
        size = sum(path.stat().st_size for path in folder.rglob("*") if path.is_file())
        rows.append((f"{name} ({folder})", size / 1e6))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, nargs="+", default=[5, 10])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=200, help="env steps per rung per round")
    parser.add_argument("--clock", choices=list(CLOCKS), default="cpu")
    parser.add_argument("--skip-start-up", action="store_true", help="only the step ratios")
    parser.add_argument("--mujoco", action="store_true", help="the MuJoCo rung too (its compiled controller tick)")
    args = parser.parse_args(argv)
    os.environ.setdefault("MJCROWD_JIT", "1")  # the kernels from the first step (the default waits: jit.WARM_STEPS)
    print(f"machine: {platform.machine()} ({platform.processor() or 'cpu'}), python {platform.python_version()}, "
          f"{time.strftime('%Y-%m-%d')}, {args.clock} clock, load average {os.getloadavg()[0]:.1f}")
    for humans in args.humans:
        times = step_ratios(humans, args.rounds, args.steps, args.clock, args.mujoco)
        medians = {name: statistics.median(values) for name, values in times.items()}
        print(f"\n{humans} humans: env.step, ORCA robot, median of {args.rounds} interleaved rounds of {args.steps}")
        print(f"{'rung':<26}{'ms/step':>10}{'x holonomic':>14}  per round")
        for name, values in times.items():
            per_round = " ".join(f"{v / h:.2f}" for v, h in zip(values, times["holonomic"]))
            print(f"{name:<26}{medians[name] * 1e3:>10.3f}{medians[name] / medians['holonomic']:>14.2f}  {per_round}")
        for world in ("unicycle", "mujoco"):
            if world in medians:
                print(f"{world}: compiled / Python ticks {medians[world] / medians[f'{world}, Python ticks']:.2f}")
    if not args.skip_start_up:
        print("\nstart-up, fresh processes, wall seconds")
        for label, seconds in start_up(["unicycle", "mujoco"] if args.mujoco else ["unicycle"]):
            print(f"  {label:<66}{seconds:>8.3f}")
    print("\ninstall size")
    for label, mb in install_size():
        print(f"  {label:<66}{mb:>8.1f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
