"""Observation dicts → network inputs.

Positions (P_{t-1}, P_t of every agent, and the goal) are expressed relative
to the robot's current position, so the networks see the same picture
wherever the robot is; velocities and radii are unchanged. ``agent_mask``
gives the networks' mask from the observation's ``humans_mask``.

The hidden input is [goal − robot position, v_pref]; the kinodynamic variant
(``networks.KINODYNAMIC_VARIANTS``) adds [cos heading, sin heading,
yaw_rate·Δt]: the heading in the networks' frame (world axes, robot origin)
and the turn over the last control step in radians (within ±π), so that a
base at rest still says which way it faces.
"""

from __future__ import annotations

import numpy as np
import torch

from mjcrowd.config import CONTROL_DT
from mjcrowd.env.observation import POS_X, POS_Y, PREV_X, PREV_Y


def stack_observations(observations: list[dict]) -> dict[str, np.ndarray]:
    """The arrays the networks read, stacked; ``humans_mask`` only where every
    observation has one."""
    keys = ["robot", "humans", "goal", "v_pref"]
    for optional in ("humans_mask", "heading", "yaw_rate"):
        if all(optional in o for o in observations):
            keys.append(optional)
    return {key: np.stack([o[key] for o in observations]) for key in keys}


def agent_mask(batch: dict[str, np.ndarray]) -> np.ndarray | None:
    """(B, 1+N) bool, the robot first and always True, from the batch's
    ``humans_mask``; None (every agent present) without one."""
    humans = batch.get("humans_mask")
    if humans is None:
        return None
    humans = np.asarray(humans, dtype=bool)
    return np.concatenate([np.ones((len(humans), 1), dtype=bool), humans], axis=1)


def network_inputs(batch: dict[str, np.ndarray], history_len: int,
                   kinodynamic: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Batched observation arrays → agents (B, 1+N, H', 7) and hidden (B, 3),
    or (B, 6) with ``kinodynamic``, float32, keeping the newest
    ``history_len`` vectors."""
    robot = batch["robot"][:, -history_len:]
    humans = batch["humans"][:, :, -history_len:]
    agents = np.concatenate([robot[:, None], humans], axis=1).astype(np.float32)
    origin = robot[:, -1, POS_X:POS_Y + 1].astype(np.float32)  # (B, 2)
    agents[..., PREV_X:PREV_Y + 1] -= origin[:, None, None, :]
    agents[..., POS_X:POS_Y + 1] -= origin[:, None, None, :]
    goal = batch["goal"].astype(np.float32) - origin
    parts = [goal, batch["v_pref"].astype(np.float32)]
    if kinodynamic:
        parts.append(kinodynamic_inputs(batch))
    return agents, np.concatenate(parts, axis=-1)


def kinodynamic_inputs(batch: dict[str, np.ndarray]) -> np.ndarray:
    """(B, 3) float32 [cos heading, sin heading, yaw_rate·Δt] from the
    observations' ``heading`` and ``yaw_rate``."""
    missing = [key for key in ("heading", "yaw_rate") if key not in batch]
    if missing:
        raise ValueError(f"the kinodynamic variant reads the observation's heading and yaw_rate; it has no "
                         f"{' or '.join(missing)}")
    heading = batch["heading"][:, 0]
    return np.stack([np.cos(heading), np.sin(heading), batch["yaw_rate"][:, 0] * CONTROL_DT], axis=-1).astype(
        np.float32)


def inputs_and_mask(observations: list[dict], history_len: int, masked: bool, kinodynamic: bool = False):
    """``network_inputs`` of a list of observations, and their ``agent_mask``
    where ``masked`` (an env with perception), else None: without perception
    every slot holds a human and the networks take no mask."""
    batch = stack_observations(observations)
    return (*network_inputs(batch, history_len, kinodynamic), agent_mask(batch) if masked else None)


def to_tensors(batch: dict[str, np.ndarray], history_len: int, device="cpu", kinodynamic: bool = False):
    agents, hidden = network_inputs(batch, history_len, kinodynamic)
    return torch.from_numpy(agents).to(device), torch.from_numpy(hidden).to(device)
