"""What one holonomic step's robot–wall check costs, numpy against Python floats.

    python benchmarks/swept_clearance_cost.py [--rounds 20] [--calls 500]

``ObstacleMap._piece_clearance`` (numpy) against ``FewCapsules.piece_clearance``
(the float path ``swept_clearance`` takes up to ``FEW_CAPSULES`` capsules), on
random maps of K capsules and random short steps. The rounds visit every K
and both paths in turn, so a load on the shared machine falls on all alike;
per call, the median over rounds of the CPU time (``time.process_time``).
The float path should win up to ``FEW_CAPSULES`` and lose beyond it.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from mjcrowd.few_capsules import FEW_CAPSULES, FewCapsules
from mjcrowd.obstacles import ObstacleMap

SIZES = (1, 2, 4, 8, 12, FEW_CAPSULES, 24)


def _timed(call, steps) -> float:
    start = time.process_time()
    for p, q in steps:
        call(p, q)
    return (time.process_time() - start) / len(steps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=20)
    parser.add_argument("--calls", type=int, default=500, help="calls per path per K per round")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    steps = [(p, p + rng.normal(size=2) * 0.1) for p in rng.normal(size=(args.calls, 2)) * 3]
    maps, times = {}, {}
    for k in SIZES:
        capsules = rng.normal(size=(k, 5)) * 3
        capsules[:, 4] = np.abs(capsules[:, 4]) * 0.1
        obstacles = ObstacleMap.from_capsules(capsules)
        floats = FewCapsules(obstacles.capsules.tolist(), obstacles._length_sq.tolist())  # beyond FEW_CAPSULES too
        maps[k] = (obstacles._piece_clearance, lambda p, q, f=floats: f.piece_clearance(*p.tolist(), *q.tolist()))
        times[k] = ([], [])
    for _ in range(args.rounds):
        for k, (numpy_path, float_path) in maps.items():
            times[k][0].append(_timed(numpy_path, steps))
            times[k][1].append(_timed(float_path, steps))
    print(f"one-piece swept clearance per call, medians of {args.rounds} rounds of {args.calls} calls, CPU time")
    print("  capsules   numpy      floats     numpy / floats")
    for k, (numpy_times, float_times) in times.items():
        numpy_us, float_us = 1e6 * statistics.median(numpy_times), 1e6 * statistics.median(float_times)
        print(f"  {k:8d}  {numpy_us:6.1f} µs  {float_us:6.1f} µs  {numpy_us / float_us:5.2f}x"
              + ("" if k <= FEW_CAPSULES else "   (beyond FEW_CAPSULES: numpy is used)"))


if __name__ == "__main__":
    main()
