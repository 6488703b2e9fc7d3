"""What a value-based planner (SARL, RGL) assumes about the next step.

The joint state is kept as two raw arrays in the world frame, batched:

- ``robot`` (B, 8): px, py, vx, vy, r, gx, gy, v_pref;
- ``humans`` (B, N, 5): px, py, vx, vy, r; with ``mask`` (B, N) bool, True
  where a human fills the slot (None: every slot).

Each network turns them into its own features (``value_networks``). This
module holds the 81 holonomic actions, the one-step propagation of the robot
(it jumps to p + v·dt), the constant-velocity propagation of the humans and
the one-step estimate of CrowdNav's reward, all in numpy (a decision's
geometry is a few hundred numbers: numpy's per-call cost is a fraction of
torch's). The env is never queried: the planner works from the observation
alone.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mjcrowd.config import CONTROL_DT, CrowdNavReward
from mjcrowd.env.observation import POS_X, POS_Y, RADIUS, VEL_X, VEL_Y
from mjcrowd.policies.base import humans_mask

# Column layout of the raw joint state.
R_PX, R_PY, R_VX, R_VY, R_RADIUS, R_GX, R_GY, R_VPREF = range(8)
ROBOT_DIM = 8
H_PX, H_PY, H_VX, H_VY, H_RADIUS = range(5)
HUMAN_DIM = 5

N_SPEEDS = 5
N_HEADINGS = 16
N_ACTIONS = 1 + N_SPEEDS * N_HEADINGS  # stop + 5 speeds x 16 headings = 81


def speed_fractions(n_speeds: int = N_SPEEDS) -> np.ndarray:
    """(e^((i+1)/n) − 1)/(e − 1) for i = 0..n−1: 0.129, 0.286, 0.479, 0.713, 1.0
    of v_pref (denser at low speed, as CrowdNav's ``build_action_space``)."""
    i = np.arange(n_speeds)
    return (np.exp((i + 1) / n_speeds) - 1.0) / (math.e - 1.0)


def action_velocities(v_pref: float = 1.0, n_speeds: int = N_SPEEDS, n_headings: int = N_HEADINGS) -> np.ndarray:
    """(1 + n_speeds·n_headings, 2) velocities in the world frame, float64:
    row 0 stops; row 1 + k·n_speeds + i moves at speed i along heading
    2πk/n_headings (headings in [0, 2π), CCW from +x)."""
    speeds = speed_fractions(n_speeds) * v_pref
    headings = np.arange(n_headings) * (2.0 * math.pi / n_headings)
    vx = (np.cos(headings)[:, None] * speeds[None, :]).reshape(-1)
    vy = (np.sin(headings)[:, None] * speeds[None, :]).reshape(-1)
    return np.concatenate([np.zeros((1, 2)), np.stack([vx, vy], axis=1)])


def joint_state(observation: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The newest state of an observation: robot (8,), humans (N, 5), mask (N,),
    float64 in the world frame (masked slots keep whatever the env put there)."""
    robot = observation["robot"][-1]
    humans = observation["humans"][:, -1]
    state = np.empty(ROBOT_DIM)
    state[[R_PX, R_PY]] = robot[[POS_X, POS_Y]]
    state[[R_VX, R_VY]] = robot[[VEL_X, VEL_Y]]
    state[R_RADIUS] = robot[RADIUS]
    state[[R_GX, R_GY]] = observation["goal"]
    state[R_VPREF] = observation["v_pref"][0]
    human_state = humans[:, [POS_X, POS_Y, VEL_X, VEL_Y, RADIUS]].astype(np.float64)
    return state, human_state, humans_mask(observation)


def stack_joint_states(observations: list[dict]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``joint_state`` of several observations: (B, 8), (B, N, 5), (B, N)."""
    states = [joint_state(o) for o in observations]
    return tuple(np.stack([s[k] for s in states]) for k in range(3))


def propagate_robot(robot: np.ndarray, velocities: np.ndarray, dt: float) -> np.ndarray:
    """(B, 8) robot states and (A, 2) or (B, A, 2) velocities → (B, A, 8): the
    holonomic robot at p + v·dt moving at v."""
    velocities = np.broadcast_to(velocities, (robot.shape[0], *velocities.shape[-2:]))
    nxt = np.repeat(robot[:, None, :], velocities.shape[1], axis=1)
    nxt[..., R_PX:R_PY + 1] += velocities * dt
    nxt[..., R_VX:R_VY + 1] = velocities
    return nxt


def propagate_humans(humans: np.ndarray, dt: float) -> np.ndarray:
    """Constant velocity: every human at p + v·dt, same velocity and radius."""
    nxt = np.array(humans, dtype=np.float64)
    nxt[..., H_PX:H_PY + 1] += nxt[..., H_VX:H_VY + 1] * dt
    return nxt


@dataclasses.dataclass(frozen=True)
class PlannerConfig:
    """How a value planner scores an action: Q = r̂ + γ^(dt·v_pref)·V(ŝ').

    ``depth``/``width``: RGL's d-step lookahead over the top-``width`` actions
    (d = 1: one step, SARL's rule). ``reward``: the weights of CrowdNav's
    reward that the one-step estimate uses (the env's ``crowdnav_reward``).
    """

    gamma: float = 0.9
    dt: float = CONTROL_DT
    depth: int = 1
    width: int = 1
    reward: CrowdNavReward = CrowdNavReward()

    def __post_init__(self) -> None:
        if not 0 < self.gamma <= 1:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma}")
        if not self.dt > 0:
            raise ValueError(f"dt must be positive, got {self.dt}")
        if not (isinstance(self.depth, int) and self.depth >= 1):
            raise ValueError(f"depth must be an integer >= 1, got {self.depth!r}")
        if not (isinstance(self.width, int) and 1 <= self.width <= N_ACTIONS):
            raise ValueError(f"width must be an integer in 1..{N_ACTIONS}, got {self.width!r}")
        if not isinstance(self.reward, CrowdNavReward):
            raise ValueError("reward must be a mjcrowd.config.CrowdNavReward")

    def discount(self, v_pref):
        """γ̄ = γ^(dt·v_pref), CrowdNav's per-step discount (numpy or torch)."""
        return self.gamma ** (self.dt * v_pref)

    def to_dict(self) -> dict:
        return {**dataclasses.asdict(self), "reward": dataclasses.asdict(self.reward)}

    @classmethod
    def from_dict(cls, values: dict) -> "PlannerConfig":
        values = dict(values)
        values["reward"] = CrowdNavReward(**values.get("reward", {}))
        return cls(**values)


def estimate_reward(robot: np.ndarray, next_robot: np.ndarray, humans: np.ndarray, next_humans: np.ndarray,
                    mask: np.ndarray | None, config: PlannerConfig) -> tuple[np.ndarray, np.ndarray]:
    """CrowdNav's reward for moving robot → next_robot while the humans move
    humans → next_humans, both in straight lines: (reward, terminal), each of
    the leading shape of ``next_robot``.

    ``robot`` (..., 8) and ``humans`` (..., N, 5) broadcast against the next
    states (..., 8) and (..., N, 5). The gap is the closest approach of the
    discs during the step, the env's continuous check (CrowdNav's estimate
    looks only at the end of the step, and misses a human crossed mid-step).
    Masked humans are left out; without any human the gap is +inf.
    """
    rel_start = humans[..., H_PX:H_PY + 1] - robot[..., None, R_PX:R_PY + 1]
    rel_end = next_humans[..., H_PX:H_PY + 1] - next_robot[..., None, R_PX:R_PY + 1]
    rel_start = np.broadcast_to(rel_start, rel_end.shape)
    d = rel_end - rel_start
    length_sq = (d * d).sum(-1)
    u = np.clip(-(rel_start * d).sum(-1) / np.maximum(length_sq, 1e-300), 0.0, 1.0)
    closest = rel_start + u[..., None] * d
    gap = np.sqrt((closest * closest).sum(-1)) - next_robot[..., None, R_RADIUS] - humans[..., H_RADIUS]
    if mask is not None:
        gap = np.where(mask, gap, np.inf)
    d_min = gap.min(-1) if gap.shape[-1] else np.full(gap.shape[:-1], np.inf)
    to_goal = next_robot[..., R_GX:R_GY + 1] - next_robot[..., R_PX:R_PY + 1]
    reached = np.sqrt((to_goal * to_goal).sum(-1)) < next_robot[..., R_RADIUS]
    collided = d_min < 0
    w = config.reward
    discomfort = np.where(d_min < w.discomfort_dist,
                          (d_min - w.discomfort_dist) * w.discomfort_penalty_factor * config.dt, 0.0)
    reward = np.where(collided, w.collision, np.where(reached, w.success, discomfort))
    return reward, collided | reached
