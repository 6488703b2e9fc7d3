"""SH-SACGNN networks at the paper's sizes (section III, IV-B).

    history vectors ──► SubgraphEncoder ──► agent features h_i (128)
    h_0..h_N ──► SelfAttentionGNN (one layer, Q/K/V 128) ──► robot node ⊕ [goal, v_pref]
    state feature ──► Actor (256,256,256): tanh-squashed Gaussian × action bound
                  ──► TwinCritic (256,256,256) each, on [state, action]
                  ──► SelectionQ (256,256), on [state, action]

One encoder (subgraph + GNN) is shared by all heads, as the paper's Fig. 2
draws it: it is trained by the critic's TD loss; the actor and the selection
network read its features detached.

Masks: every forward that reads agents takes an optional ``mask`` (B, 1+N)
bool, True for the agents present (the robot always). An absent agent gets a
score of -inf in the attention, so its weight is exactly 0 and nothing of its
vector reaches the robot's node. ``mask=None`` (what training passes) is
every agent present, and an all-True mask gives bit-identical outputs:
``masked_fill`` then changes no score.
"""

from __future__ import annotations

import dataclasses
import math

import torch
from torch import nn

from mjcrowd.config import CONTROL_DT, HISTORY_LEN, V_PREF
from mjcrowd.env.observation import VECTOR_SIZE

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0
# The paper's three, and two variants of this project's (the paper's stay as they are):
# - "sh-sacgnn-kd" (kinodynamic): SH-SACGNN with the robot's heading and turn over the last step added to the
#   hidden input (issue 25, item 5);
# - "sh-sacgnn-obs" (obstacle-aware): SH-SACGNN whose graph also holds the nearest points of the static
#   obstacles as nodes at rest, flagged by an extra vector column (issue 24, item 5).
VARIANTS = ("sacgnn", "h-sacgnn", "sh-sacgnn", "sh-sacgnn-kd", "sh-sacgnn-obs")
KINODYNAMIC_VARIANTS = ("sh-sacgnn-kd",)
OBSTACLE_VARIANTS = ("sh-sacgnn-obs",)
# The variants with SH-SACGNN's selection network.
SELECTION_VARIANTS = ("sh-sacgnn", *KINODYNAMIC_VARIANTS, *OBSTACLE_VARIANTS)
# Graph nodes for obstacles: the nearest points of the OBSTACLE_NODES nearest capsules whose surface is within
# OBSTACLE_NODE_RANGE of the robot's centre (``mjcrowd.policies.features.obstacle_points``).
OBSTACLE_NODES = 4
OBSTACLE_NODE_RANGE = 3.0  # m
# The hidden input: [goal (2), v_pref (1)], and for the kinodynamic variant also
# [cos heading, sin heading, yaw_rate·Δt] (``mjcrowd.policies.features``).
HIDDEN_SIZE = 3
KINODYNAMIC_SIZE = 3


@dataclasses.dataclass(frozen=True)
class InputSpec:
    """What the networks read from an observation (``mjcrowd.policies.features``):
    the newest ``history_len`` vectors, the kinodynamic hidden inputs or not,
    and how many obstacle nodes."""

    history_len: int
    kinodynamic: bool = False
    obstacle_nodes: int = 0


def input_spec(inputs: InputSpec | int) -> InputSpec:
    """``inputs``, or a plain history length as the paper's inputs."""
    return inputs if isinstance(inputs, InputSpec) else InputSpec(int(inputs))


@dataclasses.dataclass(frozen=True)
class NetworkConfig:
    """Sizes from the paper; ``variant`` switches the ablations."""

    variant: str = "sh-sacgnn"
    n_humans: int = 5
    subgraph_layers: int = 3
    subgraph_hidden: int = 64
    attention_dim: int = 128
    actor_hidden: tuple[int, ...] = (256, 256, 256)
    critic_hidden: tuple[int, ...] = (256, 256, 256)
    selection_hidden: tuple[int, ...] = (256, 256)
    n_samples: int = 4  # m, actions scored by the selection network
    action_bound: float = V_PREF * CONTROL_DT  # m, EnvConfig.max_step_length

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise ValueError(f"unknown variant {self.variant!r}; choose one of {', '.join(VARIANTS)}")
        if self.n_humans < 1:
            raise ValueError(f"n_humans must be >= 1, got {self.n_humans}")
        if self.n_samples < 1:
            raise ValueError(f"n_samples must be >= 1, got {self.n_samples}")
        if not self.action_bound > 0:
            raise ValueError(f"action_bound must be positive, got {self.action_bound}")

    @property
    def history_len(self) -> int:
        """SACGNN sees the current state only; the others the last HISTORY_LEN steps."""
        return 1 if self.variant == "sacgnn" else HISTORY_LEN

    @property
    def uses_selection(self) -> bool:
        return self.variant in SELECTION_VARIANTS

    @property
    def obstacle_nodes(self) -> int:
        """Obstacle nodes after the robot and the humans (0: the graph holds agents only)."""
        return OBSTACLE_NODES if self.variant in OBSTACLE_VARIANTS else 0

    @property
    def vector_size(self) -> int:
        """Columns of a node's vectors: the paper's 7, and a node-type flag (1: an obstacle) with obstacle nodes."""
        return VECTOR_SIZE + (1 if self.obstacle_nodes else 0)

    @property
    def kinodynamic(self) -> bool:
        """The hidden input also carries the robot's heading and last turn."""
        return self.variant in KINODYNAMIC_VARIANTS

    @property
    def inputs(self) -> InputSpec:
        return InputSpec(self.history_len, self.kinodynamic, self.obstacle_nodes)

    @property
    def hidden_dim(self) -> int:
        return HIDDEN_SIZE + (KINODYNAMIC_SIZE if self.kinodynamic else 0)

    @property
    def state_dim(self) -> int:
        return self.attention_dim + self.hidden_dim  # robot node ⊕ the hidden input


def mlp(sizes: list[int], out_activation: bool = False) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2 or out_activation:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class SubgraphEncoder(nn.Module):
    """Paper eqs. (4)-(7): per-vector MLP, max-pool over the history copied
    back and concatenated, three times; then max-pool to one feature per agent."""

    def __init__(self, n_layers: int = 3, hidden: int = 64, vector_size: int = VECTOR_SIZE) -> None:
        super().__init__()
        sizes = [vector_size] + [2 * hidden] * (n_layers - 1)
        self.layers = nn.ModuleList(
            nn.Sequential(nn.Linear(size, hidden), nn.LayerNorm(hidden), nn.ReLU()) for size in sizes
        )
        self.out_dim = 2 * hidden

    def forward(self, vectors: torch.Tensor) -> torch.Tensor:
        """(..., H, 7) → (..., 2·hidden)."""
        x = vectors
        for layer in self.layers:
            a = layer(x)
            pooled = a.amax(dim=-2, keepdim=True).expand_as(a)
            x = torch.cat([a, pooled], dim=-1)
        return x.amax(dim=-2)


class SelfAttentionGNN(nn.Module):
    """Paper eq. (8): H' = ReLU(softmax(Q Kᵀ / √d_k) V), one layer."""

    def __init__(self, in_dim: int, dim: int = 128) -> None:
        super().__init__()
        # Q, K and V in one matrix product: the same maths, fewer kernel calls.
        self.qkv = nn.Linear(in_dim, 3 * dim)
        self.scale = 1.0 / math.sqrt(dim)

    def forward(self, nodes: torch.Tensor, mask: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, A, in) → node features (B, A, dim) and attention (B, A, A);
        ``mask`` (B, A) bool: agents with False are attended by no one."""
        q, k, v = self.qkv(nodes).chunk(3, dim=-1)
        scores = q @ k.transpose(-1, -2) * self.scale
        if mask is not None:
            scores = scores.masked_fill(~mask[:, None, :], -math.inf)
        attention = torch.softmax(scores, dim=-1)
        return torch.relu(attention @ v), attention


class StateEncoder(nn.Module):
    """History vectors of all agents → the robot's state feature."""

    def __init__(self, config: NetworkConfig) -> None:
        super().__init__()
        self.subgraph = SubgraphEncoder(config.subgraph_layers, config.subgraph_hidden, config.vector_size)
        self.gnn = SelfAttentionGNN(self.subgraph.out_dim, config.attention_dim)

    def forward(self, agents: torch.Tensor, hidden: torch.Tensor,
                mask: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """agents (B, 1+N, H, 7) with the robot first, hidden (B, hidden_dim) = [goal, v_pref(, kinodynamic)],
        ``mask`` (B, 1+N) bool or None (all present). Returns the state
        feature (B, state_dim) and the robot's attention over all agents (B, 1+N)."""
        nodes, attention = self.gnn(self.subgraph(agents), mask)
        return torch.cat([nodes[:, 0], hidden], dim=-1), attention[:, 0]


class Actor(nn.Module):
    """Tanh-squashed Gaussian over the displacement, scaled to ±action_bound."""

    def __init__(self, state_dim: int, hidden: tuple[int, ...], action_bound: float) -> None:
        super().__init__()
        self.body = mlp([state_dim, *hidden], out_activation=True)
        self.mean = nn.Linear(hidden[-1], 2)
        self.log_std = nn.Linear(hidden[-1], 2)
        self.action_bound = action_bound

    def distribution(self, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.body(state)
        log_std = self.log_std(h).clamp(LOG_STD_MIN, LOG_STD_MAX)
        return self.mean(h), log_std

    def sample(self, state: torch.Tensor, n: int | None = None, generator: torch.Generator | None = None):
        """Reparameterised actions and their log-probabilities.
        With ``n``, draws n actions per state: shapes (B, n, 2) and (B, n)."""
        mean, log_std = self.distribution(state)
        if n is not None:
            mean, log_std = mean.unsqueeze(1).expand(-1, n, -1), log_std.unsqueeze(1).expand(-1, n, -1)
        std = log_std.exp()
        noise = torch.randn(mean.shape, generator=generator, dtype=mean.dtype, device=mean.device)
        pre_tanh = mean + std * noise
        squashed = torch.tanh(pre_tanh)
        log_prob = (-0.5 * noise.pow(2) - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
        # Change of variables for tanh and the constant scale.
        log_prob = log_prob - (torch.log(1 - squashed.pow(2) + 1e-6) + math.log(self.action_bound)).sum(-1)
        return squashed * self.action_bound, log_prob

    def mean_action(self, state: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.distribution(state)[0]) * self.action_bound


class QNetwork(nn.Module):
    def __init__(self, state_dim: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        self.net = mlp([state_dim + 2, *hidden, 1])

    def forward(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        if action.dim() == state.dim() + 1:  # several actions per state
            state = state.unsqueeze(-2).expand(*action.shape[:-1], state.shape[-1])
        return self.net(torch.cat([state, action], dim=-1)).squeeze(-1)


class TwinCritic(nn.Module):
    def __init__(self, state_dim: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        self.q1 = QNetwork(state_dim, hidden)
        self.q2 = QNetwork(state_dim, hidden)

    def forward(self, state, action):
        return self.q1(state, action), self.q2(state, action)


class SacgnnModel(nn.Module):
    """All trainable parts of one agent; the target copies live in training."""

    def __init__(self, config: NetworkConfig) -> None:
        super().__init__()
        self.config = config
        self.encoder = StateEncoder(config)
        self.actor = Actor(config.state_dim, config.actor_hidden, config.action_bound)
        self.critic = TwinCritic(config.state_dim, config.critic_hidden)
        self.selection = QNetwork(config.state_dim, config.selection_hidden) if config.uses_selection else None

    @torch.no_grad()
    def decide(self, agents, hidden, deterministic: bool = False, generator=None,
               mask=None) -> dict[str, torch.Tensor]:
        """Actions for a batch of states. SH-SACGNN samples m actions and keeps
        the one the selection network scores highest; the ablations sample
        one action (or take the mean with ``deterministic``). ``mask`` (B, 1+N)
        bool: the agents present (None: all)."""
        state, attention = self.encoder(agents, hidden, mask)
        out = {"attention": attention}
        if deterministic:
            out["action"] = self.actor.mean_action(state)
            return out
        if self.selection is None:
            out["action"] = self.actor.sample(state, generator=generator)[0]
            return out
        samples, _ = self.actor.sample(state, self.config.n_samples, generator=generator)
        scores = self.selection(state, samples)
        best = scores.argmax(dim=-1)
        out["action"] = samples[torch.arange(len(samples)), best]
        out["samples"], out["scores"] = samples, scores
        return out
