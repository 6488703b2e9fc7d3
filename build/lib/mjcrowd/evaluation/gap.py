"""The sim-to-real gap: one policy, the same cases, the holonomic and the MuJoCo world.

Both runs go through ``mjcrowd.evaluation.evaluate`` (and so resume and use the
workers); this module pairs their episodes by case and adds what only the
pairing shows: per-case outcome agreement, the path-length ratio, the kinds
of collision, and the MuJoCo world's tracking statistics.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np

from mjcrowd.atomic import atomic_write_text
from mjcrowd.evaluation import run_dir
from mjcrowd.evaluation.evaluate import EvalSpec, evaluate
from mjcrowd.evaluation.metrics import OUTCOMES, EpisodeRecord
from mjcrowd.evaluation.records import GAP_FILE, GAP_TABLE_FILE

WORLD_PAIR = ("holonomic", "mujoco")


def pair_statistics(holonomic: list[EpisodeRecord], mujoco: list[EpisodeRecord]) -> dict:
    """What the two runs' episodes, paired by seed, say about the gap."""
    by_seed = {r.seed: r for r in holonomic}
    pairs = [(by_seed[m.seed], m) for m in mujoco if m.seed in by_seed]
    if not pairs:
        raise ValueError("the two runs share no case")
    confusion = Counter(f"{h.outcome}->{m.outcome}" for h, m in pairs)
    both_success = [(h, m) for h, m in pairs if h.outcome == m.outcome == "success" and h.path_length > 0]
    tracked = [m.tracking for m in mujoco if m.tracking]
    collided = [m for m in mujoco if m.outcome == "collision"]

    def mean(key):
        return float(np.mean([t[key] for t in tracked])) if tracked else float("nan")

    def peak(key):
        return float(np.max([t[key] for t in tracked])) if tracked else float("nan")

    return {
        "cases": len(pairs),
        "outcome_agreement": sum(h.outcome == m.outcome for h, m in pairs) / len(pairs),
        "confusion": {f"{a}->{b}": confusion.get(f"{a}->{b}", 0) for a in OUTCOMES for b in OUTCOMES},
        "path_length_ratio": (float(np.mean([m.path_length / h.path_length for h, m in both_success]))
                              if both_success else float("nan")),
        "nav_time_delta": (float(np.mean([m.nav_time - h.nav_time for h, m in both_success]))
                           if both_success else float("nan")),
        "tracking_error_mean": mean("tracking_error_mean"),
        "tracking_error_max": peak("tracking_error_max"),
        "omega_mean": mean("omega_mean"),
        "omega_max": peak("omega_max"),
        "wheel_speed_mean": mean("wheel_speed_mean"),
        "wheel_speed_max": peak("wheel_speed_max"),
        "human_speed_max": peak("human_speed_max"),
        "episodes_with_contact": sum(m.contact for m in mujoco) / len(mujoco),
        "episodes_with_disc_overlap": sum(m.disc_overlap for m in mujoco) / len(mujoco),
        "collisions_with_contact": sum(m.contact for m in collided),
        "collisions_disc_only": sum(not m.contact for m in collided),
    }


def run_gap(policy: str, policy_kwargs: dict, env_kwargs: dict, seeds: list[int], out_dir: str | Path | None,
            workers: int = 2, progress: bool = True, overwrite: bool = False,
            world_kwargs: dict[str, dict] | None = None) -> dict:
    """Evaluate in both worlds; returns the gap.json payload: the summaries by
    world and the pair statistics (``mjcrowd.evaluation.report.present_gap``
    prints it).

    ``world_kwargs``: env arguments for one world only, by world (``mjcrowd
    gap --rung``: the rung's delays, randomisation and perception go to the
    MuJoCo side, the holonomic reference stays as it is).

    With ``out_dir``, each world's run goes to ``out_dir/<world>``; both are
    checked before either is played, so a directory that holds another run is
    refused (unless ``overwrite``) before any hour is spent.
    """
    extra = world_kwargs or {}
    specs = {world: EvalSpec(policy, policy_kwargs, {**env_kwargs, "world": world, **extra.get(world, {})})
             for world in WORLD_PAIR}
    if out_dir is not None:
        for spec in specs.values():
            spec.check()
        _check_gap_dir(Path(out_dir), specs, seeds, overwrite)
    records, summaries = {}, {}
    for world, spec in specs.items():
        sub = None if out_dir is None else Path(out_dir) / world
        records[world], summaries[world] = evaluate(spec, seeds, sub, workers, progress, overwrite)
    payload = {"policy": policy, "policy_kwargs": policy_kwargs, "env_kwargs": env_kwargs,
               "summaries": summaries, "pairs": pair_statistics(records["holonomic"], records["mujoco"])}
    if world_kwargs:
        payload["world_env_kwargs"] = {world: specs[world].to_json()["env_kwargs"] for world in extra}
    if out_dir is not None:
        atomic_write_text(Path(out_dir) / GAP_FILE, json.dumps(payload, indent=2))
    return payload


def _check_gap_dir(out: Path, specs: dict[str, EvalSpec], seeds: list[int], overwrite: bool) -> None:
    run_dir.usable_dir(out)
    if run_dir.check([(out / world, spec.to_json(), seeds) for world, spec in specs.items()], overwrite):
        # The old gap table must not outlive the runs it came from.
        for name in (GAP_FILE, GAP_TABLE_FILE):
            (out / name).unlink(missing_ok=True)
