"""Today's unicycle ticks, op for op, as they were before issue 26 made them
fast: ``PointTracker`` (mjcrowd/robots/scout_mini/tracking.py) and the
unicycle world's tick loop (mjcrowd/worlds/unicycle.py). They live here, not
in ``mjcrowd``: they exist only so that tests/test_unicycle_fast.py can show
the fast ticks give the same trajectories, bit for bit."""

from __future__ import annotations

import math
from typing import Sequence

from mjcrowd.geometry import wrap_angle
from mjcrowd.robots.reference import line_references
from mjcrowd.robots.scout_mini.tracking import TrackingConfig


def _clip(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


def _slew(target: float, previous: float, max_step: float) -> float:
    """Move from previous towards target by at most max_step."""
    return previous + _clip(target - previous, max_step)


class ReferencePointTracker:
    """Outer loop: drive to a target point; outputs the twist command (v, ω).

    Distance error = the along-track projection d·cos(heading error), so the
    robot slows while misaligned and turns in place for a point abeam. Both
    derivative terms act on the measured twist (not the error), so a new
    target every 0.25 s gives no derivative kick.
    """

    def __init__(self, config: TrackingConfig = TrackingConfig()) -> None:
        self.config = config
        self.reset()

    def reset(self, command: tuple[float, float] = (0.0, 0.0)) -> None:
        """Forget the loop's state. ``command`` is the (v, ω) the base is
        already driving at (the acceleration limits start from it); at rest by
        default."""
        self._command = (float(command[0]), float(command[1]))
        self._distance_integral = 0.0
        self._heading_integral = 0.0
        self._direction = 0  # +1 forward, -1 reverse, 0 not chosen yet

    @property
    def last_command(self) -> tuple[float, float]:
        """The (v, ω) returned by the latest call of command()."""
        return self._command

    @property
    def direction(self) -> int:
        """+1 driving forward, -1 reversing, 0 before the first command."""
        return self._direction

    def command(
        self,
        pose: Sequence[float],
        twist: Sequence[float],
        target: Sequence[float],
        reference: Sequence[float] | None = None,
        speed_feedforward: float = 0.0,
    ) -> tuple[float, float]:
        """(v, ω) command for the robot at pose (x, y, yaw) moving at twist (v, ω).

        Point mode (no ``reference``): PID on the distance to ``target``,
        braking to stop on it. Trajectory mode: ``reference`` is where the
        robot should be now on its way to ``target``, and
        ``speed_feedforward`` that way's speed; the distance PID closes the
        along-track error to the reference on top of the feedforward.
        """
        cfg = self.config
        x, y, yaw = pose
        v_measured, omega_measured = twist
        dx, dy = target[0] - x, target[1] - y
        distance = math.hypot(dx, dy)
        if distance <= cfg.goal_tolerance and reference is None:
            self._distance_integral = self._heading_integral = 0.0
            return self._limit(0.0, 0.0)

        heading_error = wrap_angle(math.atan2(dy, dx) - yaw)
        direction = self._choose_direction(heading_error)
        if direction < 0:  # steer the rear towards the point
            heading_error = wrap_angle(heading_error + math.pi)
        if reference is None:
            along_track = distance * math.cos(heading_error)
            speed = _clip(self._distance_pid(along_track, direction * v_measured), cfg.v_max)
            # The fastest speed from which the robot can still stop at the point.
            speed = min(speed, math.sqrt(2.0 * cfg.accel_max * max(along_track, 0.0)))
        else:
            # Along-track error to the moving reference (negative: ahead of it).
            lag = direction * ((reference[0] - x) * math.cos(yaw) + (reference[1] - y) * math.sin(yaw))
            # The derivative term would brake the feedforward: damp only the
            # speed difference from it.
            v_relative = direction * v_measured - speed_feedforward
            speed = _clip(speed_feedforward + self._distance_pid(lag, v_relative), cfg.v_max)
        # Slow down while misaligned, so a point to the side is reached by
        # turning first rather than by a wide arc through the crowd.
        speed *= max(math.cos(heading_error), 0.0) ** cfg.heading_gate_power
        if cfg.turn_in_place_above is not None and abs(heading_error) > cfg.turn_in_place_above:
            speed = 0.0
        if distance < cfg.heading_radius:
            omega = 0.0
        else:
            omega = self._heading_pid(heading_error, omega_measured)
        return self._limit(direction * speed, omega)

    def _choose_direction(self, heading_error: float) -> int:
        if not self.config.allow_reverse:
            self._direction = 1
            return 1
        behind = abs(heading_error) > math.pi / 2
        if self._direction == 0:
            self._direction = -1 if behind else 1
        else:
            # Hysteresis: only switch once clearly on the other side.
            margin = self.config.reverse_hysteresis
            forward_error = heading_error if self._direction > 0 else wrap_angle(heading_error + math.pi)
            if abs(forward_error) > math.pi / 2 + margin:
                self._direction = -self._direction
        return self._direction

    def _distance_pid(self, error: float, speed_measured: float) -> float:
        gains, cfg = self.config.distance, self.config
        if not self.config.allow_reverse:
            error = max(error, 0.0)
        raw = gains.kp * error + self._distance_integral - gains.kd * speed_measured
        if abs(raw) < cfg.v_max:  # anti-windup: integrate only while unsaturated
            self._distance_integral = _clip(
                self._distance_integral + gains.ki * error * cfg.dt, gains.integral_limit
            )
        return raw

    def _heading_pid(self, error: float, omega_measured: float) -> float:
        gains, cfg = self.config.heading, self.config
        raw = gains.kp * error + self._heading_integral - gains.kd * omega_measured
        if abs(raw) < cfg.omega_max:
            self._heading_integral = _clip(
                self._heading_integral + gains.ki * error * cfg.dt, gains.integral_limit
            )
        return raw

    def _limit(self, v: float, omega: float) -> tuple[float, float]:
        """Clip to the speed limits, then to the acceleration limits."""
        cfg = self.config
        v_previous, omega_previous = self._command
        v = _slew(_clip(v, cfg.v_max), v_previous, cfg.accel_max * cfg.dt)
        omega = _slew(_clip(omega, cfg.omega_max), omega_previous, cfg.angular_accel_max * cfg.dt)
        self._command = (v, omega)
        return self._command


class ReferenceUnicycle:
    """The unicycle world's robot as it was: ``UnicycleWorld.step``'s tick
    loop (pose, twist, the carried segment of a delayed point), without the
    humans. ``step`` returns the step's trace rows (x, y, θ, v, ω)."""

    def __init__(self, tracker, tracking: TrackingConfig, dt: float, ticks: int, delay: int,
                 pose: tuple[float, float, float]) -> None:
        self.tracker, self.dt, self.ticks, self.delay = tracker, dt, ticks, delay
        self.tick_dt, self._feedforward = float(tracking.dt), tracking.feedforward
        self._pose, self._twist, self._carried = pose, (0.0, 0.0), None
        tracker.reset()

    def step(self, target: tuple[float, float]) -> list[tuple[float, float, float, float, float]]:
        x, y, theta = self._pose
        v, omega = self._twist
        ticks, delay = self.ticks, self.delay
        segment = self._carried
        command, h = self.tracker.command, self.tick_dt
        cos, sin = math.cos, math.sin
        rows = [(x, y, theta, v, omega)]
        for tick in range(1, ticks + 1):
            if tick == delay + 1:
                references, speed = line_references((x, y), target, ticks, self.dt, self._feedforward)
                segment = (target, references, speed, delay)
            if segment is None:
                rows.append((x, y, theta, v, omega))
                continue
            tracked, references, speed, offset = segment
            v, omega = command((x, y, theta), (v, omega), tracked, references[tick - offset - 1], speed)
            half = 0.5 * omega * h
            chord = v * h * (sin(half) / half if half else 1.0)
            x += chord * cos(theta + half)
            y += chord * sin(theta + half)
            theta += omega * h
            rows.append((x, y, theta, v, omega))
        theta = _bounded(theta)
        self._pose, self._twist = (x, y, theta), (v, omega)
        if delay:
            self._carried = (target, references, speed, delay - ticks)
        return rows


def _bounded(angle: float) -> float:
    return angle if -math.pi <= angle < math.pi else wrap_angle(angle)
