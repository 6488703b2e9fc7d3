"""Two robots' ladders on the same cases, paired per rung: a markdown table
and a figure with both ladders.

Reads ladder directories written by ``mjcrowd ladder ... --robot NAME --out DIR``
(one per robot, same policy, humans and seeds), pairs each rung's episodes by
case seed (``mjcrowd.evaluation.statistics.paired_records``) and prints the
table; the figure goes to --figure.

    python benchmarks/robot_ladders.py --base DIR_SCOUT --other DIR_KOBUKI [--figure PNG]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from mjcrowd.evaluation.records import LADDER_FILE, read_episodes
from mjcrowd.evaluation.report.figures import plot_ladder
from mjcrowd.evaluation.report.labels import ladder_label
from mjcrowd.evaluation.statistics import paired_records


def _ladder(directory: Path) -> dict:
    return json.loads((directory / LADDER_FILE).read_text())


def paired_rows(base_dir: Path, other_dir: Path) -> tuple[dict, dict, list[list[str]]]:
    """Both ladders and, per rung, (rung, base success, other success, paired Δ ± se, McNemar p, cases)."""
    base, other = _ladder(base_dir), _ladder(other_dir)
    if base["seeds"] != other["seeds"]:
        raise ValueError(f"the ladders ran other cases: {base['seeds']} and {other['seeds']}")
    rows = []
    for base_row, other_row in zip(base["rungs"], other["rungs"]):
        if base_row["name"] != other_row["name"]:
            raise ValueError(f"the ladders' rungs differ: {base_row['name']} and {other_row['name']}")
        paired = paired_records(read_episodes(base_dir / base_row["dir"] / "episodes.jsonl").values(),
                                read_episodes(other_dir / other_row["dir"] / "episodes.jsonl").values())
        b, o = base_row["summary"], other_row["summary"]
        rows.append([base_row["name"], f"{base_row['robot_radius']:.3f} / {other_row['robot_radius']:.3f}",
                     f"{paired.rate_a:.3f}", f"{paired.rate_b:.3f}",
                     f"{paired.difference:+.3f} [{paired.difference - 1.96 * paired.se:+.3f}, "
                     f"{paired.difference + 1.96 * paired.se:+.3f}]", f"{paired.p_mcnemar:.3g}",
                     f"{b['collision_rate']:.3f} / {o['collision_rate']:.3f}",
                     f"{b['timeout_rate']:.3f} / {o['timeout_rate']:.3f}",
                     f"{b['nav_time']:.1f} / {o['nav_time']:.1f}", str(paired.n)])
    return base, other, rows


HEADERS = ["rung", "radius (m)", "success A", "success B", "Δ B−A [paired 95 %]", "McNemar p", "collision A / B",
           "timeout A / B", "time (s) A / B", "cases"]


def markdown_table(base: dict, other: dict, rows: list[list[str]]) -> str:
    lines = [f"A = {ladder_label(base)} ({base['robot']['name']}, v_pref {base['robot']['v_pref']:g} m/s), "
             f"B = {ladder_label(other)} ({other['robot']['name']}, v_pref {other['robot']['v_pref']:g} m/s); "
             f"{base['humans']} humans, {base['cases']} cases (seeds {base['seeds'][0]}-{base['seeds'][1]}), "
             "paired by case per rung", "",
             "| " + " | ".join(HEADERS) + " |", "|" + "---|" * len(HEADERS)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", type=Path, required=True, action="append", help="ladder dir of robot A (repeat)")
    parser.add_argument("--other", type=Path, required=True, action="append", help="ladder dir of robot B (repeat)")
    parser.add_argument("--figure", type=Path, default=None, help="both robots' ladders in one figure")
    args = parser.parse_args()
    runs = []
    for base_dir, other_dir in zip(args.base, args.other):
        base, other, rows = paired_rows(base_dir, other_dir)
        print(markdown_table(base, other, rows), end="\n\n")
        runs += [base, other]
    if args.figure is not None:
        print(f"saved {plot_ladder(runs, args.figure)}")


if __name__ == "__main__":
    main()
