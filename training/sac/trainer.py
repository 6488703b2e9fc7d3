"""The SAC trainer: imitation warm start, then SAC, in one run directory.

A run directory holds ``config.json``, ``train.csv`` and ``validation.csv``,
TensorBoard events under ``tb/`` (per-epoch imitation losses under
``tb/imitation/``), ``latest.pt`` (+ ``replay.npz``) for ``--resume``,
``best.pt`` (best validation success, small: no critics) and
``learning_curve.png`` (``training.common.run_dir``).

The same seed and config on the same machine give the same logs (wall times
aside) and weights. ``--resume`` continues from ``latest.pt``: the logs are cut
back to its episode, so the rows an interrupted run wrote after its last
checkpoint are written once, by the resumed run.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections import deque
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from mjcrowd.config import HISTORY_LEN
from mjcrowd.policies.checkpoint import (CheckpointError, load_checkpoint, network_config_from_dict,
                                       network_config_to_dict, save_checkpoint)
from mjcrowd.policies.decision_rules import default_rule
from mjcrowd.policies.features import inputs_and_mask
from mjcrowd.policies.networks import InputSpec, NetworkConfig
from training.common import run_dir
from training.common.episodes import outcome_rates, validation_seeds
from training.common.run import TrainingRun
from training.sac.agent import SacAgent
from training.sac.collector import VecCollector
from training.sac.config import RESUMABLE, TrainConfig
from training.sac.imitation import collect_demonstrations, pretrain
from training.sac.replay import ReplayBuffer
from training.sac.widen import can_widen, widen_weights

# Validation decisions draw from their own stream, the same at every validation.
_VALIDATION_SEED = 12345
# Log columns that measure wall-clock time: the only ones that differ between
# two runs of the same seed and config.
TIMING_COLUMNS = ("wall_time", "demo_collect_s", "collect_s", "update_s")


class Trainer(TrainingRun):
    RESUMABLE = RESUMABLE

    def __init__(self, config: TrainConfig) -> None:
        super().__init__(config)
        torch.set_num_threads(config.threads)
        device = "cuda" if config.device == "auto" and torch.cuda.is_available() else config.device
        self.device = "cpu" if device == "auto" else device
        rung = config.env_rung
        base = {"n_humans": config.n_humans, "history_len": HISTORY_LEN, **rung.env_kwargs()}
        # A mix of scenario families: one env kwargs per family, cycled over the envs.
        self.env_kwargs = [{**base, "scenario": name} for name in config.scenarios] if config.scenarios else base
        # What checkpoints record: plain values only (they load with weights_only); the
        # rung's factor configs are named by the rung. The footprint sets the trained radius.
        self.env_record = {"n_humans": config.n_humans, "history_len": HISTORY_LEN, "world": rung.world,
                           "footprint": rung.footprint, "rung": config.rung or rung.world,
                           **({"scenarios": list(config.scenarios)} if config.scenarios else {})}
        self.network_config = NetworkConfig(variant=config.variant, n_humans=config.n_humans)
        # Seeded before the networks are built: their initial weights come from torch's global stream
        # (which the SAC updates draw from as well).
        torch.manual_seed(config.seed)
        self.agent = SacAgent(self.network_config, config.lr, config.alpha, config.gamma, config.tau, self.device,
                              conservative=config.conservative)
        self.agent.set_lr(config.lr, config.actor_lr)
        if config.freeze_encoder:
            self.agent.freeze_encoder()
        self.rng = np.random.default_rng(config.seed)
        self.generator = torch.Generator().manual_seed(config.seed)
        net = self.network_config
        agents_shape = (config.n_humans + 1 + net.obstacle_nodes, net.history_len, net.vector_size)
        self.replay = ReplayBuffer(config.replay_size, agents_shape,
                                   masked=rung.perception is not None or net.obstacle_nodes > 0,
                                   hidden_dim=net.hidden_dim)

    # -- run directory, checkpoints -------------------------------------------

    def _check_inputs(self) -> None:
        if self.config.init_from and not Path(self.config.init_from).is_file():
            raise CheckpointError(f"--init-from {self.config.init_from} does not exist")

    def prepare(self) -> None:
        super().prepare()
        if self.config.init_from and not self.config.resume:
            # Resuming a fine-tuning run continues it; it does not start it again.
            self._start_from(Path(self.config.init_from))

    def _check_network(self, path: Path, payload: dict) -> None:
        # The crowd size is not in the weights (attention takes any number of
        # humans): a run may start from a checkpoint of another size, a curriculum.
        theirs = {**payload["network"], "n_humans": self.network_config.n_humans}
        if theirs != network_config_to_dict(self.network_config):
            raise CheckpointError(f"{path} was trained with another network config: {payload['network']}")

    def _start_from(self, path: Path) -> None:
        """Fine-tuning: the networks, targets and optimisers of another run;
        fresh counters and an empty replay buffer (its data came from another
        world). Validating first makes episode 0 the starting point, so
        ``best.pt`` is only replaced by a policy that does better here."""
        payload = load_checkpoint(path, map_location=self.device)
        if "training" in payload:
            self._check_network(path, payload)
            self.agent.load_state_dict(payload["training"]["agent"])
        else:
            self._start_from_deploy_checkpoint(path, payload)
        self.agent.set_lr(self.config.lr, self.config.actor_lr)  # the loaded optimiser state carries the old rates
        # The anchor is the actor this run starts from (not one a loaded run may have had).
        if self.config.actor_anchor:
            self.agent.anchor_actor(self.config.actor_anchor)
        else:
            self.agent.drop_anchor()
        self.state["stage"] = "rl"
        val = self.validate()
        self.state["best_success"] = val["success"]
        print(f"starting from {path}: validation in the {self.config.rung or self.config.world} world {val}", file=sys.stderr)
        self.checkpoint(best=True)

    def _start_from_deploy_checkpoint(self, path: Path, payload: dict) -> None:
        """The encoder, actor and selection network of a checkpoint without
        critics; the critics keep their fresh weights, with fresh optimisers,
        and need a way to learn before the actor follows them."""
        c = self.config
        if not (c.critic_warmup or c.values_only or c.value_pretrain_episodes):
            raise CheckpointError(f"{path} is not a training checkpoint (it has no critics); pass a run's "
                                  "latest.pt, or start fresh critics on its actor with --critic-warmup N, "
                                  "--value-pretrain-episodes N or --values-only")
        weights = payload["model"]
        loaded = dataclasses.replace(network_config_from_dict(payload["network"]),
                                     n_humans=self.network_config.n_humans)  # as _check_network: not in the weights
        if can_widen(loaded, self.network_config):
            # The variant starts as the SH-SACGNN policy it loads: zero weights on its new inputs.
            weights = widen_weights(weights, loaded, self.network_config)
        else:
            self._check_network(path, payload)
        fresh = self.agent.model.state_dict()
        missing = [k for k in fresh if k not in weights and not k.startswith("critic.")]
        if missing:
            raise CheckpointError(f"{path} lacks {len(missing)} policy weights (e.g. {missing[0]})")
        self.agent.model.load_state_dict({**fresh, **weights})
        self.agent.sync_target()
        if self.config.value_pretrain_episodes:
            self._pretrain_values()

    def _pretrain_values(self) -> None:
        """The loaded policy's own episodes on this rung, acting as in training;
        the critics and the selection network regress their discounted returns."""
        c = self.config
        t0 = time.time()
        inputs = self.network_config.inputs
        demonstrator = _SingleObservation(self._act(False, self.generator), inputs, self.replay.masked)
        demos, returns, outcomes = collect_demonstrations(
            self.env_kwargs, c.value_pretrain_episodes, 0.0, inputs, c.gamma, self.rng, demonstrator=demonstrator)
        collect_s = time.time() - t0
        for start in range(0, len(returns), 4096):
            self.replay.add(**{k: v[start:start + 4096] for k, v in demos.items()})
        self.state["env_steps"] += len(returns)
        history = pretrain(self.agent, demos, returns, c.value_pretrain_epochs, c.lr, c.batch_size, self.rng,
                           values_only=True)
        self.train_log.write({"stage": "value_pretrain", "episodes": 0, "env_steps": len(returns), "updates": 0,
                              "wall_time": round(self._wall(), 1), "demo_collect_s": round(collect_s, 1),
                              **{f"demo_{k}": v / c.value_pretrain_episodes for k, v in outcomes.items()},
                              **{k: v for k, v in history[-1].items() if k != "epoch"}})
        print(f"value pre-training: {len(returns)} steps of the loaded policy ({outcomes}), "
              f"loss {history[0]['il_value']:.3f} -> {history[-1]['il_value']:.3f}", file=sys.stderr)

    def _restore(self, latest: Path, payload: dict) -> None:
        self._check_network(latest, payload)
        saved = payload["training"]
        self.agent.load_state_dict(saved["agent"])
        self.agent.set_lr(self.config.lr, self.config.actor_lr)  # the config's rates (the same, unless changed)
        # Generator states are CPU byte tensors, wherever map_location put the rest.
        self.generator.set_state(saved["torch_rng"].cpu())
        if "torch_global_rng" in saved:  # checkpoints from before it was kept restart torch's stream
            torch.set_rng_state(saved["torch_global_rng"].cpu())
        self._load_replay(latest, saved.get("replay_added"))

    def _load_replay(self, latest: Path, expected: int | None) -> None:
        """The buffer that belongs to ``latest``. The two files are written one
        after the other (replay first), so a crash between them leaves a buffer
        ahead of the checkpoint: its newest transitions are dropped. A buffer
        behind the checkpoint cannot be repaired."""
        replay = self.out / run_dir.REPLAY_FILE
        if not replay.exists():
            if expected:
                raise CheckpointError(f"{latest} was saved with {expected} replay transitions added "
                                      f"but {replay} is missing")
            return
        self.replay.load(replay)
        if expected is None:  # a checkpoint from before the counter: nothing to check against
            return
        ahead = self.replay.added - expected
        if ahead < 0:
            raise CheckpointError(f"{replay} ({self.replay.added} transitions added) is older than {latest} "
                                  f"({expected}); the two files are not from the same checkpoint")
        if ahead > 0:
            lost = self.replay.rewind(ahead)
            print(f"{replay} was written after {latest}: dropped its {ahead} newer transitions"
                  + (f" (they had overwritten {lost} older ones)" if lost else ""), file=sys.stderr)

    def _save_checkpoints(self, training: dict, best: dict | None) -> None:
        base = {"network": network_config_to_dict(self.network_config), "env": self.env_record}
        self.replay.save(self.out / run_dir.REPLAY_FILE)
        save_checkpoint(self.out / run_dir.LATEST_FILE, {
            **base, "model": self.agent.model.state_dict(),
            "training": {"agent": self.agent.state_dict(), **training, "torch_rng": self.generator.get_state(),
                         "torch_global_rng": torch.get_rng_state(), "replay_added": self.replay.added},
        })
        if best is not None:
            # Inference needs the encoder, actor and selection network only.
            save_checkpoint(self.out / run_dir.BEST_FILE, {**self._deploy_payload(), **best})

    # -- decisions, validation --------------------------------------------------

    def _act(self, deterministic: bool, generator):
        def act(observations, agents, hidden, mask):
            out = self.agent.model.decide(torch.from_numpy(agents).to(self.device),
                                          torch.from_numpy(hidden).to(self.device), deterministic, generator,
                                          mask=None if mask is None else torch.from_numpy(mask).to(self.device))
            return out["action"].cpu().numpy()
        return act

    def validate(self) -> dict:
        """The first ``val_cases`` validation cases with the deployable policy."""
        n = self.config.val_cases
        collector = VecCollector(self.env_kwargs, min(self.config.n_envs, n), self.network_config.inputs)
        collector.start(n, self.rng, validation_seeds(n))
        rule = self.config.val_rule or default_rule(self.network_config.uses_selection)
        act = self._act(rule == "mean", torch.Generator().manual_seed(_VALIDATION_SEED))
        results = []
        while collector.active:
            results.extend(collector.tick(act)[1])
        row = self.log_validation(results)
        if self.config.keep_validated:
            self._save_validated(row["success"])
        return row

    def _deploy_payload(self) -> dict:
        """What a deploy checkpoint holds: the configs and the encoder, actor and selection network."""
        weights = {k: v for k, v in self.agent.model.state_dict().items() if not k.startswith("critic.")}
        return {"network": network_config_to_dict(self.network_config), "env": self.env_record, "model": weights}

    def _save_validated(self, success: float) -> None:
        folder = self.out / run_dir.VALIDATED_DIR
        folder.mkdir(exist_ok=True)
        episodes = self.state["episodes"]
        save_checkpoint(folder / f"episode_{episodes:05d}.pt",
                        {**self._deploy_payload(), "validation": success, "episodes": episodes})

    # -- stages -----------------------------------------------------------------

    def imitation(self) -> None:
        c = self.config
        if c.il_episodes == 0:
            self.state["stage"] = "rl"
            return
        t0 = time.time()
        demos, returns, outcomes = collect_demonstrations(
            self.env_kwargs, c.il_episodes, c.il_safety_space, self.network_config.inputs, c.gamma, self.rng)
        collect_s = time.time() - t0
        for start in range(0, len(returns), 4096):
            self.replay.add(**{k: v[start:start + 4096] for k, v in demos.items()})
        history = pretrain(self.agent, demos, returns, c.il_epochs, c.il_lr, c.batch_size, self.rng)
        self.log_imitation_epochs(history)
        self.state["stage"] = "rl"
        val = self.validate()
        self.state["best_success"] = val["success"]
        self.train_log.write({"stage": "imitation", "episodes": 0, "env_steps": len(returns), "updates": 0,
                              "wall_time": round(self._wall(), 1), "demo_collect_s": round(collect_s, 1),
                              **{f"demo_{k}": v / c.il_episodes for k, v in outcomes.items()},
                              **{k: v for k, v in history[-1].items() if k != "epoch"}})
        print(f"imitation: {len(returns)} demo steps ({outcomes}), validation {val}", file=sys.stderr)
        self.checkpoint(best=True)

    def reinforcement(self) -> None:
        c = self.config
        remaining = c.rl_episodes - self.state["episodes"]
        if remaining <= 0:
            return
        collector = VecCollector(self.env_kwargs, min(c.n_envs, remaining), self.network_config.inputs)
        collector.start(remaining, self.rng)
        act = self._act(False, self.generator)
        recent = deque(maxlen=c.log_interval)
        losses: dict[str, list[float]] = {}
        owed = 0.0  # fractional updates carried between ticks
        bar = tqdm(total=c.rl_episodes, initial=self.state["episodes"], desc=f"SAC {c.variant}", unit="ep")
        tick_time = update_time = 0.0
        while collector.active:
            t0 = time.time()
            transitions, finished = collector.tick(act)
            self.replay.add(**transitions)
            steps = len(transitions["reward"])
            self.state["env_steps"] += steps
            t1 = time.time()
            if self.replay.size >= max(c.batch_size, c.learning_starts):
                owed += steps * c.updates_per_step
            while owed >= 1.0:
                batch = self.replay.sample(c.batch_size, self.rng)
                values_only = c.values_only or self.state["updates"] < c.critic_warmup
                update = self.agent.update_critics if values_only else self.agent.update
                for k, v in update(batch).items():
                    losses.setdefault(k, []).append(v)
                self.state["updates"] += 1
                owed -= 1.0
            tick_time += t1 - t0
            update_time += time.time() - t1
            for result in finished:
                self.state["episodes"] += 1
                recent.append(result)
                bar.update(1)
                episodes = self.state["episodes"]
                if episodes % c.log_interval == 0:
                    self._log_train(recent, losses, tick_time, update_time)
                    losses, tick_time, update_time = {}, 0.0, 0.0
                if episodes % c.val_interval == 0 or episodes == c.rl_episodes:
                    self.validate_and_checkpoint(bar)
        bar.close()

    def _log_train(self, recent, losses, tick_time, update_time) -> None:
        rates = outcome_rates(list(recent))
        row = {"stage": "rl", "episodes": self.state["episodes"], "env_steps": self.state["env_steps"],
               "updates": self.state["updates"], "wall_time": round(self._wall(), 1),
               "return": float(np.mean([r.episode_return for r in recent])), **rates,
               **{f"loss_{k}": float(np.mean(v)) for k, v in losses.items()},
               "collect_s": round(tick_time, 2), "update_s": round(update_time, 2)}
        self.train_log.write(row)
        charts = {"return", *rates}
        self.write_row_scalars(row, charts)


class _SingleObservation:
    """A batched ``act(observations, agents, hidden, mask)`` as a policy of one
    observation (what ``collect_demonstrations`` steps)."""

    def __init__(self, act, inputs: InputSpec, masked: bool) -> None:
        self._act, self._inputs, self._masked = act, inputs, masked

    def act(self, observation):
        agents, hidden, mask = inputs_and_mask([observation], self._inputs, self._masked)
        return self._act([observation], agents, hidden, mask)[0]
