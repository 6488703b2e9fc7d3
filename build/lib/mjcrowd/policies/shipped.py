"""The checkpoints shipped with the repository, found through their manifest.

``training/checkpoints/manifest.json`` lists each file with its variant,
number of humans, world, training episodes and validation score, and how it
is deployed:

``deploy_rung``       the rung (or world) it was trained or fine-tuned on, its
                      ``world``; ``mjcrowd eval`` runs there unless told.
``deploy_rule``       SACGNN family only: the decision rule ``make_policy``
                      uses unless told (``mjcrowd.policies.decision_rules``).
                      SARL and RGL have none: their planner takes the argmax.
``deploy_turn_cost``  turn-aware entries only: the rule's turn cost.

Entries written before these fields deploy by their variant's default rule.
"""

from __future__ import annotations

import json
from pathlib import Path

from mjcrowd.resources import CHECKPOINT_DIR
MANIFEST = CHECKPOINT_DIR / "manifest.json"


def manifest() -> list[dict]:
    if not MANIFEST.exists():
        return []
    return json.loads(MANIFEST.read_text())["checkpoints"]


def shipped_entry(variant: str, n_humans: int, world: str = "holonomic") -> dict:
    """The manifest entry of the shipped checkpoint for a variant and crowd size (trained in ``world``)."""
    entries = manifest()
    for entry in entries:
        if entry["variant"] == variant and entry["humans"] == n_humans and entry["world"] == world:
            return entry
    available = ", ".join(f"{e['variant']} ({e['humans']} humans, {e['world']})" for e in entries) or "none"
    raise ValueError(
        f"no shipped {variant} checkpoint for {n_humans} humans trained in the {world} world "
        f"(shipped: {available}); pass --checkpoint PATH"
    )


def shipped_checkpoint(variant: str, n_humans: int, world: str = "holonomic") -> Path:
    """The shipped checkpoint file for a variant and crowd size (trained in ``world``)."""
    return CHECKPOINT_DIR / shipped_entry(variant, n_humans, world)["file"]


def main() -> int:
    """``python -m mjcrowd.policies.shipped``: one "variant humans world" line per
    shipped checkpoint, for ``make eval`` to loop over."""
    for entry in manifest():
        print(entry["variant"], entry["humans"], entry["world"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
