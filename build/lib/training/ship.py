"""Copy a run's best checkpoint into training/checkpoints/ and list it in the manifest.

    python -m training.ship runs/sh-sacgnn_h5_seed0

The shipped file is the inference checkpoint (encoder, actor, selection
network; no critics or optimiser state), so it stays small. The run's record
(config, logs, learning curve) is copied to ``docs/runs/<name>/`` (``--records``).
The entry says how to deploy it: on the rung it trained on (``deploy_rung``)
and, for the SACGNN family, by ``--deploy-rule`` (``--turn-cost``), the
variant's default unless told (see ``mjcrowd.policies.shipped``).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import shutil
import sys
from pathlib import Path

from mjcrowd.atomic import atomic_write, atomic_write_text
from mjcrowd.policies.checkpoint import FORMAT, checkpoint_format, load_checkpoint, load_model
from mjcrowd.policies.decision_rules import DECISION_RULES, decision_rule
from mjcrowd.policies.shipped import CHECKPOINT_DIR, MANIFEST
from mjcrowd.policies.value_networks import VALUE_FORMAT, load_value_model

# A developer tool, run from the repository root: the records are docs, not package data.
RUN_RECORDS = Path("docs") / "runs"
RECORD_FILES = ("config.json", "train.csv", "validation.csv", "learning_curve.png")


def _deploy_fields(model, value_based: bool, rule: str | None, turn_cost: float | None) -> dict:
    """The manifest's deploy_rule (and deploy_turn_cost) for a checkpoint; none for SARL and RGL."""
    variant = model.config.variant
    if value_based:
        if rule is not None or turn_cost is not None:
            raise ValueError(f"{variant} takes no decision rule or turn cost: its planner takes the argmax")
        return {}
    chosen = decision_rule(model.config.uses_selection, rule, turn_cost, what=f"this {variant} checkpoint")
    fields = {"deploy_rule": chosen.name}
    if chosen.turn_cost is not None:
        fields["deploy_turn_cost"] = chosen.turn_cost
    return fields


def _check_trained_where(best: Path, payload: dict, model, config: dict, world: str) -> None:
    """The checkpoint's own record agrees with the entry written from the run's config.json: a config
    that says another world, variant or crowd size would ship a network under a name it was not trained for."""
    env = payload.get("env") or {}
    # SACGNN checkpoints name their rung (and world); SARL/RGL ones their world. Older ones trained holonomic.
    trained = env.get("rung") or env.get("world", "holonomic")
    recorded = {"world/rung": (trained, world), "variant": (model.config.variant, config.get("variant")),
                "n_humans": (model.config.n_humans, config.get("n_humans"))}
    differ = [f"{name} {mine!r} in {best.name}, {theirs!r} in config.json" for name, (mine, theirs) in recorded.items()
              if theirs is not None and mine != theirs]
    if differ:
        raise ValueError(f"{best} is not the run its config.json describes ({'; '.join(differ)}): it would ship as "
                         f"{world} and deploy on {world!r}; ship a run directory that holds one run")


def ship(run_dir: str | Path, records: str | Path = RUN_RECORDS, replace: bool = False,
         deploy_rule: str | None = None, turn_cost: float | None = None) -> dict:
    """``deploy_rule`` (``turn_cost``): how the SACGNN family's checkpoint
    decides when deployed; default: the variant's rule."""
    run_dir = Path(run_dir)
    best = run_dir / "best.pt"
    # Refuses a corrupt or mismatched file. SARL/RGL runs (training.value_train) have their own format.
    value_based = checkpoint_format(best) == VALUE_FORMAT
    model, payload = load_value_model(best) if value_based else load_model(best)
    config = json.loads((run_dir / "config.json").read_text())
    # A run validated by a rule (--val-rule) deploys with it unless told otherwise.
    deploy = _deploy_fields(model, value_based, deploy_rule or config.get("val_rule") or None, turn_cost)
    latest = load_checkpoint(run_dir / "latest.pt", expected_format=VALUE_FORMAT if value_based else FORMAT)
    latest = latest["training"]["state"]
    with open(run_dir / "validation.csv", newline="") as f:
        validation = list(csv.DictReader(f))
    best_row = max(validation, key=lambda r: float(r["success"]))
    # Where it trained: its rung (training's --rung), else its world (runs from
    # before the field existed trained holonomic). ``--trained-world`` selects it.
    world = config.get("rung") or config.get("world", "holonomic")
    _check_trained_where(best, payload, model, config, world)
    suffix = "" if world == "holonomic" else f"_{world}"
    name = f"{model.config.variant}_h{model.config.n_humans}{suffix}.pt"
    if (CHECKPOINT_DIR / name).exists() and not replace:
        # A shipped checkpoint is what the README's tables were measured with.
        raise ValueError(f"{CHECKPOINT_DIR / name} is already shipped; pass --replace to replace it and its record")
    atomic_write(CHECKPOINT_DIR / name, lambda tmp: shutil.copyfile(best, tmp))
    entry = {
        "file": name,
        "variant": model.config.variant,
        "humans": model.config.n_humans,
        "world": world,
        # It deploys where it was trained (tuned).
        "deploy_rung": world,
        **deploy,
        "seed": config["seed"],
        "init_from": config.get("init_from") or None,
        # A fine-tuning run skips imitation; its RL episodes are the fine-tuning ones.
        "il_episodes": 0 if config.get("init_from") else config["il_episodes"],
        "rl_episodes_planned": config["rl_episodes"],
        "rl_episodes_at_checkpoint": int(payload.get("episodes", best_row["episodes"])),
        "rl_episodes_trained": latest["episodes"],
        # SAC runs: updates per env step; SARL/RGL runs: gradient batches per episode.
        **({"batches_per_episode": config["batches_per_episode"]} if value_based
           else {"updates_per_step": config["updates_per_step"]}),
        "validation_success": float(best_row["success"]),
        "validation_collision": float(best_row["collision"]),
        "validation_timeout": float(best_row["timeout"]),
        "wall_time_h": round(latest["wall_time"] / 3600, 2),
        "sha256": hashlib.sha256((CHECKPOINT_DIR / name).read_bytes()).hexdigest(),
    }
    record = Path(records) / Path(name).stem
    record.mkdir(parents=True, exist_ok=True)
    for file in RECORD_FILES:
        if (run_dir / file).exists():
            shutil.copyfile(run_dir / file, record / file)
    entry["record"] = record.as_posix()
    entries = json.loads(MANIFEST.read_text())["checkpoints"] if MANIFEST.exists() else []
    entries = [e for e in entries if e["file"] != name] + [entry]
    atomic_write_text(MANIFEST, json.dumps({"checkpoints": sorted(entries, key=lambda e: e["file"])}, indent=2) + "\n")
    return entry


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m training.ship", description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", help="a finished run (best.pt, latest.pt, config.json, validation.csv)")
    parser.add_argument("--records", default=str(RUN_RECORDS),
                        help="folder for the run's record, relative to the current directory (default: %(default)s)")
    parser.add_argument("--replace", action="store_true", help="replace a shipped checkpoint of the same name")
    parser.add_argument("--deploy-rule", default=None, choices=DECISION_RULES,
                        help="SACGNN family: the decision rule it deploys with (default: the variant's, selection "
                             "for SH-SACGNN, mean for the others)")
    parser.add_argument("--turn-cost", type=float, default=None,
                        help="with --deploy-rule turn-aware: score per radian of turn (default: "
                             "mjcrowd.policies.decision_rules.DEFAULT_TURN_COST)")
    args = parser.parse_args(argv)
    try:
        entry = ship(args.run_dir, args.records, args.replace, args.deploy_rule, args.turn_cost)
    except (OSError, ValueError) as error:  # CheckpointError is a ValueError
        print(f"training.ship: error: {error}", file=sys.stderr)
        return 2
    print(json.dumps(entry, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
