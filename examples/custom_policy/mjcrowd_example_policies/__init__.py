"""Example policies for mjcrowd (see docs/custom-policy.md)."""
