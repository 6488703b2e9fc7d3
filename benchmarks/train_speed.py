"""Training speed: collection steps/s, gradient updates/s, projected schedule.

    python benchmarks/train_speed.py [--humans 5] [--updates-per-step 0.125]

Projection of the paper's schedule (2k imitation episodes, 15k RL episodes)
= demo collection + imitation epochs + RL collection + RL updates, with the
mean episode length given by --episode-steps (default 45 steps, which is what
successful 5-human episodes take: 11 s / 0.25 s). Runs on CUDA too when one is
present (the update figures then come from the GPU).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

# training/ lives beside the package, not inside it: import it from the repository root.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mjcrowd.policies.networks import NetworkConfig
from training.collector import VecCollector
from training.imitation import collect_demonstrations
from training.replay import ReplayBuffer
from training.sac import SacAgent


def _time(fn, seconds: float) -> float:
    """Calls per second of fn over about ``seconds``."""
    fn()
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        fn()
        n += 1
    return n / (time.perf_counter() - start)


def measure(n_humans: int, device: str, seconds: float, n_envs: int) -> dict:
    config = NetworkConfig(n_humans=n_humans)
    agent = SacAgent(config, 3e-4, 0.05, 0.99, 0.005, device)
    rng = np.random.default_rng(0)
    replay = ReplayBuffer(20_000, (n_humans + 1, 3, 7))

    # Collection: n_envs envs, one batched SH-SACGNN decision (m = 4 + selection) a tick.
    collector = VecCollector({"n_humans": n_humans}, n_envs, 3)
    collector.start(10**9, rng)
    generator = torch.Generator().manual_seed(0)

    def act(observations, agents, hidden):
        out = agent.model.decide(torch.from_numpy(agents).to(device), torch.from_numpy(hidden).to(device),
                                 generator=None if device != "cpu" else generator)
        return out["action"].cpu().numpy()

    def tick():
        transitions, _ = collector.tick(act)
        replay.add(**transitions)

    ticks = _time(tick, seconds)
    batch = lambda: replay.sample(256, rng)  # noqa: E731
    updates = _time(lambda: agent.update(batch()), seconds)
    imitation_optim = torch.optim.Adam(agent.model.parameters(), lr=1e-3)
    returns = torch.zeros(256, device=device)
    il_updates = _time(lambda: agent.imitation_update(batch(), returns, imitation_optim), seconds)
    t0 = time.perf_counter()
    collect_demonstrations({"n_humans": n_humans}, 40, 0.15, 3, 0.99, rng, progress=False)
    demo_episodes = 40 / (time.perf_counter() - t0)
    return {"collect_steps": ticks * n_envs, "updates": updates, "il_updates": il_updates,
            "demo_episodes": demo_episodes}


def project(m: dict, episode_steps: float, updates_per_step: float, il_epochs: int) -> dict:
    il_steps = 2000 * episode_steps
    rl_steps = 15000 * episode_steps
    parts = {
        "demonstrations": 2000 / m["demo_episodes"],
        "imitation epochs": il_epochs * il_steps / 256 / m["il_updates"],
        "RL collection": rl_steps / m["collect_steps"],
        "RL updates": rl_steps * updates_per_step / m["updates"],
    }
    parts["total"] = sum(parts.values())
    return parts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, nargs="+", default=[5, 10])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--n-envs", type=int, default=16)
    parser.add_argument("--episode-steps", type=float, default=45.0)
    parser.add_argument("--updates-per-step", type=float, nargs="+", default=[1.0, 0.25, 0.125])
    parser.add_argument("--il-epochs", type=int, default=20)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    for device in devices:
        for n in args.humans:
            m = measure(n, device, args.seconds, args.n_envs)
            print(f"[{device}, {args.threads} threads, {n} humans] collection {m['collect_steps']:.0f} env steps/s "
                  f"({args.n_envs} envs, batched SH-SACGNN decisions); SAC updates {m['updates']:.1f}/s "
                  f"(batch 256); imitation updates {m['il_updates']:.1f}/s; demos {m['demo_episodes']:.0f} episodes/s")
            for utd in args.updates_per_step:
                p = project(m, args.episode_steps, utd, args.il_epochs)
                detail = ", ".join(f"{k} {v / 60:.1f} min" for k, v in p.items() if k != "total")
                print(f"    paper schedule at {utd:g} updates/step: {p['total'] / 3600:.2f} h ({detail})")


if __name__ == "__main__":
    main()
