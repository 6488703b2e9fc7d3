"""The protocol step's compiled kernels give the numpy code's doubles.

``holonomic_kernels.motion`` against ``holonomic.numpy_motion`` and
``overlap_kernel.count_overlaps`` against the numpy count, on random
crowds that include the corner cases (the robot standing still, humans at
rest, near-zero segments); then whole episodes with ``MJCROWD_JIT=0`` and
``1``: the same reports and states (the episode fingerprints check the
trajectories of every shipped policy).
"""

import numpy as np
import pytest

from mjcrowd import jit
from mjcrowd.env import CrowdNavEnv
from mjcrowd.env import events
from mjcrowd.policies import make_policy
from mjcrowd.worlds.holonomic import numpy_motion

pytestmark = pytest.mark.skipif(not jit.enabled(), reason="the compiled kernels are off here (mjcrowd.jit.enabled)")


def _random_step(rng: np.random.Generator, n: int):
    scale = rng.choice([1e-6, 1.0, 5.0])
    step = rng.choice([0.0, 1e-12, 0.2])  # the robot standing, nearly standing, moving
    position = rng.normal(size=2)
    velocities = rng.normal(size=(n, 2)) * rng.choice([0.0, 1.0])
    return (position, position + rng.normal(size=2) * step, position + rng.normal(size=(n, 2)) * scale,
            velocities, np.full(n, 0.3), 0.422, 0.25)


def test_motion_gives_numpys_doubles():
    from mjcrowd.worlds.holonomic_kernels import motion

    rng = np.random.default_rng(7)
    for _ in range(3000):
        case = _random_step(rng, int(rng.integers(1, 13)))
        for compiled, expected in zip(motion(*case), numpy_motion(*case)):
            assert compiled.tobytes() == expected.tobytes()


def test_overlap_count_is_numpys():
    from mjcrowd.env.overlap_kernel import count_overlaps

    rng = np.random.default_rng(8)
    for _ in range(2000):
        n = int(rng.integers(2, 13))
        positions = rng.uniform(-1.5, 1.5, size=(n, 2))
        first, second = np.triu_indices(n, k=1)
        reach = np.full(len(first), 0.6)
        assert count_overlaps(positions, first, second, reach) == events._numpy_overlaps(positions, first, second,
                                                                                         reach)


def _episode(monkeypatch, mode: str, seed: int) -> list:
    monkeypatch.setenv(jit.ENV_VAR, mode)
    env = CrowdNavEnv(n_humans=10)
    policy = make_policy("orca")
    obs, info = env.reset(seed=seed)
    played = []
    while True:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
        state = env.world.state
        played.append((reward, info["d_min"], info["human_collisions"], state.robot_velocity.tobytes(),
                       state.human_positions.tobytes()))
        if terminated or truncated:
            return played


def test_episodes_are_the_same_compiled_and_in_numpy(monkeypatch):
    for seed in (1000, 1001, 1002):
        assert _episode(monkeypatch, "1", seed) == _episode(monkeypatch, "0", seed)
    assert jit.is_loaded("holonomic") and jit.is_loaded("overlaps")
