"""Named tracker options (``EnvConfig.tracker``, ``--tracker``): what
``turn-in-place`` changes in the point tracker, that ``default`` changes
nothing, and where an option is refused. The default episodes themselves are
pinned bit for bit by ``test_episode_hashes.py``."""

from __future__ import annotations

import dataclasses
import math

import pytest

from mjcrowd.config import EnvConfig
from mjcrowd.evaluation.request import build_request
from mjcrowd.robots.scout_mini.tracking import (
    TRACKER_OPTIONS,
    PointTracker,
    TrackingConfig,
    with_tracker_option,
)
from mjcrowd.worlds.unicycle import UnicycleWorld

DEFAULT = TrackingConfig()
TURN = with_tracker_option(DEFAULT, "turn-in-place")


def commands(target, config, ticks=100, pose=(0.0, 0.0, 0.0)):
    """The tracker's (v, ω) over ``ticks`` ticks, the robot held at ``pose``."""
    tracker = PointTracker(config)
    return [tracker.command(pose, (0.0, 0.0), target) for _ in range(ticks)]


def point_at(bearing_deg, distance=1.0):
    return (distance * math.cos(math.radians(bearing_deg)), distance * math.sin(math.radians(bearing_deg)))


@pytest.mark.parametrize("value", [0.0, -0.3, math.nan, math.inf, 4.0])
def test_turn_in_place_above_rejects_bad_values(value):
    with pytest.raises(ValueError, match="turn_in_place_above"):
        TrackingConfig(turn_in_place_above=value)


def test_default_option_is_the_default_config():
    assert with_tracker_option(DEFAULT, "default") is DEFAULT
    assert DEFAULT.turn_in_place_above is None
    assert EnvConfig(world="unicycle").tracking == DEFAULT


def test_turn_in_place_sets_its_threshold_and_nothing_else():
    assert TURN.turn_in_place_above == pytest.approx(math.radians(60.0))
    assert dataclasses.replace(TURN, turn_in_place_above=None) == DEFAULT


def test_past_the_threshold_the_base_only_turns():
    # 70° off: the default's heading gate still creeps forward (cos⁴ 70° ≈ 0.014 of
    # the speed); turn-in-place holds v at 0 and turns towards the point.
    default_v, default_w = commands(point_at(70.0), DEFAULT)[-1]
    turn_v, turn_w = commands(point_at(70.0), TURN)[-1]
    assert default_v > 0.005
    assert turn_v == 0.0
    assert turn_w > 0.0 and turn_w == pytest.approx(default_w)


def test_a_point_behind_past_the_threshold_reverses_only_after_turning():
    # 180° - 70°: the base reverses (allow_reverse), so the error is 70° to the rear.
    assert commands(point_at(110.0), DEFAULT)[-1][0] < -0.005
    assert commands(point_at(110.0), TURN)[-1][0] == 0.0


@pytest.mark.parametrize("bearing", [0.0, 10.0, -25.0, 45.0, -55.0, 180.0, 130.0])
def test_inside_the_threshold_the_commands_are_the_defaults_bit_for_bit(bearing):
    assert commands(point_at(bearing), TURN) == commands(point_at(bearing), DEFAULT)


def test_env_config_applies_the_option_to_the_world_tracker():
    config = EnvConfig(world="unicycle", n_humans=5, tracker="turn-in-place")
    assert config.tracking == TURN
    assert UnicycleWorld(config).tracker.config == TURN
    # Over a tracking config given by hand, too.
    custom = dataclasses.replace(DEFAULT, heading_gate_power=2.0)
    config = EnvConfig(world="unicycle", tracking=custom, tracker="turn-in-place")
    assert config.tracking.heading_gate_power == 2.0 and config.tracking.turn_in_place_above == TURN.turn_in_place_above


def test_refusals_name_the_tracker():
    with pytest.raises(ValueError, match="tracker"):
        EnvConfig(tracker="no-such-option", world="unicycle")
    with pytest.raises(ValueError, match="tracking layer"):
        EnvConfig(tracker="turn-in-place", world="holonomic")
    with pytest.raises(ValueError, match="tracker must be one of"):
        with_tracker_option(DEFAULT, "no-such-option")


def test_an_option_the_config_lacks_is_refused(monkeypatch):
    monkeypatch.setitem(TRACKER_OPTIONS, "bogus", {"no_such_field": 1.0})
    with pytest.raises(ValueError, match="no_such_field"):
        with_tracker_option(DEFAULT, "bogus")


def test_the_default_tracker_leaves_the_eval_spec_as_it_was():
    base = {"policy": "orca", "humans": 5, "cases": 1, "rung": "mujoco"}
    assert "tracker" not in build_request(base).spec.env_kwargs
    assert "tracker" not in build_request({**base, "tracker": "default"}).spec.env_kwargs
    assert build_request({**base, "tracker": "turn-in-place"}).spec.env_kwargs["tracker"] == "turn-in-place"
