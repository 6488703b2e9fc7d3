"""False tracks from walls, with and without the map filter (mjcrowd.perception.detection.drop_map_hits).

    python benchmarks/wall_false_tracks.py [--family corridor] [--cases 10] [--world holonomic]

Plays ``--cases`` test cases (seeds 1000...) of a scenario family with the
perception pipeline (LiDAR, detector, tracker, AMCL-like pose error) and
ORCA as the robot's policy, once with the map filter off, once with its
fixed distance alone and once with the default (the distance plus a part
growing with range, for the pose estimate's heading error), and prints the tracking totals pooled over the
episodes: false tracks (tracks matched to no human, summed over control
steps), false tracks per step, recall and position RMSE.
"""

from __future__ import annotations

import argparse
import dataclasses

from mjcrowd.env.crowdnav import CrowdNavEnv
from mjcrowd.evaluation.rollout import run_episode
from mjcrowd.perception.config import PerceptionConfig
from mjcrowd.perception.metrics import TOTALS, summarise
from mjcrowd.policies import make_policy


def pooled(family: str, world: str, cases: int, filter_distance: float, per_metre: float) -> dict:
    base = PerceptionConfig()
    perception = dataclasses.replace(base, detection=dataclasses.replace(
        base.detection, map_filter_distance=filter_distance, map_filter_per_metre=per_metre))
    env = CrowdNavEnv(scenario=family, world=world, n_humans=5, perception=perception)
    totals = dict.fromkeys(TOTALS, 0.0)
    try:
        for case in range(cases):
            record = run_episode(env, make_policy("orca"), 1000 + case, case)
            for key in TOTALS:
                totals[key] += record.perception[key]
    finally:
        env.close()
    return summarise(totals)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--family", default="corridor")
    parser.add_argument("--world", default="holonomic")
    parser.add_argument("--cases", type=int, default=10)
    args = parser.parse_args()
    detection = PerceptionConfig().detection
    fixed, per_metre = detection.map_filter_distance, detection.map_filter_per_metre
    print(f"{args.family}, {args.world} world, ORCA robot, 5 humans, {args.cases} test cases")
    for label, distance, slope in (("no filter", 0.0, 0.0), (f"{fixed:g} m", fixed, 0.0),
                                   (f"{fixed:g} m + {per_metre:g}/m (default)", fixed, per_metre)):
        s = pooled(args.family, args.world, args.cases, distance, slope)
        print(f"  {label:>26}: false tracks {s['false_tracks']:.0f} ({s['false_tracks'] / s['steps']:.2f} per step, "
              f"{s['steps']:.0f} steps), recall {s['recall']:.3f}, position RMSE {s['position_rmse']:.3f} m")


if __name__ == "__main__":
    main()
