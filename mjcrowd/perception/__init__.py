"""Perception for the sim-to-real ladder: what a robot would know of the humans.

A 2D LiDAR slice (``lidar``), clustered into candidate humans (``detection``)
and followed by constant-velocity Kalman tracks (``tracking``); ``metrics``
scores the tracks against the truth. Pure numpy in, numpy out: nothing here
reads an env or a world.

Per scan::

    ranges = scan_discs(origin, heading, centres, radii, lidar, rng)  # or MujocoLidar.scan(rng)
    found = detect(beam_points(ranges, origin, heading, lidar), origin, detection)
    tracks = tracker.step(found.centres)

``detect_scans`` detects a batch of scans given by their hits at once (the
env's 5 scans per control step), with the same floats as ``detect`` on each.
"""

from mjcrowd.perception.config import PerceptionConfig, PoseErrorConfig
from mjcrowd.perception.detection import DetectionConfig, Detections, detect, detect_scans
from mjcrowd.perception.lidar import LidarConfig, MujocoLidar, beam_points, scan_discs, scan_points
from mjcrowd.perception.metrics import TrackingMetrics, in_range
from mjcrowd.perception.tracking import Tracker, TrackerConfig, Tracks

__all__ = [
    "DetectionConfig",
    "Detections",
    "LidarConfig",
    "MujocoLidar",
    "PerceptionConfig",
    "PoseErrorConfig",
    "Tracker",
    "TrackerConfig",
    "TrackingMetrics",
    "Tracks",
    "beam_points",
    "detect",
    "detect_scans",
    "in_range",
    "scan_discs",
    "scan_points",
]
