"""Replay storage in preallocated float32 arrays (network inputs, not dicts)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mjcrowd.atomic import atomic_write
from mjcrowd.policies.networks import HIDDEN_SIZE

_FIELDS = ("agents", "hidden", "action", "reward", "next_agents", "next_hidden", "terminated")
# A masked buffer's extra fields: the agents present (perception rungs).
_MASK_FIELDS = ("mask", "next_mask")


class ReplayBuffer:
    """A ring buffer of transitions. ``terminated`` is 1 only for real ends
    (collision, success): a time-limit truncation keeps 0, so the target
    still bootstraps from the next state.

    ``added`` counts every transition ever added (also those since
    overwritten); a checkpoint records it to know which buffer belongs to it.

    ``masked``: every transition also holds ``mask`` and ``next_mask``
    ((1+N,) bool, the agents present), as collected on a perception rung.
    """

    def __init__(self, capacity: int, agents_shape: tuple[int, ...], masked: bool = False,
                 hidden_dim: int = HIDDEN_SIZE) -> None:
        self.capacity = capacity
        self.masked = masked
        self.fields = _FIELDS + (_MASK_FIELDS if masked else ())
        if masked:
            self.mask = np.ones((capacity, agents_shape[0]), bool)
            self.next_mask = np.ones((capacity, agents_shape[0]), bool)
        self.agents = np.zeros((capacity, *agents_shape), np.float32)
        self.next_agents = np.zeros((capacity, *agents_shape), np.float32)
        self.hidden = np.zeros((capacity, hidden_dim), np.float32)
        self.next_hidden = np.zeros((capacity, hidden_dim), np.float32)
        self.action = np.zeros((capacity, 2), np.float32)
        self.reward = np.zeros(capacity, np.float32)
        self.terminated = np.zeros(capacity, np.float32)
        self.size = 0
        self.cursor = 0
        self.added = 0

    def add(self, agents, hidden, action, reward, next_agents, next_hidden, terminated,
            mask=None, next_mask=None) -> None:
        """Add a batch of transitions (leading dimension = batch)."""
        if self.masked != (mask is not None and next_mask is not None):
            raise ValueError("a masked replay buffer takes transitions with mask and next_mask, an unmasked one "
                             f"without (buffer masked: {self.masked}, mask given: {mask is not None})")
        n = len(reward)
        index = (self.cursor + np.arange(n)) % self.capacity
        if self.masked:
            self.mask[index] = mask
            self.next_mask[index] = next_mask
        self.agents[index] = agents
        self.hidden[index] = hidden
        self.action[index] = action
        self.reward[index] = reward
        self.next_agents[index] = next_agents
        self.next_hidden[index] = next_hidden
        self.terminated[index] = terminated
        self.cursor = (self.cursor + n) % self.capacity
        self.size = min(self.size + n, self.capacity)
        self.added += n

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        index = rng.integers(0, self.size, batch_size)
        return {name: getattr(self, name)[index] for name in self.fields}

    def rewind(self, n: int) -> int:
        """Drop the ``n`` newest transitions, as if they had never been added.

        Exact while those transitions filled empty slots; once they had
        overwritten older ones, those are gone too. Returns how many older
        transitions are lost that way (0 when the rewind is exact)."""
        if not 0 <= n <= self.added:
            raise ValueError(f"cannot rewind {n} of {self.added} added transitions")
        size_before = min(self.added - n, self.capacity)
        kept = max(self.size - n, 0)
        oldest = (self.cursor - self.size) % self.capacity
        if oldest != 0:
            # Move the kept transitions, oldest first, to the front: the
            # buffer samples from [0, size).
            index = (oldest + np.arange(kept)) % self.capacity
            for name in self.fields:
                array = getattr(self, name)
                array[:kept] = array[index]
        self.size, self.cursor, self.added = kept, kept % self.capacity, self.added - n
        return size_before - kept

    def save(self, path: str | Path) -> None:
        """The filled part and the counters, written atomically."""
        atomic_write(path, lambda tmp: np.savez(
            tmp, size=self.size, cursor=self.cursor, added=self.added,
            **{n: getattr(self, n)[: self.size] for n in self.fields}))

    def load(self, path: str | Path) -> None:
        with np.load(path) as data:
            size = int(data["size"])
            if (size > self.capacity or data["agents"].shape[1:] != self.agents.shape[1:]
                    or data["hidden"].shape[1:] != self.hidden.shape[1:]):
                raise ValueError(f"replay file {path} does not fit this buffer")
            if ("mask" in data) != self.masked:
                raise ValueError(f"replay file {path} is {'' if 'mask' in data else 'un'}masked, this buffer is not")
            # The file's oldest transition sits at its cursor (0 unless it was full).
            oldest = int(data["cursor"]) % size if size else 0
            # In a larger buffer the next slot must follow the newest: oldest first.
            reorder = size < self.capacity and oldest != 0
            for name in self.fields:
                values = data[name]
                getattr(self, name)[:size] = np.roll(values, -oldest, axis=0) if reorder else values
            self.size, self.cursor = size, (oldest if size == self.capacity else size)
            # Files from before the counter: at least ``size`` were added.
            self.added = int(data["added"]) if "added" in data else size
