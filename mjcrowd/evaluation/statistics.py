"""Intervals for the rates in every table, and paired comparisons on the same cases.

A rate over n cases gets a Wilson score interval (it stays inside [0, 1] and
keeps its coverage at rates near 0 or 1, where the normal approximation's
``p ± 1.96·SE`` does not: 0.998 on 500 cases is [0.989, 1.000], not
[0.994, 1.002]).

Two runs on the same cases (two worlds, two rungs, two policies) are paired
data: each case gives a pair of outcomes, and only the cases whose outcome
differs carry information about the difference. ``paired_comparison`` gives
the mean per-case difference with its standard error and a normal 95 %
interval (what ``mjcrowd ladder`` has always printed), and McNemar's exact
test on the discordant cases (a two-sided binomial test of the cases ``b``
won against those ``a`` won, at one half).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence

from scipy import stats

CONFIDENCE = 0.95


def _z(confidence: float) -> float:
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    return float(stats.norm.ppf(0.5 + confidence / 2))


def wilson_interval(successes: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of the rate ``successes / n``; (nan, nan) for n = 0."""
    if n < 0 or not 0 <= successes <= max(n, 0):
        raise ValueError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return math.nan, math.nan
    z = _z(confidence)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    # At the ends the bound is exactly 0 or 1 (the formula gives it up to rounding).
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


def rate_interval(rate: float, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson interval of a rate given as a fraction of ``n`` cases (a summary's ``success_rate``)."""
    return wilson_interval(round(rate * n), n, confidence)


def mcnemar_exact(lost: int, gained: int) -> float:
    """Two-sided exact McNemar p-value from the discordant cases: ``lost`` where
    only the first run succeeded, ``gained`` where only the second did."""
    if lost < 0 or gained < 0:
        raise ValueError(f"discordant counts must be >= 0, got {lost} and {gained}")
    if lost + gained == 0:
        return 1.0
    return float(stats.binomtest(gained, lost + gained, 0.5).pvalue)


@dataclasses.dataclass(frozen=True)
class PairedComparison:
    """Run ``b`` against run ``a`` on the same ``n`` cases (one outcome, e.g. success)."""

    n: int
    rate_a: float
    rate_b: float
    lost: int  # cases where a succeeded and b did not
    gained: int  # cases where b succeeded and a did not
    difference: float  # rate_b - rate_a, the mean per-case difference
    se: float  # its standard error (the per-case differences' sample sd / sqrt(n))
    low: float  # normal interval of the difference at ``confidence``
    high: float
    p_mcnemar: float  # exact McNemar p-value
    confidence: float = CONFIDENCE

    def to_json(self) -> dict:
        return dataclasses.asdict(self)


def paired_from_counts(n: int, successes_a: int, lost: int, gained: int,
                       confidence: float = CONFIDENCE) -> PairedComparison:
    """The paired comparison from a 2x2 table's margins: ``successes_a`` of the
    ``n`` cases in run a, ``lost`` and ``gained`` the discordant cases."""
    if n < 0 or min(successes_a, lost, gained) < 0 or lost > successes_a or gained > n - successes_a:
        raise ValueError(f"inconsistent paired counts: n {n}, a {successes_a}, lost {lost}, gained {gained}")
    if n == 0:
        nan = math.nan
        return PairedComparison(0, nan, nan, 0, 0, nan, nan, nan, nan, 1.0, confidence)
    mean = (gained - lost) / n
    # The per-case differences are -1 (lost), +1 (gained) or 0: their sample variance (ddof 1).
    variance = ((gained + lost) - n * mean * mean) / (n - 1) if n > 1 else 0.0
    se = math.sqrt(max(variance, 0.0) / n)
    z = _z(confidence)
    successes_b = successes_a - lost + gained
    return PairedComparison(n, successes_a / n, successes_b / n, lost, gained, mean, se, mean - z * se,
                            mean + z * se, mcnemar_exact(lost, gained), confidence)


def paired_comparison(a: Sequence[bool], b: Sequence[bool], confidence: float = CONFIDENCE) -> PairedComparison:
    """Run b against run a: two outcome vectors (True = the outcome, e.g. success) on the same cases, in order."""
    if len(a) != len(b):
        raise ValueError(f"paired outcomes need the same cases, got {len(a)} and {len(b)}")
    a, b = [bool(x) for x in a], [bool(x) for x in b]
    lost = sum(x and not y for x, y in zip(a, b))
    gained = sum(y and not x for x, y in zip(a, b))
    return paired_from_counts(len(a), sum(a), lost, gained, confidence)


def paired_records(a: Iterable, b: Iterable, outcome: str = "success",
                   confidence: float = CONFIDENCE) -> PairedComparison:
    """Two runs' episode records (``.seed``, ``.outcome``), paired by seed on the
    seeds both have: run b's rate of ``outcome`` against run a's."""
    first = {r.seed: r.outcome == outcome for r in a}
    second = {r.seed: r.outcome == outcome for r in b}
    seeds = [s for s in second if s in first]
    return paired_comparison([first[s] for s in seeds], [second[s] for s in seeds], confidence)


def format_interval(low: float, high: float, spec: str = "{:.3f}") -> str:
    """``[low, high]``; ``-`` when undefined."""
    if math.isnan(low) or math.isnan(high):
        return "-"
    return f"[{spec.format(low)}, {spec.format(high)}]"


def format_rate(rate: float, n: int, confidence: float = CONFIDENCE) -> str:
    """A table cell: the rate and its Wilson interval, ``0.994 [0.983, 0.998]``."""
    if n <= 0 or math.isnan(rate):
        return "-"
    return f"{rate:.3f} {format_interval(*rate_interval(rate, n, confidence))}"


def format_p(p: float) -> str:
    """A p-value cell: three decimals, ``< 0.001`` below that."""
    if math.isnan(p):
        return "-"
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def format_screen_line(label: str, summary: dict, paired: PairedComparison | None = None, width: int = 10) -> str:
    """One line of a screening (benchmarks/tracker_options.py, perception_options.py):
    a run's success with its Wilson interval, collision and timeout rates, and
    its paired change against the baseline when ``paired`` is given."""
    line = (f"{label:{width}s} success {format_rate(summary['success_rate'], summary['episodes'])} "
            f"collision {summary['collision_rate']:.3f} timeout {summary['timeout_rate']:.3f}")
    if paired is not None:
        line += (f"  paired {paired.difference:+.3f} [{paired.low:+.3f}, {paired.high:+.3f}], lost {paired.lost} / "
                 f"gained {paired.gained}, McNemar p {format_p(paired.p_mcnemar)}")
    return line


# -- means of per-episode metrics ---------------------------------------------------

BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 20261217  # one fixed stream: the same episodes give the same interval every time


def bootstrap_mean_interval(values: Sequence[float], confidence: float = CONFIDENCE,
                            resamples: int = BOOTSTRAP_RESAMPLES,
                            rng: "np.random.Generator | None" = None) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of per-episode ``values``
    ((nan, nan) for none; a point for one).

    Why the bootstrap and not a t interval: the social metrics are fractions
    piled up at 0 or 1 (compliance, zones), capped (time to collision at
    5 s) or heavy-tailed (jerk), so their means' sampling distribution is
    skewed at the 100-500 episodes of a run, and a symmetric t interval
    can leave [0, 1]. The percentile bootstrap assumes no shape and stays
    within the values' range. The resamples are drawn from ``rng``
    (default: a generator seeded with BOOTSTRAP_SEED), so a report is
    reproducible.
    """
    import numpy as np

    _z(confidence)  # checks it
    data = np.asarray(list(values), dtype=float)
    if data.size == 0:
        return math.nan, math.nan
    if data.size == 1:
        return float(data[0]), float(data[0])
    rng = np.random.default_rng(BOOTSTRAP_SEED) if rng is None else rng
    means = data[rng.integers(0, data.size, size=(resamples, data.size))].mean(axis=1)
    tail = (1 - confidence) / 2
    low, high = np.quantile(means, [tail, 1 - tail])
    return float(low), float(high)
