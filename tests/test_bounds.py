"""Issue 23 items 7 and 9 (env part): every EnvConfig value has a range, checked
once on construction; reset refuses unknown options and non-integer case seeds."""

from __future__ import annotations

import dataclasses
import typing

import numpy as np
import pytest

from mjcrowd.config import EnvConfig
from mjcrowd.env import CrowdNavEnv
from mjcrowd.env.crowdnav import RESET_OPTIONS
from mjcrowd.validation import ENV_RANGES, MAX_EPISODE_STEPS

# -- item 7: bounds --------------------------------------------------------------------


@pytest.mark.parametrize("kwargs, message", [
    # Was a MemoryError allocating 358 GiB for the delay's history.
    ({"world": "mujoco", "observation_delay": 1e9}, "observation_delay must be a number in"),
    # Was an OverflowError in max_steps.
    ({"time_limit": 1e308}, "time_limit must be a number in"),
    # Was 2.4e10 steps per episode, running for ever.
    ({"dt": 1e-9}, "dt must be a number in"),
    # Was accepted silently: a delay longer than the whole episode.
    ({"observation_delay": 5000.0}, "observation_delay must be a number in"),
    ({"observation_delay": 30.0}, r"observation_delay must be at most time_limit \(24 s\)"),
    # Within each range, but together too long an episode.
    ({"time_limit": 3600.0, "dt": 0.25}, f"at most {MAX_EPISODE_STEPS} control steps"),
    ({"n_humans": 1000}, r"n_humans must be an integer in \[1, 100\]"),
    ({"history_len": 10**6}, "history_len must be an integer in"),
    ({"circle_radius": 1e6}, "circle_radius must be a number in"),
])
def test_out_of_range_values_give_one_clear_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        EnvConfig(**kwargs)


def test_every_numeric_field_has_a_documented_range_that_holds_its_default():
    hints = typing.get_type_hints(EnvConfig)
    numeric = {f.name for f in dataclasses.fields(EnvConfig) if hints[f.name] in (int, float)}
    assert numeric == set(ENV_RANGES)
    default = EnvConfig()
    for name, (low, high, unit) in ENV_RANGES.items():
        assert low <= getattr(default, name) <= high and unit, name


def test_the_ends_of_the_ranges_are_accepted():
    EnvConfig(time_limit=2500.0, dt=0.25)  # exactly MAX_EPISODE_STEPS
    EnvConfig(dt=1.0, time_limit=3600.0, n_humans=1, history_len=100)
    EnvConfig(observation_delay=24.0)
    with pytest.raises(ValueError, match="control steps"):
        EnvConfig(time_limit=2500.25, dt=0.25)


def test_the_ladder_rungs_are_within_the_ranges():
    from mjcrowd.rungs import DIAGNOSTIC_RUNGS, FACTOR_RUNGS, RUNGS

    for rung in (*RUNGS.values(), *FACTOR_RUNGS.values(), *DIAGNOSTIC_RUNGS.values()):
        EnvConfig(n_humans=10, **rung.env_kwargs())


# -- item 9: reset options ---------------------------------------------------------------


def test_reset_refuses_an_unknown_option_and_names_the_known_ones():
    env = CrowdNavEnv(n_humans=2)
    with pytest.raises(ValueError, match=r"unknown reset option 'case_sed'; the options are case_seed, scenario"):
        env.reset(options={"case_sed": 1})
    assert RESET_OPTIONS == ("case_seed", "scenario")


@pytest.mark.parametrize("case_seed", [1.5, True, np.True_, "1", 1.0, None])
def test_reset_refuses_a_case_seed_that_is_not_an_integer(case_seed):
    env = CrowdNavEnv(n_humans=2)
    with pytest.raises(ValueError, match=r"options\['case_seed'\] must be an integer"):
        env.reset(options={"case_seed": case_seed})


@pytest.mark.parametrize("case_seed", [1001, np.int64(1001), np.uint32(1001)])
def test_a_case_seed_of_any_integer_type_plays_that_case(case_seed):
    env = CrowdNavEnv(n_humans=2)
    by_seed, _ = env.reset(seed=1001)
    by_option, info = env.reset(options={"case_seed": case_seed})
    assert info["case_seed"] == 1001
    for key in by_seed:
        np.testing.assert_array_equal(by_seed[key], by_option[key])
