"""Evaluate a policy on a range of cases, in parallel, with results on disk.

Each finished episode is appended to ``episodes.jsonl`` at once, so an
interrupted evaluation keeps what it did; run it again with the same
arguments and it resumes, playing only the cases not yet on file. A directory
that holds another run is refused rather than replaced (``run_dir``).
"""

from __future__ import annotations

import dataclasses
import json
import multiprocessing
import signal
import sys
from collections.abc import Iterator
from pathlib import Path

from tqdm import tqdm

from mjcrowd.scenes import check_config
from mjcrowd.atomic import atomic_write_text
from mjcrowd.config import MAX_CASE_SEED, SPLIT_SEED_START, SPLIT_SIZE, EnvConfig
from mjcrowd.evaluation import run_dir
from mjcrowd.evaluation.metrics import EpisodeRecord, summarize
from mjcrowd.evaluation.rollout import run_episode
from mjcrowd.policies import make_policy


@dataclasses.dataclass(frozen=True)
class EvalSpec:
    """What to evaluate: a policy (by name and arguments) in an env config."""

    policy: str
    policy_kwargs: dict
    env_kwargs: dict
    # What produced the files (mjcrowd.identity): filled in from the policy
    # and its checkpoint file when not given.
    identity: dict | None = None

    def __post_init__(self) -> None:
        if self.identity is None:
            from mjcrowd.identity import run_identity

            object.__setattr__(self, "identity", run_identity(self.policy, self.policy_kwargs))

    def to_json(self) -> dict:
        # Through JSON and back: nested configs (a rung's RandomisationConfig,
        # PerceptionConfig) compare equal to the spec.json they are written as.
        return json.loads(json.dumps(dataclasses.asdict(self)))

    def check(self) -> None:
        """Fail on a bad config or policy name now, not inside a worker or
        after an output directory was made."""
        check_config(EnvConfig(**self.env_kwargs))  # a scenario file's errors too
        make_policy(self.policy, **self.policy_kwargs)


def case_seeds(split: str | None, cases: int, seed_start: int | None = None) -> list[int]:
    """Seeds of ``cases`` consecutive cases: from a split or from ``seed_start``."""
    if cases < 1:
        raise ValueError(f"cases must be >= 1, got {cases}")
    if seed_start is None:
        if split not in SPLIT_SEED_START:
            raise ValueError(f"unknown split {split!r}; choose one of {', '.join(SPLIT_SEED_START)}")
        size = SPLIT_SIZE.get(split)
        if size is not None and cases > size:
            raise ValueError(f"the {split} split has {size} cases, {cases} requested")
        seed_start = SPLIT_SEED_START[split]
    if seed_start < 0:
        raise ValueError(f"seed_start must be >= 0, got {seed_start}")
    if seed_start + cases - 1 > MAX_CASE_SEED:
        raise ValueError(f"seed_start {seed_start} with {cases} cases reaches seed {seed_start + cases - 1}; "
                         f"case seeds go up to {MAX_CASE_SEED}")
    return list(range(seed_start, seed_start + cases))


# Worker state: each process builds its env and policy once (per spec).
_worker = {}


def _one_torch_thread() -> None:
    torch = sys.modules.get("torch")
    if torch is not None:  # two workers on two cores: one thread each
        torch.set_num_threads(1)


def _init_worker(spec: EvalSpec) -> None:
    # First: a forked worker must not start an OpenMP team (loading the
    # policy's weights copies tensors), since the parent's cannot be forked.
    _one_torch_thread()
    if _worker.get("env") is not None:
        _worker["env"].close()
    _worker.clear()
    _worker["env"] = _make_env(spec)
    _worker["policy"] = make_policy(spec.policy, **spec.policy_kwargs)
    _one_torch_thread()  # a policy that imported torch just now (a Ray worker's first task)
    _worker["spec"] = spec.to_json()


def _init_pool_worker(spec: EvalSpec) -> None:
    # Ctrl-C is the parent's to handle (it stops the pool): a worker that took
    # it too would print its own traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _init_worker(spec)


def _make_env(spec: EvalSpec):
    from mjcrowd.env import CrowdNavEnv

    return CrowdNavEnv(**spec.env_kwargs)


def _run_case(task: tuple[int, int]) -> EpisodeRecord:
    case, seed = task
    return run_episode(_worker["env"], _worker["policy"], seed, case)


def play(spec: EvalSpec, tasks) -> Iterator[EpisodeRecord]:
    """The episode loop of every evaluation: play ``(case, seed)`` tasks in this
    process, with one env and policy per spec, built on first use and kept.

    ``evaluate`` runs it in-process (one worker; its pool workers run the same
    ``_run_case`` on what ``_init_worker`` built), and a sweep's Ray task
    (``mjcrowd.evaluation.sweep``) runs it on its chunk of cases. Each
    case's random streams come from its seed, so a record does not depend on
    which process played it or after which other case.
    """
    if _worker.get("spec") != spec.to_json():
        _init_worker(spec)
    for task in tasks:
        yield _run_case(task)


def write_summary(out_dir: str | Path, spec: EvalSpec, seeds: list[int], records: list[EpisodeRecord]) -> dict:
    """``summary.json`` of a finished run (records in seed order); returns the summary."""
    summary = summarize(records)
    payload = {"spec": spec.to_json(), "seeds": [seeds[0], seeds[-1]], **summary}
    atomic_write_text(Path(out_dir) / run_dir.SUMMARY_FILE, json.dumps(payload, indent=2))
    return summary


def evaluate(
    spec: EvalSpec,
    seeds: list[int],
    out_dir: str | Path | None = None,
    workers: int = 1,
    progress: bool = True,
    overwrite: bool = False,
) -> tuple[list[EpisodeRecord], dict]:
    """Play every seed; returns the records (in seed order) and their summary.

    With ``out_dir``, writes ``episodes.jsonl``, ``spec.json`` and
    ``summary.json`` there, resuming from an earlier partial run of the same
    spec. A directory that holds another run is refused unless ``overwrite``
    (see ``mjcrowd.evaluation.run_dir``). Results do not depend on ``workers``.
    """
    spec.check()
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    done: dict[int, EpisodeRecord] = {}
    sink = None
    if out_dir is not None:
        done = run_dir.claim(out_dir, spec.to_json(), seeds, overwrite)
        sink = open(Path(out_dir) / run_dir.EPISODES_FILE, "a")
    index = {seed: case for case, seed in enumerate(seeds)}
    todo = [(index[s], s) for s in seeds if s not in done]
    bar = tqdm(total=len(seeds), initial=len(done), desc=f"{spec.policy}", unit="ep",
               disable=not progress, file=sys.stderr, dynamic_ncols=True)
    try:
        for record in _map(spec, todo, workers):
            done[record.seed] = record
            if sink is not None:
                sink.write(json.dumps(record.to_json()) + "\n")
                sink.flush()
            bar.update(1)
    finally:
        bar.close()
        if sink is not None:
            sink.close()
    records = [dataclasses.replace(done[s], case=index[s]) for s in seeds]
    if out_dir is not None:
        return records, write_summary(out_dir, spec, seeds, records)
    return records, summarize(records)


def _map(spec: EvalSpec, tasks, workers: int):
    if not tasks:
        return
    if workers <= 1:
        _init_worker(spec)  # a fresh env and policy for every evaluation, as each pool worker builds its own
        yield from play(spec, tasks)
        return
    # Fork keeps start-up cheap; every worker builds its own env and policy.
    context = multiprocessing.get_context("fork")
    with context.Pool(workers, initializer=_init_pool_worker, initargs=(spec,)) as pool:
        chunk = max(1, min(8, len(tasks) // (4 * workers)))
        yield from pool.imap_unordered(_run_case, tasks, chunksize=chunk)
