"""``PointTracker.command`` compiled (``mjcrowd.jit``), for the tick loops.

``point_command`` is ``PointTracker.command`` op for op (the same clips,
slews, PIDs and direction choice, in the same order), over a flat array of
the tracker's numbers (``tracker_constants``) and a flat array of its state
(``STATE_*``), so that a world's whole control step of ticks runs in one
compiled call (``mjcrowd.worlds.unicycle_kernels``). ``math.hypot`` is
CPython's algorithm (``mjcrowd.jit_math``), the other maths the same libm
calls. tests/test_unicycle_fast.py compares it with the Python tracker bit
for bit.
"""

from __future__ import annotations

import math

import numpy as np

from mjcrowd.jit import njit
from mjcrowd.jit_math import python_hypot

# tracker_constants(): indices into the flat array of the tracker's numbers.
(C_GOAL_TOLERANCE, C_ALLOW_REVERSE, C_SWITCH_ABOVE, C_V_MAX, C_OMEGA_MAX, C_TWICE_ACCEL_MAX, C_GATE_POWER,
 C_TURN_IN_PLACE_ABOVE, C_HEADING_RADIUS, C_DISTANCE_KP, C_DISTANCE_KI, C_DISTANCE_KD, C_DISTANCE_LIMIT,
 C_DISTANCE_INTEGRATES, C_HEADING_KP, C_HEADING_KI, C_HEADING_KD, C_HEADING_LIMIT, C_HEADING_INTEGRATES, C_DT,
 C_V_STEP, C_OMEGA_STEP) = range(22)
TRACKER_CONSTANTS = 22
# The tracker's state in a flat array: the last (v, ω), both integrals, the direction (+1, -1, 0).
STATE_V, STATE_OMEGA, STATE_DISTANCE_INTEGRAL, STATE_HEADING_INTEGRAL, STATE_DIRECTION = range(5)
TRACKER_STATE = 5

_PI = math.pi
_TAU = math.tau


def tracker_constants(tracker) -> np.ndarray:
    """A ``PointTracker``'s numbers (its ``_constants``) as the flat float
    array ``point_command`` reads: booleans as 0/1, no turn-in-place as +inf
    (``abs(e) > inf`` is never true, as ``None`` skipped the test)."""
    (goal_tolerance, allow_reverse, switch_above, v_max, omega_max, twice_accel_max, gate_power,
     turn_in_place_above, heading_radius, distance_gains, heading_gains, dt, v_step, omega_step) = tracker._constants
    values = [goal_tolerance, float(allow_reverse), switch_above, v_max, omega_max, twice_accel_max, gate_power,
              math.inf if turn_in_place_above is None else turn_in_place_above, heading_radius]
    for kp, ki, kd, limit, integrates in (distance_gains, heading_gains):
        values += [kp, ki, kd, limit, float(integrates)]
    values += [dt, v_step, omega_step]
    constants = np.array(values, dtype=np.float64)
    assert len(constants) == TRACKER_CONSTANTS
    return constants


def read_state(tracker, state: np.ndarray) -> None:
    """The tracker's state into ``state[:TRACKER_STATE]``."""
    state[:TRACKER_STATE] = (*tracker._command, tracker._distance_integral, tracker._heading_integral,
                             float(tracker._direction))


def write_state(tracker, state: np.ndarray) -> None:
    """``state[:TRACKER_STATE]`` back into the tracker (its ``last_command``, integrals, direction)."""
    v, omega, distance_integral, heading_integral, direction = state[:TRACKER_STATE].tolist()
    tracker._command = (v, omega)
    tracker._distance_integral = distance_integral
    tracker._heading_integral = heading_integral
    tracker._direction = int(direction)


@njit
def point_command(c, s, x, y, yaw, v_measured, omega_measured, target_x, target_y, has_reference,
                  reference_x, reference_y, speed_feedforward):
    """``PointTracker.command`` over the constants ``c`` and state ``s``
    (updated in place); ``has_reference`` False is point mode (the
    reference's numbers are then not read). Returns (v, ω)."""
    dx, dy = target_x - x, target_y - y
    distance = python_hypot(dx, dy)
    v_max = c[C_V_MAX]
    omega_max = c[C_OMEGA_MAX]
    allow_reverse = c[C_ALLOW_REVERSE] != 0.0
    if distance <= c[C_GOAL_TOLERANCE] and not has_reference:
        s[STATE_DISTANCE_INTEGRAL] = 0.0
        s[STATE_HEADING_INTEGRAL] = 0.0
        v = 0.0
        omega = 0.0
    else:
        heading_error = (math.atan2(dy, dx) - yaw + _PI) % _TAU - _PI
        if not allow_reverse:
            direction = 1.0
            s[STATE_DIRECTION] = direction
        else:
            direction = s[STATE_DIRECTION]
            if direction == 0.0:
                direction = -1.0 if abs(heading_error) > _PI / 2 else 1.0
                s[STATE_DIRECTION] = direction
            else:
                forward_error = heading_error if direction > 0.0 else (heading_error + _PI + _PI) % _TAU - _PI
                if abs(forward_error) > c[C_SWITCH_ABOVE]:
                    direction = -direction
                    s[STATE_DIRECTION] = direction
        if direction < 0.0:
            heading_error = (heading_error + _PI + _PI) % _TAU - _PI

        kp, ki, kd = c[C_DISTANCE_KP], c[C_DISTANCE_KI], c[C_DISTANCE_KD]
        integral_limit = c[C_DISTANCE_LIMIT]
        along_track = 0.0
        if not has_reference:
            along_track = distance * math.cos(heading_error)
            error = along_track
            speed_measured = direction * v_measured
        else:
            error = direction * ((reference_x - x) * math.cos(yaw) + (reference_y - y) * math.sin(yaw))
            speed_measured = direction * v_measured - speed_feedforward
        if not allow_reverse:
            error = 0.0 if 0.0 > error else error
        integral = s[STATE_DISTANCE_INTEGRAL]
        raw = kp * error + integral - kd * speed_measured
        if c[C_DISTANCE_INTEGRATES] != 0.0 and abs(raw) < v_max:
            integral = integral + ki * error * c[C_DT]
            integral = integral if integral < integral_limit else integral_limit
            s[STATE_DISTANCE_INTEGRAL] = integral if integral > -integral_limit else -integral_limit
        if not has_reference:
            speed = raw if raw < v_max else v_max
            speed = speed if speed > -v_max else -v_max
            stopping = math.sqrt(c[C_TWICE_ACCEL_MAX] * (0.0 if 0.0 > along_track else along_track))
            speed = stopping if stopping < speed else speed
        else:
            speed = speed_feedforward + raw
            speed = speed if speed < v_max else v_max
            speed = speed if speed > -v_max else -v_max
        gate = math.cos(heading_error)
        speed *= (0.0 if 0.0 > gate else gate) ** c[C_GATE_POWER]
        if abs(heading_error) > c[C_TURN_IN_PLACE_ABOVE]:
            speed = 0.0
        v = direction * speed

        if distance < c[C_HEADING_RADIUS]:
            omega = 0.0
        else:
            kp, ki, kd = c[C_HEADING_KP], c[C_HEADING_KI], c[C_HEADING_KD]
            integral_limit = c[C_HEADING_LIMIT]
            integral = s[STATE_HEADING_INTEGRAL]
            omega = kp * heading_error + integral - kd * omega_measured
            if c[C_HEADING_INTEGRATES] != 0.0 and abs(omega) < omega_max:
                integral = integral + ki * heading_error * c[C_DT]
                integral = integral if integral < integral_limit else integral_limit
                s[STATE_HEADING_INTEGRAL] = integral if integral > -integral_limit else -integral_limit

    v_previous, omega_previous = s[STATE_V], s[STATE_OMEGA]
    v_step, omega_step = c[C_V_STEP], c[C_OMEGA_STEP]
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
    s[STATE_V] = v
    s[STATE_OMEGA] = omega
    return v, omega


@njit
def point_commands(c, s, calls):
    """``point_command`` over the rows of ``calls`` (x, y, yaw, v, ω,
    target x, y, has reference, reference x, y, speed feedforward; tests),
    resetting nothing: returns the (n, 2) commands and the (n, 5) states after each."""
    n = calls.shape[0]
    out = np.empty((n, 2))
    states = np.empty((n, TRACKER_STATE))
    for i in range(n):
        row = calls[i]
        v, omega = point_command(c, s, row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7] != 0.0,
                                 row[8], row[9], row[10])
        out[i, 0] = v
        out[i, 1] = omega
        states[i] = s[:TRACKER_STATE]
    return out, states


# twist_constants(): the inner loop's and the mixer's numbers, after the tracker's.
(T_V_KP, T_V_KI, T_V_LIMIT, T_OMEGA_KP, T_OMEGA_KI, T_OMEGA_LIMIT, T_DT, T_WHEEL_RADIUS, T_EFFECTIVE_TRACK,
 T_WHEEL_SPEED_MAX) = range(TRACKER_CONSTANTS, TRACKER_CONSTANTS + 10)
TWIST_CONSTANTS = 10
# The inner loop's state after the tracker's: its two integrals.
STATE_V_INTEGRAL, STATE_OMEGA_INTEGRAL = TRACKER_STATE, TRACKER_STATE + 1
CONTROLLER_STATE = TRACKER_STATE + 2


def twist_constants(twist) -> np.ndarray:
    """A ``TwistTracker``'s numbers (its config's inner gains and its drive) as a flat float array."""
    cfg, drive = twist.config, twist.drive
    values = np.array([cfg.twist_v.kp, cfg.twist_v.ki, cfg.twist_v.integral_limit, cfg.twist_omega.kp,
                       cfg.twist_omega.ki, cfg.twist_omega.integral_limit, cfg.dt, drive.wheel_radius,
                       drive.effective_track, drive.wheel_speed_max], dtype=np.float64)
    assert len(values) == TWIST_CONSTANTS
    return values


@njit
def twist_wheel_speeds(c, s, v_command, omega_command, v_measured, omega_measured, wheels):
    """``TwistTracker.wheel_speeds`` with ``skid_steer_wheel_speeds`` as its
    mix: writes the wheel speeds (left, right, left, right, as many as
    ``wheels`` holds: 2 for a differential drive) and updates the integrals in ``s``."""
    v_error = v_command - v_measured
    omega_error = omega_command - omega_measured
    v_ref = v_command + c[T_V_KP] * v_error + s[STATE_V_INTEGRAL]
    omega_ref = omega_command + c[T_OMEGA_KP] * omega_error + s[STATE_OMEGA_INTEGRAL]
    # skid_steer_wheel_speeds; _clip(x, L) is max(-L, min(L, x)).
    radius = c[T_WHEEL_RADIUS]
    rim_speed_max = c[T_WHEEL_SPEED_MAX] * radius
    turn = 0.5 * c[T_EFFECTIVE_TRACK] * omega_ref
    turn = turn if turn < rim_speed_max else rim_speed_max
    turn = turn if turn > -rim_speed_max else -rim_speed_max
    limit = rim_speed_max - abs(turn)
    v = v_ref if v_ref < limit else limit
    v = v if v > -limit else -limit
    left = (v - turn) / radius
    right = (v + turn) / radius
    for i in range(wheels.shape[0]):
        wheels[i] = left if i % 2 == 0 else right
    # Anti-windup: hold the integrals while a wheel sits at its limit.
    largest = abs(left)
    if abs(right) > largest:
        largest = abs(right)
    if largest < c[T_WHEEL_SPEED_MAX] * (1.0 - 1e-9):
        for index, gain, error, lim in ((STATE_V_INTEGRAL, c[T_V_KI], v_error, c[T_V_LIMIT]),
                                        (STATE_OMEGA_INTEGRAL, c[T_OMEGA_KI], omega_error, c[T_OMEGA_LIMIT])):
            integral = s[index] + gain * error * c[T_DT]
            integral = integral if integral < lim else lim
            s[index] = integral if integral > -lim else -lim
