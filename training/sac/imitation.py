"""Imitation stage: ORCA demonstrations and the supervised warm start."""

from __future__ import annotations

import numpy as np
import torch
from tqdm import tqdm

from mjcrowd.env import CrowdNavEnv
from mjcrowd.evaluation.metrics import OUTCOMES
from mjcrowd.policies import make_policy
from mjcrowd.policies.features import inputs_and_mask
from mjcrowd.policies.networks import InputSpec
from training.common.episodes import discounted_returns, training_case_seed
from training.common.lockstep import perceives


def collect_demonstrations(env_kwargs: dict | list[dict], n_episodes: int, safety_space: float,
                           inputs: InputSpec | int, gamma: float, rng: np.random.Generator, progress: bool = True,
                           demonstrator=None):
    """ORCA episodes (or ``demonstrator``'s: anything with ``act(observation)``)
    as transitions plus each step's discounted return.

    ``env_kwargs`` may be a list (a mix of scenario families): episode k
    plays in an env of entry k mod its length.

    Returns (transitions dict of arrays, returns array, outcome counts)."""
    envs = [CrowdNavEnv(**kind) for kind in (env_kwargs if isinstance(env_kwargs, list) else [env_kwargs])]
    if demonstrator is None:
        demonstrator = make_policy("orca", safety_space=safety_space, dt=envs[0].config.dt)
    chunks, returns = [], []
    outcomes = dict.fromkeys(OUTCOMES, 0)
    for episode in tqdm(range(n_episodes), desc="demonstrations", unit="ep", disable=not progress):
        env = envs[episode % len(envs)]
        seed = training_case_seed(rng)
        obs, _ = env.reset(seed=seed)
        observations, actions, rewards, terminated = [obs], [], [], []
        while True:
            action = demonstrator.act(obs)
            obs, reward, term, trunc, info = env.step(action)
            observations.append(obs)
            actions.append(action)
            rewards.append(reward)
            terminated.append(term)
            if term or trunc:
                break
        outcomes[info["event"]] += 1
        agents, hidden, mask = inputs_and_mask(observations, inputs, perceives(env_kwargs))
        chunks.append({
            "agents": agents[:-1], "hidden": hidden[:-1],
            "action": np.asarray(actions, np.float32), "reward": np.asarray(rewards, np.float32),
            "next_agents": agents[1:], "next_hidden": hidden[1:],
            "terminated": np.asarray(terminated, np.float32),
            **({} if mask is None else {"mask": mask[:-1], "next_mask": mask[1:]}),
        })
        returns.append(discounted_returns(rewards, gamma))
    transitions = {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}
    return transitions, np.concatenate(returns), outcomes


def pretrain(agent, transitions: dict, returns: np.ndarray, epochs: int, lr: float, batch_size: int,
             rng: np.random.Generator, progress: bool = True, values_only: bool = False) -> list[dict]:
    """Supervised initialisation of every network on the demonstrations;
    ``values_only``: of the critics and the selection network alone (their
    returns regressed, the actor and the encoder untouched)."""
    m = agent.model
    heads = [m.critic, *([m.selection] if m.selection is not None else [])]
    params = [p for module in (heads if values_only else [m]) for p in module.parameters() if p.requires_grad]
    optimizer = torch.optim.Adam(params, lr=lr)
    n = len(returns)
    history = []
    for epoch in tqdm(range(epochs), desc="imitation", unit="epoch", disable=not progress):
        order = rng.permutation(n)
        sums: dict[str, float] = {}
        batches = 0
        for start in range(0, n - batch_size + 1, batch_size):
            index = order[start:start + batch_size]
            batch = {k: v[index] for k, v in transitions.items()}
            target = torch.as_tensor(returns[index], device=agent.device)
            for k, v in agent.imitation_update(batch, target, optimizer, fit_actor=not values_only).items():
                sums[k] = sums.get(k, 0.0) + v
            batches += 1
        history.append({"epoch": epoch, **{k: v / max(batches, 1) for k, v in sums.items()}})
    agent.sync_target()
    return history
