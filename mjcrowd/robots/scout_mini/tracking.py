"""PID tracking layer: next position point -> body twist (v, ω) -> wheel speeds.

The policies output a position point every 0.25 s; a skid-steer base cannot
jump there. Two loops, both run at ``TrackingConfig.control_rate_hz``:

- ``PointTracker`` (outer): PID on the distance and heading error to the point
  gives a twist command (v, ω) within speed and acceleration limits.
- ``TwistTracker`` (inner): feedforward skid-steer mixing plus PI on the
  measured (v, ω). Skid-steer turning slips (the base reaches only ≈ 40 % of
  the no-slip turn rate), so open-loop mixing alone turns far too slowly.

Pure numpy/math on purpose: no MuJoCo here, so every rule is unit-testable.
Wheel order everywhere: front left, front right, rear left, rear right.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

from mjcrowd.robots.scout_mini import constants as scout

MIN_CONTROL_RATE_HZ = 50.0  # below this the (v, ω) loop cannot hold the slip


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(message)


def _check_finite(name: str, value: float, *, positive: bool = False) -> None:
    ok = isinstance(value, (int, float)) and math.isfinite(value) and value >= 0
    if positive:
        ok = ok and value > 0
    kind = "positive" if positive else "non-negative"
    _check(ok, f"{name} must be a {kind} finite number, got {value!r}")


def _clip(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


@dataclasses.dataclass(frozen=True)
class PidGains:
    """One PID loop. The integral term's contribution is clamped to ±integral_limit."""

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    integral_limit: float = 1.0

    def validate(self, name: str) -> None:
        _check_finite(f"{name}.kp", self.kp, positive=True)
        _check_finite(f"{name}.ki", self.ki)
        _check_finite(f"{name}.kd", self.kd)
        _check_finite(f"{name}.integral_limit", self.integral_limit)


@dataclasses.dataclass(frozen=True)
class SkidSteer:
    """What the mixer needs to know about the base."""

    wheel_radius: float = scout.WHEEL_RADIUS
    effective_track: float = scout.EFFECTIVE_TRACK
    wheel_speed_max: float = scout.WHEEL_SPEED_MAX

    def __post_init__(self) -> None:
        _check_finite("wheel_radius", self.wheel_radius, positive=True)
        _check_finite("effective_track", self.effective_track, positive=True)
        _check_finite("wheel_speed_max", self.wheel_speed_max, positive=True)


@dataclasses.dataclass(frozen=True)
class TrackingConfig:
    """Gains and limits of the tracking layer (SI units, radians).

    Limits default to AgileX's Gazebo controller for the SCOUT MINI, except
    v_max: the benchmark keeps CrowdNav's v_pref of 1 m/s (robot_v_max = 2).
    A point behind the robot is reached by reversing (allow_reverse): no
    half-turn on the spot, and a skid-steer base drives equally well both
    ways. With allow_reverse=False the robot turns in place first.
    """

    # Outer loops: no integral by default; the inner loop already removes the
    # steady-state error, and an integrator on a point target overshoots it.
    distance: PidGains = PidGains(kp=4.0, kd=0.1)
    heading: PidGains = PidGains(kp=8.0, kd=0.1)
    # Forward speed is scaled by cos(heading error) ** heading_gate_power.
    heading_gate_power: float = 4.0
    v_max: float = 1.0
    robot_v_max: float = scout.V_MAX
    omega_max: float = scout.OMEGA_MAX
    accel_max: float = scout.ACCEL_MAX
    angular_accel_max: float = scout.ANGULAR_ACCEL_MAX
    # 100 Hz: 25 ticks per 0.25 s env step, 5 physics steps of 2 ms per tick
    # (50 Hz would need 12.5 ticks per env step).
    control_rate_hz: float = 100.0
    # Inside goal_tolerance the tracker commands a stop.
    goal_tolerance: float = 0.01
    # Closer than heading_radius the bearing to the point swings wildly, so
    # heading control holds still and only the along-track distance is closed.
    heading_radius: float = 0.1
    allow_reverse: bool = True
    # Track the step's straight line to the point instead of stopping on it:
    # the reference slides from the step's start position to the point over
    # Δt, and its speed is fed forward. Without it the robot brakes to a halt
    # at every point and cruises at about half of v_pref.
    feedforward: bool = True
    # Extra angle beyond ±90° before switching drive direction (no chatter
    # for points abeam).
    reverse_hysteresis: float = 0.2
    # Turn in place past a heading error (rad): above it the forward speed is
    # held at 0 (the heading gate's cos**power would still creep forward) and
    # the base only turns. None (the default): the heading gate alone. A
    # named tracker option (TRACKER_OPTIONS), not a default: docs/experiments/.
    turn_in_place_above: float | None = None
    # Inner (v, ω) loop: feedforward + PI; integral limits in m/s and rad/s.
    # Small v integral: the wheel servos hold v within 1 %, and a large one
    # winds up while a fast turn holds the base back, then overshoots v_max.
    twist_v: PidGains = PidGains(kp=0.5, ki=2.0, integral_limit=0.1)
    twist_omega: PidGains = PidGains(kp=1.0, ki=8.0, integral_limit=1.0)

    def __post_init__(self) -> None:
        for name in ("distance", "heading", "twist_v", "twist_omega"):
            gains = getattr(self, name)
            _check(isinstance(gains, PidGains), f"{name} must be PidGains, got {gains!r}")
            gains.validate(name)
        _check_finite("heading_gate_power", self.heading_gate_power)
        for name in ("v_max", "robot_v_max", "omega_max", "accel_max", "angular_accel_max"):
            _check_finite(name, getattr(self, name), positive=True)
        _check(
            self.v_max <= self.robot_v_max,
            f"v_max must not exceed robot_v_max ({self.robot_v_max}), got {self.v_max!r}",
        )
        _check_finite("control_rate_hz", self.control_rate_hz, positive=True)
        _check(
            self.control_rate_hz >= MIN_CONTROL_RATE_HZ,
            f"control_rate_hz must be >= {MIN_CONTROL_RATE_HZ:g}, got {self.control_rate_hz!r}",
        )
        _check_finite("goal_tolerance", self.goal_tolerance)
        _check_finite("heading_radius", self.heading_radius)
        _check(
            self.heading_radius >= self.goal_tolerance,
            f"heading_radius must be >= goal_tolerance, got {self.heading_radius!r}",
        )
        _check(isinstance(self.allow_reverse, bool), "allow_reverse must be a bool")
        _check(isinstance(self.feedforward, bool), "feedforward must be a bool")
        _check_finite("reverse_hysteresis", self.reverse_hysteresis)
        _check(self.reverse_hysteresis < math.pi / 2, "reverse_hysteresis must be < π/2")
        if self.turn_in_place_above is not None:
            _check_finite("turn_in_place_above", self.turn_in_place_above, positive=True)
            _check(self.turn_in_place_above <= math.pi,
                   f"turn_in_place_above must be <= π, got {self.turn_in_place_above!r}")

    @property
    def dt(self) -> float:
        """Control period (s)."""
        return 1.0 / self.control_rate_hz


# Named tracker options: TrackingConfig fields set over the robot's own
# tracking layer (EnvConfig.tracker, ``--tracker NAME`` in every evaluating
# command). "default" changes nothing; an option never changes a default
# episode. Measured in docs/experiments/tracker-turn-in-place.md.
TRACKER_OPTIONS: dict[str, dict] = {
    "default": {},
    # Turn in place once the point is more than 60° off the driving axis (the
    # best of 15°, 30°, 45° and 60° for sh-sacgnn_h10_mujoco.pt on 200 MuJoCo
    # cases outside the validation and test splits, seeds 5000-5199).
    "turn-in-place": {"turn_in_place_above": math.radians(60.0)},
}


def with_tracker_option(config: TrackingConfig, name: str) -> TrackingConfig:
    """``config`` with the named option's fields set (``TRACKER_OPTIONS``)."""
    _check(name in TRACKER_OPTIONS, f"tracker must be one of {', '.join(TRACKER_OPTIONS)}, got {name!r}")
    changes = TRACKER_OPTIONS[name]
    if not changes:
        return config
    missing = [field for field in changes if not hasattr(config, field)]
    _check(not missing, f"tracker option {name!r} sets {', '.join(missing)}, which "
                        f"{type(config).__name__} does not have")
    return dataclasses.replace(config, **changes)


def _integrates(gains: PidGains) -> bool:
    """Whether the loop's integral can leave 0.0. Without an integral term
    (ki = 0) it cannot: it starts at 0.0, and an update runs only with a
    finite error (the loop's output is unsaturated), so it adds 0.0 · e · dt
    = ±0.0 to 0.0, which stays 0.0 and clips to 0.0 within a positive limit.
    PointTracker skips those updates (both default loops have ki = 0)."""
    return gains.ki != 0.0 or gains.integral_limit == 0.0


class PointTracker:
    """Outer loop: drive to a target point; outputs the twist command (v, ω).

    Distance error = the along-track projection d·cos(heading error), so the
    robot slows while misaligned and turns in place for a point abeam. Both
    derivative terms act on the measured twist (not the error), so a new
    target every 0.25 s gives no derivative kick.

    ``command`` runs 25 times per 0.25 s env step on the unicycle and MuJoCo
    rungs, so it is one straight-line function over Python floats: the clips,
    the slew limits, the PIDs and the direction choice written out inline,
    the config's numbers read once here (the config is frozen). The
    arithmetic is the plain version's, op for op (tests/unicycle_reference.py
    keeps that version; tests/test_unicycle_fast.py compares them bit for bit).
    A clip to ±L is ``v if v < L else L``, then ``v if v > -L else -L``:
    what ``max(-L, min(L, v))`` returns, signed zeros and NaN included.
    """

    def __init__(self, config: TrackingConfig = TrackingConfig()) -> None:
        self.config = config
        dt = config.dt
        distance, heading = config.distance, config.heading
        # The per-call numbers, in command()'s order of use.
        self._constants = (
            config.goal_tolerance,
            config.allow_reverse,
            math.pi / 2 + config.reverse_hysteresis,
            config.v_max,
            config.omega_max,
            2.0 * config.accel_max,
            config.heading_gate_power,
            config.turn_in_place_above,
            config.heading_radius,
            (distance.kp, distance.ki, distance.kd, distance.integral_limit, _integrates(distance)),
            (heading.kp, heading.ki, heading.kd, heading.integral_limit, _integrates(heading)),
            dt,
            config.accel_max * dt,  # the slew limits per tick
            config.angular_accel_max * dt,
        )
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
        (goal_tolerance, allow_reverse, switch_above, v_max, omega_max, twice_accel_max, gate_power,
         turn_in_place_above, heading_radius, distance_gains, heading_gains, dt, v_step, omega_step) = self._constants
        pi, tau = math.pi, math.tau  # wrap_angle's numbers (math.tau == 2.0 * math.pi)
        x, y, yaw = pose
        v_measured, omega_measured = twist
        dx, dy = target[0] - x, target[1] - y
        distance = math.hypot(dx, dy)
        if distance <= goal_tolerance and reference is None:
            self._distance_integral = self._heading_integral = 0.0
            v = omega = 0.0
        else:
            heading_error = (math.atan2(dy, dx) - yaw + pi) % tau - pi  # wrap_angle
            # The drive direction: reverse to a point behind, with hysteresis
            # (switch only once clearly on the other side).
            if not allow_reverse:
                direction = self._direction = 1
            else:
                direction = self._direction
                if direction == 0:
                    direction = self._direction = -1 if abs(heading_error) > pi / 2 else 1
                else:
                    forward_error = heading_error if direction > 0 else (heading_error + pi + pi) % tau - pi
                    if abs(forward_error) > switch_above:
                        direction = self._direction = -direction
            if direction < 0:  # steer the rear towards the point
                heading_error = (heading_error + pi + pi) % tau - pi

            # Distance PID on the along-track error (point mode) or the lag
            # behind the moving reference (trajectory mode; negative: ahead).
            kp, ki, kd, integral_limit, integrates = distance_gains
            if reference is None:
                along_track = distance * math.cos(heading_error)
                error, speed_measured = along_track, direction * v_measured
            else:
                error = direction * ((reference[0] - x) * math.cos(yaw) + (reference[1] - y) * math.sin(yaw))
                # The derivative term would brake the feedforward: damp only
                # the speed difference from it.
                speed_measured = direction * v_measured - speed_feedforward
            if not allow_reverse:
                error = 0.0 if 0.0 > error else error
            integral = self._distance_integral
            raw = kp * error + integral - kd * speed_measured
            if integrates and abs(raw) < v_max:  # anti-windup: integrate only while unsaturated
                integral = integral + ki * error * dt
                integral = integral if integral < integral_limit else integral_limit
                self._distance_integral = integral if integral > -integral_limit else -integral_limit
            if reference is None:
                speed = raw if raw < v_max else v_max
                speed = speed if speed > -v_max else -v_max
                # The fastest speed from which the robot can still stop at the point.
                stopping = math.sqrt(twice_accel_max * (0.0 if 0.0 > along_track else along_track))
                speed = stopping if stopping < speed else speed
            else:
                speed = speed_feedforward + raw
                speed = speed if speed < v_max else v_max
                speed = speed if speed > -v_max else -v_max
            # Slow down while misaligned, so a point to the side is reached by
            # turning first rather than by a wide arc through the crowd.
            gate = math.cos(heading_error)
            speed *= (0.0 if 0.0 > gate else gate) ** gate_power
            if turn_in_place_above is not None and abs(heading_error) > turn_in_place_above:
                speed = 0.0
            v = direction * speed

            if distance < heading_radius:
                omega = 0.0
            else:  # heading PID
                kp, ki, kd, integral_limit, integrates = heading_gains
                integral = self._heading_integral
                omega = kp * heading_error + integral - kd * omega_measured
                if integrates and abs(omega) < omega_max:
                    integral = integral + ki * heading_error * dt
                    integral = integral if integral < integral_limit else integral_limit
                    self._heading_integral = integral if integral > -integral_limit else -integral_limit

        # Clip to the speed limits, then slew within the acceleration limits.
        v_previous, omega_previous = self._command
        v = v if v < v_max else v_max
        v = v if v > -v_max else -v_max
        step = v - v_previous
        step = step if step < v_step else v_step
        v = v_previous + (step if step > -v_step else -v_step)
        omega = omega if omega < omega_max else omega_max
        omega = omega if omega > -omega_max else -omega_max
        step = omega - omega_previous
        step = step if step < omega_step else omega_step
        omega = omega_previous + (step if step > -omega_step else -omega_step)
        self._command = command = (v, omega)
        return command


def skid_steer_wheel_speeds(v: float, omega: float, drive: SkidSteer = SkidSteer()) -> np.ndarray:
    """Twist (v, ω) -> wheel speeds (rad/s), front left, front right, rear left, rear right.

    Uses the effective track, not the geometric one, because the wheels slip
    sideways when turning. When a wheel would exceed its speed limit, forward
    speed gives way first: a late turn changes the path, a slower robot only
    arrives later.
    """
    rim_speed_max = drive.wheel_speed_max * drive.wheel_radius
    turn = _clip(0.5 * drive.effective_track * omega, rim_speed_max)
    v = _clip(v, rim_speed_max - abs(turn))
    left = (v - turn) / drive.wheel_radius
    right = (v + turn) / drive.wheel_radius
    return np.array([left, right, left, right])


class TwistTracker:
    """Inner loop: track a twist command using the measured twist.

    Reference = command + PI(command − measured), then mixed to wheel speeds.
    The feedforward alone gets close; the integral removes the remaining
    turn-rate loss, which varies with speed and turn rate.
    """

    # How many of skid_steer_wheel_speeds' (left, right, left, right) this
    # class's mix returns: the MuJoCo world's compiled ticks
    # (mjcrowd.worlds.mujoco_kernels) write as many. A subclass with another
    # mix leaves it unset (None) and runs its own Python.
    compiled_wheels: int | None = 4

    def __init__(self, config: TrackingConfig = TrackingConfig(), drive: SkidSteer = SkidSteer()) -> None:
        self.config = config
        self.drive = drive
        self.reset()

    def reset(self) -> None:
        self._v_integral = 0.0
        self._omega_integral = 0.0

    def wheel_speeds(self, command: Sequence[float], twist: Sequence[float]) -> np.ndarray:
        cfg = self.config
        v_error = command[0] - twist[0]
        omega_error = command[1] - twist[1]
        v_ref = command[0] + cfg.twist_v.kp * v_error + self._v_integral
        omega_ref = command[1] + cfg.twist_omega.kp * omega_error + self._omega_integral
        wheels = self.mix(v_ref, omega_ref)
        # Anti-windup: hold the integrals while a wheel sits at its limit.
        # (wheels[0] and wheels[1] are a left and a right wheel, and the
        # others repeat them: two Python abs calls are cheaper
        # than numpy on a 4-vector, and this runs 100 times per second per env.)
        if max(abs(wheels[0]), abs(wheels[1])) < self.drive.wheel_speed_max * (1.0 - 1e-9):
            self._v_integral = _clip(
                self._v_integral + cfg.twist_v.ki * v_error * cfg.dt, cfg.twist_v.integral_limit
            )
            self._omega_integral = _clip(
                self._omega_integral + cfg.twist_omega.ki * omega_error * cfg.dt,
                cfg.twist_omega.integral_limit,
            )
        return wheels

    def mix(self, v: float, omega: float) -> np.ndarray:
        """Body twist -> the drive's wheel speeds, left first (a base with
        other wheels overrides this; ``mjcrowd.robots.kobuki.drive``)."""
        return skid_steer_wheel_speeds(v, omega, self.drive)


class TrackingController:
    """Both loops together: target point -> wheel speed targets, once per control tick."""

    twist_tracker = TwistTracker  # the inner loop's class (a base with other wheels sets its own)

    def __init__(self, config: TrackingConfig = TrackingConfig(), drive: SkidSteer = SkidSteer()) -> None:
        self.config = config
        self.point = PointTracker(config)
        self.twist = self.twist_tracker(config, drive)

    def reset(self) -> None:
        self.point.reset()
        self.twist.reset()

    def wheel_speeds(
        self,
        pose: Sequence[float],
        twist: Sequence[float],
        target: Sequence[float],
        reference: Sequence[float] | None = None,
        speed_feedforward: float = 0.0,
    ) -> np.ndarray:
        command = self.point.command(pose, twist, target, reference, speed_feedforward)
        return self.twist.wheel_speeds(command, twist)

    def actuator_targets(
        self,
        pose: Sequence[float],
        twist: Sequence[float],
        target: Sequence[float],
        reference: Sequence[float] | None = None,
        speed_feedforward: float = 0.0,
    ) -> np.ndarray:
        """The DriveController protocol (``mjcrowd.robots.base``): the wheel
        speeds are the actuator targets. Through ``self.wheel_speeds``, so a
        probe set on the instance (tests, benchmarks) sees every call."""
        return self.wheel_speeds(pose, twist, target, reference, speed_feedforward)
