"""Screen turn-in-place thresholds of the tracking layer, paired against the
default tracker on the same cases (docs/experiments/tracker-turn-in-place.md).

Registers a ``tip-<deg>`` tracker option per threshold in this process only
(``TRACKER_OPTIONS``), then evaluates each with mjcrowd's own request builder
and ``evaluate`` (one worker; the mean action unless ``--rule`` names
another), resuming any run already in OUT.
Degree 0 is the default tracker, the baseline of the paired changes. Screen on
seeds outside the validation and test splits, as here, so that picking the
best threshold does not pick on the test cases:

    python benchmarks/tracker_options.py --out OUT --checkpoint training/checkpoints/sh-sacgnn_h10_mujoco.pt \
        --humans 10 --rung mujoco --seed-start 5000 --cases 200 --degrees 0 15 30 45 60
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from mjcrowd.robots.scout_mini.tracking import TRACKER_OPTIONS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--humans", type=int, default=10)
    parser.add_argument("--rung", default="mujoco")
    parser.add_argument("--seed-start", type=int, default=5000)
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--degrees", type=int, nargs="+", default=[0, 15, 30, 45, 60])
    parser.add_argument("--rule", default="mean",
                        help="the decision rule (the checkpoint's deploy rule for a selection-trained policy)")
    args = parser.parse_args()
    names = []
    for degrees in args.degrees:
        name = f"tip-{degrees}" if degrees else "default"
        if degrees:
            TRACKER_OPTIONS[name] = {"turn_in_place_above": math.radians(float(degrees))}
        names.append(name)

    # After the options exist: the request's --tracker choices are read at import.
    from mjcrowd.evaluation.evaluate import evaluate
    from mjcrowd.evaluation.request import build_request
    from mjcrowd.evaluation.statistics import format_screen_line, paired_records

    runs = {}
    for name in names:
        request = build_request({"policy": "sh-sacgnn", "checkpoint": args.checkpoint, "humans": args.humans,
                                 "rung": args.rung, "cases": args.cases, "seed_start": args.seed_start,
                                 "rule": args.rule, "tracker": name})
        where = Path(args.out) / f"{Path(args.checkpoint).stem}_{args.rung}_{name}"
        runs[name], summary = evaluate(request.spec, list(request.seeds), out_dir=where, workers=1, progress=False)
        paired = paired_records(runs["default"], runs[name]) if "default" in runs and name != "default" else None
        print(format_screen_line(name, summary, paired), flush=True)


if __name__ == "__main__":
    main()
