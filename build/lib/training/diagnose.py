"""Which part of a fine-tune moved its policy: swap parts between two checkpoints,
and measure what the actor asks for on a run's own replayed states.

    python -m training.diagnose mix --base training/checkpoints/sh-sacgnn_h10.pt \
        --tuned runs/RUN/latest.pt --parts actor --out actor_only.pt
    mjcrowd eval --policy sh-sacgnn --checkpoint actor_only.pt ...
    python -m training.diagnose actions --replay runs/RUN/replay.npz A.pt B.pt

``mix`` writes a deploy checkpoint (no critics) whose ``--parts`` (encoder,
actor, selection) come from ``--tuned`` and the rest from ``--base``: a
policy that stalls with the tuned actor alone and not with the tuned encoder
alone was broken by its actor's steps. ``actions`` prints, per checkpoint,
the mean action's length (the displacement it asks for per decision) and the
actor's standard deviation on states drawn from the replay buffer.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

from mjcrowd.policies.checkpoint import CheckpointError, load_checkpoint, load_model, save_checkpoint

PARTS = ("encoder", "actor", "selection")


def mix_checkpoint(base: str | Path, tuned: str | Path, parts: tuple[str, ...], out: str | Path) -> dict[str, int]:
    """``out``: ``base``'s policy with ``parts`` from ``tuned``; returns tensors taken from each."""
    unknown = [p for p in parts if p not in PARTS]
    if unknown or not parts:
        raise ValueError(f"parts must be some of {', '.join(PARTS)}, got {', '.join(parts) or 'none'}")
    base_payload, tuned_payload = load_checkpoint(base), load_checkpoint(tuned)
    if base_payload["network"] != tuned_payload["network"]:
        raise CheckpointError(f"{base} and {tuned} have different network configs")
    model = {}
    taken = {"base": 0, "tuned": 0}
    for name, value in base_payload["model"].items():
        if name.startswith("critic."):
            continue  # a deploy checkpoint has no critics
        source = "tuned" if name.split(".")[0] in parts else "base"
        model[name] = (tuned_payload if source == "tuned" else base_payload)["model"][name]
        taken[source] += 1
    # The env record (radius, rung) is the tuned run's: the mixed policy is judged where it trained.
    save_checkpoint(out, {"network": tuned_payload["network"], "env": tuned_payload.get("env", {}),
                          "model": model, "validation": float("nan"), "episodes": 0})
    return taken


def action_statistics(checkpoint: str | Path, replay: dict, index: np.ndarray) -> dict[str, float]:
    """The actor's mean action length (m per decision), its share below a tenth
    of the bound, and its mean standard deviation (pre-tanh), on replayed states."""
    model, _ = load_model(checkpoint)
    agents = torch.from_numpy(replay["agents"][index])
    hidden = torch.from_numpy(replay["hidden"][index])
    mask = torch.from_numpy(replay["mask"][index]) if "mask" in replay else None
    with torch.no_grad():
        state, _ = model.encoder(agents, hidden, mask)
        mean, log_std = model.actor.distribution(state)
    bound = model.actor.action_bound
    length = (torch.tanh(mean) * bound).norm(dim=-1)
    return {"mean_action_m": length.mean().item(), "still_share": (length < 0.1 * bound).float().mean().item(),
            "std": log_std.exp().mean().item()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m training.diagnose", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    mix = commands.add_parser("mix", help="a checkpoint with some parts from another")
    mix.add_argument("--base", required=True)
    mix.add_argument("--tuned", required=True)
    mix.add_argument("--parts", required=True, help=f"comma-separated, of {', '.join(PARTS)}")
    mix.add_argument("--out", required=True)
    actions = commands.add_parser("actions", help="what each checkpoint's actor asks for on replayed states")
    actions.add_argument("--replay", required=True, help="a run's replay.npz")
    actions.add_argument("--states", type=int, default=2000)
    actions.add_argument("--seed", type=int, default=0)
    actions.add_argument("checkpoints", nargs="+")
    args = parser.parse_args(argv)
    try:
        if args.command == "mix":
            parts = tuple(p.strip() for p in args.parts.split(",") if p.strip())
            taken = mix_checkpoint(args.base, args.tuned, parts, args.out)
            print(f"wrote {args.out}: {taken['tuned']} tensors from {args.tuned}, {taken['base']} from {args.base}")
            return 0
        with np.load(args.replay) as data:
            replay = {k: data[k] for k in ("agents", "hidden", "mask") if k in data}
            size = int(data["size"])
        index = np.sort(np.random.default_rng(args.seed).choice(size, min(args.states, size), replace=False))
        print(f"{'checkpoint':<60} {'mean action (m)':>15} {'share still':>11} {'std':>6}")
        for checkpoint in args.checkpoints:
            s = action_statistics(checkpoint, replay, index)
            print(f"{checkpoint:<60} {s['mean_action_m']:>15.3f} {s['still_share']:>11.3f} {s['std']:>6.3f}")
        return 0
    except (OSError, ValueError, KeyError) as error:  # CheckpointError is a ValueError
        print(f"training.diagnose: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
