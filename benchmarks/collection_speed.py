"""Training collection speed on every rung of the ladder: env steps/s and what it implies.

    python benchmarks/collection_speed.py [--humans 5 10] [--seconds 8] [--n-envs 16]

``VecCollector`` steps ``--n-envs`` envs of the rung in lockstep with one
batched SH-SACGNN decision (m = 4 samples + selection, untrained weights) a
tick, as training does; one thread. The rungs are interleaved in rounds
(the machine's speed drifts), and each prints its median steps/s, its ratio
to the holonomic rung, and the collection time of a fine-tune of
``--episodes`` episodes at ``--episode-steps`` steps each (updates not
included: ``benchmarks/train_speed.py`` gives their rate).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mjcrowd.config import HISTORY_LEN  # noqa: E402
from mjcrowd.policies.networks import NetworkConfig, SacgnnModel  # noqa: E402
from mjcrowd.rungs import LADDER  # noqa: E402
from training.sac.collector import VecCollector  # noqa: E402


def steps_per_second(collector: VecCollector, act, seconds: float, rng: np.random.Generator) -> float:
    collector.start(10**9, rng)
    collector.tick(act)  # the first tick pays for lazy set-up
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        steps += len(collector.tick(act)[0]["reward"])
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, nargs="+", default=[5, 10])
    parser.add_argument("--seconds", type=float, default=8.0, help="per rung per round")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--n-envs", type=int, default=16)
    parser.add_argument("--episodes", type=int, default=1500, help="fine-tune length for the projection")
    parser.add_argument("--episode-steps", type=float, default=60.0, help="mean steps per training episode")
    args = parser.parse_args()
    torch.set_num_threads(1)
    for n in args.humans:
        torch.manual_seed(0)
        model = SacgnnModel(NetworkConfig(n_humans=n)).eval()
        generator = torch.Generator().manual_seed(0)

        def act(observations, agents, hidden, mask):
            with torch.no_grad():
                return model.decide(torch.from_numpy(agents), torch.from_numpy(hidden), generator=generator,
                                    mask=None if mask is None else torch.from_numpy(mask))["action"].numpy()

        collectors = {rung.name: VecCollector({"n_humans": n, "history_len": HISTORY_LEN, **rung.env_kwargs()},
                                              args.n_envs, HISTORY_LEN) for rung in LADDER}
        rates: dict[str, list[float]] = {name: [] for name in collectors}
        for round_ in range(args.rounds):
            for name, collector in collectors.items():
                rates[name].append(steps_per_second(collector, act, args.seconds, np.random.default_rng(round_)))
        base = statistics.median(rates["holonomic"])
        print(f"\n{n} humans, {args.n_envs} envs, batched SH-SACGNN decisions, 1 thread "
              f"(median of {args.rounds} interleaved rounds of {args.seconds:g} s)")
        print(f"{'rung':<22}{'steps/s':>10}{'x holonomic':>13}{f'{args.episodes} episodes':>16}")
        for name, values in rates.items():
            rate = statistics.median(values)
            minutes = args.episodes * args.episode_steps / rate / 60
            print(f"{name:<22}{rate:10.0f}{rate / base:13.2f}{minutes:13.1f} min")


if __name__ == "__main__":
    main()
