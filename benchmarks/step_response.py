"""Step response of the PID tracking layer on a MuJoCo robot (the SCOUT-MINI-like base by default).

Drives the robot from rest to a point 1 m ahead, 1 m behind and 1 m to the
left, prints rise time (10 -> 90 % of the distance), settling time (inside
2 cm for good), overshoot and final error, and saves docs/step_response.png
(docs/step_response_<robot>.png for another robot).

    python benchmarks/step_response.py [--robot scout_mini|kobuki] [--duration 4] [--out PNG]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from mjcrowd.geometry import yaw_from_quat  # noqa: E402
from mjcrowd.robots import DEFAULT_ROBOT, RobotSpec, robot_spec  # noqa: E402
from mjcrowd.robots.kobuki import constants as kobuki  # noqa: E402
from mjcrowd.robots.scout_mini import constants as scout  # noqa: E402

# Each built-in robot's constants: its scene.xml and sensor names.
CONSTANTS = {"scout_mini": scout, "kobuki": kobuki}

TARGETS = {"1 m ahead": (1.0, 0.0), "1 m behind": (-1.0, 0.0), "1 m left": (0.0, 1.0)}
SETTLE_BAND = 0.02  # m


def simulate(target, duration: float, robot: RobotSpec, config=None) -> dict[str, np.ndarray]:
    """The robot's tracking layer (``config``, default its own) driving its scene.xml to ``target``."""
    config = robot.tracking if config is None else config
    c = CONSTANTS[robot.name]
    model = mujoco.MjModel.from_xml_path(str(c.SCENE_XML_PATH))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(c.HOME_KEYFRAME).id)
    mujoco.mj_forward(model, data)
    controller = robot.drive_controller(config)
    substeps = round(config.dt / model.opt.timestep)
    rows = []
    for _ in range(round(duration / config.dt)):
        x, y = data.sensor(c.POS_SENSOR).data[:2]
        yaw = yaw_from_quat(data.sensor(c.QUAT_SENSOR).data)
        twist = (data.sensor(c.LINVEL_SENSOR).data[0], data.sensor(c.ANGVEL_SENSOR).data[2])
        data.ctrl[:] = controller.wheel_speeds((x, y, yaw), twist, target)
        v_command, omega_command = controller.point.last_command
        rows.append((data.time, x, y, yaw, *twist, v_command, omega_command))
        mujoco.mj_step(model, data, substeps)
    t, x, y, yaw, v, omega, v_cmd, omega_cmd = np.array(rows).T
    return dict(t=t, x=x, y=y, yaw=yaw, v=v, omega=omega, v_cmd=v_cmd, omega_cmd=omega_cmd)


def settling_time(t: np.ndarray, error: np.ndarray, band: float) -> float:
    """First time from which the error stays inside the band (inf: never)."""
    outside = np.nonzero(error >= band)[0]
    if len(outside) == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return math.inf
    return float(t[outside[-1] + 1])


def step_metrics(log: dict[str, np.ndarray], target) -> dict[str, float]:
    start = math.hypot(target[0], target[1])
    error = np.hypot(log["x"] - target[0], log["y"] - target[1])
    progress = 1.0 - error / start
    t = log["t"]
    rise = t[np.argmax(progress >= 0.9)] - t[np.argmax(progress >= 0.1)]
    settle = settling_time(t, error, SETTLE_BAND)
    along = (log["x"] * target[0] + log["y"] * target[1]) / start
    return dict(rise_s=rise, settle_s=settle, overshoot_m=max(0.0, along.max() - start), final_error_m=error[-1])


def plot(logs: dict[str, dict], out: Path, title: str) -> None:
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for (name, log), color in zip(logs.items(), ("C0", "C1", "C2")):
        target = TARGETS[name]
        error = np.hypot(log["x"] - target[0], log["y"] - target[1])
        axes[0].plot(log["t"], error, color=color, label=name)
        axes[1].plot(log["t"], log["v"], color=color)
        axes[1].plot(log["t"], log["v_cmd"], color=color, ls="--", lw=0.8)
        axes[2].plot(log["t"], log["omega"], color=color)
        axes[2].plot(log["t"], log["omega_cmd"], color=color, ls="--", lw=0.8)
    axes[0].axhline(SETTLE_BAND, color="grey", lw=0.8, ls=":")
    axes[0].set_ylabel("distance to point (m)")
    axes[0].legend()
    axes[1].set_ylabel("v (m/s)\nsolid measured, dashed command")
    axes[2].set_ylabel("ω (rad/s)")
    axes[2].set_xlabel("time (s)")
    fig.suptitle(title)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="seconds simulated per target")
    parser.add_argument("--robot", default=DEFAULT_ROBOT, choices=tuple(CONSTANTS), help="the robot (mjcrowd.robots)")
    parser.add_argument("--out", type=Path, default=None,
                        help="the plot (default: docs/step_response.png, docs/step_response_<robot>.png for another)")
    args = parser.parse_args()
    robot = robot_spec(args.robot)
    out = args.out or Path("docs/step_response.png" if args.robot == DEFAULT_ROBOT else f"docs/step_response_{args.robot}.png")
    config = robot.tracking
    logs = {name: simulate(target, args.duration, robot) for name, target in TARGETS.items()}
    print(f"{robot.name}: control {config.control_rate_hz:g} Hz, v_max {config.v_max} m/s, "
          f"ω_max {config.omega_max:.3g} rad/s, settle band {SETTLE_BAND} m")
    for name, log in logs.items():
        m = step_metrics(log, TARGETS[name])
        print(
            f"{name:11s} rise {m['rise_s']:.2f} s  settle {m['settle_s']:.2f} s  "
            f"overshoot {m['overshoot_m'] * 100:.1f} cm  final error {m['final_error_m'] * 100:.1f} cm"
        )
    names = {"scout_mini": "SCOUT-MINI-like skid-steer base", "kobuki": "Kobuki-like differential drive"}
    plot(logs, out, f"PID tracking layer, {names.get(robot.name, robot.name)} in MuJoCo")
    print(f"saved {out}")


if __name__ == "__main__":
    main()
