"""The SARL/RGL trainer, CrowdNav's way: imitation of ORCA, then value-based RL.

1. **Imitation.** ORCA (safety space 0.15, robot invisible) plays
   ``il_episodes`` training cases; the success and collision episodes become
   the demonstrations and fill the replay memory. V(s_t) regresses on the
   discounted return Σ_k γ̄^k r_{t+k}, γ̄ = γ^(dt·v_pref), with CrowdNav's
   reward (the env's ``reward="crowdnav"``). RGL's state predictor regresses
   on the humans' true next states.
2. **RL.** The planner (``mjcrowd.policies.value_policy``) acts ε-greedily
   (a random one of the 81 actions with probability ε, 0.5 → 0.1 over the
   first ``epsilon_decay`` of the episodes) in ``n_envs`` envs at once; each
   finished success or collision episode enters the memory, then
   ``batches_per_episode`` batches regress V(s) on r + γ̄·(1 − done)·V'(s'),
   V' the target network (copied every ``target_update_interval`` episodes).
   RGL's predictor takes an MSE step on every batch. The targets are computed
   at batch time with a done mask; RGL's code has none (the value past a
   collision or the goal leaks into the target), CrowdNav's SARL computes
   them once at insertion with the target network of that moment.

A run directory holds ``config.json``, ``train.csv``, ``validation.csv``,
TensorBoard events under ``tb/`` (imitation epochs under ``tb/imitation/``),
``latest.pt`` (with the memory and optimiser state, for ``--resume``),
``best.pt`` (best validation success, inference only) and
``learning_curve.png``. ``python -m training.ship RUN`` ships ``best.pt``.
"""

from __future__ import annotations

import copy
import sys
import time
from collections import deque
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from mjcrowd.config import CONTROL_DT, CrowdNavReward
from mjcrowd.policies.checkpoint import CheckpointError, save_checkpoint
from mjcrowd.policies.lookahead import N_ACTIONS, R_VPREF, PlannerConfig, propagate_humans
from mjcrowd.policies.orca import OrcaPolicy
from mjcrowd.policies.value_networks import VALUE_FORMAT, ValueModel, ValueNetworkConfig
from mjcrowd.policies.value_policy import UNIT_ACTIONS, q_values
from training.common import run_dir
from training.common.episodes import discounted_returns, outcome_rates, validation_seeds
from training.common.run import TrainingRun
from training.value.collector import FIELDS, EpisodeCollector
from training.value.config import RESUMABLE, ValueTrainConfig
from training.value.memory import ValueMemory

TIMING_COLUMNS = ("wall_time", "demo_collect_s", "collect_s", "update_s", "episodes_per_s")


class ValueTrainer(TrainingRun):
    RESUMABLE = RESUMABLE
    CHECKPOINT_FORMAT = VALUE_FORMAT

    def __init__(self, config: ValueTrainConfig) -> None:
        super().__init__(config)
        c = config
        torch.set_num_threads(c.threads)
        self.env_kwargs = {"n_humans": c.n_humans, "world": c.world, "reward": "crowdnav", "history_len": 1}
        self.network_config = ValueNetworkConfig(variant=c.variant, n_humans=c.n_humans)
        self.planner = PlannerConfig(gamma=c.gamma, dt=CONTROL_DT, depth=c.planning_depth, width=c.planning_width,
                                     reward=CrowdNavReward())
        torch.manual_seed(c.seed)  # initial weights
        self.model = ValueModel(self.network_config, self.planner)
        self.target = copy.deepcopy(self.model.network).requires_grad_(False)
        self.optimizers = self._optimizers(c.il_lr)
        self.rng = np.random.default_rng(c.seed)
        self.memory = ValueMemory(c.memory_size, c.n_humans)

    def _optimizers(self, lr: float) -> dict[str, torch.optim.Optimizer]:
        def make(params):
            if self.config.optimizer == "sgd":
                return torch.optim.SGD(params, lr=lr, momentum=self.config.momentum)
            return torch.optim.Adam(params, lr=lr)

        optimizers = {"value": make(self.model.network.parameters())}
        if self.model.predictor is not None:
            optimizers["predictor"] = make(self.model.predictor.parameters())
        return optimizers

    def _set_lr(self, lr: float) -> None:
        for optimizer in self.optimizers.values():
            for group in optimizer.param_groups:
                group["lr"] = lr

    # -- run directory, checkpoints -------------------------------------------

    def _base_payload(self) -> dict:
        return {"network": self.network_config.to_dict(), "planner": self.planner.to_dict(), "env": self.env_kwargs}

    def _restore(self, latest: Path, payload: dict) -> None:
        if payload["network"] != self.network_config.to_dict() or payload.get("planner") != self.planner.to_dict():
            raise CheckpointError(f"{latest} was trained with another network or planner config: "
                                  f"{payload['network']}, {payload.get('planner')}")
        saved = payload["training"]
        self.model.load_state_dict(payload["model"])
        self.target.load_state_dict(saved["target"])
        self._set_lr(self.config.rl_lr)  # a latest.pt is written after imitation: RL's rate
        for name, optimizer in self.optimizers.items():
            optimizer.load_state_dict(saved["optimizers"][name])
        self.memory.load_state_dict(saved["memory"])
        torch.set_rng_state(saved["torch_rng"].cpu())

    def _save_checkpoints(self, training: dict, best: dict | None) -> None:
        save_checkpoint(self.out / run_dir.LATEST_FILE, {
            **self._base_payload(), "model": self.model.state_dict(),
            "training": {"target": self.target.state_dict(),
                         "optimizers": {k: o.state_dict() for k, o in self.optimizers.items()},
                         "memory": self.memory.state_dict(), **training, "torch_rng": torch.get_rng_state()},
        }, format=VALUE_FORMAT)
        if best is not None:
            save_checkpoint(self.out / run_dir.BEST_FILE, {**self._base_payload(), "model": self.model.state_dict(),
                                                           **best}, format=VALUE_FORMAT)

    # -- decisions, validation --------------------------------------------------

    def _target_values(self, robot: np.ndarray, humans: np.ndarray) -> np.ndarray:
        return self.model.evaluate(robot, humans, network=self.target)

    def _planner_act(self, epsilon: float):
        """ε-greedy over the 81 actions for every active env: one batched plan."""
        def act(observations, robot, humans, mask):
            index = q_values(self.model, robot, humans, None if mask.all() else mask).argmax(1)
            if epsilon > 0:
                explore = self.rng.random(len(index)) < epsilon
                index = np.where(explore, self.rng.integers(0, N_ACTIONS, len(index)), index)
            return UNIT_ACTIONS[index] * (robot[:, R_VPREF:R_VPREF + 1] * self.planner.dt)
        return act

    def validate(self) -> dict:
        """The first ``val_cases`` validation cases, greedy."""
        n = self.config.val_cases
        collector = EpisodeCollector(self.env_kwargs, min(self.config.n_envs, n))
        collector.start(n, self.rng, validation_seeds(n))
        self.model.eval()
        results = [e.result for e in collector.run(self._planner_act(0.0))]
        collector.close()
        return self.log_validation(results)

    # -- learning ---------------------------------------------------------------

    def _step(self, batch: dict[str, np.ndarray], value_target: np.ndarray) -> dict[str, float]:
        """One gradient step of the value network (and of RGL's predictor)."""
        losses = {}
        value = self.model.network(*self.model.inputs(batch["robot"], batch["humans"]))
        value_target = torch.from_numpy(np.asarray(value_target, np.float32))
        loss = torch.nn.functional.mse_loss(value, value_target)
        self.optimizers["value"].zero_grad()
        loss.backward()
        self.optimizers["value"].step()
        losses["value"] = loss.item()
        if self.model.predictor is not None:
            constant_velocity = torch.from_numpy(propagate_humans(batch["humans"], self.planner.dt).astype(np.float32))
            predicted = constant_velocity + self.model.correction(batch["robot"], batch["humans"])
            loss = torch.nn.functional.mse_loss(predicted, torch.from_numpy(batch["next_humans"]))
            self.optimizers["predictor"].zero_grad()
            loss.backward()
            self.optimizers["predictor"].step()
            losses["predictor"] = loss.item()
        return losses

    def _update_target(self) -> None:
        self.target.load_state_dict(self.model.network.state_dict())
        self.memory.refresh(self._target_values)

    def _rl_step(self) -> dict[str, float]:
        batch = self.memory.sample(self.config.batch_size, self.rng)
        # The target network's V'(s'), cached in the memory; the done mask: no
        # value after a collision or the goal (RGL's target loop has none).
        value_target = (batch["reward"] + self.planner.discount(batch["robot"][:, R_VPREF])
                        * (1 - batch["terminated"]) * batch["bootstrap"])
        return self._step(batch, value_target)

    # -- stages -----------------------------------------------------------------

    def imitation(self) -> None:
        c = self.config
        self.state["stage"] = "rl"
        if c.il_episodes == 0:
            self._set_lr(c.rl_lr)
            return
        t0 = time.time()
        collector = EpisodeCollector(self.env_kwargs, min(c.n_envs, c.il_episodes))
        collector.start(c.il_episodes, self.rng)
        demonstrator = OrcaPolicy(safety_space=c.il_safety_space, dt=self.planner.dt)
        bar = tqdm(total=c.il_episodes, desc="demonstrations", unit="ep")
        episodes = []
        while collector.active:
            finished = collector.tick(lambda obs, *_: np.stack([demonstrator.act(o) for o in obs]))[1]
            episodes.extend(finished)
            bar.update(len(finished))
        bar.close()
        collector.close()
        collect_s = time.time() - t0
        outcomes = outcome_rates([e.result for e in episodes])
        kept = [e for e in episodes if e.kept]
        if not kept:
            raise ValueError(f"none of the {c.il_episodes} ORCA demonstrations succeeded or collided: "
                             "nothing to imitate")
        demos = {name: np.concatenate([e.transitions[name] for e in kept]) for name in FIELDS}
        # v_pref is the same in every case: one discount for all.
        discount = float(self.planner.discount(demos["robot"][0, R_VPREF]))
        returns = np.concatenate([discounted_returns(e.transitions["reward"], discount) for e in kept])
        history = self._fit_demonstrations(demos, returns)
        self._update_target()
        self.memory.add(demos, self._target_values)
        self._set_lr(c.rl_lr)
        self.log_imitation_epochs(history)
        val = self.validate()
        self.state["best_success"] = val["success"]
        self.train_log.write({"stage": "imitation", "episodes": 0, "env_steps": len(returns), "updates": 0,
                              "wall_time": round(self._wall(), 1), "demo_collect_s": round(collect_s, 1),
                              **{f"demo_{k}": v for k, v in outcomes.items()},
                              **{f"loss_{k}": v for k, v in (history[-1] if history else {}).items() if k != "epoch"}})
        print(f"imitation: {len(kept)} of {len(episodes)} demonstrations kept ({len(returns)} steps), "
              f"validation {val}", file=sys.stderr)
        self.checkpoint(best=True)

    def _fit_demonstrations(self, demos: dict[str, np.ndarray], returns: np.ndarray) -> list[dict]:
        c = self.config
        n = len(returns)
        size = min(c.batch_size, n)
        history = []
        self.model.train()
        for epoch in tqdm(range(c.il_epochs), desc="imitation", unit="epoch"):
            order = self.rng.permutation(n)
            sums: dict[str, float] = {}
            batches = 0
            for start in range(0, n - size + 1, size):
                index = order[start:start + size]
                for k, v in self._step({k: a[index] for k, a in demos.items()}, returns[index]).items():
                    sums[k] = sums.get(k, 0.0) + v
                batches += 1
            history.append({"epoch": epoch, **{k: v / batches for k, v in sums.items()}})
        return history

    def reinforcement(self) -> None:
        c = self.config
        remaining = c.rl_episodes - self.state["episodes"]
        if remaining <= 0:
            return
        collector = EpisodeCollector(self.env_kwargs, min(c.n_envs, remaining))
        collector.start(remaining, self.rng)
        recent = deque(maxlen=c.log_interval)
        losses: dict[str, list[float]] = {}
        bar = tqdm(total=c.rl_episodes, initial=self.state["episodes"], desc=f"RL {c.variant}", unit="ep")
        collect_time = update_time = 0.0
        while collector.active:
            t0 = time.time()
            steps, finished = collector.tick(self._planner_act(c.epsilon(self.state["episodes"])))
            self.state["env_steps"] += steps
            t1 = time.time()
            collect_time += t1 - t0
            for episode in finished:
                self.state["episodes"] += 1
                recent.append(episode.result)
                t2 = time.time()
                if episode.kept:
                    self.memory.add(episode.transitions, self._target_values)
                if self.memory.size:
                    for _ in range(c.batches_per_episode):
                        for k, v in self._rl_step().items():
                            losses.setdefault(k, []).append(v)
                        self.state["updates"] += 1
                episodes = self.state["episodes"]
                if episodes % c.target_update_interval == 0:
                    self._update_target()
                update_time += time.time() - t2
                bar.update(1)
                if episodes % c.log_interval == 0:
                    self._log_train(recent, losses, collect_time, update_time)
                    losses, collect_time, update_time = {}, 0.0, 0.0
                if episodes % c.val_interval == 0 or episodes == c.rl_episodes:
                    self.validate_and_checkpoint(bar)
        collector.close()
        bar.close()

    def _log_train(self, recent, losses, collect_time: float, update_time: float) -> None:
        c = self.config
        rates = outcome_rates(list(recent))
        spent = collect_time + update_time
        row = {"stage": "rl", "episodes": self.state["episodes"], "env_steps": self.state["env_steps"],
               "updates": self.state["updates"], "wall_time": round(self._wall(), 1),
               "epsilon": c.epsilon(self.state["episodes"]),
               "return": float(np.mean([r.episode_return for r in recent])), **rates,
               **{f"loss_{k}": float(np.mean(v)) for k, v in losses.items()},
               "collect_s": round(collect_time, 2), "update_s": round(update_time, 2),
               "episodes_per_s": round(len(recent) / spent, 3) if spent > 0 else float("nan")}
        self.train_log.write(row)
        charts = {"return", "epsilon", "episodes_per_s", *rates}
        self.write_row_scalars(row, charts)
