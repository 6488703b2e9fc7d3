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


def _hit_segments(hits: np.ndarray, p: np.ndarray, n: int, jump_distance: float, min_points: int) -> np.ndarray:
    """Cluster label per hit (beams ``hits`` (M,) in order, points ``p``
    (M, 2)), -1 for the hits of small clusters; see ``segment_jumps``.

    A few whole-array calls per scan, scalars in Python: at 5 scans per
    control step numpy's per-call overhead is the cost, not the arithmetic.
    """
    m = len(hits)
    step = p[1:] - p[:-1]  # hit j to hit j+1
    step *= step
    link = (step[:, 0] + step[:, 1] <= jump_distance**2) & (hits[1:] - hits[:-1] == 1)
    first, last = p[0].tolist(), p[-1].tolist()
    dx, dy = first[0] - last[0], first[1] - last[1]
    wraps = int(hits[0]) + n - int(hits[-1]) == 1 and dx * dx + dy * dy <= jump_distance**2
    starts = np.empty(m, dtype=bool)
    starts[0] = not wraps
    np.logical_not(link, out=starts[1:])
    if not starts.any():  # one closed ring
        segment = np.zeros(m, dtype=np.int64)
    else:
        # Numbered from the first start, so one that wraps past the last beam
        # keeps the label it began with: the hits before the first start
        # (numbered -1 here) belong to the last segment.
        segment = np.cumsum(starts) - 1
        if wraps:
            segment[segment < 0] = segment[-1]
    counts = np.bincount(segment)
    keep = counts >= min_points
    if keep.all():
        return segment
    return np.where(keep[segment], np.cumsum(keep)[segment] - 1, -1)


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
        labels[hits] = _hit_segments(hits, points[hits], len(points), jump_distance, min_points)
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
    return _centres(points[member], labels[member], origin, radius)


def _centres(points: np.ndarray, labels: np.ndarray, origin: np.ndarray, radius: float) -> Detections:
    """``cluster_centres`` of member points (M, 2) with labels 0..K-1 (M,),
    in beam order. Sums are ``bincount``s in point order, so the floats do
    not depend on how the points were grouped."""
    k = int(labels.max()) + 1 if len(labels) else 0
    if k == 0:
        return Detections(np.empty((0, 2)), np.empty(0), np.empty(0, dtype=int))
    counts = np.bincount(labels, minlength=k)
    # x and y sums in one bincount: bin 2·label + axis.
    xy = np.empty((len(labels), 2), dtype=np.int64)
    np.multiply(labels, 2, out=xy[:, 0])
    np.add(xy[:, 0], 1, out=xy[:, 1])
    centroid = np.bincount(xy.ravel(), points.ravel(), 2 * k).reshape(k, 2) / counts[:, None]
    bearing = centroid - origin
    bearing /= np.sqrt(np.square(bearing).sum(axis=1, keepdims=True))  # np.linalg.norm's arithmetic
    across = bearing[:, ::-1] * (-1.0, 1.0)
    along = np.einsum("ij,ij->i", points - origin, bearing[labels])  # range along the cluster's bearing
    lateral = np.einsum("ij,ij->i", points - centroid[labels], across[labels])
    behind = radius**2 - np.square(lateral)
    np.maximum(behind, 0.0, out=behind)
    np.sqrt(behind, out=behind)
    behind += along
    depth = np.bincount(labels, behind, k) / counts
    centres = origin + bearing * depth[:, None]
    order = np.argsort(labels, kind="stable")
    first = np.cumsum(counts) - counts
    lateral = lateral[order]
    half_widths = 0.5 * (np.maximum.reduceat(lateral, first) - np.minimum.reduceat(lateral, first))
    return Detections(centres, half_widths, counts)


def drop_map_hits(points: np.ndarray, obstacles, distance: float, origin=None, per_metre: float = 0.0) -> np.ndarray:
    """``points`` (n_beams, 2) with the hits within ``distance`` (plus
    ``per_metre`` times their range from ``origin``) of a known obstacle (an
    ``ObstacleMap``) turned into misses (NaN), beam order kept."""
    if (distance <= 0.0 and per_metre <= 0.0) or obstacles is None or not len(obstacles):
        return points
    hit = ~np.isnan(points[:, 0])
    near = np.zeros(len(points), dtype=bool)
    tolerance = distance
    if per_metre > 0.0:
        offset = points[hit] - np.asarray(origin, dtype=float)
        tolerance = distance + per_metre * np.hypot(offset[:, 0], offset[:, 1])
    near[hit] = obstacles.clearance(points[hit]) < tolerance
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
    if config.method == "jump":
        x = points[:, 0]
        hits = np.flatnonzero(x == x)  # not NaN
        if len(hits) == 0:
            return _centres(points[:0], hits, origin, config.human_radius)
        points = points[hits]
        labels = _hit_segments(hits, points, len(x), config.jump_distance, config.min_points)
    else:
        points = points[~np.isnan(points[:, 0])]
        labels = cluster_dbscan(points, config.dbscan_eps, config.min_points)
    member = labels >= 0
    if not member.all():
        points, labels = points[member], labels[member]
    return _centres(points, labels, origin, config.human_radius)
