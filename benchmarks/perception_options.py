"""Screen changes to the robot's perception settings (the people tracker,
the detector), paired against the rung's own perception on the same cases.

Each ``--set`` is one variant, a comma-separated list of
``part.field=value`` over ``PerceptionConfig`` (``tracker``, ``detection``,
``lidar``, ``pose_error``), e.g. ``tracker.max_coast_time=4`` or
``tracker.confirm_hits=2,tracker.max_position_sigma=1.2``. The policy,
cases and everything else stay; each variant is evaluated with mjcrowd's
request builder and ``evaluate`` (one worker), resuming any run already in
OUT, and its success is paired against the default's (normal 95 %
interval, lost / gained, exact McNemar); ``--baseline DIR`` pairs against
a finished eval folder instead (the same checkpoint, cases and rule with
the rung's own perception). Screen on seeds outside the
validation and test splits (the default 5000-5199) so that picking a
variant does not pick on the test cases:

    python benchmarks/perception_options.py --out OUT --checkpoint training/checkpoints/sh-sacgnn_h10_unicycle.pt \\
        --humans 10 --rung real --rule selection --set tracker.max_coast_time=4 tracker.confirm_hits=2
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path


def parse_variant(text: str):
    """``"tracker.max_coast_time=4,..."`` -> {part: {field: value}}, values typed by the field's default."""
    from mjcrowd.perception.config import PerceptionConfig

    default = PerceptionConfig()
    changes: dict[str, dict] = {}
    for item in text.split(","):
        key, _, value = item.partition("=")
        part, _, field = key.strip().partition(".")
        config = getattr(default, part, None)
        if not dataclasses.is_dataclass(config) or not hasattr(config, field) or not value:
            raise SystemExit(f"--set {text!r}: {key!r} is not a PerceptionConfig part.field=value")
        current = getattr(config, field)
        kind = type(current) if current is not None else float
        try:
            typed = kind(value) if kind is not bool else {"1": True, "true": True, "0": False, "false": False}[
                value.lower()]
        except (ValueError, KeyError):
            raise SystemExit(f"--set {text!r}: {key} takes a {kind.__name__}, got {value!r}") from None
        changes.setdefault(part, {})[field] = typed
    return changes


def with_changes(perception, changes: dict):
    """``perception`` (a PerceptionConfig) with ``changes`` applied (its checks run again)."""
    return dataclasses.replace(perception, **{part: dataclasses.replace(getattr(perception, part), **fields)
                                              for part, fields in changes.items()})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--humans", type=int, default=10)
    parser.add_argument("--rung", default="real")
    parser.add_argument("--rule", default="selection")
    parser.add_argument("--seed-start", type=int, default=5000)
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--set", nargs="+", default=[], dest="variants", metavar="PART.FIELD=VALUE[,...]")
    parser.add_argument("--baseline", default=None, metavar="DIR",
                        help="pair against this eval folder's episodes (the same checkpoint and cases with the "
                             "rung's own perception, run before) instead of evaluating the default here")
    args = parser.parse_args()
    variants = {**({} if args.baseline else {"default": {}}), **{text: parse_variant(text) for text in args.variants}}

    from mjcrowd.evaluation.evaluate import EvalSpec, evaluate
    from mjcrowd.evaluation.request import build_request
    from mjcrowd.evaluation.statistics import format_screen_line, paired_records

    request = build_request({"policy": "sh-sacgnn", "checkpoint": args.checkpoint, "humans": args.humans,
                             "rung": args.rung, "cases": args.cases, "seed_start": args.seed_start,
                             "rule": args.rule})
    base = request.spec
    if base.env_kwargs.get("perception") is None:
        raise SystemExit(f"rung {args.rung!r} has no perception to change")
    runs = {}
    if args.baseline:
        from mjcrowd.evaluation.records import read_episodes

        runs["default"] = list(read_episodes(Path(args.baseline) / "episodes.jsonl").values())
        print(f"{'default (' + args.baseline + ')':50s} {len(runs['default'])} episodes", flush=True)
    for index, (text, changes) in enumerate(variants.items(), start=1 if args.baseline else 0):
        env_kwargs = {**base.env_kwargs, "perception": with_changes(base.env_kwargs["perception"], changes)}
        spec = EvalSpec(base.policy, base.policy_kwargs, env_kwargs, base.identity)
        where = Path(args.out) / f"{Path(args.checkpoint).stem}_{args.rung}_{index}"
        runs[text], summary = evaluate(spec, list(request.seeds), out_dir=where, workers=1, progress=False)
        paired = paired_records(runs["default"], runs[text]) if text != "default" else None
        print(format_screen_line(text, summary, paired, width=50), flush=True)


if __name__ == "__main__":
    main()
