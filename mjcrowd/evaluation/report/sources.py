"""The runs a report is made of: every ``*/gap.json`` and ``*/ladder.json``
one level below a directory, the episodes of each gap run's worlds, and the
``mjcrowd eval`` runs there (``*/summary.json`` with its ``spec.json``).

Nothing is dropped without a word: a file that cannot be read (truncated,
foreign, an older schema) or an episodes line that is not a record becomes a
``Skipped`` entry naming the file and the reason. A caller that passes no
list to collect them gets a ValueError instead.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from mjcrowd.evaluation.records import (
    EPISODES_FILE, GAP_FILE, LADDER_FILE, SPEC_FILE, SUMMARY_FILE, read_episode_file)
from mjcrowd.evaluation.report import schema
from mjcrowd.evaluation.report.labels import ladder_label, policy_label, policy_rank
from mjcrowd.evaluation.report.scenarios import scenario_label


@dataclasses.dataclass(frozen=True)
class Skipped:
    path: Path
    why: str

    def __str__(self) -> str:
        return f"{self.path}: {self.why}"


def _skip(skipped: list[Skipped] | None, path: Path, why: str) -> None:
    if skipped is None:
        raise ValueError(f"cannot read {path}: {why}")
    skipped.append(Skipped(path, why))


def _read_json(path: Path, check, skipped: list[Skipped] | None):
    """The file's content if it parses and ``check`` finds no problem in it, else None (skipped)."""
    try:
        content = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as error:
        _skip(skipped, path, f"unreadable ({error})")
        return None
    except json.JSONDecodeError as error:
        _skip(skipped, path, f"not JSON, truncated or corrupt ({error})")
        return None
    problem = check(content)
    if problem:
        _skip(skipped, path, f"not a {path.name} this report reads: {problem}")
        return None
    return content


def gap_files(directory: str | Path) -> list[Path]:
    return sorted(Path(directory).glob(f"*/{GAP_FILE}"))


def ladder_files(directory: str | Path) -> list[Path]:
    return sorted(Path(directory).glob(f"*/{LADDER_FILE}"))


def load_gap_runs(directory: str | Path, skipped: list[Skipped] | None = None) -> list[dict]:
    """Every readable gap.json below ``directory``, each with its row label,
    crowd size and folder, by crowd size and then the paper's order (none: [])."""
    runs = []
    for path in gap_files(directory):
        run = _read_json(path, schema.gap_problem, skipped)
        if run is not None:
            run["label"] = scenario_label(policy_label(run["policy"], run["policy_kwargs"]), run)
            run["humans"] = run["env_kwargs"].get("n_humans", 5)
            run["dir"] = str(path.parent)
            runs.append(run)
    return sorted(runs, key=lambda run: (run["humans"], policy_rank(run["policy"]), run["label"]))


def load_ladder_runs(directory: str | Path, skipped: list[Skipped] | None = None) -> list[dict]:
    """Every readable ladder.json below ``directory``, by mode, crowd size and policy (none: [])."""
    runs = [{**run, "path": str(path)} for path in ladder_files(directory)
            if (run := _read_json(path, schema.ladder_problem, skipped)) is not None]
    return sorted(runs, key=lambda run: (run["mode"], run["humans"], policy_rank(run["policy"]), ladder_label(run)))


def eval_files(directory: str | Path) -> list[Path]:
    """The summary.json of each ``mjcrowd eval`` run one level below ``directory``."""
    return sorted(Path(directory).glob(f"*/{SUMMARY_FILE}"))


def load_eval_runs(directory: str | Path, skipped: list[Skipped] | None = None) -> list[dict]:
    """Every readable eval run below ``directory``: its spec's policy, policy
    and env arguments, its ``summary``, row label, crowd size and folder."""
    runs = []
    for path in eval_files(directory):
        spec = _read_json(path.parent / SPEC_FILE, schema.eval_spec_problem, skipped)
        summary = _read_json(path, schema.summary_problem, skipped) if spec is not None else None
        if spec is not None and summary is not None:
            runs.append({**spec, "summary": summary,
                         "label": scenario_label(policy_label(spec["policy"], spec["policy_kwargs"]), spec),
                         "humans": spec["env_kwargs"].get("n_humans", 5), "dir": str(path.parent)})
    return sorted(runs, key=lambda run: (run["humans"], policy_rank(run["policy"]), run["label"]))


class GapEpisodes:
    """The episodes of gap runs by world, read once each. A world whose
    episodes.jsonl is missing, or holds a line that is not a record, has
    None: its cases cannot all be paired (the latter is also skipped)."""

    def __init__(self, skipped: list[Skipped] | None = None):
        self._skipped = skipped
        self._read: dict[tuple[str, str], dict | None] = {}

    def __call__(self, run: dict, world: str) -> dict | None:
        key = (run["dir"], world)
        if key not in self._read:
            path = Path(run["dir"]) / world / EPISODES_FILE
            records, bad = read_episode_file(path)
            if bad:
                lines = ", ".join(map(str, bad[:5])) + (" ..." if len(bad) > 5 else "")
                _skip(self._skipped, path, f"line{'s' * (len(bad) > 1)} {lines} not an episode record (torn or "
                                           f"foreign); its case-by-case comparisons are left out")
            self._read[key] = records if records and not bad else None
        return self._read[key]
