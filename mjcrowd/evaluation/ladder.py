"""The sim-to-real ladder: one policy, the same cases, rung by rung.

Every rung (``mjcrowd.rungs``) is one ``evaluate`` run into ``OUT/<rung>/``
(the same files as ``mjcrowd eval``, so it resumes, and another run there is
refused unless ``overwrite``); all of them are checked before any is played.
``OUT/ladder.json`` then holds each rung's summary, its change from the rung
before (success with a paired 95 % interval: the same cases), the robot
radius it used and, with perception, the tracking metrics summed over its
episodes. The report makes ``ladder.txt`` (the printed table) and
``ladder.png`` (success per rung) of it; ``mjcrowd report --dir PARENT``
draws several ladders in one figure.

The robot's radius. ORCA and the straight policy take the chassis's true
radius from ``holonomic+footprint`` on. A trained policy takes the radius of
its checkpoint (0.3 m for every checkpoint so far): its rungs run without
the footprint, and ``holonomic+footprint`` is then the same env as
``holonomic`` and is not played again (its row says so). ``footprint=True``
(``--footprint``) forces the footprint on where the rung has it, as a stress
test of a 0.3 m policy; ``footprint=False`` (``--no-footprint``) keeps the
0.3 m disc everywhere.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from mjcrowd.atomic import atomic_write_text
from mjcrowd.config import EnvConfig
from mjcrowd.evaluation import run_dir
from mjcrowd.evaluation.evaluate import EvalSpec, evaluate
from mjcrowd.evaluation.metrics import EpisodeRecord
from mjcrowd.evaluation.records import LADDER_FIGURE_FILE, LADDER_FILE, LADDER_TABLE_FILE
from mjcrowd.evaluation.statistics import paired_records
from mjcrowd.perception.metrics import TOTALS, summarise
from mjcrowd.policies.footprint import policy_footprint  # noqa: F401  (re-exported: the ladder's rule)
from mjcrowd.robots import DEFAULT_ROBOT, robot_spec
from mjcrowd.rungs import LADDER, Rung, factor_rungs, for_policy

# Beside the rungs: this run's ladder.json, and the table and figure the report
# makes of it (``mjcrowd.evaluation.report.present_ladder``).
OUTPUT_FILES = (LADDER_FILE, LADDER_TABLE_FILE, LADDER_FIGURE_FILE)
PERCEPTION_KEYS = ("recall", "position_rmse", "velocity_rmse", "id_switches", "false_tracks")


@dataclasses.dataclass(frozen=True)
class PlannedRung:
    preset: Rung  # as defined
    rung: Rung  # as this policy runs it
    env_kwargs: dict
    same_as: str | None  # an earlier rung with the same env: not played again

    @property
    def directory(self) -> str:
        return self.same_as or self.rung.name


def _robot(env_kwargs: dict):
    return robot_spec(env_kwargs.get("robot_model", DEFAULT_ROBOT))


def robot_record(env_kwargs: dict) -> dict:
    """The robot a run drove, for ladder.json and the tables' captions: its
    name, top speed and the v_pref the policy was told (capped at it)."""
    config = EnvConfig(**env_kwargs)
    return {"name": config.robot_spec.name, "model": config.robot_model,
            "top_speed": config.robot_spec.top_speed, "v_pref": config.robot.v_pref}


def plan(rungs, env_kwargs: dict, footprint: bool) -> list[PlannedRung]:
    """The rungs as the policy runs them; one whose env equals an earlier
    rung's points to it instead of being played twice."""
    names = [r.name for r in rungs]
    if len(set(names)) != len(names):
        raise ValueError(f"rung names must differ, got {names}")
    planned, seen = [], {}
    for preset in rungs:
        rung = for_policy(preset, footprint).for_robot(_robot(env_kwargs))
        kwargs = {**env_kwargs, **rung.env_kwargs()}
        config = EnvConfig(**kwargs)  # a bad combination fails here, before any run
        key = repr(config)
        planned.append(PlannedRung(preset, rung, kwargs, seen.get(key)))
        seen.setdefault(key, preset.name)
    return planned


def perception_summary(records: list[EpisodeRecord]) -> dict | None:
    """The tracking metrics of a run's episodes, pooled (None without perception)."""
    totals = [r.perception for r in records if r.perception is not None]
    if not totals:
        return None
    return summarise({key: sum(t[key] for t in totals) for key in TOTALS})


def run_ladder(policy: str, policy_kwargs: dict, env_kwargs: dict, seeds: list[int], out_dir: str | Path | None,
               rungs=LADDER, footprint: bool | None = None, workers: int = 2, progress: bool = True,
               overwrite: bool = False, mode: str = "ladder") -> dict:
    """Play every rung on ``seeds``; returns the ladder.json payload (written
    to ``out_dir``; ``mjcrowd.evaluation.report.present_ladder`` makes its
    table and figure).

    ``rungs``: ``Rung`` objects in order (default: the ladder); ``mode``
    "ladder" compares each rung with the one before, "factors" each with the
    first (``factors_ladder`` makes those). ``env_kwargs`` are the run's own
    (humans, robot_visible, ...); the rungs set the world and the factors.
    """
    rungs = tuple(rungs)
    if not rungs:
        raise ValueError("a ladder needs at least one rung")
    if mode not in ("ladder", "factors"):
        raise ValueError(f"mode must be 'ladder' or 'factors', got {mode!r}")
    clash = set(env_kwargs) & set(Rung("x").env_kwargs())
    if clash:
        raise ValueError(f"the rungs set {', '.join(sorted(clash))}; leave them out of the run's env arguments")
    uses_footprint, why = policy_footprint(policy, policy_kwargs, footprint)
    planned = plan(rungs, env_kwargs, uses_footprint)
    specs = {p.rung.name: EvalSpec(policy, policy_kwargs, p.env_kwargs) for p in planned if p.same_as is None}
    for spec in specs.values():
        spec.check()
    out = None
    if out_dir is not None:
        out = run_dir.usable_dir(out_dir)
        _check_ladder_file(out, _ladder_identity(policy, specs, planned, mode, env_kwargs), overwrite)
        runs = [(out / name, spec.to_json(), seeds) for name, spec in specs.items()]
        if run_dir.check(runs, overwrite):
            for name in OUTPUT_FILES:  # the old table must not outlive its runs
                (out / name).unlink(missing_ok=True)
    records, summaries = {}, {}
    for name, spec in specs.items():
        sub = None if out is None else out / name
        records[name], summaries[name] = evaluate(spec, seeds, sub, workers, progress, overwrite)
    rows = []
    for i, p in enumerate(planned):
        source = p.directory
        base = None if i == 0 else (planned[i - 1] if mode == "ladder" else planned[0])
        change = None
        if base is not None:
            before, after = summaries[base.directory], summaries[source]
            paired = paired_records(records[base.directory], records[source])
            change = {"compared_to": base.preset.name, "success_rate": paired.difference,
                      "success_rate_se": paired.se,
                      **{k: after[k] - before[k] for k in ("collision_rate", "timeout_rate", "nav_time")}}
        rows.append({
            "name": p.preset.name,
            "adds": p.preset.adds,
            "factors": list(p.rung.factors),
            "world": p.rung.world,
            "footprint": p.rung.footprint,
            "robot_radius": EnvConfig(**p.env_kwargs).robot_body_radius,
            "dir": source,
            "same_as": p.same_as,
            "summary": summaries[source],
            "change": change,
            "perception": perception_summary(records[source]),
        })
    payload = {
        "mode": mode,
        "policy": policy,
        "policy_kwargs": policy_kwargs,
        "identity": next(iter(specs.values())).identity,
        "env_kwargs": env_kwargs,
        "humans": env_kwargs.get("n_humans", 5),
        "robot": robot_record(env_kwargs),
        "robot_visible": bool(env_kwargs.get("robot_visible", False)),
        "footprint": {"uses_true_radius": uses_footprint, "why": why},
        "cases": len(seeds),
        "seeds": [seeds[0], seeds[-1]],
        "rungs": rows,
    }
    if out is not None:
        # Only inside OUT: the figure over several ladders is `mjcrowd report --dir PARENT`'s.
        atomic_write_text(out / LADDER_FILE, json.dumps(payload, indent=2))
    return payload


def _ladder_identity(policy: str, specs: dict, planned, mode: str, env_kwargs: dict) -> dict:
    """What makes two ladders the same ladder: mode, rungs, policy (with its
    identity) and env. The seeds are the rung runs' to check (more cases resume)."""
    first = next(iter(specs.values()))
    return json.loads(json.dumps({"mode": mode, "rungs": [p.preset.name for p in planned], "policy": policy,
                                  "policy_kwargs": first.policy_kwargs, "identity": first.identity,
                                  "env_kwargs": env_kwargs}))


def _check_ladder_file(out: Path, identity: dict, overwrite: bool) -> None:
    """Refuse an OUT whose ladder.json is another ladder's (other rungs, mode,
    policy or cases), unless ``overwrite``: its table must not be replaced
    silently. A ladder.json that cannot be read is refused too."""
    path = out / LADDER_FILE
    if overwrite or not path.exists():
        return
    try:
        payload = json.loads(path.read_text())
        here = {"mode": payload["mode"], "rungs": [row["name"] for row in payload["rungs"]],
                "policy": payload["policy"], "policy_kwargs": payload["policy_kwargs"],
                "identity": payload.get("identity"), "env_kwargs": payload["env_kwargs"]}
    except (OSError, ValueError, KeyError, TypeError):
        raise run_dir.RunDirError(f"{path} is not a ladder this version can read; pass --overwrite to replace it, "
                                  f"or choose another --out") from None
    if here == identity:
        return
    differences = [f"{key}: {here[key]!r} here, {identity[key]!r} asked" for key in identity if here[key] != identity[key]]
    raise run_dir.RunDirError(f"{out} holds another run, another ladder ({'; '.join(differences)[:600]}); pass --overwrite to "
                              f"replace it, or choose another --out")


def factors_ladder(factors) -> tuple[Rung, ...]:
    """``bare-mujoco`` and each factor alone on it (run with ``mode="factors"``)."""
    return factor_rungs(factors)
