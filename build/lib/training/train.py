"""Train SH-SACGNN (or an ablation): imitation warm start, then SAC.

    python -m training.train                      # SH-SACGNN, 5 humans, paper schedule
    python -m training.train --resume --out runs/sh-sacgnn_h5_seed0
    python -m training.train --world mujoco --init-from runs/sh-sacgnn_h5_seed0/latest.pt \\
        --rl-episodes 1000 --learning-starts 4000    # physics-aware fine-tuning

The trainer is ``training.sac.trainer.Trainer``; the flags are
``training.sac.config.TrainConfig``'s fields.
"""

from __future__ import annotations

import sys

from training.common.run import run_command
from training.sac.config import parse_args
from training.sac.trainer import Trainer


def main(argv: list[str] | None = None) -> int:
    return run_command(parse_args, Trainer, argv)


if __name__ == "__main__":
    sys.exit(main())
