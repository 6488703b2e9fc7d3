"""An evaluation's output directory holds one run, and a rerun never loses it.

A run directory holds ``spec.json`` (what was evaluated: policy, its
arguments, env arguments), ``episodes.jsonl`` (one line per finished
episode) and ``summary.json``. Evaluating into it again resumes when the spec
is the same and no episode on file would be dropped (the same seeds, or more);
anything else is refused with the differences named, unless ``overwrite``.
``mjcrowd eval`` claims one directory, ``mjcrowd gap`` checks both of its
worlds before playing either; a sweep would check all of its runs the same way.
"""

from __future__ import annotations

import dataclasses
import json
import tempfile
from collections.abc import Iterable
from pathlib import Path

from mjcrowd.atomic import atomic_write, atomic_write_text
from mjcrowd.config import EnvConfig
from mjcrowd.evaluation.metrics import EpisodeRecord
from mjcrowd.evaluation.records import EPISODES_FILE, SPEC_FILE, SUMMARY_FILE, read_episodes

RUN_FILES = (SPEC_FILE, EPISODES_FILE, SUMMARY_FILE)


class RunDirError(ValueError):
    """An output directory that cannot take the run asked for."""


def usable_dir(path: str | Path) -> Path:
    """``path`` as a directory that exists and takes new files (created if needed)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise RunDirError(f"output directory {path} is a file")
    try:
        path.mkdir(parents=True, exist_ok=True)
        # Writing a file is the only sure test: root passes os.access checks
        # that a read-only mount still refuses.
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as error:
        raise RunDirError(f"cannot write to output directory {path}: {error.strerror or error}") from None
    return path


def format_seeds(seeds: Iterable[int]) -> str:
    """Seeds as ranges: ``1000-1059, 1070``."""
    seeds = sorted(set(seeds))
    parts, start = [], None
    for i, seed in enumerate(seeds):
        if start is None:
            start = seed
        if i + 1 == len(seeds) or seeds[i + 1] != seed + 1:
            parts.append(str(start) if start == seed else f"{start}-{seed}")
            start = None
    return ", ".join(parts) or "none"


_MISSING = object()


def _show(value) -> str:
    return "not set" if value is _MISSING else repr(value)


def _differences(here: dict, asked: dict, prefix: str = "") -> list[str]:
    lines = []
    for key in [*asked, *(k for k in here if k not in asked)]:
        a, b = here.get(key, _MISSING), asked.get(key, _MISSING)
        if isinstance(a, dict) and isinstance(b, dict):
            lines += _differences(a, b, f"{prefix}{key}.")
        elif a != b:
            lines.append(f"{prefix}{key}: {_show(a)} here, {_show(b)} asked")
    return lines


def _env_fields(env_kwargs: dict) -> dict | None:
    try:
        return dataclasses.asdict(EnvConfig(**env_kwargs))
    except (TypeError, ValueError):
        return None


def spec_differences(here: dict, asked: dict) -> list[str]:
    """What differs between two specs, one line per field. Env arguments are
    compared as the EnvConfig they make, so ``{}`` and ``{"n_humans": 5}`` are
    the same env."""
    here_env, asked_env = _env_fields(here.get("env_kwargs", {})), _env_fields(asked.get("env_kwargs", {}))
    if here_env is not None and asked_env is not None:
        here, asked = {**here, "env_kwargs": here_env}, {**asked, "env_kwargs": asked_env}
    return _differences(here, asked)


def conflict(out_dir: str | Path, spec: dict, seeds: list[int]) -> str | None:
    """Why ``out_dir`` cannot take the run ``spec`` on ``seeds`` without losing
    what it holds, or None (empty, or the same run: resume)."""
    out = Path(out_dir)
    spec_path = out / SPEC_FILE
    if not spec_path.exists():
        stray = [name for name in (EPISODES_FILE, SUMMARY_FILE) if (out / name).exists()]
        if stray:
            return f"{out} holds {' and '.join(stray)} but no {SPEC_FILE}: results of an unknown run"
        return None
    try:
        here = json.loads(spec_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError):
        return f"{spec_path} cannot be read"
    lines = spec_differences(here, spec) if isinstance(here, dict) else [f"{SPEC_FILE}: not a spec"]
    on_file = read_episodes(out / EPISODES_FILE)
    if set(on_file) - set(seeds):
        lines.append(f"seeds: episodes of {format_seeds(on_file)} here, {format_seeds(seeds)} asked")
    if not lines:
        return None
    return f"{out} holds another run ({'; '.join(lines)})"


def check(runs: Iterable[tuple[str | Path, dict, list[int]]], overwrite: bool = False) -> list[Path]:
    """Check the directories of several runs, each ``(out_dir, spec, seeds)``,
    before any is played (gap's two worlds, a sweep's runs); creates them.

    If any holds another run, raises ``RunDirError`` naming every difference,
    unless ``overwrite``; returns those directories (for the caller to clear).
    """
    taken, problems = [], []
    for out_dir, spec, seeds in runs:
        out = usable_dir(out_dir)
        problem = conflict(out, spec, seeds)
        if problem is not None:
            taken.append(out)
            problems.append(problem)
    if problems and not overwrite:
        it = "it" if len(problems) == 1 else "them"
        raise RunDirError(f"{'; '.join(problems)}; pass --overwrite to replace {it}, or choose another --out")
    return taken


def claim(out_dir: str | Path, spec: dict, seeds: list[int], overwrite: bool = False) -> dict[int, EpisodeRecord]:
    """Make ``out_dir`` the directory of the run ``spec`` on ``seeds``; returns
    the episodes already on file to resume from.

    Another run there is refused (``RunDirError``, naming what differs) or,
    with ``overwrite``, deleted.
    """
    out = Path(out_dir)
    if check([(out, spec, seeds)], overwrite):
        for name in RUN_FILES:
            (out / name).unlink(missing_ok=True)
    episodes_path = out / EPISODES_FILE
    done = read_episodes(episodes_path)
    atomic_write_text(out / SPEC_FILE, json.dumps(spec, indent=2))
    # Rewrite what is kept (drops a torn last line) before appending to it;
    # atomically, so an interruption here loses nothing.
    lines = "".join(json.dumps(record.to_json()) + "\n" for record in done.values())
    atomic_write(episodes_path, lambda tmp: tmp.write_text(lines))
    return done
