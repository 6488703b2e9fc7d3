"""Moved to ``mjcrowd.robots.reference`` (any robot's tracking layer uses it); kept importable."""

from mjcrowd.robots.reference import line_references, ticks_per_step

__all__ = ["line_references", "ticks_per_step"]
