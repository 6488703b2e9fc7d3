"""Train SARL or RGL the CrowdNav way: imitation of ORCA, then value-based RL.

    python -m training.value_train --variant sarl --n-humans 5
    python -m training.value_train --variant rgl --n-humans 10 --rl-episodes 3000
    python -m training.value_train --resume --out runs/rgl_h10_seed0

The trainer is ``training.value.trainer.ValueTrainer`` (its docstring gives
the protocol); the flags are ``training.value.config.ValueTrainConfig``'s fields.
"""

from __future__ import annotations

import sys

from training.common.run import run_command
from training.value.config import parse_args
from training.value.trainer import ValueTrainer


def main(argv: list[str] | None = None) -> int:
    return run_command(parse_args, ValueTrainer, argv)


if __name__ == "__main__":
    sys.exit(main())
