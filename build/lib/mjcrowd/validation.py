"""Checks that configs run on construction, so a bad value fails early with a
message that names the field. One copy, shared by every frozen config."""

from __future__ import annotations

import math
from collections.abc import Iterable


def require(condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(message)


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def positive(name: str, value: float) -> None:
    require(_is_number(value) and value > 0, f"{name} must be a positive finite number, got {value!r}")


def non_negative(name: str, value: float) -> None:
    require(_is_number(value) and value >= 0, f"{name} must be a non-negative finite number, got {value!r}")


def at_least(name: str, value: int, minimum: int) -> None:
    require(
        isinstance(value, int) and not isinstance(value, bool) and value >= minimum,
        f"{name} must be an integer >= {minimum}, got {value!r}",
    )


def choice(name: str, value: str, choices: Iterable[str]) -> None:
    choices = tuple(choices)
    require(value in choices, f"unknown {name} {value!r}; choose one of {', '.join(choices)}")


# -- documented ranges --------------------------------------------------------------

# An episode is at most this many control steps (time_limit / dt), so that no
# value of time_limit or dt makes one run for ever or allocate without bound.
MAX_EPISODE_STEPS = 10_000

# The range of every numeric EnvConfig field: field -> (low, high, unit), both
# ends included. EnvConfig checks them once, on construction (check_ranges),
# after its own per-field checks; the CLI can show them in --help. Fields not
# here are choices (scenario, world, robot_model, crowd, reward,
# collision_check, collision_source: checked against their registries or
# tuples), bools (robot_visible, footprint) or nested configs that check
# themselves (robot, human, orca, tracking, rewards, randomisation,
# perception). Beyond the bounds, EnvConfig also asks for: time_limit / dt <=
# MAX_EPISODE_STEPS, actuation_delay < dt, observation_delay <= time_limit.
ENV_RANGES: dict[str, tuple[float, float, str]] = {
    "n_humans": (1, 100, "humans"),
    # The tracking layer's 100 Hz tick (0.01 s) up to 1 s; CrowdNav's is 0.25 s.
    "dt": (0.01, 1.0, "s"),
    # One control step up to an hour; with dt the step cap is usually tighter.
    "time_limit": (0.01, 3600.0, "s"),
    "history_len": (1, 100, "vectors"),
    # Within the observation's ±1000 m bound with room to spare.
    "circle_radius": (0.1, 100.0, "m"),
    "square_width": (0.1, 200.0, "m"),
    "actuation_delay": (0.0, 1.0, "s"),
    "observation_delay": (0.0, 3600.0, "s"),
}


def in_range(name: str, value, low: float, high: float, unit: str = "") -> None:
    """``low <= value <= high`` (an int where both ends are ints), else a ValueError naming the range."""
    integral = isinstance(low, int) and isinstance(high, int)
    kind = (isinstance(value, int) if integral else isinstance(value, (int, float))) and not isinstance(value, bool)
    ok = kind and (integral or math.isfinite(value)) and low <= value <= high
    what = "an integer" if integral else "a number"
    require(ok, f"{name} must be {what} in [{low:g}, {high:g}]{' ' + unit if unit else ''}, got {value!r}")


def check_ranges(config, ranges: dict[str, tuple[float, float, str]] = ENV_RANGES) -> None:
    """Every field of ``config`` named in ``ranges`` within its range."""
    for name, (low, high, unit) in ranges.items():
        in_range(name, getattr(config, name), low, high, unit)
