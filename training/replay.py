"""Replay storage in preallocated float32 arrays (network inputs, not dicts)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

_FIELDS = ("agents", "hidden", "action", "reward", "next_agents", "next_hidden", "terminated")


class ReplayBuffer:
    """A ring buffer of transitions. ``terminated`` is 1 only for real ends
    (collision, success): a time-limit truncation keeps 0, so the target
    still bootstraps from the next state."""

    def __init__(self, capacity: int, agents_shape: tuple[int, ...]) -> None:
        self.capacity = capacity
        self.agents = np.zeros((capacity, *agents_shape), np.float32)
        self.next_agents = np.zeros((capacity, *agents_shape), np.float32)
        self.hidden = np.zeros((capacity, 3), np.float32)
        self.next_hidden = np.zeros((capacity, 3), np.float32)
        self.action = np.zeros((capacity, 2), np.float32)
        self.reward = np.zeros(capacity, np.float32)
        self.terminated = np.zeros(capacity, np.float32)
        self.size = 0
        self.cursor = 0

    def add(self, agents, hidden, action, reward, next_agents, next_hidden, terminated) -> None:
        """Add a batch of transitions (leading dimension = batch)."""
        n = len(reward)
        index = (self.cursor + np.arange(n)) % self.capacity
        self.agents[index] = agents
        self.hidden[index] = hidden
        self.action[index] = action
        self.reward[index] = reward
        self.next_agents[index] = next_agents
        self.next_hidden[index] = next_hidden
        self.terminated[index] = terminated
        self.cursor = (self.cursor + n) % self.capacity
        self.size = min(self.size + n, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        index = rng.integers(0, self.size, batch_size)
        return {name: getattr(self, name)[index] for name in _FIELDS}

    def save(self, path: str | Path) -> None:
        """The filled part, written atomically."""
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, size=self.size, cursor=self.cursor, **{n: getattr(self, n)[: self.size] for n in _FIELDS})
        tmp.replace(path)

    def load(self, path: str | Path) -> None:
        with np.load(path) as data:
            size = int(data["size"])
            if size > self.capacity or data["agents"].shape[1:] != self.agents.shape[1:]:
                raise ValueError(f"replay file {path} does not fit this buffer")
            for name in _FIELDS:
                getattr(self, name)[:size] = data[name]
            self.size, self.cursor = size, int(data["cursor"])
