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

``--flops`` also prints the FLOPs of each phase of ``SacAgent.update``
(``torch.utils.flop_counter``: the matrix products, which are what a
CPU update spends its time on), each phase run on its own in the update's
order, against the whole fast update and the reference update
(tests/sac_reference.py). At equal GEMM efficiency the speed-up is the FLOP
ratio, so the table says which phases a ×2 would have to remove.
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
from training.sac.fast_heads import min_twin_q, q_fast, twin_q_fast  # noqa: E402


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


def _gflop(fn) -> tuple[float, object]:
    from torch.utils.flop_counter import FlopCounterMode

    with FlopCounterMode(display=False) as counter:
        out = fn()
    return counter.get_total_flops() / 1e9, out


def flops_by_phase(agent: SacAgent, batch: dict) -> list[tuple[str, float]]:
    """(phase, GFLOP) of one ``SacAgent.update`` on ``batch``, its phases called
    one by one as update() calls them (no optimiser steps: they multiply no
    matrices); the last row is a whole update, counted alone."""
    b, m = agent.tensors(batch), agent.model
    rows = []

    def count(name, fn):
        gflop, out = _gflop(fn)
        rows.append((name, gflop))
        return out

    count("targets on s' (target encoder, actor, target critics, selection over m)", lambda: agent.targets(b))
    state = count("online encoder forward on s",
                  lambda: encode_fast(m.encoder, b["agents"], b["hidden"], b.get("mask")))
    q1, q2 = count("twin critics forward", lambda: twin_q_fast(m.critic, state, b["action"]))
    count("critic loss backward (critics and encoder)", lambda: (q1.mean() + q2.mean()).backward())
    features = state.detach()
    action, log_prob = count("actor forward and sample", lambda: m.actor.sample(features))
    m.critic.requires_grad_(False)
    try:
        q = count("min twin Q of the sampled action (critics frozen)", lambda: min_twin_q(m.critic, features, action))
    finally:
        m.critic.requires_grad_(True)
    selection = count("selection forward", lambda: q_fast(m.selection, features, b["action"]))
    count("actor and selection loss backward", lambda: (q.mean() + log_prob.mean() + selection.mean()).backward())
    for network in (m.encoder, m.critic, m.actor, m.selection):
        network.zero_grad(set_to_none=True)
    rows.append(("whole update (counted alone)", _gflop(lambda: agent.update(batch))[0]))
    return rows


def print_flops(n: int, agent: SacAgent, batch: dict) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from sac_reference import ReferenceSacAgent

    reference = ReferenceSacAgent(agent.model.config, 3e-4, 0.05, 0.99, 0.005, "cpu")
    reference_gflop = _gflop(lambda: reference.update(batch))[0]
    rows = flops_by_phase(agent, batch)
    whole = rows[-1][1]
    print(f"  GFLOP per update by phase, {n} humans (reference update {reference_gflop:.3f}; "
          f"fast/reference = 1/{reference_gflop / whole:.2f}; a x2 at equal efficiency needs <= "
          f"{reference_gflop / 2:.3f}):")
    for name, gflop in rows:
        print(f"  {name:<72}{gflop:8.3f}{100 * gflop / whole:7.1f}%")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, nargs="+", default=[5, 10])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--updates", type=int, default=30, help="updates under the profiler")
    parser.add_argument("--top", type=int, default=12)
    parser.add_argument("--flops", action="store_true", help="also the FLOPs of each phase of the update")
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
        if args.flops:
            print_flops(n, agent, sample())


if __name__ == "__main__":
    main()
