"""Decision latency of trained-size policies on one core.

    python benchmarks/policy_latency.py

Times ``Policy.act`` on single observations (what a robot runs every 0.25 s):
SH-SACGNN with m = 4 samples and selection, and its mean action (target:
<= 3 ms per decision); SARL and RGL, whose decision plans over the 81 actions
in one batched forward (RGL also at d = 2, w = 2), in the default portable
(float64) and the fast (float32) numerics (target: <= 5 ms at 10 humans).
Untrained weights have the same cost as trained ones.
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
from mjcrowd.policies.value_networks import VALUE_FORMAT, ValueModel, ValueNetworkConfig
from mjcrowd.policies.value_policy import ValuePolicy


def _time(policy, observations, rng, label: str, n: int) -> None:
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
    print(f"{n:>2} humans, {label:<24}: median {np.median(times):.2f} ms, p95 {np.percentile(times, 95):.2f} ms "
          f"(1 thread, {len(times)} decisions)")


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
            for deterministic, label in ((False, "sh-sacgnn m=4 + selection"), (True, "sh-sacgnn mean action")):
                _time(SacgnnPolicy(path, deterministic=deterministic), observations, rng, label, n)
            for variant in ("sarl", "rgl"):
                value_config = ValueNetworkConfig(variant=variant, n_humans=n)
                value_path = Path(tmp) / f"{variant}_h{n}.pt"
                save_checkpoint(value_path, {"network": value_config.to_dict(),
                                             "model": ValueModel(value_config).state_dict()}, format=VALUE_FORMAT)
                lookaheads = [(None, None)] + ([(2, 2)] if variant == "rgl" else [])
                for depth, width in lookaheads:
                    for numerics in ("portable", "fast"):
                        policy = ValuePolicy(value_path, depth=depth, width=width, numerics=numerics)
                        plan = f" d={depth} w={width}" if depth else ""
                        _time(policy, observations, rng, f"{variant}{plan} {numerics}", n)


if __name__ == "__main__":
    main()
