"""The replay memory of SARL/RGL training: raw joint states, and the target network's values cached."""

from __future__ import annotations

import numpy as np
import torch

from mjcrowd.policies.checkpoint import CheckpointError
from mjcrowd.policies.lookahead import HUMAN_DIM, ROBOT_DIM
from training.value.collector import FIELDS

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
