"""What SAC training (``training.train``) and value-based training
(``training.value_train``) share once each has its own stages: the run from
start or resume to the last checkpoint, the log row's TensorBoard split, and
the command line's error handling."""

from __future__ import annotations

import sys

from mjcrowd.policies.checkpoint import CheckpointError
from training.logger import write_scalars


class TrainingRun:
    """A trainer with ``prepare``, ``imitation``, ``reinforcement``, ``validate``,
    ``checkpoint``, ``_wall``, ``state``, ``tb`` and ``out`` gets ``run``."""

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
    """``trainer(parse_args(argv)).run()``; a bad config or checkpoint exits 2 with a message."""
    try:
        trainer(parse_args(argv)).run()
    except (ValueError, CheckpointError) as error:
        print(f"training: error: {error}", file=sys.stderr)
        return 2
    return 0
