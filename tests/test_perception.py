"""The perception pipeline: LiDAR slice, detection, tracking, metrics."""

import math

import numpy as np
import pytest

from mjcrowd.config import CONTROL_DT
from mjcrowd.perception import (
    DetectionConfig,
    LidarConfig,
    MujocoLidar,
    Tracker,
    TrackerConfig,
    TrackingMetrics,
    Tracks,
    beam_points,
    detect,
    scan_discs,
    scan_points,
)

LIDAR = LidarConfig()
EXACT = LidarConfig(range_sigma=0.0)
ORIGIN = np.zeros(2)
R = 0.3


def _forward_beam(config):
    return config.n_beams // 2  # beam k looks at heading - π + k·Δ


def _detections(centres, config=DetectionConfig(), rng=None, origin=ORIGIN, heading=0.0):
    centres = np.asarray(centres, dtype=float)
    ranges = scan_discs(origin, heading, centres, np.full(len(centres), R), LIDAR, rng)
    return detect(beam_points(ranges, origin, heading, LIDAR), origin, config)


# -- LiDAR ---------------------------------------------------------------------


def test_range_to_a_disc_is_right_within_its_noise():
    centre, expected = np.array([[5.0, 0.0]]), 5.0 - R
    beam = _forward_beam(LIDAR)
    exact = scan_discs(ORIGIN, 0.0, centre, [R], EXACT, None)
    assert exact[beam] == pytest.approx(expected, abs=1e-12)
    # Beams beyond the disc's angular half-width asin(r / d) miss.
    half_width = math.asin(R / 5.0)
    angles = EXACT.beam_angles()
    assert np.all(np.isinf(exact[np.abs(angles) > half_width + 1e-9]))
    assert np.all(np.isfinite(exact[np.abs(angles) < half_width - 1e-9]))

    rng = np.random.default_rng(1)
    n = 2000
    noisy = np.array([scan_discs(ORIGIN, 0.0, centre, [R], LIDAR, rng)[beam] for _ in range(n)])
    assert abs(noisy.mean() - expected) < 3 * LIDAR.range_sigma / math.sqrt(n)
    assert noisy.std() == pytest.approx(LIDAR.range_sigma, rel=0.1)


def test_points_lie_on_the_disc_for_any_heading():
    heading, centre = 2.0, np.array([[-1.0, 3.0]])
    ranges = scan_discs(ORIGIN, heading, centre, [R], EXACT, None)
    points = scan_points(ranges, ORIGIN, heading, EXACT)
    assert len(points) > 10
    np.testing.assert_allclose(np.linalg.norm(points - centre, axis=1), R, atol=1e-9)


def test_a_human_behind_another_gets_no_hit_and_no_detection():
    near, far = [3.0, 0.0], [5.0, 0.05]
    ranges = scan_discs(ORIGIN, 0.0, np.array([near, far]), [R, R], EXACT, None)
    hits = ranges[np.isfinite(ranges)]
    assert hits.max() < 3.0 + 0.05  # only the near disc's front arc
    for method in ("jump", "dbscan"):
        found = _detections([near, far], DetectionConfig(method=method))
        assert len(found) == 1
        np.testing.assert_allclose(found.centres[0], near, atol=0.05)


def test_scans_per_control_step_must_be_whole():
    assert LIDAR.scans_per(CONTROL_DT) == 5
    with pytest.raises(ValueError, match="scan_rate"):
        LidarConfig(scan_rate=10.0, azimuth_step_deg=0.2).scans_per(CONTROL_DT)


def test_mujoco_lidar_agrees_with_scan_discs_on_the_crowd_scene():
    from mjcrowd.worlds.scene import CrowdScene

    scene = CrowdScene(4)
    # Human 3 stands right behind human 0, as seen from the sensor.
    humans = np.array([[2.0, 1.0], [3.0, 3.0], [-2.0, 0.5], [3.5, 2.2]])
    scene.reset((0.5, -0.2), 0.7, humans)
    lidar = MujocoLidar(scene.model, scene.data, EXACT, scene.robot_body_id)
    got = lidar.scan().copy()
    np.testing.assert_allclose(lidar.origin, (0.5, -0.2), atol=1e-9)
    assert lidar.heading == pytest.approx(0.7)
    want = scan_discs(lidar.origin, lidar.heading, scene.human_positions(), np.full(4, R), EXACT, None)
    hit = np.isfinite(want)
    np.testing.assert_array_equal(np.isfinite(got), hit)  # no robot geom, no floor
    np.testing.assert_allclose(got[hit], want[hit], atol=0.01)
    seen = set(lidar.geom_ids[lidar.geom_ids >= 0].tolist())
    assert seen == set(scene.human_geom_ids[:3].tolist())


# -- detection -----------------------------------------------------------------


@pytest.mark.parametrize("method", ["jump", "dbscan"])
def test_detectors_find_two_humans_at_their_centres(method):
    humans = np.array([[3.0, 1.0], [-2.0, 3.0]])
    rng = np.random.default_rng(2)
    found = _detections(humans, DetectionConfig(method=method), rng)
    assert len(found) == 2
    order = np.argsort(found.centres[:, 0])[::-1]
    np.testing.assert_allclose(found.centres[order], humans, atol=0.05)
    assert np.all(found.n_points >= 10)
    # The raw centroid of the visible arc is ~π/4·r short: the correction matters.
    points = scan_points(scan_discs(ORIGIN, 0.0, humans[:1], [R], EXACT, None), ORIGIN, 0.0, EXACT)
    assert np.linalg.norm(points.mean(axis=0) - humans[0]) > 0.15


def test_jump_segmentation_joins_a_cluster_across_the_seam():
    # Beam 0 looks backwards: a human straight behind spans the last and first beams.
    ranges = scan_discs(ORIGIN, 0.0, np.array([[-3.0, 0.0]]), [R], EXACT, None)
    assert np.isfinite(ranges[0]) and np.isfinite(ranges[-1])
    found = _detections([[-3.0, 0.0]])
    assert len(found) == 1
    np.testing.assert_allclose(found.centres[0], (-3.0, 0.0), atol=0.02)


def test_small_clusters_are_dropped():
    # At 60 m a 0.6 m person spans 0.57°: one or two 0.4° beams.
    assert len(_detections([[60.0, 0.0]])) == 0
    assert len(_detections([[60.0, 0.0]], DetectionConfig(min_points=1))) == 1


# -- tracking ------------------------------------------------------------------


def _walk(start, velocity, scans, rng, tracker, period=LIDAR.scan_period, sensor=ORIGIN):
    """Scan humans walking in straight lines; yields (time, truth, tracks) per scan."""
    start, velocity = np.asarray(start, dtype=float), np.asarray(velocity, dtype=float)
    for k in range(scans):
        truth = start + k * period * velocity
        found = _detections(truth, rng=rng, origin=sensor)
        yield k * period, truth, tracker.step(found.centres)


def test_track_velocity_converges_for_a_walking_human():
    tracker, rng = Tracker(), np.random.default_rng(3)
    velocity = np.array([[0.8, -0.6]])  # 1 m/s
    scans = 40  # 2 s at 20 Hz
    *_, (_, truth, tracks) = _walk([[1.0, 3.0]], velocity, scans, rng, tracker)
    assert len(tracks) == 1
    np.testing.assert_allclose(tracks.velocities[0], velocity[0], atol=0.1)
    np.testing.assert_allclose(tracks.positions[0], truth[0], atol=0.05)


def test_identities_survive_two_humans_passing_each_other():
    # Lanes 0.8 m apart (0.2 m between the bodies), 1 m/s each way, passing at
    # t = 3 s; seen from the side, so the far one is briefly hidden.
    tracker, rng, metrics = Tracker(), np.random.default_rng(4), TrackingMetrics()
    starts, velocities = np.array([[-0.4, 1.0], [0.4, 7.0]]), np.array([[0.0, 1.0], [0.0, -1.0]])
    ids_seen = [set(), set()]
    for _, truth, tracks in _walk(starts, velocities, 121, rng, tracker, sensor=np.array([-3.0, 4.0])):
        metrics.update(truth, velocities, np.ones(2, bool), tracks)
        for i in range(2):
            near = np.linalg.norm(tracks.positions - truth[i], axis=1) < 0.3
            ids_seen[i].update(tracks.ids[near].tolist())
    summary = metrics.summary()
    assert summary["id_switches"] == 0 and summary["false_tracks"] == 0
    assert ids_seen[0] == {0} and ids_seen[1] == {1}
    assert summary["recall"] > 0.95


def test_a_track_coasts_then_is_deleted_when_its_human_is_gone():
    config = TrackerConfig()
    tracker = Tracker(config)
    for _ in range(40):  # long enough for the velocity to settle
        tracks = tracker.step([[2.0, 0.0]])
    assert len(tracks) == 1
    coast = round(config.max_coast_time / config.scan_period)  # 40 scans
    for _ in range(coast):
        assert len(tracker.step(np.empty((0, 2)))) == 1
    assert len(tracker.step(np.empty((0, 2)))) == 0


def test_a_track_is_deleted_when_its_position_sigma_passes_the_limit():
    config = TrackerConfig(process_sigma=0.2, max_coast_time=100.0)
    tracker = Tracker(config)
    for _ in range(5):
        tracker.step([[2.0, 0.0]])
    sigmas = []
    while len(tracks := tracker.step(np.empty((0, 2)))):
        sigmas.append(float(tracks.position_sigmas[0]))
    assert 5 < len(sigmas) < 100
    assert np.all(np.diff(sigmas) > 0) and sigmas[-1] <= config.max_position_sigma


def test_one_scan_clutter_never_becomes_a_track():
    tracker = Tracker()
    assert len(tracker.step([[1.0, 1.0]])) == 0
    assert len(tracker.step(np.empty((0, 2)))) == 0
    assert len(tracker.tracks(include_tentative=True)) == 0
    for _ in range(3):
        tracks = tracker.step([[1.0, 1.0]])
    assert tracks.ids.tolist() == [1]  # ids are never reused
    tracker.reset()
    for _ in range(3):
        tracks = tracker.step([[1.0, 1.0]])
    assert tracks.ids.tolist() == [0]


# -- metrics -------------------------------------------------------------------


def _tracks(ids, positions, velocities):
    n = len(ids)
    return Tracks(np.array(ids), np.array(positions, float).reshape(n, 2),
                  np.array(velocities, float).reshape(n, 2), np.full(n, 0.1))


def test_metrics_count_recall_errors_switches_and_false_tracks():
    metrics = TrackingMetrics(match_radius=0.5)
    humans, velocities = np.array([[0.0, 0.0], [5.0, 0.0]]), np.array([[1.0, 0.0], [0.0, 0.0]])
    in_range = np.array([True, True])
    # Step 1: human 0 tracked 0.3 m off (velocity 0.4 m/s off), human 1 missed, one false track.
    metrics.update(humans, velocities, in_range, _tracks([7, 8], [[0.3, 0.0], [9.0, 9.0]], [[1.0, 0.4], [0, 0]]))
    # Step 2: human 0 now on track 9 (a switch); human 1 out of range and tracked exactly.
    metrics.update(humans, velocities, np.array([True, False]), _tracks([9, 3], [[0.0, 0.4], [5, 0]], [[1, 0], [0, 0]]))
    s = metrics.summary()
    assert s["steps"] == 2 and s["recall"] == pytest.approx(2 / 3)
    assert s["position_rmse"] == pytest.approx(math.sqrt((0.09 + 0.16 + 0.0) / 3))
    assert s["velocity_rmse"] == pytest.approx(math.sqrt(0.16 / 3))
    assert s["id_switches"] == 1 and s["false_tracks"] == 1


# -- configs -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: LidarConfig(scan_rate=0.0), "scan_rate"),
        (lambda: LidarConfig(azimuth_step_deg=0.7), "azimuth_step_deg"),
        (lambda: LidarConfig(max_range=-1.0), "max_range"),
        (lambda: LidarConfig(range_sigma=float("nan")), "range_sigma"),
        (lambda: LidarConfig(mount_height=-0.1), "mount_height"),
        (lambda: DetectionConfig(method="kmeans"), "detection method"),
        (lambda: DetectionConfig(jump_distance=0.0), "jump_distance"),
        (lambda: DetectionConfig(min_points=0), "min_points"),
        (lambda: DetectionConfig(dbscan_eps=-0.3), "dbscan_eps"),
        (lambda: TrackerConfig(scan_period=0.0), "scan_period"),
        (lambda: TrackerConfig(process_sigma=0.0), "process_sigma"),
        (lambda: TrackerConfig(measurement_sigma=-0.1), "measurement_sigma"),
        (lambda: TrackerConfig(initial_variance=1.0), "initial_variance"),
        (lambda: TrackerConfig(confirm_hits=0), "confirm_hits"),
        (lambda: TrackerConfig(max_coast_time=0.0), "max_coast_time"),
        (lambda: TrackingMetrics(match_radius=0.0), "match_radius"),
    ],
)
def test_configs_reject_bad_values(make, field):
    with pytest.raises(ValueError, match=field):
        make()


def _segments_by_loop(points, jump_distance, min_points):
    """Jump segmentation beam by beam: a reference for ``segment_jumps``."""
    n = len(points)
    valid = [not np.isnan(points[i, 0]) for i in range(n)]
    link = [valid[i] and valid[(i + 1) % n]
            and math.dist(points[i], points[(i + 1) % n]) <= jump_distance for i in range(n)]
    labels, label = [-1] * n, -1
    if not any(valid):
        return np.array(labels)
    starts = [i for i in range(n) if valid[i] and not link[i - 1]]
    for k in (range(starts[0], starts[0] + n) if starts else range(n)):
        i = k % n
        if valid[i]:
            if i in starts or label < 0:  # a new segment (or the one closed ring)
                label += 1
            labels[i] = label
    labels = np.array(labels)
    sizes = {lab: int((labels == lab).sum()) for lab in set(labels.tolist()) - {-1}}
    kept = sorted(lab for lab, size in sizes.items() if size >= min_points)
    return np.array([kept.index(lab) if lab in kept else -1 for lab in labels.tolist()])


def test_jump_segmentation_matches_a_beam_by_beam_loop():
    from mjcrowd.perception.detection import segment_jumps

    rng = np.random.default_rng(3)
    for _ in range(300):
        n = int(rng.integers(1, 40))
        points = np.cumsum(rng.normal(0.0, 0.15, (n, 2)), axis=0)
        points[rng.random(n) < rng.random()] = np.nan
        jump, min_points = float(rng.uniform(0.05, 0.4)), int(rng.integers(1, 4))
        np.testing.assert_array_equal(segment_jumps(points, jump, min_points),
                                      _segments_by_loop(points, jump, min_points))
