"""Learning curves: one run's outcome rates, or several runs' validation success.

    python -m training.plots docs/runs/sacgnn_h5 docs/runs/h-sacgnn_h5 docs/runs/sh-sacgnn_h5 \
        --out docs/figures/validation_h5.png
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path


def _read(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _validation_label(run_dirs: list[Path]) -> str:
    """Names the number of validation cases when every run's config.json agrees on it."""
    configs = [run_dir / "config.json" for run_dir in run_dirs]
    cases = {json.loads(c.read_text()).get("val_cases") if c.exists() else None for c in configs}
    if len(cases) == 1 and None not in cases:
        return f"validation success ({cases.pop()} cases)"
    return "validation success"


def plot_learning_curve(run_dir: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    train = [r for r in _read(run_dir / "train.csv") if r.get("stage") == "rl"]
    val = _read(run_dir / "validation.csv")
    fig, ax = plt.subplots(figsize=(7, 4))
    if train:
        x = [int(r["episodes"]) for r in train]
        for key, color in (("success", "tab:green"), ("collision", "tab:red"), ("timeout", "tab:orange")):
            ax.plot(x, [float(r[key]) for r in train], color=color, alpha=0.5, label=f"train {key}")
    if val:
        ax.plot([int(r["episodes"]) for r in val], [float(r["success"]) for r in val], "o-", color="black",
                label=_validation_label([run_dir]))
    ax.set_xlabel("RL episodes")
    ax.set_ylabel("rate")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(run_dir.name)
    fig.tight_layout()
    path = run_dir / "learning_curve.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_validation_curves(run_dirs: list[str | Path], path: str | Path) -> Path:
    """Validation success against RL episodes, one line per run (ablations side by side)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.add_subplot()
    run_dirs = [Path(run_dir) for run_dir in run_dirs]
    for run_dir in run_dirs:
        val = _read(run_dir / "validation.csv")
        if not val:
            raise ValueError(f"{run_dir} has no validation.csv")
        ax.plot([int(r["episodes"]) for r in val], [float(r["success"]) for r in val], "o-", label=run_dir.name)
    ax.set_xlabel("RL episodes (after imitation)")
    ax.set_ylabel(_validation_label(run_dirs))
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m training.plots", description=plot_validation_curves.__doc__)
    parser.add_argument("runs", nargs="+", help="run directories (or docs/runs/<name> records)")
    parser.add_argument("--out", required=True, help="output .png")
    args = parser.parse_args(argv)
    try:
        print(plot_validation_curves(args.runs, args.out))
    except ValueError as error:
        print(f"training.plots: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
