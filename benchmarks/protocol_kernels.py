"""The protocol step's two kernels per call, numpy against compiled, one process.

``HolonomicWorld``'s motion (``holonomic.numpy_motion`` against
``holonomic_kernels.motion``) and the human-overlap count
(``events._numpy_overlaps`` against ``overlap_kernel.count_overlaps``), on a
fixed random crowd of 5 and 10 humans, interleaved round by round; the best
of each round's timings, medians over the rounds (``timeit``).

    python benchmarks/protocol_kernels.py [--rounds 5] [--calls 20000]
"""

from __future__ import annotations

import argparse
import statistics
import timeit

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--calls", type=int, default=20000)
    args = parser.parse_args()

    from mjcrowd.env.events import _numpy_overlaps
    from mjcrowd.env.overlap_kernel import count_overlaps
    from mjcrowd.worlds.holonomic import numpy_motion
    from mjcrowd.worlds.holonomic_kernels import motion

    rng = np.random.default_rng(0)
    print(f"{'humans':>6}  {'call':<9}  {'numpy µs':>8}  {'compiled µs':>11}  {'ratio':>6}")
    for n in (5, 10):
        robot = rng.normal(size=2)
        step = (robot, robot + rng.normal(size=2) * 0.2, rng.normal(size=(n, 2)) * 3.0, rng.normal(size=(n, 2)),
                np.full(n, 0.3), 0.422, 0.25)
        first, second = np.triu_indices(n, k=1)
        pairs = (step[2], first, second, np.full(len(first), 0.6))
        calls = {"motion": (lambda: numpy_motion(*step), lambda: motion(*step)),
                 "overlaps": (lambda: _numpy_overlaps(*pairs), lambda: count_overlaps(*pairs))}
        for name, (plain, compiled) in calls.items():
            compiled()  # compile or load from the cache first
            times = {"numpy": [], "compiled": []}
            for _ in range(args.rounds):
                for label, call in (("numpy", plain), ("compiled", compiled)):
                    times[label].append(min(timeit.repeat(call, number=args.calls, repeat=3)) / args.calls * 1e6)
            a, b = statistics.median(times["numpy"]), statistics.median(times["compiled"])
            print(f"{n:>6}  {name:<9}  {a:>8.2f}  {b:>11.2f}  {a / b:>5.1f}x")


if __name__ == "__main__":
    main()
