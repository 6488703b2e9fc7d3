"""What the report needs from a ``gap.json`` or ``ladder.json``, checked
before any table reads it, so a foreign or older file is named and skipped
instead of failing halfway through the report.

A schema is a type (or a tuple of types), a dict of required keys (a key
ending in ``?`` may be absent), a one-item list (every item matches it), or
``Maybe(schema)`` (None allowed).
"""

from __future__ import annotations

import dataclasses

NUMBER = (int, float)  # JSON's NaN reads back as a float


@dataclasses.dataclass(frozen=True)
class Maybe:
    schema: object


def problem(value, schema, where: str = "") -> str | None:
    """What in ``value`` does not match ``schema`` (the first thing found), or None."""
    if isinstance(schema, Maybe):
        return None if value is None else problem(value, schema.schema, where)
    if isinstance(schema, dict):
        if not isinstance(value, dict):
            return f"{where or 'the top level'} is {_kind(value)}, not an object"
        for key, inner in schema.items():
            name = key.removesuffix("?")
            if name not in value:
                if key.endswith("?"):
                    continue
                return f"{where + '.' if where else ''}{name} is missing"
            found = problem(value[name], inner, f"{where + '.' if where else ''}{name}")
            if found:
                return found
        return None
    if isinstance(schema, list):
        if not isinstance(value, list):
            return f"{where} is {_kind(value)}, not a list"
        for i, item in enumerate(value):
            found = problem(item, schema[0], f"{where}[{i}]")
            if found:
                return found
        return None
    types = schema if isinstance(schema, tuple) else (schema,)
    # bool is an int to Python, but never a count or a rate here
    if isinstance(value, bool) and bool not in types or not isinstance(value, types):
        return f"{where} is {_kind(value)}, not {' or '.join(t.__name__ for t in types)}"
    return None


def _kind(value) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean",
            type(None): "null"}.get(type(value), f"a {type(value).__name__}")


SUMMARY = {"episodes": int, "success_rate": NUMBER, "collision_rate": NUMBER, "timeout_rate": NUMBER,
           "nav_time": NUMBER}
POLICY = {"policy": str, "policy_kwargs": {"trained_world?": str, "checkpoint?": Maybe(str), "rule?": Maybe(str)}}

GAP = {**POLICY, "env_kwargs": {"n_humans?": int},
       "summaries": {"holonomic": SUMMARY, "mujoco": SUMMARY},
       "pairs": {"cases": int, "confusion": dict, "outcome_agreement": NUMBER, "tracking_error_mean": NUMBER,
                 "omega_mean": NUMBER, "episodes_with_contact": NUMBER, "collisions_with_contact": int,
                 "collisions_disc_only": int}}

RUNG = {"name": str, "robot_radius": NUMBER, "same_as": Maybe(str), "summary": SUMMARY,
        "change": Maybe({"success_rate": NUMBER, "success_rate_se": NUMBER, "collision_rate": NUMBER}),
        "perception": Maybe(dict)}
LADDER = {**POLICY, "mode": str, "humans": int, "cases": int, "seeds": [int], "footprint": {"why": str},
          "rungs": [RUNG]}
LADDER_MODES = ("ladder", "factors")
# One ``mjcrowd eval`` run: its spec.json and summary.json.
EVAL_SPEC = {**POLICY, "env_kwargs": dict}


def gap_problem(run) -> str | None:
    return problem(run, GAP)


def ladder_problem(run) -> str | None:
    found = problem(run, LADDER)
    if found:
        return found
    if run["mode"] not in LADDER_MODES:
        return f"mode is {run['mode']!r}, not one of {', '.join(LADDER_MODES)}"
    if len(run["seeds"]) != 2 or not run["rungs"]:
        return "seeds is not [first, last]" if len(run["seeds"]) != 2 else "rungs is empty"
    return None


def eval_spec_problem(spec) -> str | None:
    return problem(spec, EVAL_SPEC)


def summary_problem(summary) -> str | None:
    return problem(summary, SUMMARY)
