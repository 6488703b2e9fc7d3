"""Episodes as training counts them: their results, their returns and the cases they play."""

from __future__ import annotations

import dataclasses

import numpy as np

from mjcrowd.config import MAX_CASE_SEED, SPLIT_SEED_START
from mjcrowd.evaluation.evaluate import case_seeds
from mjcrowd.evaluation.metrics import OUTCOMES


@dataclasses.dataclass
class EpisodeResult:
    seed: int
    outcome: str
    nav_time: float
    episode_return: float
    steps: int


def outcome_rates(results: list[EpisodeResult]) -> dict[str, float]:
    """The fraction of episodes that ended in each outcome."""
    if not results:
        raise ValueError("no episodes to rate")
    return {o: sum(r.outcome == o for r in results) / len(results) for o in OUTCOMES}


def discounted_returns(rewards, discount: float) -> np.ndarray:
    """G_t = Σ_k discount^k r_{t+k} of one episode's rewards: the imitation stages' target."""
    returns = np.empty(len(rewards), np.float32)
    g = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        g = float(rewards[t]) + discount * g
        returns[t] = g
    return returns


def training_case_seed(rng: np.random.Generator) -> int:
    """A training case: drawn from ``rng`` in the training range, so it is never a validation or test case."""
    return int(rng.integers(SPLIT_SEED_START["train"], MAX_CASE_SEED))


def validation_seeds(cases: int) -> list[int]:
    """The first ``cases`` cases of the validation split, as ``mjcrowd eval --split val`` plays them."""
    return case_seeds("val", cases)
