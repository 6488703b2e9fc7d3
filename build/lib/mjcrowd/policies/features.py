"""Observation dicts → network inputs.

Positions (P_{t-1}, P_t of every agent, and the goal) are expressed relative
to the robot's current position, so the networks see the same picture
wherever the robot is; velocities and radii are unchanged. ``agent_mask``
gives the networks' mask from the observation's ``humans_mask``.
"""

from __future__ import annotations

import numpy as np
import torch

from mjcrowd.env.observation import POS_X, POS_Y, PREV_X, PREV_Y


def stack_observations(observations: list[dict]) -> dict[str, np.ndarray]:
    """The arrays the networks read, stacked; ``humans_mask`` only where every
    observation has one."""
    keys = ["robot", "humans", "goal", "v_pref"]
    if all("humans_mask" in o for o in observations):
        keys.append("humans_mask")
    return {key: np.stack([o[key] for o in observations]) for key in keys}


def agent_mask(batch: dict[str, np.ndarray]) -> np.ndarray | None:
    """(B, 1+N) bool, the robot first and always True, from the batch's
    ``humans_mask``; None (every agent present) without one."""
    humans = batch.get("humans_mask")
    if humans is None:
        return None
    humans = np.asarray(humans, dtype=bool)
    return np.concatenate([np.ones((len(humans), 1), dtype=bool), humans], axis=1)


def network_inputs(batch: dict[str, np.ndarray], history_len: int) -> tuple[np.ndarray, np.ndarray]:
    """Batched observation arrays → agents (B, 1+N, H', 7) and hidden (B, 3),
    float32, keeping the newest ``history_len`` vectors."""
    robot = batch["robot"][:, -history_len:]
    humans = batch["humans"][:, :, -history_len:]
    agents = np.concatenate([robot[:, None], humans], axis=1).astype(np.float32)
    origin = robot[:, -1, POS_X:POS_Y + 1].astype(np.float32)  # (B, 2)
    agents[..., PREV_X:PREV_Y + 1] -= origin[:, None, None, :]
    agents[..., POS_X:POS_Y + 1] -= origin[:, None, None, :]
    goal = batch["goal"].astype(np.float32) - origin
    hidden = np.concatenate([goal, batch["v_pref"].astype(np.float32)], axis=-1)
    return agents, hidden


def inputs_and_mask(observations: list[dict], history_len: int, masked: bool):
    """``network_inputs`` of a list of observations, and their ``agent_mask``
    where ``masked`` (an env with perception), else None: without perception
    every slot holds a human and the networks take no mask."""
    batch = stack_observations(observations)
    return (*network_inputs(batch, history_len), agent_mask(batch) if masked else None)


def to_tensors(batch: dict[str, np.ndarray], history_len: int, device="cpu"):
    agents, hidden = network_inputs(batch, history_len)
    return torch.from_numpy(agents).to(device), torch.from_numpy(hidden).to(device)
