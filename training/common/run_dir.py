"""A training run directory holds one run, and no command loses it by accident.

Any of the files a run writes (``RUN_FILES``) makes a directory a run: a
fresh start into it is refused unless ``--overwrite``, which removes them
first. ``--resume`` continues the run only with the config it was started
with; only the fields a trainer names as its budget may change (each
trainer's ``RESUMABLE`` and its ``--resume`` help say which).
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

from mjcrowd.evaluation.run_dir import RunDirError, usable_dir

CONFIG_FILE = "config.json"
LATEST_FILE = "latest.pt"
BEST_FILE = "best.pt"
REPLAY_FILE = "replay.npz"
TRAIN_LOG = "train.csv"
VALIDATION_LOG = "validation.csv"
CURVE_FILE = "learning_curve.png"
TENSORBOARD_DIR = "tb"
VALIDATED_DIR = "validated"  # every validation point's policy, with --keep-validated
RUN_FILES = (CONFIG_FILE, LATEST_FILE, BEST_FILE, REPLAY_FILE, TRAIN_LOG, VALIDATION_LOG, CURVE_FILE, TENSORBOARD_DIR,
             VALIDATED_DIR)
# Fields that say how a run was asked for, not what it is.
INVOCATION_FIELDS = frozenset({"out", "resume", "overwrite"})


def default_run_dir(variant: str, n_humans: int, world: str, seed: int) -> str:
    """``runs/<variant>_h<N>[_<world>]_seed<S>``; ``world``: a world or a rung name (the run trains there)."""
    suffix = "" if world == "holonomic" else f"_{world}"
    return f"runs/{variant}_h{n_humans}{suffix}_seed{seed}"


def run_files(out: Path) -> list[str]:
    """The run files in ``out``, in ``RUN_FILES`` order."""
    return [name for name in RUN_FILES if (out / name).exists()] if out.is_dir() else []


def claim(out: Path, resume: bool, overwrite: bool) -> None:
    """Refuse, before anything is written, a directory this start would damage."""
    if out.exists() and not out.is_dir():
        raise RunDirError(f"output directory {out} is a file")
    if resume and overwrite:
        raise RunDirError("--resume continues the run in --out and --overwrite replaces it: pass one of them")
    if not resume and not overwrite and (found := run_files(out)):
        raise RunDirError(f"{out} already holds a run ({', '.join(found)}); pass --resume to continue it, "
                          "--overwrite to replace it, or choose another --out")


def prepare_dir(out: Path, replace: bool) -> None:
    """``out`` as a writable directory; ``replace``: without the run files of an earlier run."""
    usable_dir(out)
    if replace:
        for name in run_files(out):
            path = out / name
            shutil.rmtree(path) if path.is_dir() else path.unlink()


def check_same_run(recorded: dict, config, resumable: frozenset[str], where: Path) -> None:
    """``config`` continues the run ``recorded`` (its config as saved) describes:
    the same in every field but ``resumable`` ones and the invocation's. A field
    missing from an older record counts as its default (what that run used)."""
    asked = dataclasses.asdict(config)
    defaults = {f.name: f.default for f in dataclasses.fields(config) if f.default is not dataclasses.MISSING}
    changed = [f"--{name.replace('_', '-')} {recorded.get(name, defaults.get(name))!r} -> {value!r}"
               for name, value in asked.items()
               if name not in resumable | INVOCATION_FIELDS and recorded.get(name, defaults.get(name)) != value]
    if changed:
        may = ", ".join(f"--{name.replace('_', '-')}" for name in sorted(resumable))
        raise RunDirError(f"{where} is another run: {'; '.join(changed)}. --resume may change only {may}; "
                          "start a new run in another --out")
