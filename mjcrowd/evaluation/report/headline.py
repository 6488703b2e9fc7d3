"""The headline table: each policy at its deploy rule, success on every world
or rung it was run in, at every crowd size (the README's "Results" table).

Cells come from gap runs (holonomic and MuJoCo), ``mjcrowd eval`` runs (the
rung their env arguments make, e.g. ``--rung real``) and ladder runs (each
rung), in that order: a cell already filled is not filled again.
"""

from __future__ import annotations

from mjcrowd.evaluation.report.labels import ladder_label, policy_rank
from mjcrowd.evaluation.report.tables import Table
from mjcrowd.evaluation.statistics import format_rate
from mjcrowd.rungs import LADDER

# Rung order in the columns: the ladder's, then any other rung by name.
RUNG_ORDER = [rung.name for rung in LADDER]


def _factor_on(env_kwargs: dict, factor: str) -> bool:
    if factor == "delay":
        return bool(env_kwargs.get("actuation_delay") or env_kwargs.get("observation_delay"))
    return env_kwargs.get({"randomised": "randomisation", "perception": "perception"}[factor]) is not None


def rung_name(env_kwargs: dict) -> str:
    """The ladder rung an eval run's env arguments make (the footprint aside,
    which a 0.3 m policy runs without), or world+factors when none does."""
    world = env_kwargs.get("world", "holonomic")
    on = {f for f in ("delay", "randomised", "perception") if _factor_on(env_kwargs, f)}
    footprint = bool(env_kwargs.get("footprint"))
    for rung in LADDER:
        same_footprint = world != "holonomic" or rung.footprint == footprint
        if rung.world == world and set(rung.factors) - {"footprint"} == on and same_footprint:
            return rung.name
    return world + "".join(f"+{factor}" for factor in sorted(on))


def at_deploy_rule(policy_kwargs: dict) -> bool:
    """No decision rule asked for: the policy's deploy default (its manifest's rule)."""
    return policy_kwargs.get("rule") is None and not policy_kwargs.get("deterministic")


def headline_cells(gap_runs: list[dict], eval_runs: list[dict], ladder_runs: list[dict]) -> dict:
    """{(label, humans, rung): (success rate, episodes)} of the runs at their deploy
    rule, rows in the paper's policy order, then by label."""
    cells: dict[tuple, tuple[float, int]] = {}
    rank: dict[str, tuple] = {}

    def put(run: dict, label: str, humans: int, rung: str, summary: dict) -> None:
        if at_deploy_rule(run["policy_kwargs"]):
            rank.setdefault(label, (policy_rank(run["policy"]), label))
            cells.setdefault((label, humans, rung), (summary["success_rate"], summary["episodes"]))

    for run in gap_runs:
        for world in ("holonomic", "mujoco"):
            put(run, run["label"], run["humans"], world, run["summaries"][world])
    for run in eval_runs:
        put(run, run["label"], run["humans"], rung_name(run["env_kwargs"]), run["summary"])
    for run in ladder_runs:
        if run["mode"] == "ladder":
            for row in run["rungs"]:
                put(run, ladder_label(run), run["humans"], row["name"], row["summary"])
    return dict(sorted(cells.items(), key=lambda item: rank[item[0][0]]))


def headline_table(gap_runs: list[dict], eval_runs: list[dict], ladder_runs: list[dict]) -> Table | None:
    """Rows: policies in the runs' order; columns: crowd size × rung. None when no run is at its deploy rule."""
    cells = headline_cells(gap_runs, eval_runs, ladder_runs)
    if not cells:
        return None
    labels = list(dict.fromkeys(label for label, _, _ in cells))
    rank = {name: i for i, name in enumerate(RUNG_ORDER)}
    columns = sorted({(humans, rung) for _, humans, rung in cells},
                     key=lambda c: (c[0], rank.get(c[1], len(rank)), c[1]))
    headers = ["policy", *(f"{humans} humans: {rung}" for humans, rung in columns)]
    rows = [[label, *(format_rate(*cells[(label, *column)]) if (label, *column) in cells else "–"
                      for column in columns)] for label in labels]
    return Table("Each policy at its deploy rule", headers, rows,
                 "Success with its Wilson 95 % interval; – where the policy was not run there. A world a gap run "
                 "played is taken from it, not from a ladder's rung of that name (whose robot radius may differ).")
