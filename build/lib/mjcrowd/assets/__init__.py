"""MJCF assets, installed as the data package ``mjcrowd.assets`` (see pyproject.toml)."""
