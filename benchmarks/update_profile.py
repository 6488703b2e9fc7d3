"""Where the fast SAC update's time goes: top ops and the encoder's share.

    python benchmarks/update_profile.py [--humans 5 10] [--threads 2] [--updates 30]

For each crowd size, on random batches of 256 (the update's cost does not
depend on the values):

- the top aten ops by self CPU time over ``--updates`` updates
  (torch.profiler), with their share of the profiled total and call counts;
- the encoder's share of one update: the target encoder's no-grad forward on
  s' plus the online encoder's forward and backward on s, each timed alone on
  the update's own shapes, interleaved with whole updates, divided by the
  update's time. These are the only encoder passes of ``SacAgent``. Timed in
  this process's CPU time (``time.process_time``), which the other jobs of a
  shared machine do not inflate; the profiler's milliseconds are wall-clock,
  so only the shares within one profile compare.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch
from torch.profiler import ProfilerActivity, profile

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mjcrowd.policies.fast_encoder import encode_fast  # noqa: E402
from mjcrowd.policies.networks import NetworkConfig  # noqa: E402
from training.sac.replay import ReplayBuffer  # noqa: E402
from training.sac.agent import SacAgent  # noqa: E402


def random_replay(n_humans: int, rng: np.random.Generator, size: int = 4096) -> ReplayBuffer:
    replay = ReplayBuffer(size, (n_humans + 1, 3, 7))
    replay.add(agents=rng.normal(size=(size, n_humans + 1, 3, 7)), hidden=rng.normal(size=(size, 3)),
               action=rng.uniform(-0.25, 0.25, (size, 2)), reward=rng.normal(size=size),
               next_agents=rng.normal(size=(size, n_humans + 1, 3, 7)), next_hidden=rng.normal(size=(size, 3)),
               terminated=(rng.random(size) < 0.05).astype(np.float32))
    return replay


def _seconds(fn, repeats: int) -> float:
    """CPU seconds per call."""
    start = time.process_time()
    for _ in range(repeats):
        fn()
    return (time.process_time() - start) / repeats


def encoder_share(agent: SacAgent, sample, rounds: int = 5, repeats: int = 5) -> tuple[float, float, float]:
    """(ms per update, ms of its encoder passes, share), medians of interleaved rounds."""
    batch = agent.tensors(sample())
    m, t = agent.model, agent.target
    grad = torch.ones_like(encode_fast(m.encoder, batch["agents"], batch["hidden"]))

    def encoder_passes():
        with torch.no_grad():
            encode_fast(t.encoder, batch["next_agents"], batch["next_hidden"])
        encode_fast(m.encoder, batch["agents"], batch["hidden"]).backward(grad)
        m.encoder.zero_grad(set_to_none=True)

    updates, encoders = [], []
    for _ in range(rounds):
        updates.append(_seconds(lambda: agent.update(sample()), repeats))
        encoders.append(_seconds(encoder_passes, repeats))
    update_ms, encoder_ms = 1e3 * statistics.median(updates), 1e3 * statistics.median(encoders)
    return update_ms, encoder_ms, encoder_ms / update_ms


def top_ops(agent: SacAgent, sample, updates: int, top: int) -> list[tuple[str, float, float, int]]:
    """(op, self CPU ms per update, share of the total, calls per update) of the top ``top`` ops."""
    agent.update(sample())
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(updates):
            agent.update(sample())
    rows = [e for e in prof.key_averages() if e.self_cpu_time_total > 0]
    total = sum(e.self_cpu_time_total for e in rows)
    rows.sort(key=lambda e: e.self_cpu_time_total, reverse=True)
    return [(e.key, e.self_cpu_time_total / 1e3 / updates, e.self_cpu_time_total / total, e.count // updates)
            for e in rows[:top]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, nargs="+", default=[5, 10])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--updates", type=int, default=30, help="updates under the profiler")
    parser.add_argument("--top", type=int, default=12)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    for n in args.humans:
        torch.manual_seed(0)
        rng = np.random.default_rng(0)
        agent = SacAgent(NetworkConfig(n_humans=n), 3e-4, 0.05, 0.99, 0.005, "cpu")
        replay = random_replay(n, rng)
        sample = lambda: replay.sample(256, rng)  # noqa: E731
        update_ms, encoder_ms, share = encoder_share(agent, sample)
        print(f"\n{n} humans, batch 256, {args.threads} threads: {update_ms:.1f} ms CPU per fast update; "
              f"encoder passes {encoder_ms:.1f} ms = {100 * share:.0f} % of it")
        print(f"  top ops by self CPU time over {args.updates} updates (profiler on):")
        print(f"  {'op':<40}{'ms/update':>10}{'share':>8}{'calls':>7}")
        for name, ms, part, calls in top_ops(agent, sample, args.updates, args.top):
            print(f"  {name:<40}{ms:10.2f}{100 * part:7.1f}%{calls:7d}")


if __name__ == "__main__":
    main()
