"""The run both trainers share: from a fresh start or a resume to the last
checkpoint, its directory, logs, validation rows and checkpoints. A trainer
adds its stages (``imitation``, ``reinforcement``), its validation episodes
and what its checkpoints hold; ``run_command`` is its command line."""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from mjcrowd.atomic import atomic_write_text
from mjcrowd.policies.checkpoint import FORMAT, CheckpointError, load_checkpoint
from training.common import run_dir
from training.common.episodes import EpisodeResult, outcome_rates
from training.common.logs import CsvLog, open_tensorboard, write_scalars


class TrainingRun:
    """A trainer's shared part. Subclasses set ``RESUMABLE`` (the config fields
    ``--resume`` may change), ``CHECKPOINT_FORMAT``, ``self.rng`` (and ``self.device``), and define
    ``imitation``, ``reinforcement``, ``validate``, ``_restore`` and
    ``_save_checkpoints``."""

    RESUMABLE: frozenset[str] = frozenset()
    CHECKPOINT_FORMAT: str = FORMAT
    rng: np.random.Generator
    device = "cpu"

    def __init__(self, config) -> None:
        self.config = config
        self.out = Path(config.out)
        self.state = {"stage": "imitation", "episodes": 0, "env_steps": 0, "updates": 0,
                      "best_success": -1.0, "wall_time": 0.0}
        self.train_log = CsvLog(self.out / run_dir.TRAIN_LOG)
        self.val_log = CsvLog(self.out / run_dir.VALIDATION_LOG)
        self.tb = None
        self._started = time.time()
        self._wall_before = 0.0

    # -- start or resume --------------------------------------------------------

    def prepare(self) -> None:
        """Claim ``out`` (refusing another run's files, or a resume of another
        config, before writing anything), then record the config and open the logs."""
        c = self.config
        run_dir.claim(self.out, c.resume, c.overwrite)
        if c.resume:
            self._resume(self.out / run_dir.LATEST_FILE)
            last_logged = self.state["episodes"]
        else:
            self._check_inputs()
            last_logged = -1
        run_dir.prepare_dir(self.out, replace=c.overwrite)
        atomic_write_text(self.out / run_dir.CONFIG_FILE, json.dumps(dataclasses.asdict(c), indent=2))
        for log in (self.train_log, self.val_log):
            if dropped := log.cut(last_logged):
                print(f"{log.path}: dropped {dropped} rows that latest.pt does not cover", file=sys.stderr)
        # Events at the checkpoint's episode were written before it; later ones are the interrupted run's.
        self.tb = open_tensorboard(self.out / run_dir.TENSORBOARD_DIR, purge_step=last_logged + 1)

    def _check_inputs(self) -> None:
        """A fresh start's inputs exist (checked before ``out`` is written)."""

    def _resume(self, latest: Path) -> None:
        payload = load_checkpoint(latest, map_location=self.device, expected_format=self.CHECKPOINT_FORMAT)
        saved = payload.get("training")
        if saved is None:
            raise CheckpointError(f"{latest} is not a training checkpoint (it has no critics or memory); "
                                  "resume from a run's latest.pt")
        recorded = saved.get("config")
        if recorded is None:  # a checkpoint from before it kept its config
            recorded = json.loads((self.out / run_dir.CONFIG_FILE).read_text())
        run_dir.check_same_run(recorded, self.config, self.RESUMABLE, self.out)
        self._restore(latest, payload)
        self.state = dict(saved["state"])
        self.rng.bit_generator.state = saved["numpy_rng"]
        self._wall_before = self.state["wall_time"]
        print(f"resumed {self.out} at stage {self.state['stage']}, episode {self.state['episodes']}", file=sys.stderr)

    def _restore(self, latest: Path, payload: dict) -> None:
        """The networks, optimisers, buffers and random streams of a training checkpoint."""
        raise NotImplementedError

    # -- the run ----------------------------------------------------------------

    def run(self) -> None:
        self.prepare()
        if self.state["stage"] == "imitation":
            self.imitation()
        self.reinforcement()
        self.state["wall_time"] = self._wall()
        self.checkpoint()
        self.tb.close()
        from training.plots import plot_learning_curve

        plot_learning_curve(self.out)
        print(f"done: {self.state['episodes']} RL episodes, {self.state['updates']} updates, "
              f"{self.state['wall_time'] / 60:.1f} min; best validation success {self.state['best_success']:.2f}",
              file=sys.stderr)

    def _wall(self) -> float:
        return self._wall_before + time.time() - self._started

    def checkpoint(self, best: bool = False) -> None:
        """``latest.pt`` (everything a resume needs) and, if ``best``, ``best.pt`` (inference only)."""
        self.state["wall_time"] = self._wall()
        self.tb.flush()  # events up to the checkpoint are on disk before it
        training = {"state": dict(self.state), "numpy_rng": self.rng.bit_generator.state,
                    "config": dataclasses.asdict(self.config)}
        best_record = {"validation": self.state["best_success"], "episodes": self.state["episodes"]}
        self._save_checkpoints(training, best_record if best else None)

    def _save_checkpoints(self, training: dict, best: dict | None) -> None:
        raise NotImplementedError

    # -- logs -------------------------------------------------------------------

    def log_validation(self, results: list[EpisodeResult]) -> dict:
        """The validation row of these episodes, in validation.csv and TensorBoard."""
        times = [r.nav_time for r in results if r.outcome == "success"]
        row = {"episodes": self.state["episodes"], "updates": self.state["updates"],
               "wall_time": round(self._wall(), 1), **outcome_rates(results),
               "nav_time": float(np.mean(times)) if times else float("nan"),
               "return": float(np.mean([r.episode_return for r in results]))}
        self.val_log.write(row)
        write_scalars(self.tb, {f"validation/{k}": v for k, v in row.items() if k != "episodes"},
                      self.state["episodes"])
        return row

    def log_imitation_epochs(self, history: list[dict]) -> None:
        """Steps here are epochs, not episodes: a run of their own, which no RL resume purges."""
        with open_tensorboard(self.out / run_dir.TENSORBOARD_DIR / "imitation", purge_step=0) as writer:
            for row in history:
                write_scalars(writer, {f"imitation/{k}": v for k, v in row.items() if k != "epoch"}, row["epoch"])

    def validate_and_checkpoint(self, bar) -> None:
        """Validate, keep the best score (a strict improvement replaces best.pt), checkpoint, show both."""
        val = self.validate()
        best = val["success"] > self.state["best_success"]
        if best:
            self.state["best_success"] = val["success"]
        self.checkpoint(best=best)
        bar.set_postfix(val_success=val["success"], best=self.state["best_success"])

    def write_row_scalars(self, row: dict, charts: set[str]) -> None:
        """A training log row's float columns to TensorBoard: ``charts`` under
        charts/, the rest (losses) under losses/; wall time stays in the CSV."""
        write_scalars(self.tb, {("charts/" if k in charts else "losses/") + k: v for k, v in row.items()
                                if isinstance(v, float) and k != "wall_time"}, self.state["episodes"])


def run_command(parse_args, trainer, argv: list[str] | None) -> int:
    """``trainer(parse_args(argv)).run()``; a bad config, checkpoint or output
    directory exits 2 with one line (RunDirError is a ValueError)."""
    try:
        trainer(parse_args(argv)).run()
    except (ValueError, CheckpointError) as error:
        print(f"training: error: {error}", file=sys.stderr)
        return 2
    return 0
