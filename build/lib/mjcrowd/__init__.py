"""mjcrowd: robot navigation in crowds, kinematic and physical worlds side by side."""

import gymnasium as gym

__version__ = "0.1.0"

gym.register(id="mjcrowd/CrowdNav-v0", entry_point="mjcrowd.env:CrowdNavEnv")
