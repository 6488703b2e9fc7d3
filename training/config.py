"""The training config: one typed, frozen dataclass; every field a CLI flag.

    python -m training.train --variant h-sacgnn --n-humans 10 --rl-episodes 5000
"""

from __future__ import annotations

import argparse
import dataclasses
import typing


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    variant: str = "sh-sacgnn"
    """sacgnn (current state, no selection), h-sacgnn (history) or sh-sacgnn (history + selection)."""
    n_humans: int = 5
    """Humans in the training and validation env."""
    seed: int = 0
    """Seeds the networks, the exploration noise and the training cases."""
    out: str = "runs/sh-sacgnn_h5_seed0"
    """Run directory: config, logs, checkpoints."""
    resume: bool = False
    """Continue the run in ``out`` from its latest checkpoint."""
    world: str = "holonomic"
    """World to train and validate in: holonomic (the paper's) or mujoco (physics-aware fine-tuning)."""
    init_from: str = ""
    """A training checkpoint (a run's latest.pt) to start SAC from; skips imitation. Used to fine-tune.
    With ``resume`` the run continues from its own latest.pt and this is only kept on record."""
    learning_starts: int = 0
    """Env steps to collect before the first update (fills an empty replay buffer when fine-tuning)."""
    # Imitation stage (paper: 2k ORCA demonstration episodes, lr 1e-3).
    il_episodes: int = 2000
    """ORCA demonstration episodes (safety space below, robot invisible)."""
    il_safety_space: float = 0.15
    """ORCA safety space of the demonstrator, as CrowdNav's imitation learning."""
    il_epochs: int = 20
    """Passes of supervised learning over the demonstrations."""
    il_lr: float = 1e-3
    # SAC stage (paper: 15k episodes, lr 3e-4, alpha 0.05, gamma 0.99, batch 256, replay 400k).
    rl_episodes: int = 15000
    """Reinforcement-learning episodes."""
    lr: float = 3e-4
    alpha: float = 0.05
    """Fixed entropy temperature."""
    gamma: float = 0.99
    batch_size: int = 256
    replay_size: int = 400_000
    tau: float = 0.005
    """Polyak factor of the target networks."""
    updates_per_step: float = 0.125
    """Gradient updates per environment step (the paper's loop does 1)."""
    n_envs: int = 16
    """Envs stepped together during collection (one batched forward each tick)."""
    val_interval: int = 500
    """Validate on the validation cases every this many RL episodes."""
    val_cases: int = 100
    """Validation cases (seeds 0..val_cases-1; the CrowdNav split has 100)."""
    log_interval: int = 100
    """Write a training log row every this many RL episodes."""
    device: str = "auto"
    """cpu, cuda, or auto (cuda when available)."""
    threads: int = 2
    """torch CPU threads (the machine's cores)."""

    def __post_init__(self) -> None:
        from mjcrowd.policies.networks import VARIANTS

        if self.variant not in VARIANTS:
            raise ValueError(f"unknown variant {self.variant!r}; choose one of {', '.join(VARIANTS)}")
        positive = ("n_humans", "batch_size", "replay_size", "n_envs", "val_interval", "val_cases", "log_interval",
                    "threads")
        for name in positive:
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        from mjcrowd.config import WORLDS

        if self.world not in WORLDS:
            raise ValueError(f"unknown world {self.world!r}; choose one of {', '.join(WORLDS)}")
        for name in ("il_episodes", "il_epochs", "rl_episodes", "seed", "learning_starts"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not 0 < self.gamma <= 1:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma}")
        if not 0 < self.tau <= 1:
            raise ValueError(f"tau must be in (0, 1], got {self.tau}")
        if self.updates_per_step <= 0:
            raise ValueError(f"updates_per_step must be positive, got {self.updates_per_step}")
        if self.val_cases > 100:
            raise ValueError(f"val_cases must be <= 100 (the validation split), got {self.val_cases}")
        if self.device not in ("auto", "cpu", "cuda"):
            raise ValueError(f"device must be auto, cpu or cuda, got {self.device!r}")


def _field_docs() -> dict[str, str]:
    """Docstrings written under each field (as cleanrl/tyro read them)."""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(TrainConfig))
    body = tree.body[0].body
    docs = {}
    for node, after in zip(body, body[1:]):
        if isinstance(node, ast.AnnAssign) and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant):
            docs[node.target.id] = str(after.value.value)
    return docs


def parse_args(argv: list[str] | None = None) -> TrainConfig:
    parser = argparse.ArgumentParser(prog="python -m training.train", description="Train SH-SACGNN and its ablations.")
    docs = _field_docs()
    hints = typing.get_type_hints(TrainConfig)
    for field in dataclasses.fields(TrainConfig):
        flag = "--" + field.name.replace("_", "-")
        kind = hints[field.name]
        help_text = f"{docs.get(field.name, '')} (default: {field.default})"
        # The run directory defaults to a name built from variant, humans, seed.
        default = None if field.name == "out" else field.default
        if kind is bool:
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=default, help=help_text)
        else:
            parser.add_argument(flag, type=kind, default=default, help=help_text)
    values = vars(parser.parse_args(argv))
    if values["out"] is None:
        world = "" if values["world"] == "holonomic" else f"_{values['world']}"
        values["out"] = f"runs/{values['variant']}_h{values['n_humans']}{world}_seed{values['seed']}"
    return TrainConfig(**values)
