"""Kobuki-like differential-drive base (the TurtleBot 2's): constants
(``constants``), the drive that turns a next position point into two wheel
speeds (``drive``), and its ``RobotSpec`` (``spec``: what the worlds read)."""
