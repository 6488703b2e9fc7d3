"""Humans from a scan: cluster the hit points, then estimate each centre.

Two clusterers behind ``DetectionConfig.method``:

- ``"jump"`` (default, ~10x cheaper): walk the beams in order and split where
  a beam misses or two neighbours' points lie more than ``jump_distance``
  apart (leg_tracker-style range segmentation); the sweep wraps around, so
  the last beam's segment may continue into the first's;
- ``"dbscan"``: sklearn's DBSCAN on the points, order-free.

Clusters with fewer than ``min_points`` points are dropped: a human mostly
hidden behind another yields one or two points and no detection.

A centroid of the visible arc lies in front of the disc's centre (towards the
sensor). With the known ``human_radius`` r each point is pushed back by the
half-chord depth at its lateral offset s from the centroid's bearing,
sqrt(r² - s²), and the centre's range is the mean over the points. This is
exact for a noise-free arc centred on that bearing, and range noise averages
out (pushing the centroid back by r minus the mean depth behind the nearest
point would not: the nearest of n noisy points is biased by ~2σ).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mjcrowd.humans.constants import RADIUS as HUMAN_RADIUS
from mjcrowd.validation import at_least, choice, positive

METHODS = ("jump", "dbscan")


@dataclasses.dataclass(frozen=True)
class DetectionConfig:
    method: str = "jump"
    # Beam spacing on a person at 8 m with 0.4° beams is ~0.06 m (up to ~3x at
    # the grazing edges); 0.2 m sits in leg_tracker's 0.13-0.25 m range.
    jump_distance: float = 0.2  # m
    min_points: int = 3
    dbscan_eps: float = 0.3  # m; people detectors use 0.2-0.3 (sklearn's default 0.5)
    human_radius: float = HUMAN_RADIUS  # m, for the centre correction
    # m: hits this close to a known obstacle (the robot's map, as AMCL has it)
    # are dropped before clustering, so walls do not become humans; 0 = off.
    # Wider than the pose error's 5 cm per axis plus 0.03 rad at a few metres,
    # narrower than a human (0.3 m), whose hits against a wall partly survive.
    map_filter_distance: float = 0.25
    # m per m of range added to it: the pose estimate's heading error turns
    # the whole scan, moving a wall hit at range ρ sideways by ~ρ·δθ; 0.03 is
    # AMCL_HEADING_SIGMA (rad) in metres per metre (benchmarks/wall_false_tracks.py).
    map_filter_per_metre: float = 0.03

    def __post_init__(self) -> None:
        choice("detection method", self.method, METHODS)
        positive("jump_distance", self.jump_distance)
        at_least("min_points", self.min_points, 1)
        positive("dbscan_eps", self.dbscan_eps)
        positive("human_radius", self.human_radius)
        for name in ("map_filter_distance", "map_filter_per_metre"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value < float("inf"):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")


@dataclasses.dataclass(frozen=True)
class Detections:
    """K candidate humans (world frame)."""

    centres: np.ndarray  # (K, 2), corrected for the visible-arc bias
    half_widths: np.ndarray  # (K,) half the cluster's extent across its bearing (≤ r if partly hidden)
    n_points: np.ndarray  # (K,) points in each cluster

    def __len__(self) -> int:
        return len(self.centres)


def _compact(labels: np.ndarray, min_points: int) -> np.ndarray:
    """Labels 0..K-1 for clusters of at least ``min_points``, -1 elsewhere."""
    out = np.full(labels.shape, -1)
    members = labels >= 0
    if not members.any():
        return out
    counts = np.bincount(labels[members])
    keep = counts >= min_points
    new_id = np.cumsum(keep) - 1
    kept = members.copy()
    kept[members] = keep[labels[members]]
    out[kept] = new_id[labels[kept]]
    return out


def _hit_segments(beams: np.ndarray, points: np.ndarray, scans: np.ndarray, n_beams: int, jump_distance: float,
                  min_points: int) -> np.ndarray:
    """Cluster label per hit, -1 for the hits of small clusters (see
    ``segment_jumps``), over a batch of scans at once: ``beams`` (M,) the
    hits' beam indices, in beam order within each scan, ``points`` (M, 2)
    their points, ``scans`` (M,) their scan, non-decreasing. Labels run
    0..K-1 over the batch, scan by scan, each scan's numbered as
    ``segment_jumps`` numbers them.

    Whole-array calls only: at 5 scans per control step numpy's per-call
    overhead is the cost, not the arithmetic, so a batch pays it once.
    """
    m = len(beams)
    same = scans[1:] == scans[:-1]
    step = points[1:] - points[:-1]  # hit j to hit j+1
    step *= step
    link = step[:, 0] + step[:, 1] <= jump_distance**2
    link &= beams[1:] - beams[:-1] == 1
    link &= same
    starts = np.empty(m, dtype=bool)
    starts[0] = True
    np.logical_not(link, out=starts[1:])
    boundary = np.empty(m, dtype=bool)
    boundary[0] = True
    np.logical_not(same, out=boundary[1:])
    first = boundary.nonzero()[0]  # each scan's first hit
    last = np.empty_like(first)
    last[:-1] = first[1:] - 1
    last[-1] = m - 1
    # The sweep wraps: a scan's last hit links to its first across the seam.
    gap = points[first] - points[last]
    gap *= gap
    wraps = (beams[first] == 0) & (beams[last] == n_beams - 1) & (gap[:, 0] + gap[:, 1] <= jump_distance**2)
    if not np.count_nonzero(wraps):
        segment = starts.cumsum()
        segment -= 1
    else:
        starts[first] = ~wraps
        ring = wraps & (np.add.reduceat(starts, first) == 0)
        starts[first[ring]] = True  # one closed ring: one segment
        segment = starts.cumsum()
        segment -= 1
        # A wrapping segment keeps the label it began with: the hits before
        # their scan's first start (they still carry the number before it)
        # belong to the scan's last segment.
        for s in (wraps & ~ring).nonzero()[0].tolist():  # a scan or two per batch
            i, j = first[s], last[s]
            prefix = segment[i:j + 1] == segment[i]
            segment[i:j + 1][prefix] = segment[j]
    keep = np.bincount(segment) >= min_points
    kept = np.count_nonzero(keep)
    if kept == len(keep):
        return segment, kept
    renumbered = keep.cumsum()
    renumbered -= 1
    return np.where(keep.take(segment), renumbered.take(segment), -1), kept


def segment_jumps(points: np.ndarray, jump_distance: float, min_points: int) -> np.ndarray:
    """Cluster label per beam, (n_beams,), -1 for misses and small clusters.

    ``points`` (n_beams, 2) in beam order, NaN rows for misses. Two hits
    link when their beams are neighbours (the last beam's neighbour is the
    first) and their points lie within ``jump_distance``. Only the hits are
    looked at: a few dozen to a few hundred of the 900 beams.
    """
    labels = np.full(len(points), -1)
    x = points[:, 0]
    hits = np.flatnonzero(x == x)  # not NaN
    if len(hits):
        labels[hits] = _hit_segments(hits, points[hits], np.zeros(len(hits), dtype=int), len(points), jump_distance,
                                     min_points)[0]
    return labels


def cluster_dbscan(points: np.ndarray, eps: float, min_points: int) -> np.ndarray:
    """Cluster label per row of ``points`` (M, 2) (finite), -1 for noise."""
    from sklearn.cluster import DBSCAN  # ~0.3 s to import; only this method needs it

    if len(points) == 0:
        return np.empty(0, dtype=int)
    return _compact(DBSCAN(eps=eps, min_samples=min_points).fit(points).labels_, min_points)


def cluster_centres(points: np.ndarray, labels: np.ndarray, origin: np.ndarray, radius: float) -> Detections:
    """Bias-corrected centre and half-width of every cluster 0..K-1 of ``points``."""
    member = labels >= 0
    labels = labels[member]
    k = int(labels.max()) + 1 if len(labels) else 0
    return Detections(*_centres(points[member], labels, k, origin, origin, radius))


def _centres(points: np.ndarray, labels: np.ndarray, k: int, origin, cluster_origin, radius: float) -> tuple:
    """(centres, half_widths, counts) of member points (M, 2) with labels
    0..K-1 (M,), each point seen from ``origin`` ((2,) or one row per point)
    and each cluster from ``cluster_origin`` ((2,) or (K, 2)), the same
    sensor. Sums are ``bincount``s in point order, so the floats do not
    depend on how many scans are batched."""
    if k == 0:
        return np.empty((0, 2)), np.empty(0), np.empty(0, dtype=int)
    counts = np.bincount(labels, minlength=k)
    # x and y sums in one bincount: bin 2·label + axis.
    xy = np.empty((len(labels), 2), dtype=np.int64)
    np.multiply(labels, 2, out=xy[:, 0])
    np.add(xy[:, 0], 1, out=xy[:, 1])
    centroid = np.bincount(xy.ravel(), points.ravel(), 2 * k).reshape(k, 2) / counts[:, None]
    bearing = centroid - cluster_origin
    square = bearing * bearing
    bearing /= np.sqrt(square[:, 0] + square[:, 1])[:, None]  # np.linalg.norm's arithmetic
    across = bearing[:, ::-1] * (-1.0, 1.0)
    # Row-wise dot products as x·x' + y·y' (what einsum("ij,ij->i") computes,
    # at a third of its cost on a batch of scans).
    along = points - origin
    along *= bearing.take(labels, axis=0)
    along = along[:, 0] + along[:, 1]  # range along the cluster's bearing
    lateral = points - centroid.take(labels, axis=0)
    lateral *= across.take(labels, axis=0)
    lateral = lateral[:, 0] + lateral[:, 1]
    behind = radius**2 - np.square(lateral)
    np.maximum(behind, 0.0, out=behind)
    np.sqrt(behind, out=behind)
    behind += along
    depth = np.bincount(labels, behind, k) / counts
    centres = cluster_origin + bearing * depth[:, None]
    first = counts.cumsum()
    first -= counts
    lateral = lateral.take(labels.argsort(kind="stable"))
    half_widths = 0.5 * (np.maximum.reduceat(lateral, first) - np.minimum.reduceat(lateral, first))
    return centres, half_widths, counts


def _map_hits(points: np.ndarray, origin, obstacles, distance: float, per_metre: float) -> np.ndarray:
    """(M,) True where a point (M, 2) (finite) lies within ``distance`` plus
    ``per_metre`` times its range from ``origin`` ((2,) or one row per point)
    of an obstacle."""
    tolerance = distance
    if per_metre > 0.0:
        offset = points - origin
        tolerance = distance + per_metre * np.hypot(offset[:, 0], offset[:, 1])
    return obstacles.clearance(points) < tolerance


def _map_filter_on(obstacles, distance: float, per_metre: float) -> bool:
    return (distance > 0.0 or per_metre > 0.0) and obstacles is not None and len(obstacles) > 0


def drop_map_hits(points: np.ndarray, obstacles, distance: float, origin=None, per_metre: float = 0.0) -> np.ndarray:
    """``points`` (n_beams, 2) with the hits within ``distance`` (plus
    ``per_metre`` times their range from ``origin``) of a known obstacle (an
    ``ObstacleMap``) turned into misses (NaN), beam order kept."""
    if not _map_filter_on(obstacles, distance, per_metre):
        return points
    hit = ~np.isnan(points[:, 0])
    near = np.zeros(len(points), dtype=bool)
    near[hit] = _map_hits(points[hit], np.asarray(origin, dtype=float), obstacles, distance, per_metre)
    if near.any():
        points = points.copy()
        points[near] = np.nan
    return points


def detect(points: np.ndarray, origin: np.ndarray, config: DetectionConfig) -> Detections:
    """Candidate humans in a scan.

    ``points`` (n_beams, 2): every beam's world-frame hit in beam order, NaN
    for misses (``lidar.beam_points``); ``origin`` (2,): the sensor position.
    """
    origin = np.asarray(origin, dtype=float)
    hit = ~np.isnan(points[:, 0])
    if config.method == "jump":
        beams = hit.nonzero()[0]
        return detect_scans(beams, points[beams], np.zeros(len(beams), dtype=int), origin[None], len(points),
                            config)[0]
    points = points[hit]
    labels = cluster_dbscan(points, config.dbscan_eps, config.min_points)
    return cluster_centres(points, labels, origin, config.human_radius)


def detect_scans(beams: np.ndarray, points: np.ndarray, scans: np.ndarray, origins: np.ndarray, n_beams: int,
                 config: DetectionConfig, obstacles=None, kernels=None) -> list[Detections]:
    """``detect`` on each of a batch of S scans (jump method), given by their
    hits: ``beams`` (M,) the beam of each hit, in beam order within a scan;
    ``points`` (M, 2) its world-frame point; ``scans`` (M,) its scan (0..S-1,
    non-decreasing); ``origins`` (S, 2) the sensor positions. With
    ``obstacles`` (an ``ObstacleMap``) the hits near them are dropped first,
    as ``drop_map_hits`` drops them. The same floats as one scan at a time.
    ``kernels`` (``mjcrowd.perception.kernels``): the map filter in one call
    of its ``map_hits``, segment and centre in one of its
    ``segment_centres``, with the same floats.
    """
    if _map_filter_on(obstacles, config.map_filter_distance, config.map_filter_per_metre) and len(beams):
        if kernels is not None:
            keep = ~kernels.map_hits(points, scans, origins, obstacles.capsules, config.map_filter_distance,
                                     config.map_filter_per_metre)
        else:
            keep = ~_map_hits(points, origins.take(scans, axis=0), obstacles, config.map_filter_distance,
                              config.map_filter_per_metre)
        beams, points, scans = beams[keep], points[keep], scans[keep]
    if kernels is not None:
        centres, half_widths, counts, bounds = kernels.segment_centres(
            beams, points, scans, origins, n_beams, config.jump_distance**2, config.min_points,
            config.human_radius**2)
        bounds = bounds.tolist()
        return [Detections(centres[a:b], half_widths[a:b], counts[a:b]) for a, b in zip(bounds[:-1], bounds[1:])]
    k = 0
    if len(beams):
        labels, k = _hit_segments(beams, points, scans, n_beams, config.jump_distance, config.min_points)
        member = labels >= 0
        if np.count_nonzero(member) < len(member):
            points, labels, scans = points.compress(member, axis=0), labels.compress(member), scans.compress(member)
    if k == 0:
        empty = Detections(np.empty((0, 2)), np.empty(0), np.empty(0, dtype=int))
        return [empty] * len(origins)
    cluster_scan = np.empty(k, dtype=int)
    cluster_scan[labels] = scans  # every member of a cluster is of one scan
    centres, half_widths, counts = _centres(points, labels, k, origins.take(scans, axis=0),
                                            origins.take(cluster_scan, axis=0), config.human_radius)
    bounds = cluster_scan.searchsorted(np.arange(len(origins) + 1)).tolist()  # clusters are numbered scan by scan
    return [Detections(centres[a:b], half_widths[a:b], counts[a:b]) for a, b in zip(bounds[:-1], bounds[1:])]
