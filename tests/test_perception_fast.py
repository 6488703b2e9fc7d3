"""The fast perception code (issue 26) against the code it replaced
(``tests/perception_reference.py``), bit for bit, on the scans of ``real``
rung rollouts at 5 and 10 humans, in the open and in the corridor (walls:
the map filter drops hits). Same ranges from the LiDAR, same cluster labels
and centres, same tracks: ids, states and covariances."""

from __future__ import annotations

import numpy as np
import pytest

import perception_reference as reference
from mjcrowd.perception import DetectionConfig, Tracker, TrackerConfig, beam_points, detect
from mjcrowd.perception.detection import drop_map_hits, segment_jumps

CASES = [(5, None), (10, None), (5, "corridor"), (10, "corridor")]
STEPS = 24  # control steps per case: 5 scans each, ~120 scans a case with the resets' scans
DETECTION = DetectionConfig()


@pytest.fixture(scope="module", params=CASES, ids=[f"{n}-{s or 'open'}" for n, s in CASES])
def scans(request):
    humans, scenario = request.param
    return reference.record_scans(humans, scenario, STEPS)


def test_the_scan_is_the_reference_scan(scans):
    assert len(scans["ranges"]) >= 100
    hits = 0
    for old, new, pose, (origin, heading) in zip(scans["ranges"], scans["fast"],
                                                 zip(scans["origins"], scans["headings"]), scans["fast_poses"]):
        np.testing.assert_array_equal(new, old)
        np.testing.assert_array_equal(origin, pose[0])
        assert heading == pose[1]
        hits += int(np.isfinite(old).sum())
    assert hits > 20 * len(scans["ranges"])  # the humans (and walls) are in view


def _pipelines(scans):
    """(reference, fast) per scan: labels, detections and the tracker after it,
    with an AMCL-like pose error on each scan's origin and heading."""
    rng = np.random.default_rng(7)
    old_tracker, new_tracker = reference.ReferenceTracker(TrackerConfig()), Tracker(TrackerConfig())
    for ranges, origin, heading, obstacles in zip(scans["ranges"], scans["origins"], scans["headings"],
                                                  scans["obstacles"]):
        error = rng.normal(0.0, (0.05, 0.05, 0.03))
        origin, heading = origin + error[:2], heading + error[2]
        old_points = reference.drop_map_hits(reference.beam_points(ranges, origin, heading, scans["config"]),
                                             obstacles, DETECTION.map_filter_distance, origin,
                                             DETECTION.map_filter_per_metre)
        new_points = drop_map_hits(beam_points(ranges, origin, heading, scans["config"]), obstacles,
                                   DETECTION.map_filter_distance, origin, DETECTION.map_filter_per_metre)
        old_found, new_found = reference.detect(old_points, origin, DETECTION), detect(new_points, origin, DETECTION)
        old_labels = reference.segment_jumps(old_points, DETECTION.jump_distance, DETECTION.min_points)
        new_labels = segment_jumps(new_points, DETECTION.jump_distance, DETECTION.min_points)
        yield ((old_points, old_labels, old_found, old_tracker.step(old_found.centres), old_tracker),
               (new_points, new_labels, new_found, new_tracker.step(new_found.centres), new_tracker))


def test_detections_and_tracks_are_the_reference_ones(scans):
    detections = tracks = 0
    ids = set()
    for old, new in _pipelines(scans):
        (old_points, old_labels, old_found, old_tracks, old_tracker) = old
        (new_points, new_labels, new_found, new_tracks, new_tracker) = new
        np.testing.assert_array_equal(new_points, old_points)
        np.testing.assert_array_equal(new_labels, old_labels)
        for field in ("centres", "half_widths", "n_points"):
            np.testing.assert_array_equal(getattr(new_found, field), getattr(old_found, field), err_msg=field)
        for field in ("ids", "positions", "velocities", "position_sigmas"):
            np.testing.assert_array_equal(getattr(new_tracks, field), getattr(old_tracks, field), err_msg=field)
        for state in ("_x", "_P", "_ids", "_hits", "_misses"):
            np.testing.assert_array_equal(getattr(new_tracker, state), getattr(old_tracker, state), err_msg=state)
        detections += len(old_found)
        tracks += len(old_tracks)
        ids.update(old_tracks.ids.tolist())
    # Not a vacuous comparison: people were detected and tracked, tracks came and went.
    assert detections > 2 * len(scans["ranges"])
    assert tracks > 2 * len(scans["ranges"])
    assert len(ids) >= 3


def test_the_corridor_walls_are_filtered(scans):
    """In the corridor the map filter drops wall hits before clustering (so the
    comparison above covered it); in the open there is nothing to drop."""
    walls = scans["obstacles"][-1] is not None
    dropped = 0
    for ranges, origin, heading, obstacles in zip(scans["ranges"], scans["origins"], scans["headings"],
                                                  scans["obstacles"]):
        points = beam_points(ranges, origin, heading, scans["config"])
        kept = drop_map_hits(points, obstacles, DETECTION.map_filter_distance, origin, DETECTION.map_filter_per_metre)
        dropped += int(np.isfinite(points[:, 0]).sum() - np.isfinite(kept[:, 0]).sum())
    assert (dropped > 0) == walls
