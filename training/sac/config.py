"""The training config: one typed, frozen dataclass; every field a CLI flag.

    python -m training.train --variant h-sacgnn --n-humans 10 --rl-episodes 5000

tyro turns each field into ``--field-name`` (a bool into ``--flag`` /
``--no-flag``) and the docstring under it into the flag's help.
"""

from __future__ import annotations

import dataclasses

import tyro

from mjcrowd.config import SCENARIOS, SPLIT_SIZE, WORLDS
from mjcrowd.policies.networks import VARIANTS, NetworkConfig
from mjcrowd.rungs import RUNGS, TRAINING_RUNGS, Rung, for_policy, get_rung
from mjcrowd.validation import at_least, choice, non_negative, positive, require
from training.common.run_dir import default_run_dir

DEVICES = ("auto", "cpu", "cuda")
# What ``--resume`` may change: the budget (more RL episodes), the log's grain, the machine, and a fine-tune's
# schedule of what learns (a critic warm-up, then resumed with the actor learning, possibly at its own rate
# over a frozen encoder). Anything else would make the run's logs and checkpoints describe two runs.
RESUMABLE = frozenset({"rl_episodes", "log_interval", "device", "threads",
                       "critic_warmup", "values_only", "freeze_encoder", "actor_lr", "keep_validated"})
# Rules validation can judge a run by (the turn-aware rule needs the observation, not the batched features).
VALIDATION_RULES = ("selection", "mean")


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    variant: str = "sh-sacgnn"
    """sacgnn (current state, no selection), h-sacgnn (history) or sh-sacgnn (history + selection); or
    sh-sacgnn-kd, this project's kinodynamic variant of SH-SACGNN (the robot's heading and last turn in its hidden
    input). Its ``init_from`` may be an SH-SACGNN checkpoint: the new inputs start with zero weights, so it starts
    as that policy (``training.sac.widen``)."""
    n_humans: int = 5
    """Humans in the training and validation env."""
    seed: int = 0
    """Seeds the networks, the exploration noise and the training cases."""
    out: str = ""
    """Run directory: config, logs, checkpoints. Empty: runs/<variant>_h<n_humans>[_<world>]_seed<seed>."""
    resume: bool = False
    """Continue the run in ``out`` from its latest checkpoint. Refused if any other field differs from the run's
    config, except the budget (rl_episodes, log_interval, device, threads) and a fine-tune's schedule of what
    learns (critic_warmup, values_only, freeze_encoder, actor_lr): ``RESUMABLE``."""
    overwrite: bool = False
    """Replace the run in ``out`` (its checkpoints, logs and config are removed first). Without it a fresh start
    into a directory that holds any run file is refused."""
    world: str = "holonomic"
    """World to train and validate in: holonomic (the paper's) or mujoco (physics-aware fine-tuning)."""
    rung: str = ""
    """A ladder rung to train and validate on (``mjcrowd.rungs.RUNGS``: holonomic+footprint, mujoco, +delay,
    +randomised, real, ...) or a training rung (``TRAINING_RUNGS``: unicycle+delay+perception): its world and
    factors. Empty: ``world`` with every factor off. Randomised physics
    is drawn from each training case's own seed, so the test cases' draws are never seen."""
    scenarios: tuple[str, ...] = ()
    """Scenario families to train and validate on (``mjcrowd.config.SCENARIOS``: corridor, doorway, intersection,
    parallel, groups, circle_crossing, ...), cycled over the envs: env i plays family i mod their number. Empty:
    CrowdNav's circle crossing, the paper's."""
    footprint: bool = True
    """With ``--no-footprint`` the rung runs as a 0.3 m policy runs it in evaluation (``rungs.for_policy``): the
    observation's radius stays the benchmark disc's. For fine-tuning a 0.3 m checkpoint on a footprint rung
    (``real``, ``mujoco``) without changing the radius its actor was trained to read."""
    init_from: str = ""
    """A checkpoint to start SAC from; skips imitation. Used to fine-tune. A run's latest.pt brings its critics
    and optimisers; a deploy checkpoint (best.pt, a shipped one) has no critics and needs a way to fit fresh
    ones: ``critic_warmup``, ``value_pretrain_episodes`` or ``values_only``.
    With ``resume`` the run continues from its own latest.pt and this is only kept on record."""
    value_pretrain_episodes: int = 0
    """Fine-tuning from a checkpoint without critics: episodes of the loaded policy (acting as in training, on the
    training rung) whose discounted returns the fresh critics and the selection network regress on first, as the
    imitation stage does with ORCA's; they also seed the replay buffer. TD alone fits fresh critics too slowly."""
    value_pretrain_epochs: int = 10
    """Passes of that regression over the episodes."""
    values_only: bool = False
    """Every SAC update reaches the value networks only (critics and selection network; encoder and actor stay as
    loaded), as the critic warm-up's do: the policy changes through its selection among m samples. SH-SACGNN only."""
    critic_warmup: int = 0
    """Updates that train the value networks alone (critics and selection; encoder and actor held) before full
    SAC updates: fresh critics learn the loaded actor's values first, so its first policy steps follow a fitted Q."""
    freeze_encoder: bool = False
    """Fine-tuning: the encoder takes no step (only the critic, actor and selection heads learn), so the features
    the loaded actor reads stay as they were. Needs ``init_from``."""
    actor_lr: float | None = None
    """The actor's learning rate (default: ``lr``)."""
    actor_anchor: float = 0.0
    """Fine-tuning: weight β of KL(π ‖ π₀) in the actor's loss, π₀ the loaded actor (frozen): the actor moves only
    where the critics' gain outweighs leaving a policy that already works. 0: plain SAC."""
    conservative: float = 0.0
    """Weight w of CQL(H)'s penalty in the critics' loss (``training.sac``): Q is pushed down at actions the replay
    does not hold, so the actor has fewer critic errors to climb. 0: plain SAC critics. On wheels it made the
    anchored fine-tunes collapse (README, runs L–L3)."""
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
    """Learning rate of the imitation stage."""
    # SAC stage (paper: 15k episodes, lr 3e-4, alpha 0.05, gamma 0.99, batch 256, replay 400k).
    rl_episodes: int = 15000
    """Reinforcement-learning episodes."""
    lr: float = 3e-4
    """Learning rate of every SAC optimiser."""
    alpha: float = 0.05
    """Fixed entropy temperature."""
    gamma: float = 0.99
    """Discount factor."""
    batch_size: int = 256
    """Transitions per gradient update (and per imitation step)."""
    replay_size: int = 400_000
    """Replay buffer capacity in transitions."""
    tau: float = 0.005
    """Polyak factor of the target networks."""
    updates_per_step: float = 0.125
    """Gradient updates per environment step (the paper's loop does 1)."""
    n_envs: int = 16
    """Envs stepped together during collection (one batched forward each tick)."""
    val_interval: int = 500
    """Validate on the validation cases every this many RL episodes."""
    val_cases: int = SPLIT_SIZE["val"]
    """Validation cases (the first val_cases of the validation split)."""
    val_rule: str = ""
    """The decision rule validation (and so best.pt) is judged by: selection or mean. Empty: the variant's own
    (selection for SH-SACGNN, mean for the others). On wheels the mean can be the better deploy rule; judge the run
    by the rule it will ship with (training.ship takes it as the deploy rule)."""
    keep_validated: bool = False
    """Also keep the policy of every validation point, as ``validated/episode_<N>.pt`` (a deploy checkpoint like
    best.pt), so that the points can be compared on more cases than validation plays: the best of several
    100-case scores overstates its test score (docs/experiments/targets.md)."""
    log_interval: int = 100
    """Write a training log row every this many RL episodes."""
    device: str = "auto"
    """cpu, cuda, or auto (cuda when available)."""
    threads: int = 2
    """torch CPU threads (the machine's cores)."""

    def __post_init__(self) -> None:
        choice("variant", self.variant, VARIANTS)
        choice("world", self.world, WORLDS)
        if self.rung:
            choice("rung", self.rung, (*RUNGS, *TRAINING_RUNGS))
            rung_world = get_rung(self.rung).world
            require(self.world in ("holonomic", rung_world),
                    f"world {self.world!r} contradicts rung {self.rung!r} (a {rung_world} rung); pass one of them")
            object.__setattr__(self, "world", rung_world)
        require(self.footprint or self.rung, "footprint off applies to a --rung; a bare --world has none")
        choice("device", self.device, DEVICES)
        for scenario in self.scenarios:
            choice("scenarios", scenario, SCENARIOS)
        require(len(set(self.scenarios)) == len(self.scenarios), f"scenarios lists a family twice: {self.scenarios}")
        for name in ("n_humans", "batch_size", "replay_size", "n_envs", "val_interval", "val_cases", "log_interval",
                     "threads"):
            at_least(name, getattr(self, name), 1)
        for name in ("il_episodes", "il_epochs", "rl_episodes", "seed", "learning_starts", "critic_warmup",
                     "value_pretrain_episodes", "value_pretrain_epochs"):
            at_least(name, getattr(self, name), 0)
        for name in ("il_lr", "lr", "updates_per_step"):
            positive(name, getattr(self, name))
        selects = NetworkConfig(variant=self.variant).uses_selection
        require(not self.values_only or selects,
                f"values_only improves the policy through the selection network, which {self.variant} has none of")
        if self.val_rule:
            choice("val_rule", self.val_rule, VALIDATION_RULES)
            require(self.val_rule == "mean" or selects,
                    f"val_rule selection needs a selection network, which {self.variant} has none of")
        if self.actor_lr is not None:
            positive("actor_lr", self.actor_lr)
        require(not self.freeze_encoder or self.init_from,
                "freeze_encoder is for fine-tuning (init_from): imitation and SAC from scratch train the encoder")
        non_negative("actor_anchor", self.actor_anchor)
        require(not self.actor_anchor or self.init_from,
                "actor_anchor keeps a fine-tune close to the actor it loads: it needs init_from")
        require(not (self.actor_anchor and self.values_only),
                "actor_anchor regularises the actor's steps, and values_only takes none")
        non_negative("conservative", self.conservative)
        non_negative("alpha", self.alpha)
        positive("gamma", self.gamma)
        require(self.gamma <= 1, f"gamma must be in (0, 1], got {self.gamma}")
        positive("tau", self.tau)
        require(self.tau <= 1, f"tau must be in (0, 1], got {self.tau}")
        require(self.val_cases <= SPLIT_SIZE["val"],
                f"val_cases must be <= {SPLIT_SIZE['val']} (the validation split), got {self.val_cases}")
        if not self.out:
            # Frozen: the derived directory is set once, so config.json records it.
            object.__setattr__(self, "out", default_run_dir(self.variant, self.n_humans, self.rung or self.world,
                                                            self.seed))

    @property
    def env_rung(self) -> Rung:
        """The rung trained on: ``rung`` (without its footprint under ``--no-footprint``), or ``world`` with
        every factor off."""
        return for_policy(get_rung(self.rung), self.footprint) if self.rung else Rung(self.world, world=self.world)


def parse_args(argv: list[str] | None = None) -> TrainConfig:
    """The config from the command line. Bad values exit with status 2 and a
    message naming the flag (tyro's parse error)."""
    return tyro.cli(TrainConfig, args=argv, prog="python -m training.train",
                    description="Train SH-SACGNN and its ablations: imitation warm start, then SAC.")
