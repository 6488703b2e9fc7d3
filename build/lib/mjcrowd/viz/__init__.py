"""Pictures of episodes: off-screen MuJoCo video, trajectory and attention figures."""
