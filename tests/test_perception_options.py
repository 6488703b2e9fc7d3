"""benchmarks/perception_options.py: its ``--set`` parsing and what it changes."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from perception_options import parse_variant, with_changes  # noqa: E402

from mjcrowd.perception.config import PerceptionConfig  # noqa: E402


def test_a_variant_is_typed_by_the_fields_defaults():
    changes = parse_variant("tracker.max_coast_time=4,tracker.confirm_hits=2,detection.min_points=2")
    assert changes == {"tracker": {"max_coast_time": 4.0, "confirm_hits": 2}, "detection": {"min_points": 2}}
    assert isinstance(changes["tracker"]["confirm_hits"], int)
    # A field whose default is None (the tracker's process noise) takes a float.
    assert parse_variant("tracker.process_sigma=0.05") == {"tracker": {"process_sigma": 0.05}}


def test_a_variant_changes_only_its_fields():
    base = PerceptionConfig()
    changed = with_changes(base, parse_variant("tracker.max_coast_time=4"))
    assert changed.tracker.max_coast_time == 4.0
    assert changed.tracker.confirm_hits == base.tracker.confirm_hits
    assert (changed.lidar, changed.detection, changed.pose_error) == (base.lidar, base.detection, base.pose_error)


@pytest.mark.parametrize("text", ["tracker", "tracker.max_coast_time", "tracker.nope=1", "nope.max_coast_time=1",
                                  "warmup_scans.x=1"])
def test_a_bad_variant_is_refused_by_name(text):
    with pytest.raises(SystemExit, match="part.field=value"):
        parse_variant(text)


def test_a_value_of_the_wrong_type_is_refused_by_name():
    with pytest.raises(SystemExit, match="max_coast_time takes a float"):
        parse_variant("tracker.max_coast_time=long")


def test_a_value_the_config_refuses_fails_with_its_own_message():
    with pytest.raises(ValueError, match="confirm_hits"):
        with_changes(PerceptionConfig(), parse_variant("tracker.confirm_hits=0"))
