"""The headline table: each policy's success on ``holonomic``, ``mujoco`` and
``real`` at each crowd size, from the runs below a directory.

``holonomic`` and ``mujoco`` come from the gap runs (``*/gap.json``), ``real``
from the eval runs (``*/spec.json`` + ``*/summary.json``) whose env is the
``real`` rung's, as ``mjcrowd eval --rung real`` sets it up for the policy
(with or without the footprint). A policy's rows are matched by its label,
so a gap run and a ``real`` run of the same request share a row.
"""

from __future__ import annotations

import json
from dataclasses import asdict, is_dataclass
from pathlib import Path

from mjcrowd.evaluation.records import SPEC_FILE, SUMMARY_FILE
from mjcrowd.evaluation.report.labels import policy_label, policy_rank
from mjcrowd.evaluation.report.sources import Skipped, _read_json
from mjcrowd.evaluation.report.tables import markdown
from mjcrowd.evaluation.statistics import format_rate
from mjcrowd.rungs import for_policy, get_rung

COLUMNS = ("holonomic", "mujoco", "real")
RUNG_RUNS = ("real",)  # the columns that come from eval runs on a rung


def _as_json(value):
    return json.loads(json.dumps(value))


def rung_of(env_kwargs: dict) -> str | None:
    """The rung of ``RUNG_RUNS`` whose world and factors an eval run's env has (None: none)."""
    for name in RUNG_RUNS:
        for footprint in (True, False):
            rung = for_policy(get_rung(name), footprint).env_kwargs()
            wanted = {k: asdict(v) if is_dataclass(v) else v for k, v in rung.items()}
            if all(_as_json(wanted[k]) == env_kwargs.get(k) for k in wanted):
                return name
    return None


def _summary_problem(content) -> str | None:
    if not isinstance(content, dict):
        return "the top level is not an object"
    missing = [k for k in ("success_rate", "episodes") if k not in content]
    return f"{', '.join(missing)} missing" if missing else None


def _spec_problem(content) -> str | None:
    if not isinstance(content, dict):
        return "the top level is not an object"
    missing = [k for k in ("policy", "policy_kwargs", "env_kwargs") if k not in content]
    return f"{', '.join(missing)} missing" if missing else None


def load_rung_runs(directory: str | Path, skipped: list[Skipped] | None = None) -> list[dict]:
    """Every finished eval run one level below ``directory`` on a headline rung."""
    runs = []
    for summary_path in sorted(Path(directory).glob(f"*/{SUMMARY_FILE}")):
        spec_path = summary_path.parent / SPEC_FILE
        if not spec_path.exists():
            continue
        spec = _read_json(spec_path, _spec_problem, skipped)
        summary = _read_json(summary_path, _summary_problem, skipped)
        if spec is None or summary is None:
            continue
        rung = rung_of(spec["env_kwargs"])
        if rung is not None:
            runs.append({"policy": spec["policy"], "label": policy_label(spec["policy"], spec["policy_kwargs"]),
                         "humans": spec["env_kwargs"].get("n_humans", 5), "rung": rung, "summary": summary})
    return runs


def headline_table(gap_runs: list[dict], rung_runs: list[dict]) -> str:
    """Success [Wilson 95 %] per policy and column, 5 and 10 humans side by side ("–": not run)."""
    cells: dict[tuple[str, int, str], str] = {}
    ranks: dict[str, int] = {}
    for run in gap_runs:
        ranks[run["label"]] = policy_rank(run["policy"])
        for world in ("holonomic", "mujoco"):
            s = run["summaries"][world]
            cells[run["label"], run["humans"], world] = format_rate(s["success_rate"], s["episodes"])
    for run in rung_runs:
        ranks.setdefault(run["label"], policy_rank(run["policy"]))
        s = run["summary"]
        cells[run["label"], run["humans"], run["rung"]] = format_rate(s["success_rate"], s["episodes"])
    if not cells:
        return ""
    sizes = sorted({humans for _, humans, _ in cells})
    headers = ["policy", *(f"{humans} humans: {c}" if i == 0 else c for humans in sizes
                           for i, c in enumerate(COLUMNS))]
    labels = sorted(ranks, key=lambda label: (ranks[label], label))
    rows = [[label, *(cells.get((label, humans, c), "–") for humans in sizes for c in COLUMNS)] for label in labels]
    cases = sorted({run["summaries"]["holonomic"]["episodes"] for run in gap_runs}
                   | {run["summary"]["episodes"] for run in rung_runs})
    note = (f"Success [Wilson 95 %] on the same test cases ({', '.join(map(str, cases))} per run): `holonomic` "
            "and `mujoco` from `mjcrowd gap`, `real` from `mjcrowd eval --rung real`; – where not run.")
    return "\n".join([markdown(headers, rows), "", note, ""])
