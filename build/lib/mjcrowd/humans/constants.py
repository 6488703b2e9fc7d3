"""Human body template (assets/human/human.xml): path, size and names."""

from __future__ import annotations

from mjcrowd.resources import ASSETS_DIR

XML_PATH = ASSETS_DIR / "human" / "human.xml"

RADIUS = 0.3  # m, CrowdNav's human radius
HEIGHT = 1.7  # m
MASS = 70.0  # kg
VELOCITY_GAIN = 700.0  # N per m/s: time constant MASS / VELOCITY_GAIN = 0.1 s
FORCE_MAX = 300.0  # N per axis

BODY = "human"
JOINTS = ("slide_x", "slide_y")
ACTUATORS = ("velocity_x", "velocity_y")
SITE = "human"
COLLISION_GEOM = "body_collision"
