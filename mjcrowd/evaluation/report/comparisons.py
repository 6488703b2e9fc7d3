"""Policies compared case by case: at each crowd size and in each world, two
gap runs on the same cases, with the paired change in success and McNemar's
exact p (``mjcrowd.evaluation.statistics``).

Without a baseline, the SACGNN family is compared pair by pair (the paper's
question). With one (``mjcrowd report --baseline NAME``), every policy found
is compared with it.
"""

from __future__ import annotations

import itertools

from mjcrowd.evaluation.report.scenarios import scenario_of
from mjcrowd.evaluation.report.labels import FAMILY, WORLD_NAMES
from mjcrowd.evaluation.report.sources import GapEpisodes
from mjcrowd.evaluation.report.tables import markdown, paired_change
from mjcrowd.evaluation.statistics import format_p, format_rate, paired_records

HEADERS = ["humans", "world", "A", "B", "success A [95 %]", "success B [95 %]", "B − A [paired 95 %]",
           "cases only B / only A succeeds", "McNemar p"]


def is_baseline(run: dict, name: str) -> bool:
    """Whether ``name`` is the run's row label or its policy's name (either case)."""
    return name.casefold() in (run["label"].casefold(), run["policy"].casefold())


def check_baseline(runs: list[dict], name: str) -> None:
    if not any(is_baseline(run, name) for run in runs):
        found = ", ".join(dict.fromkeys(f"{run['label']} ({run['policy']})" for run in runs)) or "none"
        raise ValueError(f"no gap run is --baseline {name!r}; give a row label or a policy name: {found}")


def _pairs(members: list[dict], baseline: str | None) -> list[tuple[dict, dict]]:
    """(A, B) pairs at one crowd size: the family's pairs, or the baseline (A) with every other run."""
    if baseline is None:
        return list(itertools.combinations([r for r in members if r["policy"] in FAMILY], 2))
    pairs = []
    for a in (r for r in members if is_baseline(r, baseline)):
        for b in members:
            # Two runs that both match the baseline are compared once, in row order.
            if b is not a and not (is_baseline(b, baseline) and members.index(b) < members.index(a)):
                pairs.append((a, b))
    return pairs


def comparison_rows(runs: list[dict], baseline: str | None = None,
                    episodes: GapEpisodes | None = None) -> list[list[str]]:
    """The comparison rows of ``runs`` (``load_gap_runs``), on the cases both
    runs of a pair played; none when no pair has the same cases.
    ``episodes`` reads the runs' episodes (and collects what it skips)."""
    if baseline is not None:
        check_baseline(runs, baseline)
    episodes = episodes or GapEpisodes()
    rows = []
    # Pairs only within one crowd size and one scenario family: other
    # families draw other cases from the same seeds.
    for humans, scenario in sorted({(r["humans"], scenario_of(r)) for r in runs}):
        members = [r for r in runs if r["humans"] == humans and scenario_of(r) == scenario]
        pairs = _pairs(members, baseline)
        for world, world_name in WORLD_NAMES.items():
            for a, b in pairs:
                first, second = episodes(a, world), episodes(b, world)
                if not first or not second or set(first) != set(second):
                    continue  # not the same cases: no pairing
                paired = paired_records(first.values(), second.values())
                rows.append([str(humans), world_name, a["label"], b["label"], format_rate(paired.rate_a, paired.n),
                             format_rate(paired.rate_b, paired.n), paired_change(paired),
                             f"{paired.gained} / {paired.lost}", format_p(paired.p_mcnemar)])
    return rows


def policy_comparisons(runs: list[dict], baseline: str | None = None, episodes: GapEpisodes | None = None) -> str:
    """The comparison table as markdown; empty when no pair has the same cases."""
    rows = comparison_rows(runs, baseline, episodes)
    return markdown(HEADERS, rows) if rows else ""
