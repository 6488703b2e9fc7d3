"""Policies by name. ``make_policy("orca", safety_space=0.15)``,
``make_policy("sh-sacgnn", n_humans=5)`` (the shipped checkpoint) or
``make_policy("sh-sacgnn", checkpoint="runs/x/best.pt")``; ``make_policy("sarl", n_humans=5)``
and ``make_policy("rgl", n_humans=10)`` for CrowdNav's value-based planners. The SACGNN
family takes ``rule`` and ``turn_cost`` (``mjcrowd.policies.decision_rules``); a shipped
checkpoint's default is its manifest entry's ``deploy_rule``.

Any other policy comes by name through ``POLICY_REGISTRY``
(``mjcrowd.registry``): ``make_policy("mypkg.planner:MyPlanner", gain=2.0)``,
or the name an installed package registers in the entry-point group
``mjcrowd.policies``."""

from __future__ import annotations

from mjcrowd.policies.base import Policy, check_policy_object
from mjcrowd.policies.numerics import DEFAULT as NUMERICS_DEFAULT
from mjcrowd.policies.orca import OrcaPolicy
from mjcrowd.policies.straight import StraightToGoalPolicy
from mjcrowd.registry import Registry, distribution_of

# The paper's three and this project's variants (``mjcrowd.policies.networks.VARIANTS``): kinodynamic (the
# heading too) and obstacle-aware (the walls as graph nodes).
SACGNN_FAMILY = ("sh-sacgnn", "h-sacgnn", "sacgnn", "sh-sacgnn-kd", "sh-sacgnn-obs")
# CrowdNav's value-based planners (mjcrowd.policies.value_policy).
VALUE_BASED = ("sarl", "rgl")
TRAINED = SACGNN_FAMILY + VALUE_BASED


def _trained_policy(variant: str):
    def build(checkpoint=None, n_humans: int = 5, deterministic: bool | None = None, trained_world: str = "holonomic",
              numerics: str = NUMERICS_DEFAULT, rule: str | None = None, turn_cost: float | None = None):
        from mjcrowd.policies.sacgnn import SacgnnPolicy
        from mjcrowd.policies.shipped import CHECKPOINT_DIR, shipped_entry

        if checkpoint is None:
            # A shipped checkpoint decides by its manifest entry's deploy rule
            # unless told; a file given by path by its variant's default.
            entry = shipped_entry(variant, n_humans, trained_world)
            checkpoint = CHECKPOINT_DIR / entry["file"]
            if rule is None and deterministic is None:
                rule = entry.get("deploy_rule")
            if turn_cost is None and rule == entry.get("deploy_rule"):
                turn_cost = entry.get("deploy_turn_cost")
        return SacgnnPolicy(checkpoint, rule=rule, turn_cost=turn_cost, deterministic=deterministic,
                            expected_variant=variant, numerics=numerics)

    return build


def _value_policy(variant: str):
    def build(checkpoint=None, n_humans: int = 5, deterministic: bool | None = None, trained_world: str = "holonomic",
              numerics: str = NUMERICS_DEFAULT, depth: int | None = None, width: int | None = None,
              rule: str | None = None, turn_cost: float | None = None):
        from mjcrowd.policies.shipped import shipped_checkpoint
        from mjcrowd.policies.value_policy import ValuePolicy

        if rule is not None or turn_cost is not None:
            raise ValueError(f"{variant} takes no decision rule or turn cost: its planner takes the action of "
                             f"highest value (rules are for {', '.join(SACGNN_FAMILY)})")
        # ``deterministic`` is accepted for the CLI's sake: the planner's argmax always is.
        path = checkpoint or shipped_checkpoint(variant, n_humans, trained_world)
        return ValuePolicy(path, expected_variant=variant, depth=depth, width=width, numerics=numerics)

    return build


POLICIES = {
    "orca": OrcaPolicy,
    "straight": StraightToGoalPolicy,
    **{variant: _trained_policy(variant) for variant in SACGNN_FAMILY},
    **{variant: _value_policy(variant) for variant in VALUE_BASED},
}


POLICY_REGISTRY = Registry("policy", "mjcrowd.policies", POLICIES)


def make_policy(name: str, **kwargs) -> Policy:
    """The policy ``name`` stands for (built-in, ``module:attr`` or entry point), built with ``kwargs``."""
    factory = POLICY_REGISTRY.resolve(name)
    if POLICY_REGISTRY.is_builtin(name):
        return factory(**kwargs)
    try:
        policy = factory(**kwargs)
    except TypeError as error:  # the usual mistake: an argument the policy does not take
        raise ValueError(f"policy {name!r} cannot be built with {kwargs or 'no arguments'}: {error}") from None
    try:
        check_policy_object(policy, f"policy {name!r}")
    except TypeError as error:
        raise ValueError(str(error)) from None
    return policy


def policy_source(name: str) -> dict:
    """Where a policy name comes from, for a run's identity (spec.json):
    ``{"source": "builtin"}``, or the import path it resolves to and, where an
    installed distribution provides it, that distribution and its version."""
    source = POLICY_REGISTRY.source(name)
    if source == "builtin":
        return {"source": source}
    target = POLICY_REGISTRY.target_path(name)
    return {"source": source, "import": target, **(distribution_of(target) or {})}


__all__ = ["POLICIES", "POLICY_REGISTRY", "Policy", "policy_source", "SACGNN_FAMILY", "TRAINED", "VALUE_BASED", "make_policy"]
