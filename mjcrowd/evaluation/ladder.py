"""The sim-to-real ladder: one policy, the same cases, rung by rung.

Every rung (``mjcrowd.rungs``) is one ``evaluate`` run into ``OUT/<rung>/``
(the same files as ``mjcrowd eval``, so it resumes, and another run there is
refused unless ``overwrite``); all of them are checked before any is played.
``OUT/ladder.json`` then holds each rung's summary, its change from the rung
before (success with a paired 95 % interval: the same cases), the robot
radius it used and, with perception, the tracking metrics summed over its
episodes; ``ladder.txt`` the printed table and ``ladder.png`` success per rung.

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
import math
from pathlib import Path

from mjcrowd.atomic import atomic_write_text
from mjcrowd.config import EnvConfig
from mjcrowd.evaluation import run_dir
from mjcrowd.evaluation.evaluate import EvalSpec, evaluate
from mjcrowd.evaluation.metrics import EpisodeRecord
from mjcrowd.evaluation.statistics import paired_records
from mjcrowd.perception.metrics import TOTALS, summarise
from mjcrowd.policies.footprint import policy_footprint  # noqa: F401  (re-exported: the ladder's rule)
from mjcrowd.rungs import LADDER, Rung, factor_rungs, for_policy

LADDER_FILE = "ladder.json"
OUTPUT_FILES = (LADDER_FILE, "ladder.txt", "ladder.png")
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


def plan(rungs, env_kwargs: dict, footprint: bool) -> list[PlannedRung]:
    """The rungs as the policy runs them; one whose env equals an earlier
    rung's points to it instead of being played twice."""
    names = [r.name for r in rungs]
    if len(set(names)) != len(names):
        raise ValueError(f"rung names must differ, got {names}")
    planned, seen = [], {}
    for preset in rungs:
        rung = for_policy(preset, footprint)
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
               overwrite: bool = False, mode: str = "ladder") -> tuple[dict, str]:
    """Play every rung on ``seeds``; returns (the ladder.json payload, the table).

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
        "robot_visible": bool(env_kwargs.get("robot_visible", False)),
        "footprint": {"uses_true_radius": uses_footprint, "why": why},
        "cases": len(seeds),
        "seeds": [seeds[0], seeds[-1]],
        "rungs": rows,
    }
    table = format_ladder_table(payload)
    if out is not None:
        atomic_write_text(out / LADDER_FILE, json.dumps(payload, indent=2))
        atomic_write_text(out / "ladder.txt", table + "\n")
        plot_ladder([payload], out / "ladder.png")
        siblings = load_ladder_runs(out.parent, required=False)
        if len(siblings) > 1:
            plot_ladder(siblings, out.parent / "ladder.png")
    return payload, table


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


# -- tables and figure ------------------------------------------------------------


def _fmt(value, spec: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return spec.format(value)


def ladder_label(run: dict) -> str:
    from mjcrowd.evaluation.report import policy_label

    label = policy_label(run["policy"], run["policy_kwargs"])
    if run.get("robot_visible"):
        label += " (robot visible)"
    return label


def ladder_cells(row: dict) -> list[str]:
    """The cells of one rung: radius, outcomes, change, perception metrics."""
    s, c, p = row["summary"], row["change"], row["perception"] or {}
    change = "" if c is None else f"{c['success_rate']:+.3f} ± {1.96 * c['success_rate_se']:.3f}"
    name = row["name"] if row["same_as"] is None else f"{row['name']} (= {row['same_as']})"
    return [name, f"{row['robot_radius']:.3f}", f"{s['success_rate']:.3f}", change or "-",
            f"{s['collision_rate']:.3f}", _fmt(None if c is None else c["collision_rate"], "{:+.3f}"),
            f"{s['timeout_rate']:.3f}", _fmt(s["nav_time"], "{:.2f}"),
            _fmt(p.get("recall"), "{:.3f}"), _fmt(p.get("position_rmse"), "{:.3f}"),
            _fmt(p.get("velocity_rmse"), "{:.3f}"), _fmt(p.get("id_switches"), "{:d}"),
            _fmt(p.get("false_tracks"), "{:d}")]


LADDER_HEADERS = ["rung", "radius (m)", "success", "Δ success (95 %)", "collision", "Δ collision", "timeout",
                  "time (s)", "recall", "pos RMSE (m)", "vel RMSE (m/s)", "id switches", "false tracks"]


def _caption(run: dict) -> str:
    what = "each factor alone vs bare-mujoco" if run["mode"] == "factors" else "each rung vs the one before"
    return (f"sim-to-real ladder: {ladder_label(run)}, {run['humans']} humans, {run['cases']} cases "
            f"(seeds {run['seeds'][0]}-{run['seeds'][1]}); Δ: {what}, paired by case; "
            f"robot radius: {run['footprint']['why']}")


def format_ladder_table(run: dict) -> str:
    body = [ladder_cells(row) for row in run["rungs"]]
    widths = [max(len(h), *(len(r[i]) for r in body)) for i, h in enumerate(LADDER_HEADERS)]
    line = lambda cells: "  ".join(c.ljust(w) if i == 0 else c.rjust(w)
                                   for i, (c, w) in enumerate(zip(cells, widths)))
    rows = [line(LADDER_HEADERS), line(["-" * w for w in widths])] + [line(r) for r in body]
    return "\n".join([_caption(run), *rows])


def ladder_markdown(run: dict) -> str:
    out = [f"*{_caption(run)}*", "", "| " + " | ".join(LADDER_HEADERS) + " |", "|" + "---|" * len(LADDER_HEADERS)]
    out += ["| " + " | ".join(ladder_cells(row)) + " |" for row in run["rungs"]]
    return "\n".join(out)


def load_ladder_runs(directory: str | Path, required: bool = True) -> list[dict]:
    """Every ``*/ladder.json`` below ``directory`` (one level), sorted by crowd size and policy."""
    from mjcrowd.evaluation.report import _ORDER

    runs = []
    for path in sorted(Path(directory).glob(f"*/{LADDER_FILE}")):
        try:
            runs.append(json.loads(path.read_text()))
        except (OSError, json.JSONDecodeError):
            continue
    if required and not runs:
        raise ValueError(f"no {LADDER_FILE} under {directory}; run `mjcrowd ladder --out {directory}/NAME ...` first")

    def key(run):
        rank = _ORDER.index(run["policy"]) if run["policy"] in _ORDER else len(_ORDER)
        return run["mode"], run["humans"], rank, ladder_label(run)
    return sorted(runs, key=key)


def plot_ladder(runs: list[dict], path: str | Path) -> Path:
    """Success per rung, one line per run (policy), one panel per crowd size and mode."""
    from matplotlib.figure import Figure

    panels: dict[tuple, list[dict]] = {}
    for run in runs:
        panels.setdefault((run["mode"], run["humans"]), []).append(run)
    fig = Figure(figsize=(7.5, 3.6 * len(panels)), layout="constrained")
    axes = fig.subplots(len(panels), 1, squeeze=False)[:, 0]
    for ax, ((mode, humans), group) in zip(axes, panels.items()):
        names = list(dict.fromkeys(row["name"] for run in group for row in run["rungs"]))
        x = {name: i for i, name in enumerate(names)}
        for run in group:
            xs = [x[row["name"]] for row in run["rungs"]]
            ys = [row["summary"]["success_rate"] for row in run["rungs"]]
            radii = "/".join(dict.fromkeys(f"{row['robot_radius']:.2f}" for row in run["rungs"]))
            ax.plot(xs, ys, marker="o", label=f"{ladder_label(run)}, robot radius {radii} m")
        ax.set_xticks(range(len(names)), names, fontsize=8, rotation=20)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("success rate")
        cases = sorted({run["cases"] for run in group})
        what = "single factors on bare MuJoCo" if mode == "factors" else "the sim-to-real ladder"
        ax.set_title(f"{what}: {humans} humans, {'/'.join(map(str, cases))} cases", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path
