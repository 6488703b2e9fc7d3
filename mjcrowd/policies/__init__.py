"""Policies by name. ``make_policy("orca", safety_space=0.15)``."""

from __future__ import annotations

from mjcrowd.policies.base import Policy
from mjcrowd.policies.orca import OrcaPolicy
from mjcrowd.policies.straight import StraightToGoalPolicy

POLICIES: dict[str, type[Policy]] = {
    "orca": OrcaPolicy,
    "straight": StraightToGoalPolicy,
}


def make_policy(name: str, **kwargs) -> Policy:
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; choose one of {', '.join(sorted(POLICIES))}")
    return POLICIES[name](**kwargs)


__all__ = ["POLICIES", "Policy", "make_policy"]
