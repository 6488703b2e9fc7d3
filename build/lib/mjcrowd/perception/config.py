"""What the robot's perception is made of: scanner, detector, tracker, pose error.

``PerceptionConfig`` bundles the parts for ``EnvConfig(perception=True)``
(``mjcrowd.env.perceived``). The pose error stands in for AMCL on a
Gmapping map (DESIGN.md, "Perception and the ladder"): reported simulated
errors are 4–12 cm in position and 0.015–0.07 rad in heading, and the filter
only updates after some motion, so its error drifts slowly rather than
jittering from scan to scan. It is modelled as a stationary first-order
Gauss–Markov (Ornstein–Uhlenbeck) process on each of x, y and θ.
"""

from __future__ import annotations

import dataclasses

from mjcrowd.perception.detection import DetectionConfig
from mjcrowd.perception.lidar import LidarConfig
from mjcrowd.perception.tracking import TrackerConfig
from mjcrowd.validation import at_least, non_negative, positive, require

# σ per axis 0.05 m: the radial error then has mean 0.05·√(π/2) = 6.3 cm and
# RMS 0.05·√2 = 7.1 cm, inside the reported 4–12 cm.
AMCL_POSITION_SIGMA = 0.05  # m, per axis
# Near the geometric middle of the reported 0.015–0.07 rad (√(0.015·0.07) = 0.032).
AMCL_HEADING_SIGMA = 0.03  # rad
# AMCL updates after 0.2–0.25 m of motion, i.e. every ~0.25 s at 1 m/s; its
# error persists over a few updates. 1 s is a choice, not a measurement.
AMCL_CORRELATION_TIME = 1.0  # s


@dataclasses.dataclass(frozen=True)
class PoseErrorConfig:
    """Error of the robot's own pose estimate, each component an OU process
    with stationary σ and correlation time ``correlation_time``; σ = 0 turns
    that component off."""

    position_sigma: float = AMCL_POSITION_SIGMA  # m, per axis
    heading_sigma: float = AMCL_HEADING_SIGMA  # rad
    correlation_time: float = AMCL_CORRELATION_TIME  # s

    def __post_init__(self) -> None:
        non_negative("pose_error.position_sigma", self.position_sigma)
        non_negative("pose_error.heading_sigma", self.heading_sigma)
        positive("pose_error.correlation_time", self.correlation_time)


@dataclasses.dataclass(frozen=True)
class PerceptionConfig:
    """The sensing pipeline of ``EnvConfig(perception=True)``.

    ``warmup_scans``: scans of the start state (everything at rest) before
    the episode's first observation, as a robot that has been standing at its
    start for that long; with the tracker's ``confirm_hits`` scans the humans
    in view are tracked from the first step. ``match_radius`` (m) pairs tracks
    with humans for the metrics in ``info["perception"]``. The detector's
    ``human_radius`` is replaced by the env's ``human.radius`` (the known
    radius), and the tracker's ``scan_period`` must be the LiDAR's.
    """

    lidar: LidarConfig = LidarConfig()
    detection: DetectionConfig = DetectionConfig()
    tracker: TrackerConfig = TrackerConfig()
    pose_error: PoseErrorConfig = PoseErrorConfig()
    warmup_scans: int = 3
    match_radius: float = 0.5

    def __post_init__(self) -> None:
        require(isinstance(self.lidar, LidarConfig), "perception_config.lidar must be a LidarConfig")
        require(isinstance(self.detection, DetectionConfig), "perception_config.detection must be a DetectionConfig")
        require(isinstance(self.tracker, TrackerConfig), "perception_config.tracker must be a TrackerConfig")
        require(isinstance(self.pose_error, PoseErrorConfig), "perception_config.pose_error must be a PoseErrorConfig")
        require(
            abs(self.tracker.scan_period - self.lidar.scan_period) < 1e-12,
            f"perception_config.tracker.scan_period ({self.tracker.scan_period:g} s) must be the LiDAR's "
            f"scan period ({self.lidar.scan_period:g} s)",
        )
        at_least("perception_config.warmup_scans", self.warmup_scans, 1)
        positive("perception_config.match_radius", self.match_radius)


def whole_periods(seconds: float, period: float, what: str) -> int:
    """``seconds`` as a whole number of ``period``; a ValueError naming ``what`` if not."""
    count = round(seconds / period)
    require(
        count >= 0 and abs(seconds - count * period) <= 1e-9 * max(1.0, seconds),
        f"{what} must be a whole number of {period:g} s periods, got {seconds:g} s",
    )
    return int(count)
