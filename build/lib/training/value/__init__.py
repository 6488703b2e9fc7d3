"""SARL and RGL the CrowdNav way: ORCA imitation, then value-based RL (``python -m training.value_train``)."""
