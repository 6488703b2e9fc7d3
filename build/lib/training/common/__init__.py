"""What SAC training (``training.sac``) and value-based training
(``training.value``) share: the run directory and its identity, the logs, the
episodes' bookkeeping, and the run from start or resume to its last checkpoint."""
