"""How a run is named in a table, and the order rows come in."""

from __future__ import annotations

from pathlib import Path

from mjcrowd.robots import DEFAULT_ROBOT

DISPLAY_NAMES = {"orca": "ORCA", "sarl": "SARL", "rgl": "RGL", "sacgnn": "SACGNN", "h-sacgnn": "H-SACGNN",
                 "sh-sacgnn": "SH-SACGNN", "sh-sacgnn-kd": "SH-SACGNN-KD (kinodynamic variant)",
                 "sh-sacgnn-obs": "SH-SACGNN-OBS (obstacle-aware variant)",
                 "straight": "straight to goal"}
WORLD_NAMES = {"holonomic": "holonomic", "mujoco": "MuJoCo"}
# Rows in the order the paper lists its methods; any other policy after them.
POLICY_ORDER = ("orca", "straight", "sarl", "rgl", "sacgnn", "h-sacgnn", "sh-sacgnn", "sh-sacgnn-kd", "sh-sacgnn-obs")
# Without --baseline, these are compared with each other case by case.
FAMILY = ("sacgnn", "h-sacgnn", "sh-sacgnn")
# How a decision rule reads in a row label (mjcrowd.policies.decision_rules).
RULE_NAMES = {"mean": "mean action", "selection": "samples + selection", "turn-aware": "turn-aware selection"}


def policy_label(policy: str, policy_kwargs: dict) -> str:
    label = DISPLAY_NAMES.get(policy, policy)
    if policy_kwargs.get("trained_world", "holonomic") != "holonomic":
        world = policy_kwargs["trained_world"]
        # A world: fine-tuned there from a holonomic run; a rung: trained on it.
        label += f" (fine-tuned in {WORLD_NAMES[world]})" if world in WORLD_NAMES else f" (trained on {world})"
    if policy_kwargs.get("checkpoint"):
        label += f" ({Path(policy_kwargs['checkpoint']).name})"
    # A rule is in the kwargs when it is not the variant's default (or was asked for).
    rule = "mean" if policy_kwargs.get("deterministic") else policy_kwargs.get("rule")
    if rule is not None:
        label += f" [{RULE_NAMES.get(rule, rule)}]"
    return label


def ladder_label(run: dict) -> str:
    """A ladder run's label: its policy's, and how the humans reacted to the
    robot (ORCA's robot_visible, or another crowd, which says it)."""
    label = policy_label(run["policy"], run["policy_kwargs"])
    crowd = run.get("env_kwargs", {}).get("crowd", "orca")
    if crowd != "orca":
        label += f" ({crowd} humans)"
    elif run.get("robot_visible"):
        label += " (robot visible)"
    robot = (run.get("robot") or {}).get("name")
    if robot and robot != DEFAULT_ROBOT:
        label += f" on {robot}"
    return label


def policy_rank(policy: str) -> int:
    """Where a policy's rows go: the paper's order, then every other policy."""
    return POLICY_ORDER.index(policy) if policy in POLICY_ORDER else len(POLICY_ORDER)
