"""The gymnasium env: observation, reward and episode events around a world."""

from mjcrowd.env.crowdnav import CrowdNavEnv

__all__ = ["CrowdNavEnv"]
