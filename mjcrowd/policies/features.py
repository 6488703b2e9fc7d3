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

The obstacle-aware variant (``networks.OBSTACLE_VARIANTS``) also gets static
nodes after the humans: the nearest point of each of the OBSTACLE_NODES
nearest capsules within OBSTACLE_NODE_RANGE (``obstacle_points``), as a body
at rest of the capsule's radius ([q, 0, 0, r, q]), and every vector gets an
eighth column, the node type: 1 for an obstacle node, 0 for an agent. Nodes
without an obstacle are masked out (``agent_mask``).
"""

from __future__ import annotations

import numpy as np
import torch

from mjcrowd.config import CONTROL_DT
from mjcrowd.env.observation import EMPTY_SLOT_POSITION, POS_X, POS_Y, PREV_X, PREV_Y, RADIUS, VECTOR_SIZE
from mjcrowd.policies.networks import OBSTACLE_NODE_RANGE, InputSpec, input_spec


def stack_observations(observations: list[dict], obstacle_nodes: int = 0,
                       kinodynamic: bool = False) -> dict[str, np.ndarray]:
    """The arrays the networks read, stacked; ``humans_mask`` (and with
    ``kinodynamic`` ``heading`` and ``yaw_rate``) only where every
    observation has one. With ``obstacle_nodes``, also each observation's
    ``obstacle_points`` (B, obstacle_nodes, 4), computed before stacking, as
    families differ in their number of capsules."""
    keys = ["robot", "humans", "goal", "v_pref"]
    for optional in ("humans_mask", "heading", "yaw_rate") if kinodynamic else ("humans_mask",):
        if all(optional in o for o in observations):
            keys.append(optional)
    batch = {key: np.stack([o[key] for o in observations]) for key in keys}
    if obstacle_nodes:
        batch["obstacle_points"] = np.stack([obstacle_points(o, obstacle_nodes) for o in observations])
    return batch


def obstacle_points(observation: dict, count: int, reach: float = OBSTACLE_NODE_RANGE) -> np.ndarray:
    """(count, 4) [x, y, r, present] in the world frame: for the ``count``
    capsules of the observation's ``obstacles`` whose surface is nearest the
    robot's centre, and within ``reach`` of it, the nearest point of the
    capsule's axis and its radius, nearest first; the rest of the rows 0."""
    points = np.zeros((count, 4))
    capsules = observation.get("obstacles")
    if capsules is None or not len(capsules):
        return points
    capsules = capsules[np.asarray(observation["obstacles_mask"], dtype=bool)]
    robot = observation["robot"][-1, POS_X:POS_Y + 1]
    a, b, radius = capsules[:, 0:2], capsules[:, 2:4], capsules[:, 4]
    axis = b - a
    length2 = (axis * axis).sum(axis=1)
    along = np.clip(((robot - a) * axis).sum(axis=1) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    nearest = a + along[:, None] * axis
    gap = np.linalg.norm(robot - nearest, axis=1) - radius
    order = np.argsort(gap, kind="stable")[:count]
    order = order[gap[order] < reach]
    k = len(order)
    points[:k, :2], points[:k, 2], points[:k, 3] = nearest[order], radius[order], 1.0
    return points


def agent_mask(batch: dict[str, np.ndarray]) -> np.ndarray | None:
    """(B, 1+N) bool, the robot first and always True, from the batch's
    ``humans_mask``; None (every agent present) without one. With obstacle
    nodes, (B, 1+N+M): their presence follows (and there is always a mask)."""
    humans = batch.get("humans_mask")
    points = batch.get("obstacle_points")
    if humans is None and points is None:
        return None
    if humans is None:
        humans = np.ones(batch["humans"].shape[:2], dtype=bool)
    parts = [np.ones((len(humans), 1), dtype=bool), np.asarray(humans, dtype=bool)]
    if points is not None:
        parts.append(points[..., 3] > 0)
    return np.concatenate(parts, axis=1)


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
    if "obstacle_points" in batch:
        agents = np.concatenate([agents, np.zeros((*agents.shape[:-1], 1), np.float32)], axis=-1)
        agents = np.concatenate([agents, obstacle_vectors(batch["obstacle_points"], origin, agents.shape[2])], axis=1)
    return agents, np.concatenate(parts, axis=-1)


def obstacle_vectors(points: np.ndarray, origin: np.ndarray, history_len: int) -> np.ndarray:
    """(B, M, H, 8) float32 static nodes from ``obstacle_points`` (B, M, 4),
    relative to ``origin`` (B, 2); absent ones at EMPTY_SLOT_POSITION."""
    xy = np.where(points[..., 3:4] > 0, points[..., :2], np.asarray(EMPTY_SLOT_POSITION)).astype(np.float32)
    xy -= origin[:, None, :]
    vectors = np.zeros((*points.shape[:2], VECTOR_SIZE + 1), np.float32)
    vectors[..., PREV_X:PREV_Y + 1] = xy
    vectors[..., POS_X:POS_Y + 1] = xy
    vectors[..., RADIUS] = points[..., 2]
    vectors[..., VECTOR_SIZE] = 1.0  # the node type: an obstacle
    return np.repeat(vectors[:, :, None], history_len, axis=2)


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


def inputs_and_mask(observations: list[dict], inputs: InputSpec | int, masked: bool):
    """``network_inputs`` of a list of observations for ``inputs`` (an
    ``InputSpec``, or a history length), and their ``agent_mask`` where
    ``masked`` (an env with perception) or with obstacle nodes, else None:
    without perception every slot holds a human and the networks take no mask."""
    spec = input_spec(inputs)
    batch = stack_observations(observations, spec.obstacle_nodes, spec.kinodynamic)
    mask = agent_mask(batch) if masked or spec.obstacle_nodes else None
    return (*network_inputs(batch, spec.history_len, spec.kinodynamic), mask)


def to_tensors(batch: dict[str, np.ndarray], history_len: int, device="cpu"):
    agents, hidden = network_inputs(batch, history_len)
    return torch.from_numpy(agents).to(device), torch.from_numpy(hidden).to(device)
