"""What static obstacles cost in the MuJoCo world, and why it uses a pool of geoms.

    python benchmarks/obstacle_scene.py [--repeats 20]

Per layout, the two ways to put a family's walls into the scene:
- one compiled scene per layout: composing the MJCF (dm_control.mjcf) and
  compiling it (``MjModel.from_xml_string``) plus a fresh ``MjData``;
- the pool (what ``mjcrowd.worlds.scene`` does): ``CrowdScene.place_obstacles``
  moving and sizing the compiled slots at reset.
Then the per-step cost with obstacles against none: env steps of the
straight-line robot in the doorway family against circle_crossing (5
humans), holonomic and MuJoCo worlds. Medians of CPU time
(``time.process_time``: the machine is shared, wall time is not the cost).
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco

from mjcrowd.env.crowdnav import CrowdNavEnv
from mjcrowd.policies import make_policy
from mjcrowd.scenes import load_family
from mjcrowd.scenes.family import draw_obstacles
from mjcrowd.obstacles import ObstacleMap
from mjcrowd.worlds.scene import CrowdScene, build_mjcf


def _median_ms(run, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.process_time()
        run()
        times.append(time.process_time() - start)
    return 1e3 * statistics.median(times)


def _step_ms(world: str, scenario: str, steps: int = 40) -> float:
    env = CrowdNavEnv(world=world, scenario=scenario, n_humans=5)
    policy = make_policy("straight")
    times = []
    seed = 1000
    observation, _ = env.reset(seed=seed)
    while len(times) < steps:
        action = policy.act(observation)
        start = time.process_time()
        observation, _, terminated, truncated, _ = env.step(action)
        times.append(time.process_time() - start)
        if terminated or truncated:
            seed += 1
            observation, _ = env.reset(seed=seed)
    env.close()
    return 1e3 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    family = load_family("intersection")
    capsules = ObstacleMap(draw_obstacles(family, 1000)).capsules
    slots = len(capsules)

    def compile_layout():
        arena = build_mjcf(5, obstacle_slots=slots)
        model = mujoco.MjModel.from_xml_string(arena.to_xml_string(), arena.get_assets())
        mujoco.MjData(model)

    scene = CrowdScene(5, obstacle_slots=slots)
    compiled = _median_ms(compile_layout, args.repeats)
    placed = _median_ms(lambda: scene.place_obstacles(capsules), max(args.repeats, 200))
    print(f"intersection ({slots} capsules), 5 humans, per layout:")
    print(f"  compile a scene per layout: {compiled:8.2f} ms")
    print(f"  reposition the pool       : {placed:8.3f} ms  ({compiled / placed:.0f}x cheaper)")
    print("per env step, straight robot, 5 humans (doorway vs circle_crossing):")
    for world in ("holonomic", "mujoco"):
        none, walls = _step_ms(world, "circle_crossing"), _step_ms(world, "doorway")
        print(f"  {world:>9}: {none:7.3f} ms without obstacles, {walls:7.3f} ms with ({walls / none:.2f}x)")


if __name__ == "__main__":
    main()
