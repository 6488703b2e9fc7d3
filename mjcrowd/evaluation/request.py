"""What one evaluation asks for, as data: the flags, an ``EvalRequest`` built
from a plain mapping, and the checks that refuse a bad one.

Every command that evaluates (``eval``, ``gap``, ``ladder``, ``video``,
``plot``) and every cell of a sweep shares these flags:

- the case flags (policy, its arguments, cases, split, workers);
- the env flags, one per scalar ``EnvConfig`` field with the config's own
  default (a new field is a new flag), plus ``randomised``, ``perception``
  and ``rung``.

The CLI (``mjcrowd.cli``) builds its parser from ``EVAL_FLAGS``; a sweep
checks its TOML keys against the same list and calls ``build_request`` on each
cell's mapping. Nothing here imports argparse: the functions read any object
whose attributes are the flags' names (an ``argparse.Namespace`` or the
``values`` of a mapping, see ``flag_values``).
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import os
import types
import typing
from collections.abc import Mapping
from typing import Any

from mjcrowd.config import (
    COLLISION_CHECKS,
    COLLISION_SOURCES,
    MAX_CASE_SEED,
    REWARDS,
    SCENARIOS,
    SPLIT_SEED_START,
    WORLDS,
    EnvConfig,
)
from mjcrowd.evaluation.evaluate import EvalSpec, case_seeds
from mjcrowd.policies.decision_rules import DECISION_RULES
from mjcrowd.policies.numerics import DEFAULT as NUMERICS_DEFAULT
from mjcrowd.policies.numerics import PRESETS as NUMERICS_PRESETS
from mjcrowd.robots.scout_mini.tracking import TRACKER_OPTIONS
from mjcrowd.rungs import TRAINED_ON
from mjcrowd.validation import ENV_RANGES


@dataclasses.dataclass(frozen=True)
class Flag:
    """One option of the evaluation commands, named by its mapping key."""

    name: str  # mapping key and argparse dest: "humans", "policy_kwargs"
    kind: type  # int, float, str or bool
    default: Any = None
    help: str = ""
    choices: tuple | None = None
    aliases: tuple[str, ...] = ()  # other keys that mean the same (a field's own name: "n_humans")
    switch: bool = False  # a bool that is only ever turned on (--deterministic), no --no- form
    repeat: bool = False  # a list of values, the flag given once per value
    minimum: int | None = None
    metavar: str | None = None
    group: str = "case"  # "case", "policy" or "env"

    @property
    def options(self) -> list[str]:
        return [f"--{name.replace('_', '-')}" for name in (self.name, *self.aliases)]

    def coerce(self, value, where: str = ""):
        """A mapping's value as this flag's type, or ValueError naming the key."""
        key = f"{where}{self.name}"
        if value is None:
            return None
        if self.repeat:
            values = [value] if isinstance(value, str) else value
            if not isinstance(values, list) or not all(isinstance(v, str) for v in values):
                raise ValueError(f"{key} must be a string or a list of strings, got {value!r}")
            return list(values)
        if self.kind is bool:
            ok = isinstance(value, bool)
        elif self.kind is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            value = float(value) if ok else value
        elif self.kind is int:
            ok = isinstance(value, int) and not isinstance(value, bool)
        else:
            ok = isinstance(value, str)
        if not ok:
            raise ValueError(f"{key} must be {_KIND_NAMES[self.kind]}, got {value!r}")
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"{key}: {value!r} is not one of {', '.join(map(str, self.choices))}")
        if self.minimum is not None and value < self.minimum:
            raise ValueError(f"{key} must be >= {self.minimum}, got {value}")
        return value


_KIND_NAMES = {bool: "true or false", float: "a number", int: "a whole number", str: "a string"}

# -- the flags ----------------------------------------------------------------------

_POLICY_NAMES = "a built-in name (orca, straight, sh-sacgnn, h-sacgnn, sacgnn, sarl, rgl), package.module:attr, " \
                "or a name registered in the entry-point group mjcrowd.policies"

CASE_FLAGS = (
    Flag("policy", str, None, _POLICY_NAMES, metavar="NAME"),
    Flag("policy_kwargs", str, None, "keyword arguments for the policy, as a JSON object (any policy) (default: none)",
         metavar="JSON", group="policy"),
    Flag("policy_arg", str, None, "one keyword argument for the policy, k=v (v parsed as JSON, else a string); "
         "repeat it for more; merged over --policy-kwargs (default: none)", repeat=True, metavar="K=V", group="policy"),
    Flag("safety_space", float, None, "ORCA only: safety space in m (default: 0)", group="policy"),
    Flag("checkpoint", str, None, "the trained policies, or a user policy that takes a checkpoint argument: "
         "checkpoint file (default: the shipped one)", group="policy"),
    Flag("trained_world", str, None, "trained built-ins: the shipped checkpoint trained (fine-tuned) in this world "
         "or on this ladder rung, e.g. holonomic+footprint (default: holonomic)", choices=TRAINED_ON, group="policy"),
    Flag("rule", str, None, "SACGNN family: how it decides (mjcrowd.policies.decision_rules): selection (m samples, "
         "the selection network's best; SH-SACGNN only), mean (the actor's mean action) or turn-aware (selection "
         "less --turn-cost per radian off the robot's velocity) (default: a shipped checkpoint's deploy_rule, else "
         "selection for SH-SACGNN, mean for the others)", choices=DECISION_RULES, group="policy"),
    Flag("turn_cost", float, None, "the turn-aware rule's score per radian of turn (default: the shipped "
         "checkpoint's deploy_turn_cost, else decision_rules.DEFAULT_TURN_COST)", group="policy"),
    Flag("deterministic", bool, False, "trained built-ins: the same as --rule mean", switch=True, group="policy"),
    Flag("numerics", str, None, "trained built-ins: portable (float64, next point on a 0.1 mm grid: the same "
         "episodes on any x86 CPU) or fast (float32, as trained) (default: portable)",
         choices=tuple(NUMERICS_PRESETS), group="policy"),
    Flag("cases", int, 500, "number of consecutive cases", minimum=1),
    Flag("split", str, "test", "val (seeds 0-99), test (1000-1499) or train (2000+)", choices=tuple(SPLIT_SEED_START)),
    Flag("seed_start", int, None, "evaluate seeds S..S+cases-1 instead of a split (default: the split's)", minimum=0),
)

# Run settings: not part of what is evaluated (results do not depend on them).
RUN_FLAGS = (
    Flag("workers", int, min(2, os.cpu_count() or 1), "worker processes (results do not depend on them)", minimum=1),
    Flag("quiet", bool, False, "no progress bar", switch=True),
)

_ENV_FLAG_NAMES = {"n_humans": "humans"}  # field -> flag, where they differ
_ENV_FLAG_ALIASES = {"robot_model": ("robot",)}  # more spellings of a field's flag (the issue's --robot)
_ENV_CHOICES = {
    "tracker": tuple(TRACKER_OPTIONS),
    "scenario": SCENARIOS,
    "world": WORLDS,
    "reward": REWARDS,
    "collision_check": COLLISION_CHECKS,
    "collision_source": COLLISION_SOURCES,
}
_ENV_HELP = {
    "tracker": "a named option of the robot's tracking layer over its defaults (unicycle and mujoco worlds; "
               "docs/experiments/tracker-turn-in-place.md)",
    "n_humans": "number of humans",
    "scenario": "where agents start and where they go: CrowdNav's circle_crossing/square_crossing, or a shipped "
                "family with walls (docs/scenarios.md)",
    "scenario_file": "a scenario file (TOML, docs/scenarios.md) describing a family of cases; replaces --scenario",
    "world": "holonomic: CrowdNav's kinematic world; unicycle: the tracking layer on a kinematic unicycle; "
             "mujoco: the skid-steer robot in MuJoCo",
    "robot_visible": "humans see and avoid the robot",
    "reward": "paper: SH-SACGNN eq. 2; crowdnav: CrowdNav's",
    "time_limit": "episode time limit in s (24 = CrowdNav's 25, which ends at t >= 24)",
    "history_len": "history vectors per agent",
    "collision_check": "continuous: the motion made in the step; crowdnav: CrowdNav's check",
    "collision_source": "what ends an episode: auto = disc (holonomic) / either disc or contact (mujoco)",
    "dt": "control step in s",
    "circle_radius": "circle_crossing radius in m",
    "square_width": "square_crossing width in m",
    "footprint": "the robot's disc is the chassis's circumscribed radius (≈ 0.42 m); success keeps 0.3 m",
    "footprint_shape": "with --footprint, kinematic worlds: collisions and discomfort use the robot's shape "
                       "(the SCOUT MINI's box, the Kobuki's circle), not its circumscribed disc",
    "actuation_delay": "s, a new next point reaches the tracking layer this late (whole 10 ms ticks)",
    "observation_delay": "s, the policy sees the world as it was this long ago (whole 0.05 s scans)",
    "robot_model": "the robot (mjcrowd.robots): scout_mini (the default), kobuki, package.module:attr or an entry "
                   "point of mjcrowd.robots; v_pref is capped at its top speed (the Kobuki's 0.7 m/s)",
    "crowd": "the humans' model (mjcrowd.humans): orca, social-force, package.module:attr or an entry point of mjcrowd.crowds",
}
_SCALAR_TYPES = (int, float, bool, str)
# Fields a --rung sets: their flags default to the rung's value (else the
# EnvConfig default, or the command's own default world), and a flag given
# overrides the rung.
RUNG_FIELDS = ("world", "footprint", "actuation_delay", "observation_delay")
# The flags that say where to run; with none of them, eval runs a shipped
# checkpoint on its deploy rung.
WHERE_FLAGS = (*RUNG_FIELDS, "randomised", "perception", "rung")


def _env_fields() -> list[tuple[dataclasses.Field, type, str]]:
    """(field, type, flag name) for every scalar EnvConfig field with a default."""
    hints = typing.get_type_hints(EnvConfig)
    return [
        (field, hints[field.name], _ENV_FLAG_NAMES.get(field.name, field.name))
        for field in dataclasses.fields(EnvConfig)
        if hints[field.name] in _SCALAR_TYPES and field.default is not dataclasses.MISSING
    ]


def _env_flags() -> tuple[Flag, ...]:
    from mjcrowd.rungs import rung_names

    flags = []
    for field, kind, name in _env_fields():
        help_text = _ENV_HELP.get(field.name, f"EnvConfig.{field.name}")
        if field.name in ENV_RANGES:  # the one range check is EnvConfig's (mjcrowd.validation)
            low, high, unit = ENV_RANGES[field.name]
            help_text += f"; range [{low:g}, {high:g}] {unit}"
        default = field.default
        if field.name in RUNG_FIELDS:
            help_text += " (default: the --rung's, else the command's own; EnvConfig: {})".format(field.default)
            default = None
        aliases = ((field.name,) if name != field.name else ()) + _ENV_FLAG_ALIASES.get(field.name, ())
        flags.append(Flag(name, kind, default, help_text, choices=_ENV_CHOICES.get(field.name), aliases=aliases,
                          group="env"))
    flags += [
        Flag("randomised", bool, None, "per-case physics, RandomisationConfig's ranges (mujoco world) "
             "(default: the --rung's, else off)", group="env"),
        Flag("perception", bool, None, "humans through LiDAR, detector and tracker; AMCL-like pose "
             "(PerceptionConfig) (default: the --rung's, else off)", group="env"),
        Flag("rung", str, None, f"a ladder rung's world and factors (mjcrowd.rungs): {', '.join(rung_names())}; "
             "the flags above override it (default: none)", metavar="NAME", group="env"),
    ]
    return tuple(flags)


ENV_FLAGS = _env_flags()
EVAL_FLAGS = CASE_FLAGS + RUN_FLAGS + ENV_FLAGS
_BY_KEY = {key: flag for flag in EVAL_FLAGS for key in (flag.name, *flag.aliases)}


def flag_values(mapping: Mapping[str, Any], where: str = "", default_world: str = "holonomic",
                flags=EVAL_FLAGS) -> types.SimpleNamespace:
    """Every flag's value from a plain mapping (TOML, JSON, Python): keys are
    flag names, with ``_`` or ``-`` (``humans``, ``seed-start``, ``n_humans``);
    missing keys take the flag's default. Unknown keys and wrong types raise
    ValueError naming the key (prefixed with ``where``)."""
    by_key = {key: flag for flag in flags for key in (flag.name, *flag.aliases)}
    values = {flag.name: flag.default for flag in flags}
    seen = {}
    for raw_key, value in mapping.items():
        key = raw_key.replace("-", "_")
        flag = by_key.get(key)
        if flag is None:
            raise ValueError(f"{where}unknown option {raw_key!r}; known: {', '.join(f.name for f in flags)}")
        if flag.name in seen:
            raise ValueError(f"{where}{raw_key!r} and {seen[flag.name]!r} are the same option")
        seen[flag.name] = raw_key
        values[flag.name] = flag.coerce(value, where)
    return types.SimpleNamespace(**values, default_world=default_world)


# -- policy arguments ------------------------------------------------------------------


def _is_trained(values) -> bool:
    from mjcrowd.policies import TRAINED

    return getattr(values, "policy", None) in TRAINED


def _is_user_policy(name: str | None) -> bool:
    from mjcrowd.policies import POLICY_REGISTRY

    return name is not None and not POLICY_REGISTRY.is_builtin(name)


def _trained_world(values) -> str:
    return getattr(values, "trained_world", None) or "holonomic"


def user_policy_kwargs(values) -> dict:
    """``--policy-kwargs`` (a JSON object) with every ``--policy-arg k=v`` over it."""
    kwargs = {}
    text = getattr(values, "policy_kwargs", None)
    if text is not None:
        try:
            kwargs = json.loads(text)
        except json.JSONDecodeError as error:
            raise ValueError(f"--policy-kwargs is not JSON ({error.msg} at character {error.pos}): {text!r}") \
                from None
        if not isinstance(kwargs, dict):
            raise ValueError(f"--policy-kwargs must be a JSON object ({{\"name\": value}}), got {text!r}")
    for item in getattr(values, "policy_arg", None) or []:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip().isidentifier():
            raise ValueError(f"--policy-arg takes k=v with k a Python name, got {item!r}")
        try:
            kwargs[key.strip()] = json.loads(raw)
        except json.JSONDecodeError:
            kwargs[key.strip()] = raw
    return kwargs


def _takes_checkpoint(name: str) -> bool:
    from mjcrowd.policies import POLICY_REGISTRY

    try:
        parameters = inspect.signature(POLICY_REGISTRY.resolve(name)).parameters.values()
    except (TypeError, ValueError):  # no signature to read: let the build say
        return True
    return any(p.name == "checkpoint" or p.kind is p.VAR_KEYWORD for p in parameters)


def policy_kwargs(values) -> dict:
    """The policy's keyword arguments (recorded in spec.json: they identify a run)."""
    from mjcrowd.policies import TRAINED

    extra = user_policy_kwargs(values)
    if values.policy == "orca":
        safety = values.safety_space
        return {"safety_space": 0.0 if safety is None else safety, **extra}
    if values.policy in TRAINED:
        kwargs = {"n_humans": values.humans, "checkpoint": values.checkpoint}
        if _trained_world(values) != "holonomic":
            kwargs["trained_world"] = _trained_world(values)
        if values.deterministic:
            kwargs["deterministic"] = True
        # A rule is recorded when given, or when a shipped checkpoint deploys by
        # another rule than its variant's default, so a run of the default rule
        # stays the run it was.
        rule, turn_cost = values.rule, values.turn_cost
        if rule is None and not values.deterministic:
            rule, turn_cost = _deploy_rule_if_not_default(values, turn_cost)
        if rule is not None:
            kwargs["rule"] = rule
        if turn_cost is not None:
            kwargs["turn_cost"] = turn_cost
        # Always recorded: runs with other numerics are other runs (run_dir refuses to mix them).
        kwargs["numerics"] = values.numerics or NUMERICS_DEFAULT
        return {**kwargs, **extra}
    if _is_user_policy(values.policy) and values.checkpoint is not None:
        extra = {"checkpoint": values.checkpoint, **extra}
    return extra


def _deploy_rule_if_not_default(values, turn_cost):
    """(rule, turn cost) of the shipped checkpoint's manifest entry where its
    deploy rule is not the variant's default; (None, turn_cost) otherwise."""
    from mjcrowd.policies import SACGNN_FAMILY
    from mjcrowd.policies.decision_rules import default_rule
    from mjcrowd.policies.networks import NetworkConfig
    from mjcrowd.policies.shipped import shipped_entry

    if values.policy not in SACGNN_FAMILY or values.checkpoint is not None:
        return None, turn_cost
    entry = shipped_entry(values.policy, values.humans, _trained_world(values))
    rule = entry.get("deploy_rule")
    if rule is None or rule == default_rule(NetworkConfig(variant=values.policy).uses_selection):
        return None, turn_cost
    return rule, turn_cost if turn_cost is not None else entry.get("deploy_turn_cost")


# -- env arguments ---------------------------------------------------------------------


def _policy_uses_footprint(values) -> bool:
    """A rung's footprint for this policy: the true radius for a policy that was
    not trained, a trained policy's own radius (``mjcrowd.policies.footprint``)."""
    if getattr(values, "policy", None) is None:
        return True
    from mjcrowd.policies.footprint import policy_footprint

    return policy_footprint(values.policy, policy_kwargs(values))[0]


def env_kwargs(values) -> dict:
    """EnvConfig arguments: the flags, over the --rung's values, over the defaults."""
    from mjcrowd.config import RandomisationConfig
    from mjcrowd.perception.config import PerceptionConfig
    from mjcrowd.robots import DEFAULT_ROBOT, robot_spec
    from mjcrowd.rungs import for_policy, get_rung

    robot = robot_spec(getattr(values, "robot_model", None) or DEFAULT_ROBOT)
    rung = None if getattr(values, "rung", None) is None else get_rung(values.rung).for_robot(robot)
    if rung is not None and getattr(values, "footprint", None) is None:
        rung = for_policy(rung, _policy_uses_footprint(values))
    base = {} if rung is None else rung.env_kwargs()
    kwargs = {}
    for field, _, name in _env_fields():
        value = getattr(values, name)
        if value is None and field.name in RUNG_FIELDS:
            fallback = getattr(values, "default_world", "holonomic") if field.name == "world" else field.default
            value = base.get(field.name, fallback)
        if field.name == "tracker" and value == field.default:
            continue  # a run of the default tracker stays the spec.json it was
        kwargs[field.name] = value
    for name, flag, config in (("randomisation", "randomised", RandomisationConfig),
                               ("perception", "perception", PerceptionConfig)):
        on = getattr(values, flag, None)
        make = (lambda: RandomisationConfig.for_robot(robot)) if config is RandomisationConfig else config
        value = base.get(name) if on is None else (make() if on else None)
        if value is not None or name in base:
            kwargs[name] = value
    if rung is None and getattr(values, "footprint", None) is None and _is_trained(values):
        # A trained policy runs at the radius it was trained with (its checkpoint's
        # footprint), as on every rung; ORCA keeps the protocol's 0.3 m unless told.
        kwargs["footprint"] = _policy_uses_footprint(values)
    return kwargs


def take_deploy_rung(values) -> str | None:
    """``mjcrowd eval`` of a shipped checkpoint with no world, rung or factor
    flag: sets ``values.rung`` to the checkpoint's ``deploy_rung`` (the rung it
    was trained or fine-tuned on, see ``mjcrowd.policies.shipped``) and returns
    it; None where nothing changes (a flag given, ``--checkpoint``, or the
    deploy rung is the default world anyway)."""
    from mjcrowd.policies.shipped import shipped_entry

    if not _is_trained(values) or values.checkpoint is not None:
        return None
    if any(getattr(values, flag, None) is not None for flag in WHERE_FLAGS):
        return None
    rung = shipped_entry(values.policy, values.humans, _trained_world(values)).get("deploy_rung")
    if rung is None or rung == values.default_world:
        return None
    values.rung = rung
    return rung


# -- checks ----------------------------------------------------------------------------


def check_values(values) -> None:
    """Refusals that need no env or policy built, so they come first: a flag
    that does not apply to the chosen policy is refused with the reason."""
    from mjcrowd.policies import POLICY_REGISTRY, TRAINED

    names = getattr(values, "policies", None) or [values.policy]
    bases = [name.partition("@")[0] for name in names]
    for name in bases:
        POLICY_REGISTRY.source(name)  # an unknown name fails here, naming the choices
    user_policy_kwargs(values)
    trained = [name for name in bases if name in TRAINED]
    user = [name for name in bases if _is_user_policy(name)]
    if getattr(values, "checkpoint", None) is not None:
        if not trained and not (user and all(_takes_checkpoint(name) for name in user)):
            raise ValueError(f"--checkpoint is for the trained policies ({', '.join(TRAINED)}) and for user "
                             f"policies that take a checkpoint argument; {', '.join(names)} "
                             f"{'takes' if len(names) == 1 else 'take'} none")
        if getattr(values, "trained_world", None) is not None and getattr(values, "policies", None) is None:
            raise ValueError("--trained-world picks a shipped checkpoint; with --checkpoint the file is used, and "
                             "where it was trained is its own record (leave --trained-world out)")
    if not trained:
        for flag, name, given in (("--trained-world", "trained_world", None), ("--numerics", "numerics", None),
                                  ("--deterministic", "deterministic", False)):
            if getattr(values, name, given) not in (given,) and getattr(values, "policies", None) is None:
                raise ValueError(f"{flag} is for the trained built-in policies ({', '.join(TRAINED)}); "
                                 f"{', '.join(names)} {'takes' if len(names) == 1 else 'take'} none "
                                 f"(a user policy takes its own arguments through --policy-kwargs)")
    if getattr(values, "safety_space", None) is not None and "orca" not in bases:
        raise ValueError(f"--safety-space is ORCA's; {', '.join(names)} {'takes' if len(names) == 1 else 'take'} "
                         f"none (a user policy takes its own arguments through --policy-kwargs)")
    _check_rule_values(values, bases)
    seed_start = getattr(values, "seed_start", None)
    if seed_start is not None and seed_start + getattr(values, "cases", 1) - 1 > MAX_CASE_SEED:
        raise ValueError(f"--seed-start {seed_start} with --cases {values.cases} reaches seed "
                         f"{seed_start + values.cases - 1}; case seeds go up to {MAX_CASE_SEED}")


def _check_rule_values(values, names: list[str]) -> None:
    """--rule and --turn-cost: for the SACGNN family only, and --deterministic agrees."""
    from mjcrowd.policies import SACGNN_FAMILY, VALUE_BASED

    rule, turn_cost = getattr(values, "rule", None), getattr(values, "turn_cost", None)
    if getattr(values, "deterministic", False) and rule not in (None, "mean"):
        raise ValueError(f"--deterministic is --rule mean; --rule {rule} asks for another rule (pass one of them)")
    if turn_cost is not None and rule not in (None, "turn-aware"):
        raise ValueError(f"--turn-cost is for --rule turn-aware, not --rule {rule}")
    given = [flag for flag, value in (("--rule", rule), ("--turn-cost", turn_cost)) if value is not None]
    if not given:
        return
    value_based = [name for name in names if name in VALUE_BASED]
    if value_based:
        raise ValueError(f"{' and '.join(given)}: {', '.join(value_based)} take{'s' if len(value_based) == 1 else ''} "
                         f"no decision rule (the planner takes the action of highest value)")
    if not any(name in SACGNN_FAMILY for name in names):
        raise ValueError(f"{' and '.join(given)} {'is' if len(given) == 1 else 'are'} for {', '.join(SACGNN_FAMILY)}; "
                         f"{', '.join(names)} {'takes' if len(names) == 1 else 'take'} none")


# -- the request -----------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class EvalRequest:
    """One evaluation, resolved: what to play (``spec``) on which case seeds."""

    spec: EvalSpec
    seeds: tuple[int, ...]
    rung: str | None  # the --rung it runs on, if any
    deploy_rung: str | None  # set where a shipped checkpoint's deploy rung was taken


def request_from_values(values, take_deploy: bool = True) -> EvalRequest:
    """The request of flag values already checked by ``check_values`` (an
    ``argparse.Namespace`` or ``flag_values``' result; ``values.rung`` is set
    where the deploy rung is taken)."""
    if values.policy is None:
        raise ValueError("no policy: give --policy (policy = \"...\" in a sweep)")
    deploy_rung = take_deploy_rung(values) if take_deploy else None
    seeds = case_seeds(values.split, values.cases, values.seed_start)
    spec = EvalSpec(policy=values.policy, policy_kwargs=policy_kwargs(values), env_kwargs=env_kwargs(values))
    return EvalRequest(spec, tuple(seeds), values.rung, deploy_rung)


def build_request(mapping: Mapping[str, Any], where: str = "", default_world: str = "holonomic") -> EvalRequest:
    """An ``EvalRequest`` from a plain mapping of flag values (a sweep's cell)."""
    values = flag_values(mapping, where, default_world)
    check_values(values)
    return request_from_values(values)


def argv_of(mapping: Mapping[str, Any]) -> list[str]:
    """The ``mjcrowd eval`` arguments that say the same as a mapping (for messages and records)."""
    argv = []
    for key, value in mapping.items():
        flag = _BY_KEY.get(key.replace("-", "_"))
        option = "--" + key.replace("_", "-")
        if isinstance(value, bool):
            if value:
                argv.append(option)
            elif flag is None or not flag.switch:
                argv.append("--no-" + option[2:])
        elif isinstance(value, list):
            for item in value:
                argv += [option, str(item)]
        else:
            argv += [option, str(value)]
    return argv
