"""SARL and RGL as policies: plan over the 81 actions, return the next point.

For each action a the planner moves the robot to p + v_a·dt, the humans to
their predicted next states (SARL: constant velocity; RGL: its state
predictor), estimates CrowdNav's reward of the step and scores

    Q(s, a) = r̂(s, a) + γ^(dt·v_pref) · (1 − done) · V_d(ŝ'),

V_1 = V and, RGL's d-step lookahead over the top-w actions,
V_d(s) = V(s)/d + (d−1)/d · max_a' [r̂(s, a') + γ̄ · V_{d−1}(ŝ')]. The 81
next states of a decision go through the network in one batched forward.
``done`` (an estimated collision or arrival) stops the bootstrap: the value
past the end of an episode is 0, as in training. (CrowdNav and RGL add
γ̄·V(ŝ') there too, a value of a state their networks never trained on.)

The policy returns v_a·dt, the displacement to the chosen next point, so the
tracking layer drives it in the unicycle and MuJoCo worlds like any policy.
It reads only the observation.
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import torch

from mjcrowd.policies import numerics as numerics_module
from mjcrowd.policies.base import Policy
from mjcrowd.policies.checkpoint import trained_body_radius
from mjcrowd.policies.lookahead import R_VPREF, action_velocities, estimate_reward, joint_state, propagate_robot
from mjcrowd.policies.numerics import Numerics
from mjcrowd.policies.value_networks import ValueModel, load_value_model


UNIT_ACTIONS = action_velocities(1.0)  # (81, 2) action velocities at v_pref = 1
# Portable numerics: the float32 scores within this of the best are rescored in float64.
SCREEN_MARGIN = 1e-4


def q_values(model: ValueModel, robot: np.ndarray, humans: np.ndarray, mask: np.ndarray | None = None,
             depth: int | None = None, return_attention: bool = False, actions: np.ndarray | None = None):
    """Q (B, A) of every action from raw joint states (numpy; −inf for the
    actions a d > 1 lookahead does not expand past the top ``width``); with
    ``return_attention`` also the value network's attention (B, A, 1+N) at
    each action's next state. One batched forward of the value network per
    level (B·81 states), one of RGL's predictor. ``actions``: indices of a
    subset of the 81 to score instead (one-step lookahead only)."""
    planner = model.planner
    depth = planner.depth if depth is None else depth
    if actions is not None and depth > 1:
        raise ValueError("a subset of actions is scored with the one-step lookahead only")
    velocities = UNIT_ACTIONS if actions is None else UNIT_ACTIONS[actions]
    b, n = humans.shape[:2]
    a = len(velocities)
    # The humans' next states do not depend on the robot's action: it is invisible to them.
    next_humans = model.predict_humans(robot, humans, mask)
    next_robot = propagate_robot(robot, velocities[None] * robot[:, None, R_VPREF:R_VPREF + 1], planner.dt)
    reward, done = estimate_reward(robot[:, None], next_robot, humans[:, None], next_humans[:, None],
                                   None if mask is None else mask[:, None], planner)
    flat_humans = np.broadcast_to(next_humans[:, None], (b, a, n, next_humans.shape[-1])).reshape(b * a, n, -1)
    flat_mask = None if mask is None else np.broadcast_to(mask[:, None], (b, a, n)).reshape(b * a, n)
    out = model.evaluate(next_robot.reshape(b * a, -1), flat_humans, flat_mask, return_attention=return_attention)
    value, attention = out if return_attention else (out, None)
    value = value.reshape(b, a)
    discount = planner.discount(robot[:, R_VPREF])[:, None]
    alive = ~done
    q = reward + discount * alive * value
    if depth > 1:
        # V_d at the top-w next states, from V_{d-1} one step further.
        top = np.argsort(-q, axis=1, kind="stable")[:, :planner.width]  # (B, w)
        w = top.shape[1]
        rows = np.arange(b)[:, None]
        chosen_robot = next_robot[rows, top].reshape(b * w, -1)
        chosen_humans = np.broadcast_to(next_humans[:, None], (b, w, n, next_humans.shape[-1])).reshape(b * w, n, -1)
        chosen_mask = None if mask is None else np.broadcast_to(mask[:, None], (b, w, n)).reshape(b * w, n)
        inner = q_values(model, chosen_robot, chosen_humans, chosen_mask, depth - 1).max(1).reshape(b, w)
        v_d = value[rows, top] / depth + (depth - 1) / depth * inner
        deep = np.full_like(q, -np.inf)
        deep[rows, top] = reward[rows, top] + discount * alive[rows, top] * v_d
        q = deep
    if return_attention:
        return q, attention.reshape(b, a, -1)
    return q


class ValuePolicy(Policy):
    """SARL or RGL from a checkpoint (``mjcrowd.policies.value_networks``).

    ``depth``/``width`` override the checkpoint's lookahead (RGL: d = 1, w = 1
    by default; d = 2, w = 2 is the paper's deeper variant). ``numerics``:
    ``"fast"`` plans in float32 as trained. ``"portable"`` (default) decides
    as a float64 planner would, so that CPUs with other kernels pick the same
    action: with the one-step lookahead, float32 scores all 81 actions and
    float64 rescores those within ``SCREEN_MARGIN`` of the best when there
    are several (float32's error is ~1e-7, so the float64 argmax is always
    among them, and a lone candidate is it); this keeps the decision within
    the latency budget. Deeper lookaheads run in float64 throughout.
    ``last_decision["q"]`` holds the float32 scores, with the rescored ones
    in float64.
    After each ``act``, ``last_decision`` holds ``q`` (81,), ``index``, the
    value network's ``attention`` at the chosen next state (robot first,
    exactly 0 on masked humans) and the returned ``action``.
    """

    reads_humans_mask = True

    def __init__(self, checkpoint: str | Path, expected_variant: str | None = None, depth: int | None = None,
                 width: int | None = None, numerics: str | Numerics = numerics_module.DEFAULT) -> None:
        self.model, payload = load_value_model(checkpoint, expected_variant)
        if depth is not None or width is not None:
            self.model.planner = dataclasses.replace(
                self.model.planner, depth=depth or self.model.planner.depth, width=width or self.model.planner.width)
        self.config = self.model.config
        self.planner = self.model.planner
        self.numerics = numerics_module.resolve(numerics)
        dtype = self.numerics.dtype
        # The float32 weights convert to float64 exactly; a copy keeps self.model as loaded.
        self._net = self.model if dtype == torch.float32 else copy.deepcopy(self.model).to(dtype)
        self._screen = self.model if dtype != torch.float32 and self.planner.depth == 1 else None
        self.name = self.config.variant
        self.checkpoint = str(checkpoint)
        self.trained_env = payload.get("env", {})
        self.trained_radius, self.trained_footprint = trained_body_radius(self.trained_env)
        self.last_decision: dict[str, np.ndarray] = {}

    def act(self, observation):
        robot, humans, mask = joint_state(observation)
        state = (robot[None], humans[None], None if mask.all() else mask[None])
        if self._screen is None:
            q, attention = q_values(self._net, *state, return_attention=True)
        else:
            q, attention = q_values(self._screen, *state, return_attention=True)
            candidates = np.flatnonzero(q[0] >= q[0].max() - SCREEN_MARGIN)
            if len(candidates) > 1:  # one candidate: the float64 argmax already
                exact, exact_attention = q_values(self._net, *state, return_attention=True, actions=candidates)
                q[0, candidates], attention[0, candidates] = exact[0], exact_attention[0]
        index = int(np.argmax(q[0]))
        action = UNIT_ACTIONS[index] * (robot[R_VPREF] * self.planner.dt)
        self.last_decision = {"q": q[0], "index": np.array(index), "attention": attention[0, index],
                              "action": action}
        return action
