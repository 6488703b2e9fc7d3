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


@pytest.mark.parametrize("batch", [1, 3, 5])
def test_a_batch_of_scans_detects_as_one_scan_at_a_time(scans, batch):
    """``detect_scans`` (the env's one pass over a control step's scans, map
    filter included) gives each scan the reference's detections."""
    from mjcrowd.perception.detection import detect_scans
    from mjcrowd.perception.lidar import beam_directions

    rng = np.random.default_rng(3)
    items = list(zip(scans["ranges"], scans["origins"], scans["headings"], scans["obstacles"]))
    found = 0
    for start in range(0, len(items), batch):
        group = [item for item in items[start:start + batch] if item[3] is items[start][3]]  # one episode's map
        beams, points, origins, expected = [], [], [], []
        for ranges, origin, heading, obstacles in group:
            origin = origin + rng.normal(0.0, 0.05, 2)
            heading = heading + rng.normal(0.0, 0.03)
            hit = np.flatnonzero(np.isfinite(ranges))
            beams.append(hit)
            points.append(origin + ranges[hit, None] * beam_directions(heading, scans["config"])[hit])
            origins.append(origin)
            full = reference.drop_map_hits(reference.beam_points(ranges, origin, heading, scans["config"]), obstacles,
                                           DETECTION.map_filter_distance, origin, DETECTION.map_filter_per_metre)
            expected.append(reference.detect(full, origin, DETECTION))
        got = detect_scans(np.concatenate(beams), np.concatenate(points),
                           np.repeat(np.arange(len(group)), [len(b) for b in beams]), np.array(origins),
                           scans["config"].n_beams, DETECTION, group[0][3])
        assert len(got) == len(group)
        for new, old in zip(got, expected):
            for field in ("centres", "half_widths", "n_points"):
                np.testing.assert_array_equal(getattr(new, field), getattr(old, field), err_msg=field)
            found += len(old)
    assert found > 2 * len(items)


def _random_batch(rng: np.random.Generator):
    """A few short random sweeps of one beam count with gaps (NaN), their
    origins and a random detection config: (n, config, sweeps, origins, and
    detect_scans's beams, points and scan index over the hits)."""
    n, count = int(rng.integers(2, 40)), int(rng.integers(1, 6))
    config = DetectionConfig(jump_distance=float(rng.uniform(0.05, 0.4)), min_points=int(rng.integers(1, 4)))
    sweeps = []
    for _ in range(count):
        points = np.cumsum(rng.normal(0.0, 0.15, (n, 2)), axis=0) + rng.normal(0.0, 3.0, 2)
        points[rng.random(n) < rng.random() * 0.6] = np.nan
        sweeps.append(points)
    origins = rng.normal(0.0, 1.0, (count, 2))
    beams = [np.flatnonzero(~np.isnan(p[:, 0])) for p in sweeps]
    batch = (np.concatenate(beams), np.concatenate([p[b] for p, b in zip(sweeps, beams)]),
             np.repeat(np.arange(count), [len(b) for b in beams]))
    return n, config, sweeps, origins, batch


def test_a_batch_handles_wraps_and_rings_in_any_scan():
    """Random short sweeps (as test_perception's beam-by-beam loop uses), a few
    per batch, so segments crossing the seam and closed rings turn up in
    every position of a batch."""
    from mjcrowd.perception.detection import detect_scans

    rng = np.random.default_rng(11)
    wrapped = rings = 0
    for _ in range(300):
        n, config, sweeps, origins, batch = _random_batch(rng)
        got = detect_scans(*batch, origins, n, config)
        for points, origin, new in zip(sweeps, origins, got):
            old = reference.detect(points, origin, config)
            for field in ("centres", "half_widths", "n_points"):
                np.testing.assert_array_equal(getattr(new, field), getattr(old, field), err_msg=field)
            labels = reference.segment_jumps(points, config.jump_distance, 1)
            wrapped += bool(labels[0] >= 0 and labels[0] == labels[-1] and labels.max() > 0)
            rings += bool((labels == 0).all())
    assert wrapped > 10 and rings > 3


# -- the compiled pipeline (mjcrowd.perception.kernels) ---------------------------
# Its kernels compiled and as plain Python (numba's absence) against the numpy
# path above, exactly: the same ranges, hits, labels, detections and tracks.

KERNEL_SETS = ["compiled", "python"]


def _kernel_set(name):
    from mjcrowd.perception import kernels

    return kernels if name == "compiled" else reference.python_kernels()


@pytest.mark.parametrize("name", KERNEL_SETS)
def test_the_kernels_scan_is_the_reference_scan(scans, name):
    culled = 0
    for old, ids, pose, (ranges, (beams, values), geom_ids, origin, heading) in zip(
            scans["ranges"], scans["geom_ids"], zip(scans["origins"], scans["headings"]), scans["kernels"][name]):
        np.testing.assert_array_equal(ranges, old)
        np.testing.assert_array_equal(geom_ids, ids)
        np.testing.assert_array_equal(beams, np.flatnonzero(np.isfinite(old)))
        np.testing.assert_array_equal(values, old[np.isfinite(old)])
        assert beams.dtype == np.int64
        np.testing.assert_array_equal(origin, pose[0])
        assert heading == pose[1]
        culled += int((ids < 0).sum())
    assert culled > 0


@pytest.mark.parametrize("name", KERNEL_SETS)
def test_the_kernels_detect_and_track_as_the_reference(scans, name):
    """Scan by scan, with the pose error and the map filter: the kernels'
    labels, detections and tracker state are the reference's."""
    from mjcrowd.perception.detection import detect_scans

    kernels = _kernel_set(name)
    tracker = Tracker(TrackerConfig())
    tracker.use_kernels(kernels)
    rng = np.random.default_rng(7)
    old_tracker = reference.ReferenceTracker(TrackerConfig())
    detections = tracks = 0
    for ranges, origin, heading, obstacles in zip(scans["ranges"], scans["origins"], scans["headings"],
                                                  scans["obstacles"]):
        error = rng.normal(0.0, (0.05, 0.05, 0.03))
        origin, heading = origin + error[:2], heading + error[2]
        points = reference.beam_points(ranges, origin, heading, scans["config"])
        old_points = reference.drop_map_hits(points, obstacles, DETECTION.map_filter_distance, origin,
                                             DETECTION.map_filter_per_metre)
        old_found = reference.detect(old_points, origin, DETECTION)
        old_labels = reference.segment_jumps(old_points, DETECTION.jump_distance, DETECTION.min_points)
        old_tracks = old_tracker.step(old_found.centres)
        kept = np.flatnonzero(~np.isnan(old_points[:, 0]))
        if len(kept):
            labels, k = kernels.segment_labels(kept, old_points[kept], np.zeros(len(kept), dtype=np.int64),
                                               len(points), DETECTION.jump_distance**2, DETECTION.min_points)
            np.testing.assert_array_equal(labels, old_labels[kept])
            assert k == len(old_found)
        hit = np.flatnonzero(~np.isnan(points[:, 0]))
        found = detect_scans(hit, points[hit], np.zeros(len(hit), dtype=np.int64), origin[None], len(points),
                             DETECTION, obstacles, kernels=kernels)[0]
        for field in ("centres", "half_widths", "n_points"):
            np.testing.assert_array_equal(getattr(found, field), getattr(old_found, field), err_msg=field)
            assert getattr(found, field).dtype == getattr(old_found, field).dtype
        new_tracks = tracker.step(found.centres)
        for field in ("ids", "positions", "velocities", "position_sigmas"):
            np.testing.assert_array_equal(getattr(new_tracks, field), getattr(old_tracks, field), err_msg=field)
        for state in ("_x", "_P", "_ids", "_hits", "_misses"):
            np.testing.assert_array_equal(getattr(tracker, state), getattr(old_tracker, state), err_msg=state)
        detections += len(found)
        tracks += len(new_tracks)
    assert detections > 2 * len(scans["ranges"]) and tracks > 2 * len(scans["ranges"])


@pytest.mark.parametrize("name", KERNEL_SETS)
def test_the_kernels_detect_a_batch_as_the_reference(name):
    """Random short sweeps, a few per batch (wraps and rings anywhere in it),
    through the kernels' ``segment_centres`` against the reference one scan
    at a time; and the batch's tracks, fed scan by scan, against the reference tracker."""
    from mjcrowd.perception.detection import detect_scans

    kernels = _kernel_set(name)
    rng = np.random.default_rng(12)
    tracker, old_tracker = Tracker(), reference.ReferenceTracker(TrackerConfig())
    tracker.use_kernels(kernels)
    for _ in range(200):
        n, config, sweeps, origins, batch = _random_batch(rng)
        got = detect_scans(*batch, origins, n, config, kernels=kernels)
        for points, origin, new in zip(sweeps, origins, got):
            old = reference.detect(points, origin, config)
            for field in ("centres", "half_widths", "n_points"):
                np.testing.assert_array_equal(getattr(new, field), getattr(old, field), err_msg=field)
            np.testing.assert_array_equal(tracker.step(new.centres).as_array(),
                                          old_tracker.step(old.centres).as_array())


@pytest.mark.parametrize("scenario", [None, "corridor"])
def test_mjcrowd_jit_picks_the_path_and_both_give_the_same_episode(monkeypatch, scenario):
    """``MJCROWD_JIT=1``: the env's perception runs its kernels from the first
    episode; ``0``: the numpy path. Observations and tracking totals are the
    same, on the open floor and between walls (the map filter's kernel)."""
    from mjcrowd import jit
    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.policies import make_policy
    from mjcrowd.rungs import RUNGS

    def rollout(mode):
        monkeypatch.setenv(jit.ENV_VAR, mode)
        env = CrowdNavEnv(n_humans=5, **({"scenario": scenario} if scenario else {}), **RUNGS["real"].env_kwargs())
        policy = make_policy("orca")
        obs, _ = env.reset(seed=3)
        policy.reset(np.random.default_rng(3))
        assert (env._sensing._kernels is not None) == (mode == "1" and jit.enabled())
        out = []
        for _ in range(12):
            obs, _, terminated, truncated, info = env.step(policy.act(obs))
            out.append(([v.tobytes() for v in obs.values()], info["perception"]))
            if terminated or truncated:
                break
        env.close()
        return out

    assert rollout("1") == rollout("0")


def test_the_kernels_self_check_passes():
    from mjcrowd.perception import kernels

    assert kernels.self_check()


@pytest.mark.parametrize("name", KERNEL_SETS)
def test_the_kernels_map_filter_is_the_reference_one(name):
    """``map_hits`` against ``detection._map_hits`` on random walls, pillars
    (a == b) and hits, many of them at the tolerance's edge, with and
    without the per-metre term: the same booleans."""
    from mjcrowd.obstacles import ObstacleMap
    from mjcrowd.perception.detection import _map_hits

    kernels = _kernel_set(name)
    rng = np.random.default_rng(31)
    near = edge = 0
    for _ in range(300):
        k = int(rng.integers(1, 6))
        a = rng.uniform(-6.0, 6.0, (k, 2))
        b = np.where(rng.random((k, 1)) < 0.3, a, a + rng.normal(0.0, 3.0, (k, 2)))
        capsules = np.column_stack([a, b, rng.uniform(0.0, 0.4, k)])
        obstacles = ObstacleMap.from_capsules(capsules)
        s = int(rng.integers(1, 6))
        origins = rng.uniform(-3.0, 3.0, (s, 2))
        m = int(rng.integers(1, 400))
        scans = np.sort(rng.integers(0, s, m)).astype(np.int64)
        # Hits spread over the room, and hits placed at a capsule's surface plus the tolerance.
        points = rng.uniform(-8.0, 8.0, (m, 2))
        on = rng.random(m) < 0.5
        which = rng.integers(0, k, m)
        t = rng.random(m)
        axis_point = a[which] + t[:, None] * (b[which] - a[which])
        direction = rng.normal(size=(m, 2))
        direction /= np.hypot(direction[:, 0], direction[:, 1])[:, None]
        for distance, per_metre in ((0.25, 0.0), (0.25, 0.03), (0.1, 0.5)):
            offset = capsules[which, 4] + distance + rng.choice([-1e-12, 0.0, 1e-12, 0.05, -0.05], m)
            placed = np.where(on[:, None], axis_point + offset[:, None] * direction, points)
            want = _map_hits(placed, origins.take(scans, axis=0), obstacles, distance, per_metre)
            got = kernels.map_hits(placed, scans, origins, obstacles.capsules, distance, per_metre)
            assert got.dtype == np.bool_
            np.testing.assert_array_equal(got, want)
            near += int(want.sum())
            edge += int((want != _map_hits(placed, origins.take(scans, axis=0), obstacles, distance * (1 + 1e-9),
                                           per_metre)).sum())
    assert near > 10_000 and edge > 0  # both outcomes, and cases within a hair of the edge
