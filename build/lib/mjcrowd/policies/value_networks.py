"""SARL's and RGL's state-value networks, RGL's state predictor, and their checkpoints.

Both networks read the raw joint state of ``mjcrowd.policies.lookahead``
(robot (B, 8), humans (B, N, 5), mask (B, N) or None) and return V(s) (B,).
Masked humans take no part: they are left out of every attention and mean,
so what a masked slot holds cannot change the value.

- **SARL** (Chen et al. 2019, CrowdNav's ``sarl``): each human's row, in the
  goal-aligned robot-centric frame, is the robot's (dg, v_pref, θ = 0, r, vx,
  vy) followed by the human's (px, py, vx, vy, r, distance to the robot,
  r + r_robot); mlp1 13→150→100, mlp2 100→50, attention over [mlp1 row,
  mean of mlp1 rows] 200→100→100→1, and mlp3 on [attended mlp2, robot] 56→…→1.
- **RGL** (Chen et al. 2020): robot and humans are embedded (64→32), an
  embedded-Gaussian relation matrix A = softmax(X·W_a·Xᵀ) is computed once,
  two graph convolutions H ← ReLU(A·H·W) + H, and the value head reads the
  robot's row 32→32→100→100→1. The features are RGL's raw (unrotated) ones,
  but with positions relative to the robot: the robot's (gx − px, gy − py,
  vx, vy, r, v_pref, ‖g − p‖) and each human's (px − rx, py − ry, vx, vy, r).
  (RGL feeds world-frame positions; in the CrowdNav cases the goal fixes the
  frame, so this loses nothing and makes the value independent of where the
  arena is.)
- **RGL's state predictor**: its own relation graph and an MLP on the
  humans' rows predicting their next (px, py, vx, vy, r) (RGL: 32→64→5).
  Here it predicts the correction to constant-velocity motion of (px, py, vx,
  vy), 32→64→4, the radius kept; the last layer starts at zero, so an
  untrained predictor is the constant-velocity model.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import torch
from torch import nn

from mjcrowd.policies.checkpoint import CheckpointError, load_checkpoint
from mjcrowd.policies.lookahead import (
    H_PX, H_PY, H_RADIUS, H_VX, H_VY, HUMAN_DIM, R_GX, R_GY, R_PX, R_PY, R_RADIUS, R_VPREF, R_VX, R_VY,
    PlannerConfig, propagate_humans,
)

VALUE_FORMAT = "mjcrowd-value-v1"
VALUE_VARIANTS = ("sarl", "rgl")
SARL_ROW = 13
RGL_ROBOT = 7


@dataclasses.dataclass(frozen=True)
class ValueNetworkConfig:
    """Sizes of a value network (the defaults are the papers'). ``n_humans``
    is the crowd it was trained with (a record: the networks take any N)."""

    variant: str = "sarl"
    n_humans: int = 5
    # SARL
    mlp1: tuple[int, ...] = (150, 100)
    mlp2: tuple[int, ...] = (100, 50)
    attention: tuple[int, ...] = (100, 100)
    mlp3: tuple[int, ...] = (150, 100, 100)
    # RGL
    embedding: tuple[int, ...] = (64, 32)
    gcn_layers: int = 2
    value_head: tuple[int, ...] = (32, 100, 100)
    predictor_head: tuple[int, ...] = (64,)

    def __post_init__(self) -> None:
        if self.variant not in VALUE_VARIANTS:
            raise ValueError(f"variant must be one of {', '.join(VALUE_VARIANTS)}, got {self.variant!r}")
        if not (isinstance(self.n_humans, int) and self.n_humans >= 1):
            raise ValueError(f"n_humans must be an integer >= 1, got {self.n_humans!r}")

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}

    @classmethod
    def from_dict(cls, values: dict) -> "ValueNetworkConfig":
        fields = {f.name for f in dataclasses.fields(cls)}
        unknown = set(values) - fields
        if unknown:
            raise CheckpointError(f"value network config has unknown fields {sorted(unknown)}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


def mlp(sizes: list[int], last_relu: bool = False) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2 or last_relu:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


def masked_softmax(scores: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    """Softmax over the last axis among the True entries; 0 elsewhere, and 0
    everywhere when nothing is True (finite gradients in both cases)."""
    if mask is None:
        return torch.softmax(scores, dim=-1)
    scores = scores.masked_fill(~mask, torch.finfo(scores.dtype).min)
    weights = torch.softmax(scores, dim=-1) * mask
    return weights / weights.sum(-1, keepdim=True).clamp_min(torch.finfo(scores.dtype).tiny)


def sarl_features(robot: np.ndarray, humans: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The goal-aligned robot-centric frame: the robot's 6 self features (B, 6)
    and the 7 features of every human (B, N, 7), which SARL's rows append to
    the self features (13 values)."""
    dx = robot[:, R_GX] - robot[:, R_PX]
    dy = robot[:, R_GY] - robot[:, R_PY]
    rot = np.arctan2(dy, dx)
    cos, sin = np.cos(rot)[:, None], np.sin(rot)[:, None]
    r = robot[:, R_RADIUS]
    vx, vy = robot[:, R_VX], robot[:, R_VY]
    self_state = np.stack([np.sqrt(dx * dx + dy * dy), robot[:, R_VPREF], np.zeros_like(dx), r,
                           vx * cos[:, 0] + vy * sin[:, 0], vy * cos[:, 0] - vx * sin[:, 0]], axis=1)
    hx = humans[..., H_PX] - robot[:, None, R_PX]
    hy = humans[..., H_PY] - robot[:, None, R_PY]
    hvx, hvy, hr = humans[..., H_VX], humans[..., H_VY], humans[..., H_RADIUS]
    human_state = np.stack([hx * cos + hy * sin, hy * cos - hx * sin, hvx * cos + hvy * sin, hvy * cos - hvx * sin,
                            hr, np.sqrt(hx * hx + hy * hy), hr + r[:, None]], axis=2)
    return self_state, human_state


def rgl_features(robot: np.ndarray, humans: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """RGL's node features, positions relative to the robot: (B, 7), (B, N, 5)."""
    gx = robot[:, R_GX] - robot[:, R_PX]
    gy = robot[:, R_GY] - robot[:, R_PY]
    robot_features = np.stack([gx, gy, robot[:, R_VX], robot[:, R_VY], robot[:, R_RADIUS], robot[:, R_VPREF],
                               np.sqrt(gx * gx + gy * gy)], axis=1)
    human_features = np.array(humans, dtype=np.float64)
    human_features[..., H_PX:H_PY + 1] -= robot[:, None, R_PX:R_PY + 1]
    return robot_features, human_features


def _split_linear(layer: nn.Linear, per_row: torch.Tensor, per_state: torch.Tensor) -> torch.Tensor:
    """``layer([per_row, per_state])`` for rows (B, N, a) that share a state
    part (B, b): the shared half runs once per state, not once per row."""
    width = per_row.shape[-1]
    return (nn.functional.linear(per_row, layer.weight[:, :width], layer.bias)
            + nn.functional.linear(per_state, layer.weight[:, width:])[:, None])


class SarlValue(nn.Module):
    """V from ``sarl_features``: (self (B, 6), humans (B, N, 7), mask (B, N) or None)."""

    def __init__(self, config: ValueNetworkConfig) -> None:
        super().__init__()
        self.config = config
        self.mlp1 = mlp([SARL_ROW, *config.mlp1], last_relu=True)
        self.mlp2 = mlp([config.mlp1[-1], *config.mlp2])
        self.attention = mlp([2 * config.mlp1[-1], *config.attention, 1])
        self.mlp3 = mlp([config.mlp2[-1] + 6, *config.mlp3, 1])

    def forward(self, self_state, human_state, mask=None, return_attention: bool = False):
        # mlp1 on the rows [human (7), self (6)] (CrowdNav orders them self
        # first; the weights are the same function either way).
        h1 = self.mlp1[1:](_split_linear(self.mlp1[0], human_state, self_state))  # (B, N, 100)
        if mask is None:
            global_state = h1.mean(1)
        else:
            global_state = (h1 * mask[..., None]).sum(1) / mask.sum(1, keepdim=True).clamp_min(1)
        scores = self.attention[1:](_split_linear(self.attention[0], h1, global_state))[..., 0]
        weights = masked_softmax(scores, mask)
        # Σ w·mlp2(h): mlp2's last (linear) layer after the sum, the same value with
        # one matrix product per state instead of one per human.
        last = self.mlp2[-1]
        hidden = (weights[..., None] * self.mlp2[:-1](h1)).sum(1)
        attended = nn.functional.linear(hidden, last.weight) + weights.sum(1, keepdim=True) * last.bias
        value = self.mlp3(torch.cat([attended, self_state], dim=1))[:, 0]
        if not return_attention:
            return value
        # Over [robot, humans] as RGL's relation row; SARL's robot attends to humans only.
        return value, torch.cat([torch.zeros_like(weights[:, :1]), weights], dim=1)


class RelationGraph(nn.Module):
    """RGL's graph: node embeddings, A = row-softmax(X·W_a·Xᵀ) over the present
    nodes (the robot always), and ``gcn_layers`` of H ← ReLU(A·H·W) + H."""

    def __init__(self, config: ValueNetworkConfig) -> None:
        super().__init__()
        width = config.embedding[-1]
        self.robot_embedding = mlp([RGL_ROBOT, *config.embedding], last_relu=True)
        self.human_embedding = mlp([HUMAN_DIM, *config.embedding], last_relu=True)
        self.w_a = nn.Parameter(torch.randn(width, width) * width ** -0.5)
        self.w = nn.ParameterList([nn.Parameter(torch.randn(width, width) * width ** -0.5)
                                   for _ in range(config.gcn_layers)])

    def forward(self, robot_features, human_features, mask=None):
        """Node states (B, 1+N, width), robot first, and the relation matrix."""
        x = torch.cat([self.robot_embedding(robot_features)[:, None], self.human_embedding(human_features)], dim=1)
        present = None
        if mask is not None:
            present = torch.cat([torch.ones(len(x), 1, dtype=torch.bool), mask], dim=1)[:, None, :]
        relation = masked_softmax(x @ self.w_a @ x.transpose(1, 2), present)
        h = x
        for w in self.w:
            h = torch.relu(relation @ h @ w) + h
        return h, relation


class RglValue(nn.Module):
    """V from ``rgl_features``: (robot (B, 7), humans (B, N, 5), mask)."""

    def __init__(self, config: ValueNetworkConfig) -> None:
        super().__init__()
        self.config = config
        self.graph = RelationGraph(config)
        self.head = mlp([config.embedding[-1], *config.value_head, 1])

    def forward(self, robot_features, human_features, mask=None, return_attention: bool = False):
        h, relation = self.graph(robot_features, human_features, mask)
        value = self.head(h[:, 0])[:, 0]
        return (value, relation[:, 0]) if return_attention else value


class StatePredictor(nn.Module):
    """The correction (B, N, 4) to the humans' constant-velocity next (px, py,
    vx, vy), from ``rgl_features``; it starts at exactly zero."""

    def __init__(self, config: ValueNetworkConfig) -> None:
        super().__init__()
        self.graph = RelationGraph(config)
        self.head = mlp([config.embedding[-1], *config.predictor_head, HUMAN_DIM - 1])
        nn.init.zeros_(self.head[-1].weight)
        nn.init.zeros_(self.head[-1].bias)

    def forward(self, robot_features, human_features, mask=None):
        h, _ = self.graph(robot_features, human_features, mask)
        return self.head(h[:, 1:])


class ValueModel(nn.Module):
    """What a checkpoint holds: the value ``network`` and, for RGL, the state
    ``predictor``. Its methods take raw joint states (numpy) and return numpy."""

    def __init__(self, config: ValueNetworkConfig, planner: PlannerConfig = PlannerConfig()) -> None:
        super().__init__()
        self.config = config
        self.planner = planner
        self.network = SarlValue(config) if config.variant == "sarl" else RglValue(config)
        self.predictor = StatePredictor(config) if config.variant == "rgl" else None

    @property
    def dtype(self) -> torch.dtype:
        return next(self.parameters()).dtype

    def inputs(self, robot: np.ndarray, humans: np.ndarray, mask: np.ndarray | None = None) -> tuple:
        """The value network's input tensors for raw joint states."""
        features = sarl_features if self.config.variant == "sarl" else rgl_features
        return (*(torch.from_numpy(np.ascontiguousarray(f)).to(self.dtype) for f in features(robot, humans)),
                None if mask is None else torch.from_numpy(np.array(mask, dtype=bool)))

    def evaluate(self, robot, humans, mask=None, network: nn.Module | None = None, return_attention: bool = False):
        """V of raw joint states (numpy float64, and the attention with
        ``return_attention``); ``network``: another of the same kind (a target)."""
        with torch.no_grad():
            out = (network or self.network)(*self.inputs(robot, humans, mask), return_attention=return_attention)
        if return_attention:
            return out[0].double().numpy(), out[1].double().numpy()
        return out.double().numpy()

    def correction(self, robot, humans, mask=None) -> torch.Tensor:
        """RGL's predictor output (with gradients), zero-padded for the radius: (B, N, 5)."""
        out = self.predictor(*self.inputs(robot, humans, mask))
        return torch.cat([out, torch.zeros_like(out[..., :1])], dim=-1)

    def predict_humans(self, robot, humans, mask=None) -> np.ndarray:
        """The humans' next states (numpy): SARL's constant velocity, or RGL's
        predictor (constant velocity plus its learned correction)."""
        nxt = propagate_humans(humans, self.planner.dt)
        if self.predictor is None:
            return nxt
        with torch.no_grad():
            return nxt + self.correction(robot, humans, mask).double().numpy()


def load_value_model(path: str | Path, expected_variant: str | None = None, map_location="cpu"):
    """The model of a SARL/RGL checkpoint and its payload, in eval mode. A
    missing, corrupt, foreign or mismatched file raises ``CheckpointError``."""
    payload = load_checkpoint(path, map_location, expected_format=VALUE_FORMAT)
    config = ValueNetworkConfig.from_dict(payload["network"])
    if expected_variant is not None and config.variant != expected_variant:
        raise CheckpointError(f"checkpoint {path} holds {config.variant}, not {expected_variant}")
    try:
        planner = PlannerConfig.from_dict(payload.get("planner", {}))
    except (TypeError, ValueError) as error:
        raise CheckpointError(f"checkpoint {path} has a bad planner config: {error}") from error
    model = ValueModel(config, planner)
    try:
        model.load_state_dict(payload["model"])
    except RuntimeError as error:  # missing, unexpected or mis-shaped tensors
        raise CheckpointError(f"checkpoint {path} does not match its network config: {error}") from error
    model.eval()
    return model, payload
