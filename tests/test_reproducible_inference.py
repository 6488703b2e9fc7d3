"""The portable numerics of SacgnnPolicy: float64 network, action on a 1e-4 m grid."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys

import numpy as np
import pytest
import torch

from mjcrowd.env import CrowdNavEnv
from mjcrowd.policies.numerics import PRESETS, Numerics, resolve, snap_to_grid
from mjcrowd.policies.sacgnn import SacgnnPolicy
from mjcrowd.policies.shipped import shipped_checkpoint

GRID = PRESETS["portable"].action_grid


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _observations(n: int = 12, seed: int = 1000) -> list[dict]:
    env = CrowdNavEnv(n_humans=5)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(0)
    observations = []
    for _ in range(n):
        observations.append(obs)
        obs, _, terminated, truncated, _ = env.step(rng.uniform(-0.2, 0.2, 2))
        if terminated or truncated:
            obs, _ = env.reset()
    return observations


def _actions(policy: SacgnnPolicy, observations) -> np.ndarray:
    out = []
    for i, obs in enumerate(observations):
        policy.reset(np.random.default_rng(i))
        out.append(policy.act(obs))
    return np.array(out)


def test_snap_to_grid_lies_on_the_grid_within_half_a_step():
    raw = np.random.default_rng(1).uniform(-0.25, 0.25, (1000, 2))
    snapped = snap_to_grid(raw, GRID)
    steps = snapped / GRID
    assert np.allclose(steps, np.round(steps), rtol=0, atol=1e-6)
    assert np.abs(snapped - raw).max() <= GRID / 2 + 1e-12
    assert np.array_equal(snap_to_grid(raw, None), raw)


def test_presets_and_bad_names():
    assert resolve("portable") == Numerics(torch.float64, 1e-4)
    assert resolve("fast") == Numerics(torch.float32, None)
    with pytest.raises(ValueError, match="unknown numerics"):
        resolve("exact")
    with pytest.raises(ValueError, match="action_grid"):
        Numerics(torch.float64, 0.0)


@pytest.mark.parametrize("variant", ["sh-sacgnn", "h-sacgnn"])
def test_portable_is_the_default_and_rounds_the_fast_action(variant):
    path = shipped_checkpoint(variant, 5)
    deterministic = variant != "sh-sacgnn"
    portable = SacgnnPolicy(path, deterministic=deterministic)
    fast = SacgnnPolicy(path, deterministic=deterministic, numerics="fast")
    assert portable.numerics == PRESETS["portable"]
    # The loaded model stays float32; only the policy's inference copy is float64.
    assert next(portable.model.parameters()).dtype == torch.float32
    assert next(portable._net.parameters()).dtype == torch.float64
    observations = _observations()
    a_portable, a_fast = _actions(portable, observations), _actions(fast, observations)
    assert np.allclose(a_portable / GRID, np.round(a_portable / GRID), rtol=0, atol=1e-6)
    # Same noise, same selection: the portable action is the fast one rounded
    # (float32 vs float64 differ by ~1e-7 m, far below the grid).
    assert np.abs(a_portable - a_fast).max() <= GRID / 2 + 1e-6
    assert not np.array_equal(a_portable, a_fast)  # the fast path is not snapped
    assert np.array_equal(portable.last_decision["action"], a_portable[-1])


_CAPPED_RUN = """
import pickle, sys
import numpy as np
import torch
torch.set_num_threads(1)
from mjcrowd.policies.sacgnn import SacgnnPolicy
from mjcrowd.policies.shipped import shipped_checkpoint
observations = pickle.loads(sys.stdin.buffer.read())
out = {}
for numerics in ("fast", "portable"):
    policy = SacgnnPolicy(shipped_checkpoint("sh-sacgnn", 5), numerics=numerics)
    acts = []
    for i, obs in enumerate(observations):
        policy.reset(np.random.default_rng(i))
        acts.append(policy.act(obs))
    out[numerics] = np.array(acts)
sys.stdout.buffer.write(pickle.dumps(out))
"""


def test_portable_actions_do_not_depend_on_the_kernels():
    """AVX2-capped kernels in a subprocess: the portable actions are identical.
    (On a CPU without AVX-512 the capped run is the native one and this is
    trivially true; the benchmark shows the fast path differing.)"""
    observations = _observations(20)
    env = {**os.environ, "MKL_CBWR": "AVX2", "ONEDNN_MAX_CPU_ISA": "AVX2", "ATEN_CPU_CAPABILITY": "avx2"}
    run = subprocess.run([sys.executable, "-c", _CAPPED_RUN], input=pickle.dumps(observations),
                         capture_output=True, env=env, timeout=60, check=True)
    capped = pickle.loads(run.stdout)
    native = _actions(SacgnnPolicy(shipped_checkpoint("sh-sacgnn", 5)), observations)
    assert np.array_equal(capped["portable"], native)
    # The fast path is close, not necessarily identical (~1e-7 m apart).
    assert np.abs(capped["fast"] - native).max() <= GRID / 2 + 1e-6
