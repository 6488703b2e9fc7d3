"""The learning curve of a run: training outcome rates and validation success."""

from __future__ import annotations

import csv
from pathlib import Path


def _read(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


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
                label="validation success (100 cases)")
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
