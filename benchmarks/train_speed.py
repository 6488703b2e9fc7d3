"""Training speed: collection steps/s, gradient updates/s, projected schedule.

    python benchmarks/train_speed.py [--humans 5] [--updates-per-step 0.125]
    python benchmarks/train_speed.py --updates-only   # today's vs the fast SAC update only

SAC updates are timed twice in the same process, interleaved: today's update
(tests/sac_reference.py's ReferenceSacAgent) and the fast one (SacAgent, what
training uses), on the same weights and batches; with the FLOPs of one update
(torch.utils.flop_counter) and the ratio to a measured fp32 GEMM peak (2048²).
Each is timed in wall-clock and in this process's CPU time
(``time.process_time``): on a shared machine the wall clock also counts the
time other jobs held the cores, the CPU time does not, so its ratio is the
one to quote there.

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
from training.sac.collector import VecCollector
from training.sac.imitation import collect_demonstrations
from training.sac.replay import ReplayBuffer
from training.sac.agent import SacAgent

# The reference update lives with the tests it checks the fast one against.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from sac_reference import ReferenceSacAgent  # noqa: E402


def _time(fn, seconds: float) -> float:
    """Calls per second of fn over about ``seconds``."""
    fn()
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        fn()
        n += 1
    return n / (time.perf_counter() - start)


def gemm_peak(device: str, size: int = 2048, seconds: float = 1.0) -> tuple[float, float]:
    """Achieved fp32 GFLOP/s of a size² matmul, the machine's practical peak:
    per wall-clock second and per CPU second of this process (the same on a
    quiet machine; on a shared one the wall-clock figure is what the other
    jobs left)."""
    a = torch.randn(size, size, device=device)
    b = torch.randn(size, size, device=device)
    sync = torch.cuda.synchronize if device == "cuda" else (lambda: None)

    a @ b  # warm-up
    sync()
    n, start, cpu_start = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - start < seconds:
        a @ b
        sync()
        n += 1
    flop = 2 * size**3 * n
    return flop / (time.perf_counter() - start) / 1e9, flop / (time.process_time() - cpu_start) / 1e9


def update_flops(agent: SacAgent, batch: dict) -> float:
    from torch.utils.flop_counter import FlopCounterMode

    with FlopCounterMode(display=False) as counter:
        agent.update(batch)
    return counter.get_total_flops()


def compare_updates(n_humans: int, device: str, seconds: float, sample, rounds: int = 6) -> dict:
    """Today's (reference) and the fast update, same weights, interleaved in rounds."""
    config = NetworkConfig(n_humans=n_humans)
    torch.manual_seed(0)
    agents = {"today": ReferenceSacAgent(config, 3e-4, 0.05, 0.99, 0.005, device),
              "fast": SacAgent(config, 3e-4, 0.05, 0.99, 0.005, device)}
    agents["fast"].model.load_state_dict(agents["today"].model.state_dict())
    agents["fast"].target.load_state_dict(agents["today"].target.state_dict())
    batch = sample()
    out = {name: {"flops": update_flops(agent, batch), "n": 0, "time": 0.0, "cpu": 0.0}
           for name, agent in agents.items()}
    sync = torch.cuda.synchronize if device == "cuda" else (lambda: None)
    for _ in range(rounds):
        for name, agent in agents.items():
            start, cpu_start = time.perf_counter(), time.process_time()
            while time.perf_counter() - start < seconds / (2 * rounds):
                agent.update(sample())
                out[name]["n"] += 1
            sync()
            out[name]["time"] += time.perf_counter() - start
            out[name]["cpu"] += time.process_time() - cpu_start
    for o in out.values():
        o["rate"] = o["n"] / o["time"]
        o["cpu_ms"] = 1e3 * o["cpu"] / o["n"]
        o["gflops"] = o["flops"] * o["rate"] / 1e9
    return out


def measure(n_humans: int, device: str, seconds: float, n_envs: int) -> dict:
    config = NetworkConfig(n_humans=n_humans)
    agent = SacAgent(config, 3e-4, 0.05, 0.99, 0.005, device)
    rng = np.random.default_rng(0)
    replay = ReplayBuffer(20_000, (n_humans + 1, 3, 7))

    # Collection: n_envs envs, one batched SH-SACGNN decision (m = 4 + selection) a tick.
    collector = VecCollector({"n_humans": n_humans}, n_envs, 3)
    collector.start(10**9, rng)
    generator = torch.Generator().manual_seed(0)

    def act(observations, agents, hidden, mask):  # mask: None, this env has no perception
        out = agent.model.decide(torch.from_numpy(agents).to(device), torch.from_numpy(hidden).to(device),
                                 generator=None if device != "cpu" else generator)
        return out["action"].cpu().numpy()

    def tick():
        transitions, _ = collector.tick(act)
        replay.add(**transitions)

    ticks = _time(tick, seconds)
    batch = lambda: replay.sample(256, rng)  # noqa: E731
    compared = compare_updates(n_humans, device, 2 * seconds, batch)
    updates = compared["fast"]["rate"]
    imitation_optim = torch.optim.Adam(agent.model.parameters(), lr=1e-3)
    returns = torch.zeros(256, device=device)
    il_updates = _time(lambda: agent.imitation_update(batch(), returns, imitation_optim), seconds)
    t0 = time.perf_counter()
    collect_demonstrations({"n_humans": n_humans}, 40, 0.15, 3, 0.99, rng, progress=False)
    demo_episodes = 40 / (time.perf_counter() - t0)
    return {"collect_steps": ticks * n_envs, "updates": updates, "il_updates": il_updates,
            "demo_episodes": demo_episodes, "compared": compared}


def print_updates(n: int, device: str, threads: int, compared: dict, peak: tuple[float, float], episode_steps: float,
                  updates_per_step: list[float]) -> None:
    today, fast = compared["today"], compared["fast"]
    peak_wall, peak_cpu = peak
    print(f"[{device}, {threads} threads, {n} humans, batch 256] SAC updates, interleaved in one process "
          f"(GEMM peak at 2048², measured once at the start: {peak_wall:.0f} GFLOP/s wall, {peak_cpu:.0f} per CPU second):")
    for name, o in compared.items():
        cpu_gflops = o["flops"] / o["cpu_ms"] / 1e6
        hours = ", ".join(f"{15000 * episode_steps * utd / o['rate'] / 3600:.1f} h at {utd:g}" for utd in updates_per_step)
        print(f"    {name:>5}: {o['rate']:6.1f} updates/s ({1e3 / o['rate']:5.1f} ms wall, {o['cpu_ms']:5.1f} ms CPU), "
              f"{o['flops'] / 1e9:.2f} GFLOP/update, {o['gflops']:5.1f} GFLOP/s wall = {100 * o['gflops'] / peak_wall:4.1f} % "
              f"of the wall peak ({cpu_gflops:5.1f} per CPU second = {100 * cpu_gflops / peak_cpu:4.1f} % of the CPU peak); "
              f"RL updates of the paper schedule (15k episodes × {episode_steps:g} steps) at updates/step: {hours}")
    print(f"    speed-up ×{fast['rate'] / today['rate']:.2f} wall-clock, ×{today['cpu_ms'] / fast['cpu_ms']:.2f} CPU time")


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
    parser.add_argument("--updates-only", action="store_true",
                        help="only today's vs the fast SAC update (random batches, no collection)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    for device in devices:
        peak = gemm_peak(device)
        for n in args.humans:
            if args.updates_only:
                rng = np.random.default_rng(0)
                replay = ReplayBuffer(4096, (n + 1, 3, 7))
                replay.add(agents=rng.normal(size=(4096, n + 1, 3, 7)), hidden=rng.normal(size=(4096, 3)),
                           action=rng.uniform(-0.25, 0.25, (4096, 2)), reward=rng.normal(size=4096),
                           next_agents=rng.normal(size=(4096, n + 1, 3, 7)), next_hidden=rng.normal(size=(4096, 3)),
                           terminated=(rng.random(4096) < 0.05).astype(np.float32))
                compared = compare_updates(n, device, 2 * args.seconds, lambda: replay.sample(256, rng))
                print_updates(n, device, args.threads, compared, peak, args.episode_steps, args.updates_per_step)
                continue
            m = measure(n, device, args.seconds, args.n_envs)
            print_updates(n, device, args.threads, m["compared"], peak, args.episode_steps, args.updates_per_step)
            print(f"[{device}, {args.threads} threads, {n} humans] collection {m['collect_steps']:.0f} env steps/s "
                  f"({args.n_envs} envs, batched SH-SACGNN decisions); SAC updates {m['updates']:.1f}/s "
                  f"(batch 256); imitation updates {m['il_updates']:.1f}/s; demos {m['demo_episodes']:.0f} episodes/s")
            for utd in args.updates_per_step:
                p = project(m, args.episode_steps, utd, args.il_epochs)
                today = project({**m, "updates": m["compared"]["today"]["rate"]}, args.episode_steps, utd, args.il_epochs)
                detail = ", ".join(f"{k} {v / 60:.1f} min" for k, v in p.items() if k != "total")
                print(f"    paper schedule at {utd:g} updates/step: {p['total'] / 3600:.2f} h with the fast update "
                      f"({detail}); today's update: {today['total'] / 3600:.2f} h")


if __name__ == "__main__":
    main()
