"""Training sweeps: many ``training.train`` runs (seeds x variants x crowd sizes) as Ray tasks.

    python -m training.sweep sweeps/train_sacgnn_h5.toml            # local Ray, every core
    python -m training.sweep SPEC.toml --address auto                # a running cluster

The spec (TOML), read like ``mjcrowd sweep``'s::

    out = "runs/sweep_sacgnn_h5"   # default output directory (else runs/sweep_<file name>)

    [train]                        # TrainConfig fields every run shares (python -m training.train --help)
    variant = "sacgnn"
    n_humans = 5
    rl_episodes = 3000
    threads = 1                    # torch threads: the CPUs each Ray task reserves

    [grid]                         # every combination, for every [runs.NAME] table (if any)
    seed = [0, 1, 2]

Each run trains into ``OUT/<name>/`` (``<variant>_h<N>[_<world>]_seed<S>``,
as ``training.train`` names its runs, then the table name and any other
grid values), in a Ray task that reserves ``threads`` CPUs; its output goes
to ``OUT/<name>/sweep.log``. A run with a checkpoint continues with
``--resume``, so a killed sweep, rerun, loses at most each run's episodes
since its last validation; a finished run (``sweep_run.json``) is skipped.
A run directory that holds another config is refused.

Across seeds: ``OUT/summary.csv`` (one row per run: best validation
success and where it was reached, the last validation's success, wall
time), ``OUT/summary.md`` (each config's mean and standard deviation of best
validation success over its seeds, and wall times) and ``OUT/validation.png``
(every run's validation curve in one plot, ``training.plots``).
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import dataclasses
import io
import json
import math
import os
import socket
import statistics
import sys
import time
import tomllib
from pathlib import Path

from tqdm import tqdm

from mjcrowd.atomic import atomic_write_text
from training.common.run_dir import BEST_FILE, LATEST_FILE, default_run_dir, run_files
from training.sac.config import TrainConfig

DONE_FILE = "sweep_run.json"
LOG_FILE = "sweep.log"
_SPEC_KEYS = {"out", "train", "grid", "runs", "description"}
_SWEEP_FIELDS = {"out", "resume", "overwrite"}  # the sweep sets them
_NAMED = ("variant", "n_humans", "world", "rung", "seed")  # in the run's default name already
_IGNORED = {"out", "resume", "overwrite"}  # config fields that do not make another run


@dataclasses.dataclass(frozen=True)
class TrainRun:
    name: str
    config: TrainConfig  # out = OUT/<name>, resume decided when it is submitted

    def fields(self) -> dict:
        """The config's fields as config.json records them (JSON's lists for tuples)."""
        recorded = json.loads(json.dumps(dataclasses.asdict(self.config)))
        return {k: v for k, v in recorded.items() if k not in _IGNORED}

    @property
    def group(self) -> str:
        """The run's config without its seed: runs that differ only in seed are one group."""
        fields = {k: v for k, v in self.fields().items() if k != "seed"}
        return json.dumps(fields, sort_keys=True)


@dataclasses.dataclass(frozen=True)
class TrainSweep:
    runs: tuple[TrainRun, ...]
    source: str = ""
    out: str | None = None


def _fields(flags: dict, where: str) -> dict:
    known = {f.name for f in dataclasses.fields(TrainConfig)}
    fields = {}
    for key, value in flags.items():
        name = key.replace("-", "_")
        if name in _SWEEP_FIELDS:
            raise ValueError(f"{where}: {key!r} is set by the sweep, not by a run")
        if name not in known:
            raise ValueError(f"{where}: {key!r} is not a TrainConfig field (python -m training.train --help)")
        fields[name] = value
    return fields


def make_train_sweep(spec: dict, out: str | Path, source: str = "sweep") -> TrainSweep:
    """The runs of a parsed spec, each config checked (TrainConfig validates itself)."""
    from mjcrowd.evaluation.sweep import _token, check_names, grid_product

    out = Path(out)
    runs = []
    for table, varied, flags in grid_product(spec, source, "train", "runs", _SPEC_KEYS):
        where = f"{source}, run {'_'.join([table] * bool(table) + [f'{k}={v}' for k, v in varied.items()])}"
        fields = _fields(flags, where)
        try:
            probe = TrainConfig(**fields, out="-")
        except (TypeError, ValueError) as error:
            raise ValueError(f"{where}: {error}") from None
        base = Path(default_run_dir(probe.variant, probe.n_humans, probe.rung or probe.world, probe.seed)).name
        extra = [_token(k, v) for k, v in varied.items() if k.replace("-", "_") not in _NAMED]
        name = "_".join([base] + [table] * bool(table) + extra)
        runs.append(TrainRun(name, dataclasses.replace(probe, out=str(out / name))))
    check_names([run.name for run in runs], source, "run")
    return TrainSweep(tuple(runs), source, spec.get("out"))


def load_train_sweep(path: str | Path, out: str | Path | None = None) -> TrainSweep:
    path = Path(path)
    try:
        spec = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path}: {error}") from None
    return make_train_sweep(spec, out or spec.get("out") or f"runs/sweep_{path.stem}", str(path))


# -- one run: a Ray task -------------------------------------------------------------------


def train_run(config: TrainConfig) -> dict:
    """A training sweep's Ray task: ``training.train``'s Trainer on one config,
    its output in the run's ``sweep.log``; returns what the summary needs."""
    import ray

    from training.sac.trainer import Trainer

    start = time.perf_counter()
    Path(config.out).mkdir(parents=True, exist_ok=True)
    with open(Path(config.out) / LOG_FILE, "a") as log, contextlib.redirect_stdout(log), \
            contextlib.redirect_stderr(log):
        trainer = Trainer(config)
        trainer.run()
    return {"node_id": ray.get_runtime_context().get_node_id(), "host": socket.gethostname(), "pid": os.getpid(),
            "seconds": time.perf_counter() - start, "wall_time": trainer.state["wall_time"],
            "episodes": trainer.state["episodes"], "best_success": trainer.state["best_success"]}


def _check_run_dir(run: TrainRun) -> str:
    """"done", "resume", "restart" or "start"; a directory of another config is refused."""
    out = Path(run.config.out)
    done = out / DONE_FILE
    if done.exists():
        with contextlib.suppress(OSError, json.JSONDecodeError, KeyError):
            if json.loads(done.read_text())["config"] == run.fields():
                return "done"
    config = out / "config.json"
    if config.exists():
        here = {k: v for k, v in json.loads(config.read_text()).items() if k not in _IGNORED}
        asked = run.fields()
        diff = [f"{k}: {here.get(k)!r} here, {asked.get(k)!r} asked" for k in sorted(set(here) | set(asked))
                if here.get(k) != asked.get(k)]
        if diff:
            raise ValueError(f"{out} holds another training run ({'; '.join(diff)}); choose another --out")
    if (out / LATEST_FILE).exists():
        return "resume"
    if (out / BEST_FILE).exists():
        raise ValueError(f"{out} holds a run's best.pt but no latest.pt to resume from; move it or choose another --out")
    # The files of a start that died before its first checkpoint, of this config: it starts again.
    return "restart" if run_files(out) else "start"


def run_train_sweep(sweep: TrainSweep, cpus: int | None = None, address: str | None = None,
                    progress: bool = True) -> dict:
    """Train every run not finished yet (resuming those with a checkpoint); then the summary.
    Returns {"ran": [...], "skipped": [...], "summary": text}."""
    from mjcrowd.evaluation.sweep import ray_session

    state = {run.name: _check_run_dir(run) for run in sweep.runs}  # every refusal before any training
    todo = [run for run in sweep.runs if state[run.name] != "done"]
    ran = []
    if todo:
        bar = tqdm(total=len(sweep.runs), initial=len(sweep.runs) - len(todo), desc="training sweep", unit="run",
                   disable=not progress, file=sys.stderr, dynamic_ncols=True)
        try:
            with ray_session(cpus, address) as ray:
                task = ray.remote(train_run)
                pending = {}
                for run in todo:
                    config = dataclasses.replace(run.config, resume=state[run.name] == "resume",
                                                 overwrite=state[run.name] == "restart")
                    ref = task.options(num_cpus=run.config.threads, scheduling_strategy="SPREAD").remote(config)
                    pending[ref] = run
                try:
                    while pending:
                        ready, _ = ray.wait(list(pending), num_returns=1)
                        for ref in ready:
                            run = pending.pop(ref)
                            result = ray.get(ref)
                            atomic_write_text(Path(run.config.out) / DONE_FILE,
                                              json.dumps({"config": run.fields(), **result}, indent=2))
                            ran.append(run.name)
                            bar.update(1)
                finally:
                    for ref in pending:
                        ray.cancel(ref)
        finally:
            bar.close()
    out = Path(sweep.runs[0].config.out).parent
    text = write_summary(sweep, out)
    return {"ran": ran, "skipped": [run.name for run in sweep.runs if state[run.name] == "done"], "summary": text}


# -- across seeds ------------------------------------------------------------------------


def _validation(run: TrainRun) -> list[dict]:
    path = Path(run.config.out) / "validation.csv"
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def run_row(run: TrainRun) -> dict:
    """One run's line of summary.csv."""
    rows = _validation(run)
    done = json.loads((Path(run.config.out) / DONE_FILE).read_text())
    best = max(rows, key=lambda r: float(r["success"])) if rows else None  # the first best, as best.pt
    return {"run": run.name, "variant": run.config.variant, "n_humans": run.config.n_humans,
            "world": run.config.rung or run.config.world, "seed": run.config.seed,
            "rl_episodes": done["episodes"], "best_success": float(best["success"]) if best else math.nan,
            "best_at_episode": int(best["episodes"]) if best else -1,
            "last_success": float(rows[-1]["success"]) if rows else math.nan,
            "wall_time_min": round(done["wall_time"] / 60, 2), "node_id": done["node_id"]}


def _mean_std(values: list[float]) -> tuple[float, float]:
    return statistics.fmean(values), statistics.stdev(values) if len(values) > 1 else math.nan


def write_summary(sweep: TrainSweep, out: Path) -> str:
    """summary.csv, summary.md and validation.png for the finished runs; returns the markdown."""
    from training.plots import plot_validation_curves

    finished = [run for run in sweep.runs if (Path(run.config.out) / DONE_FILE).exists()]
    rows = [run_row(run) for run in finished]
    buffer = io.StringIO()
    if rows:
        writer = csv.DictWriter(buffer, list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    atomic_write_text(out / "summary.csv", buffer.getvalue())
    groups: dict[str, list[tuple[TrainRun, dict]]] = {}
    for run, row in zip(finished, rows):
        groups.setdefault(run.group, []).append((run, row))
    lines = ["| variant | humans | world | RL episodes | seeds | best validation success, mean ± std | per seed "
             "| wall time per run (min) |", "|---|---|---|---|---|---|---|---|"]
    for members in groups.values():
        first = members[0][1]
        best = [row["best_success"] for _, row in members]
        mean, std = _mean_std(best)
        spread = "-" if math.isnan(std) else f"{std:.3f}"
        lines.append("| " + " | ".join([
            first["variant"], str(first["n_humans"]), first["world"], str(first["rl_episodes"]),
            ", ".join(str(row["seed"]) for _, row in members), f"{mean:.3f} ± {spread}",
            ", ".join(f"{b:.2f}" for b in best), ", ".join(f"{row['wall_time_min']:.1f}" for _, row in members),
        ]) + " |")
    text = "\n".join(lines)
    if finished:
        figure = plot_validation_curves([run.config.out for run in finished], out / "validation.png")
        text += f"\n\n![validation success of every run]({figure.name})\n"
    atomic_write_text(out / "summary.md", text)
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m training.sweep", description=__doc__.split("\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("spec", help="the sweep's TOML file")
    parser.add_argument("--out", default=None, help="output directory (default: the spec's out, "
                                                    "else runs/sweep_<spec file name>)")
    parser.add_argument("--cpus", type=int, default=None, help="CPUs of the local Ray instance (default: every core)")
    parser.add_argument("--address", default=None, help="join a running Ray cluster: auto or HOST:PORT")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    try:
        sweep = load_train_sweep(args.spec, args.out)
        result = run_train_sweep(sweep, cpus=args.cpus, address=args.address, progress=not args.quiet)
    except ValueError as error:
        print(f"training.sweep: error: {error}", file=sys.stderr)
        return 2
    out = Path(sweep.runs[0].config.out).parent
    print(result["summary"])
    print(f"{len(result['ran'])} runs trained, {len(result['skipped'])} already finished; wrote "
          f"{out / 'summary.csv'}, {out / 'summary.md'} and {out / 'validation.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
