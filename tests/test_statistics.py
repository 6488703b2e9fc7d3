import math

import numpy as np
import pytest

from mjcrowd.evaluation.statistics import (
    format_p,
    format_rate,
    format_screen_line,
    mcnemar_exact,
    paired_comparison,
    paired_from_counts,
    paired_records,
    rate_interval,
    wilson_interval,
)


def test_wilson_interval_against_textbook_values():
    # 81 successes of 263 trials (Wilson 1927 / Newcombe 1998's worked example): [0.2553, 0.3662].
    low, high = wilson_interval(81, 263)
    assert (round(low, 4), round(high, 4)) == (0.2553, 0.3662)
    # Newcombe (1998), Table I: 15 of 148 -> [0.0624, 0.1605]; 0 of 20 -> [0, 0.1611]; 1 of 29 -> [0.0061, 0.1718].
    assert [round(v, 4) for v in wilson_interval(15, 148)] == [0.0624, 0.1605]
    assert [round(v, 4) for v in wilson_interval(0, 20)] == [0.0, 0.1611]
    assert [round(v, 4) for v in wilson_interval(1, 29)] == [0.0061, 0.1718]
    # The ends are exact, and the interval stays inside [0, 1] where p ± 1.96 SE does not.
    assert wilson_interval(10, 10)[1] == 1.0 and wilson_interval(0, 10)[0] == 0.0
    low, high = wilson_interval(499, 500)
    assert 0.998 + 1.96 * math.sqrt(0.998 * 0.002 / 500) > 1 > high > 0.998 > low
    # A wider confidence gives a wider interval; the rate form rounds to whole cases.
    assert wilson_interval(81, 263, 0.99)[0] < 0.2553 and rate_interval(81 / 263, 263) == wilson_interval(81, 263)
    assert all(math.isnan(v) for v in wilson_interval(0, 0))
    for bad in ((5, 4), (-1, 4)):
        with pytest.raises(ValueError):
            wilson_interval(*bad)


def test_mcnemar_exact_on_hand_made_tables():
    # Discordant 1 vs 9: two-sided exact binomial, 2 * P(X <= 1 | 10, 1/2) = 2 * 11 / 1024.
    assert mcnemar_exact(1, 9) == pytest.approx(22 / 1024, abs=1e-15)
    assert mcnemar_exact(9, 1) == mcnemar_exact(1, 9)
    # 0 vs 6: 2 / 64; balanced tables give p = 1, as does no discordant case.
    assert mcnemar_exact(0, 6) == pytest.approx(2 / 64)
    assert mcnemar_exact(5, 5) == pytest.approx(1.0) and mcnemar_exact(0, 0) == 1.0
    # The concordant cases do not enter: only lost and gained do.
    a = [True] * 40 + [True] * 1 + [False] * 9 + [False] * 50
    b = [True] * 40 + [False] * 1 + [True] * 9 + [False] * 50
    paired = paired_comparison(a, b)
    assert (paired.n, paired.lost, paired.gained) == (100, 1, 9)
    assert paired.p_mcnemar == mcnemar_exact(1, 9)


def test_paired_difference_matches_the_per_case_differences():
    rng = np.random.default_rng(0)
    a = rng.random(200) < 0.7
    b = np.where(rng.random(200) < 0.8, a, ~a)
    paired = paired_comparison(a, b)
    d = b.astype(float) - a.astype(float)
    assert paired.difference == pytest.approx(d.mean())
    assert paired.se == pytest.approx(d.std(ddof=1) / math.sqrt(len(d)))
    assert paired.low == pytest.approx(d.mean() - 1.959964 * paired.se, abs=1e-6)
    assert (paired.rate_a, paired.rate_b) == (pytest.approx(a.mean()), pytest.approx(b.mean()))
    # From the 2x2 table's margins, the same comparison.
    assert paired_from_counts(200, int(a.sum()), paired.lost, paired.gained) == paired
    # Paired on the same cases, the interval is far narrower than the two rates' own intervals suggest.
    assert paired.high - paired.low < (wilson_interval(int(a.sum()), 200)[1] - wilson_interval(int(a.sum()), 200)[0])
    with pytest.raises(ValueError):
        paired_comparison([True], [True, False])
    with pytest.raises(ValueError):
        paired_from_counts(10, 3, 4, 0)  # more lost than successes


def test_paired_records_pair_by_seed_and_format():
    class R:
        def __init__(self, seed, outcome):
            self.seed, self.outcome = seed, outcome

    a = [R(1, "success"), R(2, "collision"), R(3, "success")]
    b = [R(3, "timeout"), R(2, "success"), R(1, "success"), R(9, "success")]  # seed 9: not in a
    paired = paired_records(a, b)
    assert (paired.n, paired.lost, paired.gained, paired.difference) == (3, 1, 1, 0.0)
    assert format_rate(0.5, 10) == "0.500 [0.237, 0.763]" and format_rate(0.5, 0) == "-"
    assert format_p(0.0001) == "< 0.001" and format_p(0.0312) == "0.031"
    empty = paired_records([], [])
    assert empty.n == 0 and math.isnan(empty.difference)


def test_bootstrap_mean_interval_is_seeded_and_stays_in_range():
    import numpy as np

    from mjcrowd.evaluation.statistics import bootstrap_mean_interval

    assert bootstrap_mean_interval([0.7] * 20) == pytest.approx((0.7, 0.7))
    assert bootstrap_mean_interval([2.0]) == (2.0, 2.0)
    assert all(math.isnan(x) for x in bootstrap_mean_interval([]))
    values = [1.0] * 95 + [0.0] * 5  # a fraction piled up at 1: a t interval would reach past 1
    low, high = bootstrap_mean_interval(values)
    assert 0.0 <= low < 0.95 < high <= 1.0
    assert bootstrap_mean_interval(values) == (low, high)  # the same stream every time
    assert bootstrap_mean_interval(values, rng=np.random.default_rng(1)) != (low, high)
    # Against the normal approximation on a large sample: p ± 1.96·sqrt(p(1-p)/n).
    big = [1.0] * 700 + [0.0] * 300
    half = 1.96 * math.sqrt(0.7 * 0.3 / 1000)
    low, high = bootstrap_mean_interval(big, resamples=20000)
    assert abs(low - (0.7 - half)) < 0.005 and abs(high - (0.7 + half)) < 0.005


def test_a_screening_line_gives_the_rate_the_rates_and_the_paired_change():
    summary = {"success_rate": 0.9, "episodes": 200, "collision_rate": 0.075, "timeout_rate": 0.025}
    plain = format_screen_line("default", summary)
    assert plain == f"default    success {format_rate(0.9, 200)} collision 0.075 timeout 0.025"
    paired = paired_comparison([True] * 180 + [False] * 20, [True] * 176 + [False] * 4 + [True] * 8 + [False] * 12)
    line = format_screen_line("tip-60", summary, paired, width=6)
    assert line.startswith("tip-60 success 0.900")
    assert line.endswith(f"paired {paired.difference:+.3f} [{paired.low:+.3f}, {paired.high:+.3f}], "
                         f"lost 4 / gained 8, McNemar p {format_p(paired.p_mcnemar)}")
