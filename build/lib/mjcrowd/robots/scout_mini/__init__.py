"""SCOUT-MINI-like skid-steer base: constants (``constants``), the PID
tracking layer that turns a next position point into wheel speeds
(``tracking``), and its ``RobotSpec`` (``spec``: what the worlds read)."""

from mjcrowd.robots.scout_mini.tracking import TrackingConfig, TrackingController

__all__ = ["TrackingConfig", "TrackingController"]
