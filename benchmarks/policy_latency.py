"""Decision latency of a trained-size SH-SACGNN policy on one core.

    python benchmarks/policy_latency.py

Times ``Policy.act`` on single observations (what a robot runs every 0.25 s):
m = 4 samples with selection, and the mean action. Untrained weights have
the same cost as trained ones. Target: <= 3 ms per decision.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from mjcrowd.env import CrowdNavEnv
from mjcrowd.policies.checkpoint import network_config_to_dict, save_checkpoint
from mjcrowd.policies.networks import NetworkConfig, SacgnnModel
from mjcrowd.policies.sacgnn import SacgnnPolicy


def main() -> None:
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        for n in (5, 10):
            config = NetworkConfig(n_humans=n)
            path = Path(tmp) / f"h{n}.pt"
            save_checkpoint(path, {"network": network_config_to_dict(config), "model": SacgnnModel(config).state_dict()})
            env = CrowdNavEnv(n_humans=n)
            observations = []
            obs, _ = env.reset(seed=1000)
            rng = np.random.default_rng(0)
            for _ in range(20):
                observations.append(obs)
                obs, _, terminated, truncated, _ = env.step(rng.uniform(-0.1, 0.1, 2))
                if terminated or truncated:
                    obs, _ = env.reset()
            for deterministic, label in ((False, "m=4 + selection"), (True, "mean action")):
                policy = SacgnnPolicy(path, deterministic=deterministic)
                policy.reset(rng)
                for o in observations:
                    policy.act(o)
                times = []
                for _ in range(20):
                    for o in observations:
                        t0 = time.perf_counter()
                        policy.act(o)
                        times.append(time.perf_counter() - t0)
                times = np.array(times) * 1e3
                print(f"{n:>2} humans, {label:<16}: median {np.median(times):.2f} ms, p95 {np.percentile(times, 95):.2f} ms "
                      f"(1 thread, {len(times)} decisions)")


if __name__ == "__main__":
    main()
