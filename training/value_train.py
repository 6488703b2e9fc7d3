"""Train SARL or RGL the CrowdNav way: imitation of ORCA, then value-based RL.

    python -m training.value_train --variant sarl --n-humans 5
    python -m training.value_train --variant rgl --n-humans 10 --rl-episodes 3000
    python -m training.value_train --resume --out runs/rgl_h10_seed0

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
import dataclasses
import json
import sys
import time
from collections import deque
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from mjcrowd.atomic import atomic_write_text
from mjcrowd.config import CONTROL_DT, SPLIT_SEED_START, CrowdNavReward
from mjcrowd.policies.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from mjcrowd.policies.lookahead import HUMAN_DIM, N_ACTIONS, R_VPREF, ROBOT_DIM, PlannerConfig, propagate_humans
from mjcrowd.policies.orca import OrcaPolicy
from mjcrowd.policies.value_networks import VALUE_FORMAT, ValueModel, ValueNetworkConfig
from mjcrowd.policies.value_policy import UNIT_ACTIONS, q_values
from training.collector import outcome_rates
from training.logger import CsvLog, open_tensorboard, write_scalars
from training.run_loop import TrainingRun, run_command
from training.value_collect import FIELDS, EpisodeCollector, discounted_returns
from training.value_config import ValueTrainConfig, parse_args

TIMING_COLUMNS = ("wall_time", "demo_collect_s", "collect_s", "update_s", "episodes_per_s")


MEMORY_FIELDS = (*FIELDS, "bootstrap")


class ValueMemory:
    """A ring of transitions (raw joint states), preallocated float32.

    ``bootstrap`` caches V'(s') of the target network: it is filled when a
    transition is added and refilled for the whole memory whenever the target
    network changes (``refresh``), so a batch's targets equal evaluating the
    target network at batch time, without that forward on every batch.
    """

    def __init__(self, capacity: int, n_humans: int) -> None:
        self.capacity = capacity
        shapes = {"robot": (ROBOT_DIM,), "humans": (n_humans, HUMAN_DIM), "reward": (),
                  "next_robot": (ROBOT_DIM,), "next_humans": (n_humans, HUMAN_DIM), "terminated": (),
                  "bootstrap": ()}
        self.arrays = {name: np.zeros((capacity, *shapes[name]), np.float32) for name in MEMORY_FIELDS}
        self.size = self.cursor = self.added = 0

    def add(self, transitions: dict[str, np.ndarray], target_values) -> None:
        """Append transitions; ``target_values(robot, humans)`` gives V'(s') of the target network."""
        n = len(transitions["reward"])
        if n > self.capacity:  # only the newest fit
            transitions = {k: v[-self.capacity:] for k, v in transitions.items()}
            self.added += n - self.capacity
            n = self.capacity
        index = (self.cursor + np.arange(n)) % self.capacity
        for name in FIELDS:
            self.arrays[name][index] = transitions[name]
        self.arrays["bootstrap"][index] = _values(target_values, transitions["next_robot"], transitions["next_humans"])
        self.cursor = (self.cursor + n) % self.capacity
        self.size = min(self.size + n, self.capacity)
        self.added += n

    def refresh(self, target_values) -> None:
        """Recompute the cached V'(s') with a new target network."""
        a = self.arrays
        a["bootstrap"][:self.size] = _values(target_values, a["next_robot"][:self.size], a["next_humans"][:self.size])

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        if self.size == 0:
            raise ValueError("cannot sample from an empty memory")
        index = rng.integers(0, self.size, batch_size)
        return {name: array[index] for name, array in self.arrays.items()}

    def state_dict(self) -> dict:
        """The filled part as tensors (a checkpoint loads with weights_only)."""
        return {"capacity": self.capacity, "size": self.size, "cursor": self.cursor, "added": self.added,
                **{name: torch.from_numpy(array[:self.size].copy()) for name, array in self.arrays.items()}}

    def load_state_dict(self, state: dict) -> None:
        size = int(state["size"])
        # The ring's order is kept as it was: the same capacity only.
        humans = tuple(state["humans"].shape[1:])
        if int(state["capacity"]) != self.capacity or humans != self.arrays["humans"].shape[1:]:
            raise CheckpointError(f"the saved memory (capacity {int(state['capacity'])}, humans "
                                  f"{humans}) does not fit this run's memory "
                                  f"(memory_size {self.capacity}, {self.arrays['humans'].shape[1]} humans)")
        for name in MEMORY_FIELDS:
            self.arrays[name][:size] = state[name].numpy()
        self.size, self.cursor, self.added = size, int(state["cursor"]), int(state["added"])


def _values(values, robot: np.ndarray, humans: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """``values(robot, humans)`` of many states, in chunks."""
    out = np.empty(len(robot), np.float32)
    for start in range(0, len(robot), chunk):
        out[start:start + chunk] = values(robot[start:start + chunk], humans[start:start + chunk])
    return out


class ValueTrainer(TrainingRun):
    def __init__(self, config: ValueTrainConfig) -> None:
        self.config = c = config
        self.out = Path(c.out)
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
        self.state = {"stage": "imitation", "episodes": 0, "env_steps": 0, "updates": 0,
                      "best_success": -1.0, "wall_time": 0.0}
        self.train_log = CsvLog(self.out / "train.csv")
        self.val_log = CsvLog(self.out / "validation.csv")
        self.tb = None
        self._started = time.time()
        self._wall_before = 0.0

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

    def prepare(self) -> None:
        latest = self.out / "latest.pt"
        if self.config.resume:
            self._resume(latest)
            last_logged = self.state["episodes"]
        elif latest.exists():
            raise SystemExit(f"{self.out} already holds a run; pass --resume to continue it or choose another --out")
        else:
            last_logged = -1
        self.out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.out / "config.json", json.dumps(dataclasses.asdict(self.config), indent=2))
        for log in (self.train_log, self.val_log):
            if dropped := log.cut(last_logged):
                print(f"{log.path}: dropped {dropped} rows that latest.pt does not cover", file=sys.stderr)
        self.tb = open_tensorboard(self.out / "tb", purge_step=last_logged + 1)

    def _resume(self, latest: Path) -> None:
        payload = load_checkpoint(latest, expected_format=VALUE_FORMAT)
        saved = payload.get("training")
        if saved is None:
            raise CheckpointError(f"{latest} is not a training checkpoint; resume from a run's latest.pt")
        if payload["network"] != self.network_config.to_dict() or payload.get("planner") != self.planner.to_dict():
            raise CheckpointError(f"{latest} was trained with another network or planner config: "
                                  f"{payload['network']}, {payload.get('planner')}")
        self.model.load_state_dict(payload["model"])
        self.target.load_state_dict(saved["target"])
        self._set_lr(self.config.rl_lr)  # a latest.pt is written after imitation: RL's rate
        for name, optimizer in self.optimizers.items():
            optimizer.load_state_dict(saved["optimizers"][name])
        self.memory.load_state_dict(saved["memory"])
        self.state = dict(saved["state"])
        self.rng.bit_generator.state = saved["numpy_rng"]
        torch.set_rng_state(saved["torch_rng"].cpu())
        self._wall_before = self.state["wall_time"]
        print(f"resumed {self.out} at stage {self.state['stage']}, episode {self.state['episodes']}", file=sys.stderr)

    def _wall(self) -> float:
        return self._wall_before + time.time() - self._started

    def checkpoint(self, best: bool = False) -> None:
        self.state["wall_time"] = self._wall()
        self.tb.flush()
        save_checkpoint(self.out / "latest.pt", {
            **self._base_payload(), "model": self.model.state_dict(),
            "training": {"target": self.target.state_dict(),
                         "optimizers": {k: o.state_dict() for k, o in self.optimizers.items()},
                         "memory": self.memory.state_dict(), "state": dict(self.state),
                         "numpy_rng": self.rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
                         "config": dataclasses.asdict(self.config)},
        }, format=VALUE_FORMAT)
        if best:
            save_checkpoint(self.out / "best.pt", {
                **self._base_payload(), "model": self.model.state_dict(),
                "validation": self.state["best_success"], "episodes": self.state["episodes"]}, format=VALUE_FORMAT)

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
        seeds = list(range(SPLIT_SEED_START["val"], SPLIT_SEED_START["val"] + n))
        collector = EpisodeCollector(self.env_kwargs, min(self.config.n_envs, n))
        collector.start(n, self.rng, seeds)
        self.model.eval()
        results = [e.result for e in collector.run(self._planner_act(0.0))]
        collector.close()
        times = [r.nav_time for r in results if r.outcome == "success"]
        row = {"episodes": self.state["episodes"], "updates": self.state["updates"],
               "wall_time": round(self._wall(), 1), **outcome_rates(results),
               "nav_time": float(np.mean(times)) if times else float("nan"),
               "return": float(np.mean([r.episode_return for r in results]))}
        self.val_log.write(row)
        write_scalars(self.tb, {f"validation/{k}": v for k, v in row.items() if k != "episodes"},
                      self.state["episodes"])
        return row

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
        with open_tensorboard(self.out / "tb" / "imitation", purge_step=0) as writer:
            for row in history:
                write_scalars(writer, {f"imitation/{k}": v for k, v in row.items() if k != "epoch"}, row["epoch"])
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


def main(argv: list[str] | None = None) -> int:
    return run_command(parse_args, ValueTrainer, argv)


if __name__ == "__main__":
    sys.exit(main())
