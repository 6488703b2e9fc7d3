"""``mjcrowd sweep SPEC.toml``: a grid of ``mjcrowd eval`` cells, played as Ray tasks.

A cell is one ``mjcrowd eval`` command: any of its flags (policy,
checkpoint or trained world, humans, world, ``--rung`` and the factor
flags, ``--deterministic``, cases, split or seed range). Its cases are cut
into chunks, and each chunk is one Ray task that reserves one CPU and plays
its cases with ``mjcrowd.evaluation.evaluate.play``, the episode loop of
``mjcrowd eval`` itself. The spec (TOML)::

    chunk = 25                 # cases per Ray task (default 25)
    out = "outputs/sweeps/x"   # default output directory (else outputs/sweeps/<file name>)

    [eval]                     # flags every cell shares, named as on `mjcrowd eval` without the --
    cases = 100
    split = "test"

    [grid]                     # every combination of these, for every cell
    world = ["holonomic", "mujoco"]
    humans = [5, 10]

    [cells.orca]               # one table per cell: its own flags (none: [grid] alone makes the cells)
    policy = "orca"
    [cells.sacgnn]
    policy = "sacgnn"
    deterministic = true       # true: --flag; false: --no-flag (or nothing, for a plain switch)

Cell names are the table name followed by the grid values
(``orca_holonomic_humans5``: strings as they are, numbers after their flag,
booleans as the flag or ``no-`` flag). ``out``, ``overwrite``, ``workers``
and ``quiet`` are the sweep's to set, not a cell's.

What a sweep writes into OUT:

- ``OUT/<cell>/``: ``spec.json``, ``episodes.jsonl`` and ``summary.json``,
  the files ``mjcrowd eval --workers 1 --out OUT/<cell>`` writes for the
  cell's arguments, byte for byte (so ``mjcrowd eval`` resumes or refuses
  them as its own);
- ``OUT/sweep.csv``: one row per cell, with Wilson 95 % intervals on the
  success, collision and timeout rates;
- ``OUT/chunks/<cell>/<first seed>-<last seed>.json``: each finished chunk,
  written atomically the moment its task returns, with its episodes, the Ray
  node and process that played it and its time;
- ``OUT/sweep.json``: the sweep as resolved (every cell's spec, seeds and
  the chunk size).

Rerunning the same spec into the same OUT plays only the chunks not on file,
so a killed sweep loses at most the chunks that were running. Another sweep
in OUT (or another run in a cell's directory) is refused, naming what
differs, unless ``overwrite``.

Ray is imported here only, and only when a sweep runs: ``mjcrowd eval`` never
imports it. ``ray_session`` holds Ray's settings (a local instance by
default, or ``address`` to join a cluster).
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import itertools
import json
import logging
import os
import re
import socket
import sys
import time
import tomllib
from collections.abc import Iterator
from pathlib import Path

from tqdm import tqdm

from mjcrowd.atomic import atomic_write_text
from mjcrowd.evaluation import run_dir
from mjcrowd.evaluation.evaluate import EvalSpec, play, write_summary
from mjcrowd.evaluation.metrics import OUTCOMES, EpisodeRecord
from mjcrowd.evaluation.statistics import rate_interval
from mjcrowd.registry import slug

SWEEP_FILE = "sweep.json"
TABLE_FILE = "sweep.csv"
CHUNKS_DIR = "chunks"
DEFAULT_CHUNK = 25
DEFAULT_ROOT = Path("outputs/sweeps")
_SPEC_KEYS = {"chunk", "out", "eval", "grid", "cells", "description"}
# Flags a sweep sets for every cell; a cell may not.
_SWEEP_FLAGS = {"out", "overwrite", "workers", "quiet"}
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+@-]*")
_RESERVED = {CHUNKS_DIR, SWEEP_FILE, TABLE_FILE}


class SweepError(ValueError):
    """A sweep spec that cannot be run as written."""


@dataclasses.dataclass(frozen=True)
class Cell:
    """One ``mjcrowd eval`` command of a sweep."""

    name: str
    argv: tuple[str, ...]  # its `mjcrowd eval` arguments
    spec: EvalSpec
    seeds: tuple[int, ...]

    def chunks(self, size: int) -> list["Chunk"]:
        tasks = list(enumerate(self.seeds))
        return [Chunk(self.name, tuple(tasks[i:i + size])) for i in range(0, len(tasks), size)]

    def to_json(self) -> dict:
        return {"args": list(self.argv), "spec": self.spec.to_json(), "seeds": [self.seeds[0], self.seeds[-1]]}


@dataclasses.dataclass(frozen=True)
class Chunk:
    """Consecutive cases of one cell: one Ray task."""

    cell: str
    tasks: tuple[tuple[int, int], ...]  # (case index in the cell, seed)

    @property
    def name(self) -> str:
        return f"{self.tasks[0][1]}-{self.tasks[-1][1]}"

    @property
    def key(self) -> str:
        return f"{self.cell}/{self.name}"

    def path(self, out: Path) -> Path:
        return out / CHUNKS_DIR / self.cell / f"{self.name}.json"


@dataclasses.dataclass(frozen=True)
class Sweep:
    cells: tuple[Cell, ...]
    chunk: int = DEFAULT_CHUNK
    source: str = ""  # the spec file
    out: str | None = None  # the spec's own output directory

    def to_json(self) -> dict:
        return {"chunk": self.chunk, "cells": {cell.name: cell.to_json() for cell in self.cells}}

    @property
    def episodes(self) -> int:
        return sum(len(cell.seeds) for cell in self.cells)


@dataclasses.dataclass
class SweepResult:
    out: Path
    summaries: dict[str, dict]  # by cell, as in its summary.json
    ran: list[str]  # chunks this call played ("cell/first-last")
    skipped: list[str]  # chunks already on file
    nodes: dict[str, str]  # every chunk -> the Ray node id that played it
    seconds: float  # wall time of this call


# -- the spec -----------------------------------------------------------------------


def _token(key: str, value) -> str:
    flag = key.replace("_", "-")
    if isinstance(value, bool):
        return flag if value else f"no-{flag}"
    if isinstance(value, (int, float)):
        return f"{flag}{value}"
    return slug(str(value))  # an import path's ':' cannot name a directory


def _check_cell_flags(flags: dict, where: str) -> None:
    """A cell's keys: the request model's flags, less the sweep's own."""
    for key, value in flags.items():
        if key.replace("-", "_") in _SWEEP_FLAGS:
            raise SweepError(f"{where}: {key!r} is set by the sweep (mjcrowd sweep --{key}), not by a cell")
        if not isinstance(value, (bool, int, float, str)) and not (
                isinstance(value, list) and key.replace("-", "_") == "policy_arg"):
            raise SweepError(f"{where}: {key!r} must be a string, number or boolean, got {value!r} "
                             "(lists go in [grid])")


def grid_product(spec: dict, where: str, shared_key: str, tables_key: str,
                 allowed: set[str]) -> list[tuple[str, dict, dict]]:
    """The runs of a parsed spec, in order: ``(table name, grid values, all
    flags)`` for every table under ``tables_key`` (or one unnamed table) and
    every combination of ``[grid]``, over the ``shared_key`` flags. The
    training sweep (``training.sweep``) reads its spec with this too."""
    unknown = set(spec) - allowed
    if unknown:
        raise SweepError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}; a spec has "
                         f"{', '.join(sorted(allowed))}")
    shared = spec.get(shared_key, {})
    grid = spec.get("grid", {})
    tables = spec.get(tables_key, {})
    for name, value in ((shared_key, shared), ("grid", grid), (tables_key, tables)):
        if not isinstance(value, dict):
            raise SweepError(f"{where}: [{name}] must be a table")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SweepError(f"{where}: grid.{key} must be a non-empty list, got {values!r}")
    if not tables and not grid:
        raise SweepError(f"{where}: nothing to run: add [{tables_key}.NAME] tables or a [grid]")
    combos = list(itertools.product(*grid.values())) if grid else [()]
    runs = []
    for table, flags in (tables or {"": {}}).items():
        if not isinstance(flags, dict):
            raise SweepError(f"{where}: {tables_key}.{table} must be a table")
        clash = set(flags) & set(grid)
        if clash:
            raise SweepError(f"{where}: {tables_key}.{table} sets {', '.join(sorted(clash))}, which the grid varies")
        for combo in combos:
            varied = dict(zip(grid, combo))
            runs.append((table, varied, {**shared, **flags, **varied}))
    return runs


def check_names(names: list[str], where: str, what: str = "cell") -> None:
    """Names that can be directories of OUT, each once."""
    for name in names:
        if not _NAME.fullmatch(name) or name in _RESERVED:
            raise SweepError(f"{where}: {name!r} cannot name a {what}'s directory (letters, digits and _.+@-, "
                             f"not {', '.join(sorted(_RESERVED))})")
    doubles = sorted({n for n in names if names.count(n) > 1})
    if doubles:
        raise SweepError(f"{where}: {what}s named twice: {', '.join(doubles)}")


def expand(spec: dict, where: str = "sweep") -> list[tuple[str, dict]]:
    """The cells of a parsed spec: (name, flags), in order."""
    cells = [("_".join([table] * bool(table) + [_token(k, v) for k, v in varied.items()]), flags)
             for table, varied, flags in grid_product(spec, where, "eval", "cells", _SPEC_KEYS)]
    check_names([name for name, _ in cells], where)
    return cells


def make_sweep(spec: dict, source: str = "sweep") -> Sweep:
    """A sweep from a parsed TOML spec; every cell's arguments are checked as
    ``mjcrowd eval`` checks them (and its policy built once), before any Ray."""
    from mjcrowd.evaluation.request import argv_of, build_request

    chunk = spec.get("chunk", DEFAULT_CHUNK)
    if not isinstance(chunk, int) or isinstance(chunk, bool) or chunk < 1:
        raise SweepError(f"{source}: chunk must be a whole number >= 1, got {chunk!r}")
    out = spec.get("out")
    if out is not None and not isinstance(out, str):
        raise SweepError(f"{source}: out must be a string, got {out!r}")
    cells = []
    for name, flags in expand(spec, source):
        _check_cell_flags(flags, f"{source}, cell {name}")
        argv = argv_of(flags)
        try:
            request = build_request(flags)
            request.spec.check()
        except ValueError as error:
            raise SweepError(f"{source}, cell {name} (mjcrowd eval {' '.join(argv)}): {error}") from None
        cells.append(Cell(name, tuple(argv), request.spec, request.seeds))
    return Sweep(tuple(cells), chunk, source, out)


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep's TOML file."""
    path = Path(path)
    try:
        spec = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise SweepError(f"{path}: {error}") from None
    return make_sweep(spec, str(path))


def default_out(sweep: Sweep) -> str:
    return sweep.out or str(DEFAULT_ROOT / Path(sweep.source or "sweep").stem)


# -- Ray --------------------------------------------------------------------------


@contextlib.contextmanager
def ray_session(cpus: int | None = None, address: str | None = None) -> Iterator:
    """Ray for a sweep, the one place for its settings.

    A session the caller already started (``ray.init`` in a test or a
    notebook) is used as it is and left running. Otherwise: the cluster at
    ``address`` (``auto``: the one ``ray start`` runs on this machine), or a
    local instance with ``cpus`` CPUs (default every core), without the
    dashboard, its usage statistics off and its workers' output kept out of
    the progress bar; shut down on exit.
    """
    import ray

    if ray.is_initialized():
        yield ray
        return
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    quiet = {"log_to_driver": False, "logging_level": logging.WARNING}
    if address is not None:
        if cpus is not None:
            raise ValueError("--cpus sizes a local Ray instance; a cluster (--address) has the CPUs its nodes have")
        ray.init(address=address, **quiet)
    else:
        # "local": a new instance even where `ray start` (or another test's
        # cluster) runs on this machine, which ray.init() would join instead.
        ray.init(address="local", num_cpus=cpus or os.cpu_count() or 1, include_dashboard=False,
                 object_store_memory=256 * 1024 ** 2, **quiet)
    try:
        yield ray
    finally:
        ray.shutdown()


def play_chunk(spec: EvalSpec, tasks: tuple[tuple[int, int], ...]) -> dict:
    """A sweep's Ray task: the chunk's episodes, played by ``evaluate.play``,
    and where and how long."""
    import ray

    start = time.perf_counter()
    episodes = [record.to_json() for record in play(spec, tasks)]
    return {"node_id": ray.get_runtime_context().get_node_id(), "host": socket.gethostname(), "pid": os.getpid(),
            "seconds": time.perf_counter() - start, "episodes": episodes}


# -- the run ------------------------------------------------------------------------


def _differences(here: dict, asked: dict) -> list[str]:
    lines = []
    if here.get("chunk") != asked["chunk"]:
        lines.append(f"chunk: {here.get('chunk')!r} here, {asked['chunk']!r} asked")
    cells_here, cells_asked = here.get("cells", {}), asked["cells"]
    gone, new = sorted(set(cells_here) - set(cells_asked)), sorted(set(cells_asked) - set(cells_here))
    if gone:
        lines.append(f"cells here, not asked: {', '.join(gone)}")
    if new:
        lines.append(f"cells asked, not here: {', '.join(new)}")
    for name in (n for n in cells_asked if n in cells_here):
        a, b = cells_here[name], cells_asked[name]
        diff = run_dir.spec_differences(a.get("spec", {}), b["spec"])
        if a.get("seeds") != b["seeds"]:
            diff.append(f"seeds: {a.get('seeds')} here, {b['seeds']} asked")
        lines += [f"{name}: {line}" for line in diff]
    return lines


def _clear_cell(out: Path, name: str) -> None:
    """Delete what a sweep wrote for a cell (its run files and its chunks), nothing else."""
    for file in run_dir.RUN_FILES:
        (out / name / file).unlink(missing_ok=True)
    chunks = out / CHUNKS_DIR / name
    if chunks.is_dir():
        for path in chunks.glob("*.json"):
            path.unlink()
        with contextlib.suppress(OSError):
            chunks.rmdir()


def _claim(out: Path, sweep: Sweep, overwrite: bool) -> None:
    """Check OUT and every cell's directory before anything is played."""
    asked = sweep.to_json()
    path = out / SWEEP_FILE
    if path.exists():
        try:
            here = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            here = {"cells": {}, "chunk": None, "unreadable": True}
        lines = _differences(here, asked) if isinstance(here, dict) else [f"{SWEEP_FILE}: not a sweep"]
        if here.get("unreadable"):
            lines = [f"{SWEEP_FILE} cannot be read"]
        if lines:
            if not overwrite:
                raise run_dir.RunDirError(f"{out} holds another sweep ({'; '.join(lines)}); pass --overwrite to "
                                          "replace it, or choose another --out")
            for name in here.get("cells", {}) if isinstance(here, dict) else ():
                _clear_cell(out, name)
            for name in asked["cells"]:
                _clear_cell(out, name)
            (out / TABLE_FILE).unlink(missing_ok=True)
    elif (out / CHUNKS_DIR).exists() and any((out / CHUNKS_DIR).iterdir()):
        if not overwrite:
            raise run_dir.RunDirError(f"{out} holds chunks but no {SWEEP_FILE}: results of an unknown sweep; "
                                      "pass --overwrite to replace them, or choose another --out")
        for cell_dir in (out / CHUNKS_DIR).iterdir():
            _clear_cell(out, cell_dir.name)
    runs = [(out / cell.name, cell.spec.to_json(), list(cell.seeds)) for cell in sweep.cells]
    for taken in run_dir.check(runs, overwrite):
        _clear_cell(out, taken.name)
    atomic_write_text(path, json.dumps(asked, indent=2))
    for cell in sweep.cells:
        atomic_write_text(out / cell.name / run_dir.SPEC_FILE, json.dumps(cell.spec.to_json(), indent=2))


def _load_chunk(out: Path, cell: Cell, chunk: Chunk) -> dict | None:
    """A finished chunk's file, or None (absent, or not this chunk's: played again)."""
    path = chunk.path(out)
    if not path.exists():
        return None
    try:
        stored = json.loads(path.read_text())
        episodes = [EpisodeRecord.from_json(row) for row in stored["episodes"]]
    except (OSError, json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError):
        return None
    if stored.get("spec") != cell.spec.to_json() or [(r.case, r.seed) for r in episodes] != list(chunk.tasks):
        return None
    return stored


def _store_chunk(out: Path, cell: Cell, chunk: Chunk, result: dict, run_id: str) -> dict:
    """Write a finished chunk atomically: a rerun then skips it."""
    stored = {"cell": cell.name, "chunk": chunk.name, "seeds": [chunk.tasks[0][1], chunk.tasks[-1][1]],
              "spec": cell.spec.to_json(), "run": run_id, **result}
    atomic_write_text(chunk.path(out), json.dumps(stored))
    return stored


def _finish_cell(out: Path, cell: Cell, chunks: dict[str, dict]) -> dict:
    """The cell's episodes.jsonl (seed order) and summary.json from its chunks."""
    records = [EpisodeRecord.from_json(row) for name in sorted(chunks, key=lambda n: int(n.split("-")[0]))
               for row in chunks[name]["episodes"]]
    lines = "".join(json.dumps(record.to_json()) + "\n" for record in records)
    atomic_write_text(out / cell.name / run_dir.EPISODES_FILE, lines)
    return write_summary(out / cell.name, cell.spec, list(cell.seeds), records)


def run_sweep(sweep: Sweep, out: str | Path, cpus: int | None = None, address: str | None = None,
              overwrite: bool = False, progress: bool = True) -> SweepResult:
    """Play every chunk of the sweep not yet on file, as Ray tasks of one CPU
    each; then each cell's files and ``sweep.csv``. See the module docstring."""
    started = time.perf_counter()
    out = run_dir.usable_dir(out)
    _claim(out, sweep, overwrite)
    run_id = f"{socket.gethostname()}:{os.getpid()}:{time.time():.6f}"
    stored: dict[str, dict[str, dict]] = {cell.name: {} for cell in sweep.cells}
    todo: list[tuple[Cell, Chunk]] = []
    skipped = []
    for cell in sweep.cells:
        for chunk in cell.chunks(sweep.chunk):
            found = _load_chunk(out, cell, chunk)
            if found is None:
                todo.append((cell, chunk))
            else:
                stored[cell.name][chunk.name] = found
                skipped.append(chunk.key)
    wanted = {cell.name: len(cell.chunks(sweep.chunk)) for cell in sweep.cells}
    summaries = {}
    for cell in sweep.cells:
        if len(stored[cell.name]) == wanted[cell.name]:
            summaries[cell.name] = _finish_cell(out, cell, stored[cell.name])
    ran = []
    if todo:
        bar = tqdm(total=sweep.episodes, initial=sweep.episodes - sum(len(c.tasks) for _, c in todo),
                   desc="sweep", unit="ep", disable=not progress, file=sys.stderr, dynamic_ncols=True)
        try:
            with ray_session(cpus, address) as ray:
                task = ray.remote(num_cpus=1, scheduling_strategy="SPREAD")(play_chunk)
                spec_refs = {cell.name: ray.put(cell.spec) for cell in sweep.cells}
                pending = {task.remote(spec_refs[cell.name], chunk.tasks): (cell, chunk) for cell, chunk in todo}
                try:
                    while pending:
                        ready, _ = ray.wait(list(pending), num_returns=1)
                        for ref in ready:
                            cell, chunk = pending.pop(ref)
                            result = ray.get(ref)
                            stored[cell.name][chunk.name] = _store_chunk(out, cell, chunk, result, run_id)
                            ran.append(chunk.key)
                            bar.update(len(chunk.tasks))
                            if len(stored[cell.name]) == wanted[cell.name]:
                                summaries[cell.name] = _finish_cell(out, cell, stored[cell.name])
                finally:
                    for ref in pending:  # interrupted, or a task failed: stop the rest
                        ray.cancel(ref)
        finally:
            bar.close()
    summaries = {cell.name: summaries[cell.name] for cell in sweep.cells}
    nodes = {f"{cell}/{name}": chunk["node_id"] for cell, chunks in stored.items() for name, chunk in chunks.items()}
    result = SweepResult(out, summaries, ran, skipped, nodes, time.perf_counter() - started)
    atomic_write_text(out / TABLE_FILE, sweep_csv(sweep, result, stored))
    return result


# -- the table ------------------------------------------------------------------------


_CSV_COLUMNS = ["cell", "policy", "humans", "world", "episodes", "seed_first", "seed_last",
                *(f"{o}{part}" for o in OUTCOMES for part in ("", "_low", "_high")),
                "nav_time", "discomfort_frequency", "path_length", "chunks", "nodes", "task_seconds", "args"]


def sweep_csv(sweep: Sweep, result: SweepResult, stored: dict[str, dict[str, dict]]) -> str:
    """``sweep.csv``: one row per cell; rates with their Wilson 95 % interval."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, _CSV_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for cell in sweep.cells:
        s, chunks = result.summaries[cell.name], stored[cell.name].values()
        row = {"cell": cell.name, "policy": cell.spec.policy, "humans": cell.spec.env_kwargs.get("n_humans"),
               "world": cell.spec.env_kwargs.get("world"), "episodes": s["episodes"],
               "seed_first": cell.seeds[0], "seed_last": cell.seeds[-1], "nav_time": s["nav_time"],
               "discomfort_frequency": s["discomfort_frequency"], "path_length": s["path_length"],
               "chunks": len(chunks), "nodes": len({c["node_id"] for c in chunks}),
               "task_seconds": round(sum(c["seconds"] for c in chunks), 3), "args": " ".join(cell.argv)}
        for outcome in OUTCOMES:
            rate = s[f"{outcome}_rate"]
            row[outcome] = rate
            row[f"{outcome}_low"], row[f"{outcome}_high"] = rate_interval(rate, s["episodes"])
        writer.writerow(row)
    return buffer.getvalue()
