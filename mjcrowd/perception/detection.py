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


def segment_jumps(points: np.ndarray, jump_distance: float, min_points: int) -> np.ndarray:
    """Cluster label per beam, (n_beams,), -1 for misses and small clusters.

    ``points`` (n_beams, 2) in beam order, NaN rows for misses. Two hits
    link when their beams are neighbours (the last beam's neighbour is the
    first) and their points lie within ``jump_distance``. Only the hits are
    looked at: a few dozen to a few hundred of the 900 beams.
    """
    n = len(points)
    labels = np.full(n, -1)
    hits = np.flatnonzero(~np.isnan(points[:, 0]))
    m = len(hits)
    if m == 0:
        return labels
    p = points[hits]
    step = np.empty((m, 2))  # hit j to hit j+1, the last to the first
    step[:-1] = p[1:] - p[:-1]
    step[-1] = p[0] - p[-1]
    neighbour = np.empty(m, dtype=bool)
    neighbour[:-1] = hits[1:] - hits[:-1] == 1
    neighbour[-1] = hits[0] + n - hits[-1] == 1
    link = neighbour & (step[:, 0] ** 2 + step[:, 1] ** 2 <= jump_distance**2)
    starts = np.empty(m, dtype=bool)
    starts[0] = not link[-1]
    starts[1:] = ~link[:-1]
    if not starts.any():  # one closed ring
        labels[hits] = 0
        return _compact(labels, min_points)
    # Number the segments from the first start, so one that wraps past the
    # last beam keeps the label it began with.
    first = int(np.argmax(starts))
    numbered = np.cumsum(starts) - 1  # hits before the first start belong to the wrapping last segment
    numbered = np.where(np.arange(m) < first, numbered[-1], numbered)
    labels[hits] = numbered
    return _compact(labels, min_points)


def cluster_dbscan(points: np.ndarray, eps: float, min_points: int) -> np.ndarray:
    """Cluster label per row of ``points`` (M, 2) (finite), -1 for noise."""
    from sklearn.cluster import DBSCAN  # ~0.3 s to import; only this method needs it

    if len(points) == 0:
        return np.empty(0, dtype=int)
    return _compact(DBSCAN(eps=eps, min_samples=min_points).fit(points).labels_, min_points)


def cluster_centres(points: np.ndarray, labels: np.ndarray, origin: np.ndarray, radius: float) -> Detections:
    """Bias-corrected centre and half-width of every cluster 0..K-1 of ``points``."""
    member = labels >= 0
    points, labels = points[member], labels[member]
    k = int(labels.max()) + 1 if len(labels) else 0
    if k == 0:
        return Detections(np.empty((0, 2)), np.empty(0), np.empty(0, dtype=int))
    counts = np.bincount(labels, minlength=k)
    centroid = np.stack([np.bincount(labels, points[:, j], k) for j in (0, 1)], axis=1) / counts[:, None]
    bearing = centroid - origin
    bearing /= np.linalg.norm(bearing, axis=1, keepdims=True)
    across = np.stack((-bearing[:, 1], bearing[:, 0]), axis=1)
    relative = points - origin
    along = np.einsum("ij,ij->i", relative, bearing[labels])  # range along the cluster's bearing
    lateral = np.einsum("ij,ij->i", points - centroid[labels], across[labels])
    behind = along + np.sqrt(np.maximum(radius**2 - lateral**2, 0.0))
    depth = np.bincount(labels, behind, k) / counts
    centres = origin + bearing * depth[:, None]
    order = np.argsort(labels, kind="stable")
    first = np.searchsorted(labels[order], np.arange(k))
    half_widths = 0.5 * (np.maximum.reduceat(lateral[order], first) - np.minimum.reduceat(lateral[order], first))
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
        labels = segment_jumps(points, config.jump_distance, config.min_points)
    else:
        points = points[~np.isnan(points[:, 0])]
        labels = cluster_dbscan(points, config.dbscan_eps, config.min_points)
    return cluster_centres(points, labels, origin, config.human_radius)
