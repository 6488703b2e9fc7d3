"""What the LiDAR's geom groups cost: the `real` rung with the default
``LIDAR_GROUPS`` (obstacles and collision geoms) against the same rung
scanning every group but the floor's (what it did before), in one process.

Two envs play the same ORCA-robot episodes, one step of each in turn (the
machine's speed drifts within seconds), with a `mujoco` env beside them for
the issue's ratio. The two `real` envs must give the same rewards: the
visuals lie inside the collision geoms, so they never held a first hit
(tests/test_perceived_env.py compares the scans). Then ``mj_multiRay``
alone, on the states of those episodes, for both groups.

    MJCROWD_JIT=1 python benchmarks/lidar_groups.py [--humans 10] [--scenario corridor] [--steps 1000]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np


def _real_env(humans: int, scenario: str, every_group: bool):
    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.perception import MujocoLidar, kernels
    from mjcrowd.rungs import RUNGS
    from mjcrowd.worlds.scene import FLOOR_GROUP

    env = CrowdNavEnv(n_humans=humans, scenario=scenario, **RUNGS["real"].env_kwargs())
    if every_group:
        sensing, scene = env._sensing, env.world.scene
        lidar = MujocoLidar(scene.model, scene.data, sensing._lidar.config, scene.robot_body_id,
                            geom_groups=tuple(g for g in range(6) if g != FLOOR_GROUP), robot=scene.robot)
        if sensing._lidar._kernels is not None:
            lidar.use_kernels(kernels)
        sensing._lidar = lidar
    return env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, default=10)
    parser.add_argument("--scenario", default="circle_crossing")
    parser.add_argument("--steps", type=int, default=1000, help="env steps of each env")
    args = parser.parse_args()
    os.environ.setdefault("MJCROWD_JIT", "1")
    import mujoco

    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.policies import make_policy
    from mjcrowd.rungs import RUNGS

    envs = {"real, solid groups": _real_env(args.humans, args.scenario, False),
            "real, every group": _real_env(args.humans, args.scenario, True),
            "mujoco": CrowdNavEnv(n_humans=args.humans, scenario=args.scenario, **RUNGS["mujoco"].env_kwargs())}
    players = {}
    for name, env in envs.items():
        policy = make_policy("orca")
        obs, _ = env.reset(seed=1000)
        policy.reset(np.random.default_rng(1000))
        players[name] = [policy, obs, 1000]
    spent = dict.fromkeys(envs, 0.0)
    rewards = {name: [] for name in envs}
    states = []  # the solid env's (model, data copy, sensor point, beam directions) for the ray timing
    for step in range(args.steps):
        for name, env in envs.items():
            policy, obs, seed = players[name]
            action = policy.act(obs)
            start = time.process_time()
            obs, reward, terminated, truncated, _ = env.step(action)
            spent[name] += time.process_time() - start
            rewards[name].append(reward)
            if terminated or truncated:
                seed += 1
                obs, _ = env.reset(seed=seed)
                policy.reset(np.random.default_rng(seed))
            players[name][1:] = obs, seed
        if step % 10 == 0:
            env = envs["real, solid groups"]
            lidar = env._sensing._lidar
            data = mujoco.MjData(env.world.model)
            mujoco.mj_copyData(data, env.world.model, env.world.data)
            states.append((data, lidar._pnt.copy(), lidar._vec.copy()))
    if rewards["real, solid groups"] != rewards["real, every group"]:
        raise SystemExit("the two real envs played different episodes")
    print(f"machine: {platform.machine()}, python {platform.python_version()}, {time.strftime('%Y-%m-%d')}, "
          f"{args.humans} humans, {args.scenario}, {args.steps} steps of each env, one step of each in turn, "
          f"process CPU time; the same rewards on both real envs")
    base = spent["mujoco"]
    for name, seconds in spent.items():
        print(f"{name:<20} {seconds / args.steps * 1e3:7.3f} ms/step  {seconds / base:5.2f}x mujoco")
    print(f"every group / solid groups: {spent['real, every group'] / spent['real, solid groups']:.3f}")

    model = envs["real, solid groups"].world.model
    lidar = envs["real, solid groups"]._sensing._lidar
    n = lidar.config.n_beams
    ids, dist = np.empty(n, dtype=np.int32), np.empty(n)
    groups = {"solid groups": lidar._groups,
              "every group": envs["real, every group"]._sensing._lidar._groups}
    for cast in (n // 3, n):
        times = dict.fromkeys(groups, 0.0)
        for data, point, directions in states:
            for name, flags in groups.items():
                start = time.process_time()
                mujoco.mj_multiRay(model, data, point, directions[:cast].reshape(-1), flags, True, lidar.body_id,
                                   ids[:cast], dist[:cast], None, cast, lidar.config.max_range)
                times[name] += time.process_time() - start
        print(f"mj_multiRay, {cast} beams, {len(states)} states: "
              + ", ".join(f"{name} {t / len(states) * 1e6:.1f} µs" for name, t in times.items())
              + f" ({times['every group'] / times['solid groups']:.2f}x)")
    for env in envs.values():
        env.close()


if __name__ == "__main__":
    main()
