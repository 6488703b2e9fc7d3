"""Throughput of the MuJoCo world: env steps/s, overhead over raw physics, eval wall time.

For 5 and 10 ORCA humans and the straight-to-goal robot (world="mujoco"):
- env.step rate, and where its time goes: world.step (physics + the robot's
  tracking controller at 100 Hz + logging), of which the 25 controller calls;
  env.step - world.step is ORCA, observation and reward;
- overhead ratio = env.step time / raw ``mujoco.mj_step(model, data, 125)``
  on the same model, measured in the same run and from the same states:
  before every env step the physics state is copied to a second MjData, and
  after it that copy is advanced 125 physics steps with the same controls,
  so both see the same contacts and the same machine load (target <= 1.25);
- unless --skip-eval: wall time of a 500-case ORCA evaluation (5 humans,
  safety space 0, test seeds 1000-1499) on 2 worker processes (target <= 2
  min), and its success/collision/timeout rates.

    python benchmarks/mujoco_throughput.py [--seconds 10] [--skip-eval] [--clock cpu] [--no-probe]
    MJCROWD_JIT=0 python benchmarks/mujoco_throughput.py ...   # the Python controller tick

Render fps: see benchmarks/render_fps.py.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import mujoco

from mjcrowd.env import CrowdNavEnv
from mjcrowd.policies import make_policy

TARGET_OVERHEAD = 1.25  # issue 26, on both kinds of CPU
TARGET_EVAL_S = 120.0


# What a step's time is read from (--clock): as in rung_speed.py.
CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}


def _timed(function, totals: dict, key: str, clock=time.perf_counter):
    """``function`` with its time by ``clock`` added to ``totals[key]``."""

    def wrapper(*args):
        t0 = clock()
        result = function(*args)
        totals[key] += clock() - t0
        return result

    return wrapper


def measure(n_humans: int, seconds: float, clock: str = "wall", probe: bool = True) -> dict[str, float]:
    env = CrowdNavEnv(world="mujoco", n_humans=n_humans)
    world = env.unwrapped.world
    model, data = world.model, world.data
    shadow = mujoco.MjData(model)
    policy = make_policy("straight")
    totals = {"env": 0.0, "raw": 0.0, "world": 0.0, "controller": 0.0}
    # Instance attributes shadow the methods, so the world and its controller
    # report their own share (timer overhead ~0.2 µs a call, ~5 µs a step).
    timer = CLOCKS[clock]
    world.step = _timed(world.step, totals, "world", timer)
    compiled = getattr(world, "_kernels", None) is not None
    # A probe on the compiled tick would put the Python one back; without
    # --no-probe the Python controller pays its timer (2 clock reads a tick).
    if probe and not compiled:
        world.controller.wheel_speeds = _timed(world.controller.wheel_speeds, totals, "controller", timer)
    steps = episodes = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        obs, _ = env.reset(seed=2000 + episodes)
        episodes += 1
        while True:
            action = policy.act(obs)
            mujoco.mj_copyData(shadow, model, data)
            t0 = timer()
            obs, _, terminated, truncated, _ = env.step(action)
            t1 = timer()
            shadow.ctrl[:] = data.ctrl  # this step's human targets, the last wheel targets
            t2 = timer()
            mujoco.mj_step(model, shadow, world.control_ticks * world.substeps)
            t3 = timer()
            totals["env"] += t1 - t0
            totals["raw"] += t3 - t2
            steps += 1
            if terminated or truncated:
                break
    env.close()
    per_step = {k: 1e3 * v / steps for k, v in totals.items()}
    return {
        **{f"{k}_ms": v for k, v in per_step.items()},
        "env_steps_per_s": 1e3 / per_step["env"],
        "ratio": totals["env"] / totals["raw"],
        "world_ratio": totals["world"] / totals["raw"],
        "steps": steps,
        "episodes": episodes,
        "compiled": compiled,
        "probed": probe and not compiled,
    }


def evaluate_orca(workers: int) -> tuple[float, dict]:
    from mjcrowd.evaluation.evaluate import EvalSpec, evaluate

    spec = EvalSpec("orca", {"safety_space": 0.0}, {"n_humans": 5, "world": "mujoco"})
    t0 = time.perf_counter()
    _, summary = evaluate(spec, list(range(1000, 1500)), workers=workers, progress=False)
    return time.perf_counter() - t0, summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="measuring time per crowd size")
    parser.add_argument("--skip-eval", action="store_true", help="skip the 500-case evaluation")
    parser.add_argument("--workers", type=int, default=2, help="processes for the evaluation")
    parser.add_argument("--clock", choices=list(CLOCKS), default="wall",
                        help="wall: time.perf_counter; cpu: the process's CPU time, which a machine shared with "
                             "other jobs disturbs less (both the env step and the raw mj_step are read by it)")
    parser.add_argument("--no-probe", action="store_true",
                        help="do not time the controller calls apart (the ratio then pays no timer for them; the "
                             "compiled controller tick is never timed apart)")
    args = parser.parse_args()
    # The steady state: the compiled controller tick from the first step
    # (mjcrowd.jit; by default a process switches to it after jit.WARM_STEPS steps).
    os.environ.setdefault("MJCROWD_JIT", "1")
    load = os.getloadavg()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}, "
          f"mujoco {mujoco.__version__}, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, {args.clock} clock, "
          f"MJCROWD_JIT={os.environ['MJCROWD_JIT']}")
    print(f"{'humans':>6}  {'env.step/s':>10}  {'env.step':>8}  {'world.step':>10}  {'controller':>10}  "
          f"{'raw 125':>7}  {'ratio':>5}  {'world/raw':>9}  {'steps':>6}   (ms per env step)")
    for n in (5, 10):
        m = measure(n, args.seconds, args.clock, probe=not args.no_probe)
        flag = "ok" if m["ratio"] <= TARGET_OVERHEAD else f"over {TARGET_OVERHEAD}"
        print(f"{n:>6}  {m['env_steps_per_s']:>10.0f}  {m['env_ms']:>8.3f}  {m['world_ms']:>10.3f}  "
              f"{format(m['controller_ms'], '.3f') if m['probed'] else 'compiled' if m['compiled'] else '-':>10}  {m['raw_ms']:>7.3f}  {m['ratio']:>5.2f}  {m['world_ratio']:>9.2f}  "
              f"{m['steps']:>6}   {flag}")
    print("ratio = env.step / raw mj_step(model, data, 125) from the same states; controller = the 25\n"
          "TrackingController calls inside world.step (\"compiled\": the compiled controller tick, mjcrowd.jit,\n"
          "not timed apart; MJCROWD_JIT=0 runs the Python one); env.step - world.step = ORCA, observation, reward")
    print("render fps: see benchmarks/render_fps.py")
    if not args.skip_eval:
        wall, summary = evaluate_orca(args.workers)
        flag = "ok" if wall <= TARGET_EVAL_S else f"over {TARGET_EVAL_S:.0f} s"
        print(f"500-case ORCA eval, 5 humans, world=mujoco, {args.workers} workers: {wall:.1f} s  {flag}")
        print(f"  success {summary['success_rate']:.3f}  collision {summary['collision_rate']:.3f}  "
              f"timeout {summary['timeout_rate']:.3f}  nav time {summary['nav_time']:.2f} s  "
              f"(load average after: {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
