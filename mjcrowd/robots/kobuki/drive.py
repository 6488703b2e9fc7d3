"""The Kobuki's drive: the SCOUT MINI's tracking layer on two wheels.

The outer loop (next point -> twist) is the generic ``PointTracker``, with
the Kobuki's limits (``tracking_config``). The inner loop's maths is the
same too: a differential drive is a skid-steer whose effective track is its
geometric one (its casters roll, its wheels barely slip), so the twist
(v, ω) becomes ``left = (v - ω·track/2) / r`` and ``right = (v + ω·track/2) / r``
with forward speed giving way first at the wheel-speed limit. Only the
wheels differ: two (left, right) instead of four.
"""

from __future__ import annotations

import numpy as np

from mjcrowd.robots.kobuki import constants as kobuki
from mjcrowd.robots.scout_mini.tracking import (
    PidGains,
    SkidSteer,
    TrackingConfig,
    TrackingController,
    TwistTracker,
    skid_steer_wheel_speeds,
)

DIFFERENTIAL_DRIVE = SkidSteer(
    wheel_radius=kobuki.WHEEL_RADIUS, effective_track=kobuki.EFFECTIVE_TRACK, wheel_speed_max=kobuki.WHEEL_SPEED_MAX
)


def tracking_config() -> TrackingConfig:
    """The Kobuki's tracking layer: the SCOUT MINI's loops with the Kobuki's
    limits (v_max = robot_v_max = its 0.7 m/s top speed, 180 °/s) and the
    gains tuned with ``benchmarks/step_response.py --robot kobuki``
    (docs/step_response_kobuki.png)."""
    # Swept distance kp 2/4/6 x heading kp 4/8/12 (step_response.py): kp 2
    # settles 0.9 s later, 6 no faster than 4; heading 4 settles the point
    # 1 m abeam in 2.35 s (8: 2.52, 12: 2.88: the 180 °/s limit and the
    # angular slew make a stiffer loop overshoot its turn).
    return TrackingConfig(
        distance=PidGains(kp=4.0, kd=0.1),
        heading=PidGains(kp=4.0, kd=0.1),
        v_max=kobuki.V_MAX,
        robot_v_max=kobuki.V_MAX,
        omega_max=kobuki.OMEGA_MAX,
        accel_max=kobuki.ACCEL_MAX,
        angular_accel_max=kobuki.ANGULAR_ACCEL_MAX,
        # The wheels barely slip: the feedforward is within 1 %, so the
        # inner loop's PI only trims.
        twist_v=PidGains(kp=0.5, ki=2.0, integral_limit=0.1),
        twist_omega=PidGains(kp=0.5, ki=2.0, integral_limit=0.3),
    )


def differential_drive_wheel_speeds(v: float, omega: float, drive: SkidSteer = DIFFERENTIAL_DRIVE) -> np.ndarray:
    """Twist (v, ω) -> wheel speeds (rad/s), left and right."""
    return skid_steer_wheel_speeds(v, omega, drive)[:2]


class DifferentialTwistTracker(TwistTracker):
    """The inner (v, ω) loop, mixed to two wheels."""

    compiled_wheels = 2  # the skid-steer mix's left and right (TwistTracker.compiled_wheels)

    def mix(self, v: float, omega: float) -> np.ndarray:
        return differential_drive_wheel_speeds(v, omega, self.drive)


class DifferentialDriveController(TrackingController):
    """Both loops: target point -> left and right wheel speed targets (the
    ``DriveController`` of ``mjcrowd.robots.base``)."""

    twist_tracker = DifferentialTwistTracker

    def __init__(self, config: TrackingConfig | None = None, drive: SkidSteer = DIFFERENTIAL_DRIVE) -> None:
        super().__init__(tracking_config() if config is None else config, drive)
