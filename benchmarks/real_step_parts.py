"""Where the `real` rung's perception spends a control step, from a live env.

    python benchmarks/real_step_parts.py [--humans 5 10] [--scenario corridor] [--repeats 2000]

An ORCA-robot episode on the `real` rung (compiled perception, ``MJCROWD_JIT=1``)
is played for 20 steps; then, on that state, each part of the perception is
called ``--repeats`` times and timed in this process's CPU time (µs per
call): a scan's frame hook (the robot's pose, the pose error, the scan and
its queueing), the scan's own parts (``mj_multiRay`` over the beams the cull
keeps, the BLAS turn of the 900 beam directions, the cull, the hits'
bookkeeping, the range noise), a control step's 5 scans detected and tracked
(``_flush``), one ``Tracker.step`` and the tracking metrics' update. The
per-step line adds them as a control step calls them: 5 hooks, 1 flush,
1 metrics update; the `real` / `mujoco` target (issue 26) leaves
0.5 x a `mujoco` step for all of it (``benchmarks/rung_speed.py`` measures
that step).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def per_call(function, repeats: int) -> float:
    """CPU µs per call of ``function`` (after one warm call)."""
    function()
    start = time.process_time()
    for _ in range(repeats):
        function()
    return (time.process_time() - start) / repeats * 1e6


def parts(humans: int, scenario: str | None, repeats: int) -> dict[str, float]:
    import mujoco

    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.policies import make_policy
    from mjcrowd.rungs import RUNGS

    env = CrowdNavEnv(n_humans=humans, **({"scenario": scenario} if scenario else {}), **RUNGS["real"].env_kwargs())
    policy = make_policy("orca")
    obs, _ = env.reset(seed=1000)
    policy.reset(np.random.default_rng(0))
    for step in range(20):  # into the episode; a short one is replayed from the next case
        obs, _, terminated, truncated, _ = env.step(policy.act(obs))
        if terminated or truncated:
            obs, _ = env.reset(seed=1001 + step)
            policy.reset(np.random.default_rng(0))
    sensing = env._sensing
    lidar, kernels, scene = sensing._lidar, sensing._kernels, env.world.scene
    if kernels is None:
        raise SystemExit("the perception kernels did not load (numba missing, or MJCROWD_JIT=0)")
    model, data, rng = lidar.model, lidar.data, np.random.default_rng(0)
    rotation = data.xmat[lidar.body_id].reshape(3, 3)

    def cull():
        return kernels.cull_beams(data.geom_xpos, data.geom_xmat, model.geom_rbound, model.geom_size,
                                  lidar._candidates, lidar._round, lidar._pnt, rotation, lidar._vec,
                                  lidar._cast_beams, lidar._cast_vec)

    cast = cull()
    # -1: every beam may hit (walls all round): the scan then casts them all from its own arrays.
    beams, directions = (lidar._every_beam, lidar._vec) if cast < 0 else (lidar._cast_beams, lidar._cast_vec)
    cast = lidar.config.n_beams if cast < 0 else cast
    out = {"beams cast": float(cast)}
    out["frame hook (pose, pose error, scan, queue)"] = per_call(
        lambda: (sensing._on_frame(0.0), sensing._pending.clear()), repeats)
    out["  mj_multiRay"] = per_call(
        lambda: mujoco.mj_multiRay(model, data, lidar._pnt, directions[:cast].reshape(-1), lidar._groups, True,
                                   lidar.body_id, lidar._ids[:cast], lidar._dist[:cast], None, cast,
                                   lidar.config.max_range), repeats)
    out["  beam directions (BLAS, 900 x 3)"] = per_call(
        lambda: np.matmul(lidar._local_directions, rotation.T, out=lidar._vec), repeats)
    out["  cull"] = per_call(cull, repeats)
    out["  hits' bookkeeping"] = per_call(
        lambda: kernels.gather_hits(beams, lidar._ids, lidar._dist, cast, lidar.config.max_range,
                                    lidar.geom_ids, lidar._ranges, lidar._hit_beams, lidar._hit_ranges), repeats)
    out["  range noise draw"] = per_call(lambda: rng.normal(0.0, lidar.config.range_sigma, lidar._hit_count),
                                         repeats)
    for _ in range(5):
        sensing._on_frame(0.0)
    queued = list(sensing._pending)
    sensing._pending.clear()

    def flush():
        sensing._pending = list(queued)
        sensing._flush()

    out["flush: 5 scans detected and tracked"] = per_call(flush, max(repeats // 5, 1))
    tracks = sensing._tracks
    out["  one Tracker.step"] = per_call(lambda: sensing.tracker.step(tracks.positions.copy()), repeats)
    in_range = np.ones(humans, dtype=bool)
    out["metrics update"] = per_call(
        lambda: sensing.metrics.update(scene.human_positions(), scene.human_velocities(), in_range, sensing._tracks),
        repeats)
    env.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, nargs="+", default=[5, 10])
    parser.add_argument("--scenario", default=None, help="a scenario family (default: circle_crossing)")
    parser.add_argument("--repeats", type=int, default=2000)
    args = parser.parse_args()
    os.environ.setdefault("MJCROWD_JIT", "1")  # the steady state: the compiled perception
    for humans in args.humans:
        measured = parts(humans, args.scenario, args.repeats)
        print(f"\n{humans} humans{', ' + args.scenario if args.scenario else ''}: "
              f"{measured.pop('beams cast'):.0f} of 900 beams cast; CPU µs per call")
        for name, micros in measured.items():
            print(f"  {name:<48}{micros:9.1f}")
        step = (5 * measured["frame hook (pose, pose error, scan, queue)"]
                + measured["flush: 5 scans detected and tracked"] + measured["metrics update"])
        fixed = 5 * measured["  mj_multiRay"]
        print(f"  per control step (5 hooks, a flush, the metrics): {step:.0f} µs, of which mj_multiRay {fixed:.0f}")


if __name__ == "__main__":
    main()
