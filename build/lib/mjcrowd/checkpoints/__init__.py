"""Shipped checkpoints, installed as the data package ``mjcrowd.checkpoints`` (see pyproject.toml)."""
