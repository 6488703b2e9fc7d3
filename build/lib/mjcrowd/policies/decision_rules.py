"""How a SACGNN-family policy turns its networks' output into one action.

``selection``   the paper's SH-SACGNN rule: m actions sampled from the actor,
                the one the selection network scores highest.
``mean``        the actor's mean action (SACGNN's and H-SACGNN's rule).
``turn-aware``  selection on penalised scores: each sample loses
                ``turn_cost`` per radian between its displacement and the
                robot's velocity. A base that must turn (skid-steer) keeps its
                heading unless another direction scores clearly better.

The rule reads only the observation: the robot's velocity is V_t of its
newest history vector.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mjcrowd.env.observation import VEL_X, VEL_Y
from mjcrowd.validation import non_negative, require

DECISION_RULES = ("selection", "mean", "turn-aware")
# The rules that score the actor's samples: they need the selection network.
SELECTION_RULES = ("selection", "turn-aware")
# Score units (the selection network's Q-values) per radian. On the MuJoCo-tuned
# SH-SACGNN checkpoint the four samples' scores span ~0.06 (median per step), so
# a quarter turn (0.16) outweighs a typical preference. Of 0.05, 0.1 and 0.3,
# 0.1 validated best there (README, "The decision rule on wheels"), still below
# plain selection: no shipped checkpoint deploys with this rule.
DEFAULT_TURN_COST = 0.1
# m/s; slower than this the velocity gives no heading, and no sample is penalised.
MIN_HEADING_SPEED = 0.05


@dataclasses.dataclass(frozen=True)
class DecisionRule:
    """A rule by name; ``turn_cost`` is the turn-aware rule's only parameter
    (None there means DEFAULT_TURN_COST)."""

    name: str
    turn_cost: float | None = None

    def __post_init__(self) -> None:
        require(self.name in DECISION_RULES,
                f"unknown decision rule {self.name!r}; choose one of {', '.join(DECISION_RULES)}")
        if self.name != "turn-aware":
            require(self.turn_cost is None, f"turn_cost is for the turn-aware rule, not {self.name!r}")
            return
        if self.turn_cost is None:
            object.__setattr__(self, "turn_cost", DEFAULT_TURN_COST)
        non_negative("turn_cost", self.turn_cost)

    @property
    def needs_selection(self) -> bool:
        return self.name in SELECTION_RULES


def default_rule(has_selection: bool) -> str:
    """The paper's rule: selection where there is a selection network, else the mean."""
    return "selection" if has_selection else "mean"


def decision_rule(has_selection: bool, rule: str | None = None, turn_cost: float | None = None,
                  deterministic: bool | None = None, what: str = "this checkpoint") -> DecisionRule:
    """The rule a checkpoint decides by: ``rule``, else ``deterministic`` (the
    older switch: True is "mean", False a sampling rule, "selection" unless
    ``rule`` says "turn-aware"), else the default. ``what`` names the
    checkpoint in errors."""
    if deterministic and rule not in (None, "mean"):
        raise ValueError(f"deterministic=True is the mean rule, not {rule!r}")
    if deterministic is False and rule == "mean":
        raise ValueError("deterministic=False asks for a sampling rule, not 'mean'")
    if rule is None:
        rule = default_rule(has_selection) if deterministic is None else ("mean" if deterministic else "selection")
    chosen = DecisionRule(rule, turn_cost)
    if chosen.needs_selection and not has_selection:
        raise ValueError(f"the {rule} rule scores samples with the selection network, which {what} has none of "
                         f"(only SH-SACGNN has one); use the mean rule")
    return chosen


def robot_velocity(observation: dict) -> np.ndarray:
    """(2,) the robot's velocity in the world frame, from its newest history vector."""
    return np.asarray(observation["robot"][-1, VEL_X:VEL_Y + 1], dtype=float)


def turn_angles(samples: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """(m,) radians in [0, pi] between each displacement (m, 2) and the velocity;
    0 for all when the robot is slower than MIN_HEADING_SPEED (no heading), and
    for a zero displacement (no direction to turn to)."""
    samples = np.asarray(samples, dtype=float)
    velocity = np.asarray(velocity, dtype=float)
    if np.hypot(*velocity) < MIN_HEADING_SPEED:
        return np.zeros(len(samples))
    cross = velocity[0] * samples[:, 1] - velocity[1] * samples[:, 0]
    dot = samples @ velocity
    return np.arctan2(np.abs(cross), dot)


def turn_aware_scores(samples: np.ndarray, scores: np.ndarray, velocity: np.ndarray, turn_cost: float) -> np.ndarray:
    """(m,) the selection scores less ``turn_cost`` per radian of turn; with
    ``turn_cost`` 0 they equal the scores, so the choice is selection's."""
    return np.asarray(scores, dtype=float) - turn_cost * turn_angles(samples, velocity)
