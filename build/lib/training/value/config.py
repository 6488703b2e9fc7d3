"""The SARL/RGL training config: one typed, frozen dataclass; every field a CLI flag.

    python -m training.value_train --variant rgl --n-humans 10 --rl-episodes 3000

Defaults are CrowdNav's schedule (DESIGN.md, "SARL and RGL"); fields left at
None take the variant's value (SARL / RGL), and config.json records what
they resolved to.
"""

from __future__ import annotations

import dataclasses

import tyro

from mjcrowd.config import SPLIT_SIZE, WORLDS
from mjcrowd.policies.lookahead import N_ACTIONS
from mjcrowd.policies.value_networks import VALUE_VARIANTS
from mjcrowd.validation import at_least, choice, positive, require
from training.common.run_dir import default_run_dir

OPTIMIZERS = ("sgd", "adam")
# What ``--resume`` may change: the budget, the log's grain and the machine (``training.common.run_dir``).
RESUMABLE = frozenset({"rl_episodes", "log_interval", "threads"})
# Per variant: (il_episodes, il_lr, optimizer, target_update_interval).
VARIANT_DEFAULTS = {
    "sarl": {"il_episodes": 3000, "il_lr": 0.01, "optimizer": "sgd", "target_update_interval": 50},
    "rgl": {"il_episodes": 2000, "il_lr": 0.001, "optimizer": "adam", "target_update_interval": 1000},
}


@dataclasses.dataclass(frozen=True)
class ValueTrainConfig:
    variant: str = "sarl"
    """sarl (attention value network, constant-velocity humans) or rgl (relational graph + state predictor)."""
    n_humans: int = 5
    """Humans in the training and validation env."""
    seed: int = 0
    """Seeds the networks, the exploration, the batches and the training cases."""
    out: str = ""
    """Run directory: config, logs, checkpoints. Empty: runs/<variant>_h<n_humans>[_<world>]_seed<seed>."""
    resume: bool = False
    """Continue the run in ``out`` from its latest checkpoint. Refused if any other field differs from the run's
    config, except the budget: rl_episodes (epsilon's decay stretches with it), log_interval and threads
    (``RESUMABLE``)."""
    overwrite: bool = False
    """Replace the run in ``out`` (its checkpoints, logs and config are removed first). Without it a fresh start
    into a directory that holds any run file is refused."""
    world: str = "holonomic"
    """World to train and validate in."""
    # Imitation (CrowdNav: SARL 3k ORCA episodes, SGD lr 0.01; RGL 2k, Adam lr 0.001; 50 epochs).
    il_episodes: int | None = None
    """ORCA demonstration episodes (robot invisible); None: SARL 3000, RGL 2000. Successes and collisions are kept."""
    il_safety_space: float = 0.15
    """ORCA safety space of the demonstrator, as CrowdNav's imitation learning."""
    il_epochs: int = 50
    """Passes over the demonstrations, regressing V(s_t) on the discounted return."""
    il_lr: float | None = None
    """Imitation learning rate; None: SARL 0.01, RGL 0.001."""
    optimizer: str | None = None
    """sgd (momentum below) or adam; None: SARL sgd (Adam gave NaNs in users' reports), RGL adam."""
    momentum: float = 0.9
    """SGD momentum."""
    # Value-based RL (CrowdNav: 10k episodes, 100 batches of 100 after each, lr 0.001).
    rl_episodes: int = 10000
    """Reinforcement-learning episodes."""
    rl_lr: float = 0.001
    """Learning rate of the RL stage."""
    gamma: float = 0.9
    """Discount per second at v_pref = 1: a step discounts by gamma^(dt * v_pref), CrowdNav's rule."""
    batch_size: int = 100
    """Transitions per gradient step (imitation and RL)."""
    batches_per_episode: int = 100
    """Gradient steps after each finished RL episode."""
    memory_size: int = 100_000
    """Replay memory capacity in transitions (success and collision episodes only)."""
    epsilon_start: float = 0.5
    """Exploration rate at the first RL episode (uniformly random action among the 81)."""
    epsilon_end: float = 0.1
    """Exploration rate after the decay."""
    epsilon_decay: float = 0.4
    """Fraction of the RL episodes over which epsilon falls linearly (CrowdNav: 4k of 10k)."""
    target_update_interval: int | None = None
    """Copy the value network to the target network every this many RL episodes; None: SARL 50, RGL 1000."""
    planning_depth: int = 1
    """RGL's lookahead depth d (1: one step; SARL must use 1)."""
    planning_width: int = 1
    """RGL's lookahead width w (top-w actions expanded when d > 1)."""
    n_envs: int = 8
    """Envs stepped together during collection (one batched forward per tick)."""
    val_interval: int = 1000
    """Validate on the validation cases every this many RL episodes (and checkpoint)."""
    val_cases: int = SPLIT_SIZE["val"]
    """Validation cases (the first val_cases of the validation split)."""
    log_interval: int = 100
    """Write a training log row every this many RL episodes."""
    threads: int = 1
    """torch CPU threads."""

    def __post_init__(self) -> None:
        choice("variant", self.variant, VALUE_VARIANTS)
        choice("world", self.world, WORLDS)
        for name, value in VARIANT_DEFAULTS[self.variant].items():
            if getattr(self, name) is None:
                # Frozen: the resolved value is set once, so config.json records it.
                object.__setattr__(self, name, value)
        choice("optimizer", self.optimizer, OPTIMIZERS)
        for name in ("n_humans", "batch_size", "memory_size", "n_envs", "val_interval", "val_cases", "log_interval",
                     "threads", "target_update_interval", "planning_depth", "planning_width"):
            at_least(name, getattr(self, name), 1)
        for name in ("il_episodes", "il_epochs", "rl_episodes", "seed", "batches_per_episode"):
            at_least(name, getattr(self, name), 0)
        for name in ("il_lr", "rl_lr", "gamma"):
            positive(name, getattr(self, name))
        require(self.gamma <= 1, f"gamma must be in (0, 1], got {self.gamma}")
        require(0 <= self.momentum < 1, f"momentum must be in [0, 1), got {self.momentum}")
        for name in ("epsilon_start", "epsilon_end", "epsilon_decay"):
            value = getattr(self, name)
            require(0 <= value <= 1, f"{name} must be in [0, 1], got {value}")
        require(self.planning_width <= N_ACTIONS, f"planning_width must be <= {N_ACTIONS}, got {self.planning_width}")
        require(self.variant == "rgl" or self.planning_depth == 1,
                "planning_depth > 1 is RGL's lookahead; SARL plans one step")
        require(self.val_cases <= SPLIT_SIZE["val"],
                f"val_cases must be <= {SPLIT_SIZE['val']} (the validation split), got {self.val_cases}")
        if not self.out:
            # Frozen: the derived directory is set once, so config.json records it.
            object.__setattr__(self, "out", default_run_dir(self.variant, self.n_humans, self.world, self.seed))

    def epsilon(self, episode: int) -> float:
        """Exploration rate for an episode starting after ``episode`` RL episodes."""
        decay = self.epsilon_decay * self.rl_episodes
        if decay <= 0:
            return self.epsilon_end
        fraction = min(episode / decay, 1.0)
        return self.epsilon_start + (self.epsilon_end - self.epsilon_start) * fraction


def parse_args(argv: list[str] | None = None) -> ValueTrainConfig:
    """The config from the command line; bad values exit with status 2 naming the flag."""
    return tyro.cli(ValueTrainConfig, args=argv, prog="python -m training.value_train",
                    description="Train SARL or RGL: imitation of ORCA, then value-based RL (CrowdNav's protocol).")
