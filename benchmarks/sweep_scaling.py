"""Scaling of `mjcrowd sweep` on Ray: one fixed sweep at 1 and 2 CPUs, against `mjcrowd eval --workers 2`.

The sweep: 4 cells (ORCA at 5 and 10 humans, SACGNN and SH-SACGNN at 5
humans; their shipped checkpoints) x ``--cases`` MuJoCo test cases (default
100), in chunks of at most 25 cases (at least 4 chunks per cell). Prints:

- the sweep's wall time on a local Ray instance with 1 and with 2 CPUs, and
  the speed-up;
- Ray's overhead against ``evaluate(..., workers=2)`` (what ``mjcrowd eval
  --workers 2`` runs) on the same cells one after the other (target <= 10 %),
  all three in this process, so neither pays an interpreter start; Ray's own
  start and stop are timed apart (``mjcrowd sweep`` pays them once);
- the per-task scheduling overhead: trivial tasks' round trip on the
  2-CPU instance, and from the sweep itself, CPUs x wall time minus the time
  inside the tasks (which build the env and policy), per task: Ray's
  scheduling, the Ray workers' first imports and the idle tail of the last
  chunks;
- whether every run gave the same episodes (they must).

    python benchmarks/sweep_scaling.py [--cases 100] [--chunk 25] [--rounds 1]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import tempfile
import time
from pathlib import Path

from mjcrowd.evaluation.evaluate import evaluate
from mjcrowd.evaluation.run_dir import read_episodes
from mjcrowd.evaluation.sweep import make_sweep, ray_session, run_sweep

TARGET_OVERHEAD = 0.10
CELLS = {
    "orca_h5": {"policy": "orca", "humans": 5},
    "orca_h10": {"policy": "orca", "humans": 10},
    "sacgnn_h5": {"policy": "sacgnn", "humans": 5},
    "sh-sacgnn_h5": {"policy": "sh-sacgnn", "humans": 5},
}


def spec(cases: int, chunk: int) -> dict:
    chunk = min(chunk, max(1, math.ceil(cases / 4)))
    return {"chunk": chunk, "eval": {"world": "mujoco", "cases": cases, "split": "test"}, "cells": CELLS}


def time_sweep(sweep, cpus: int, out: Path) -> dict:
    t0 = time.perf_counter()
    with ray_session(cpus=cpus):
        started = time.perf_counter()
        result = run_sweep(sweep, out, progress=False)
        ran = time.perf_counter()
    stopped = time.perf_counter()
    inside = sum(json.loads(p.read_text())["seconds"] for p in out.glob("chunks/*/*.json"))
    return {"start": started - t0, "wall": ran - started, "stop": stopped - ran, "tasks": len(result.ran),
            "inside": inside, "summaries": result.summaries}


def time_noop_tasks(cpus: int, n: int = 200) -> float:
    with ray_session(cpus=cpus) as ray:
        noop = ray.remote(num_cpus=1)(lambda: None)
        ray.get([noop.remote() for _ in range(2 * cpus)])  # workers up
        t0 = time.perf_counter()
        ray.get([noop.remote() for _ in range(n)])
        return (time.perf_counter() - t0) / n


def time_eval(sweep, workers: int, out: Path) -> dict:
    t0 = time.perf_counter()
    for cell in sweep.cells:
        evaluate(cell.spec, list(cell.seeds), out / cell.name, workers=workers, progress=False)
    return {"wall": time.perf_counter() - t0}


def same_episodes(a: Path, b: Path, sweep) -> bool:
    return all(read_episodes(a / c.name / "episodes.jsonl") == read_episodes(b / c.name / "episodes.jsonl")
               for c in sweep.cells)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=100, help="MuJoCo test cases per cell")
    parser.add_argument("--chunk", type=int, default=25, help="cases per Ray task (at most; >= 4 chunks a cell)")
    parser.add_argument("--rounds", type=int, default=1, help="interleaved rounds of the three runs; the fastest counts")
    args = parser.parse_args()
    sweep = make_sweep(spec(args.cases, args.chunk), "sweep_scaling")
    load = os.getloadavg()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}, "
          f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"sweep: {len(sweep.cells)} cells x {args.cases} MuJoCo test cases ({', '.join(CELLS)}), "
          f"chunks of {sweep.chunk} cases: {sum(len(c.chunks(sweep.chunk)) for c in sweep.cells)} tasks")
    runs = {"eval": [], "ray1": [], "ray2": []}
    same = True
    for _ in range(args.rounds):  # interleaved, so a change in the machine's load hits all three
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            runs["eval"].append(time_eval(sweep, 2, tmp / "eval"))
            runs["ray1"].append(time_sweep(sweep, 1, tmp / "ray1"))
            runs["ray2"].append(time_sweep(sweep, 2, tmp / "ray2"))
            same &= same_episodes(tmp / "eval", tmp / "ray1", sweep) and same_episodes(tmp / "eval", tmp / "ray2",
                                                                                         sweep)
    baseline, one, two = (min(runs[key], key=lambda r: r["wall"]) for key in ("eval", "ray1", "ray2"))
    noop = time_noop_tasks(2)
    episodes = sweep.episodes
    print(f"{'run (fastest of ' + str(args.rounds) + ')':<34}{'wall (s)':>9}{'episodes/s':>12}")
    for name, wall in (("evaluate, workers=2, cell by cell", baseline["wall"]), ("sweep, Ray 1 CPU", one["wall"]),
                       ("sweep, Ray 2 CPUs", two["wall"])):
        print(f"{name:<34}{wall:>9.1f}{episodes / wall:>12.2f}")
    print(f"speed-up, 2 CPUs over 1: {one['wall'] / two['wall']:.2f}x")
    overhead = two["wall"] / baseline["wall"] - 1
    flag = "ok" if overhead <= TARGET_OVERHEAD else f"over {TARGET_OVERHEAD:.0%}"
    print(f"Ray's overhead against `mjcrowd eval --workers 2` on the same cells: {overhead:+.1%}  {flag}")
    with_start = (two["start"] + two["wall"] + two["stop"]) / baseline["wall"] - 1
    print(f"  with Ray's start ({two['start']:.1f} s) and stop ({two['stop']:.1f} s), once per `mjcrowd sweep`: "
          f"{with_start:+.1%}")
    idle = (2 * two["wall"] - two["inside"]) / two["tasks"]
    print(f"per-task scheduling overhead: {1e3 * noop:.2f} ms round trip of a trivial task (2 CPUs); "
          f"{1e3 * idle:.0f} ms per chunk in the sweep (2 x wall - time inside the tasks, / {two['tasks']} tasks: "
          "the workers' imports, the idle tail)")
    print(f"same episodes in all three runs: {'yes' if same else 'NO'}")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
