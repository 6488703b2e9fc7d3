"""The headline table: each policy at its deploy rule, success on every world
or rung it was run in, at every crowd size (the README's "Results" table).

Cells come from gap runs (holonomic and MuJoCo), ``mjcrowd eval`` runs (the
rung their env arguments make, e.g. ``--rung real``) and ladder runs (each
rung), in that order: a cell already filled is not filled again.
"""

from __future__ import annotations

import json
from dataclasses import asdict, is_dataclass

from mjcrowd.evaluation.report.labels import ladder_label, policy_rank
from mjcrowd.evaluation.report.tables import Table
from mjcrowd.evaluation.statistics import format_rate
from mjcrowd.rungs import LADDER, for_policy

# Rung order in the columns: the ladder's, then any other rung by name.
RUNG_ORDER = [rung.name for rung in LADDER]


def _factor_on(env_kwargs: dict, factor: str) -> bool:
    if factor == "delay":
        return bool(env_kwargs.get("actuation_delay") or env_kwargs.get("observation_delay"))
    return env_kwargs.get({"randomised": "randomisation", "perception": "perception"}[factor]) is not None


def _same_values(rung, env_kwargs: dict) -> bool:
    """The run's delays, randomisation and perception are the rung's own, value
    for value (either footprint: a 0.3 m policy runs a rung without it)."""
    from mjcrowd.robots import DEFAULT_ROBOT, robot_spec

    rung = rung.for_robot(robot_spec(env_kwargs.get("robot_model") or DEFAULT_ROBOT))  # its own payload range
    for footprint in (True, False):
        wanted = json.loads(json.dumps({k: asdict(v) if is_dataclass(v) else v
                                        for k, v in for_policy(rung, footprint).env_kwargs().items()}))
        if all(wanted[k] == env_kwargs.get(k) for k in wanted if k != "footprint"):
            return True
    return False


def rung_name(env_kwargs: dict) -> str:
    """The ladder rung an eval run's env arguments make (the footprint aside,
    which a 0.3 m policy runs without), or world+factors when none does; a run
    whose factors are the rung's but with other values (another delay) is
    marked ``(custom)``, so it is never shown as the rung."""
    world = env_kwargs.get("world", "holonomic")
    on = {f for f in ("delay", "randomised", "perception") if _factor_on(env_kwargs, f)}
    footprint = bool(env_kwargs.get("footprint"))
    for rung in LADDER:
        same_footprint = world != "holonomic" or rung.footprint == footprint
        if rung.world == world and set(rung.factors) - {"footprint"} == on and same_footprint:
            return rung.name if _same_values(rung, env_kwargs) else f"{rung.name} (custom)"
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
    # The run with the most cases first: make eval's 100-case real runs give
    # way to make eval-all's 500-case ones in the same folder.
    for run in sorted(eval_runs, key=lambda run: -run["summary"]["episodes"]):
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
