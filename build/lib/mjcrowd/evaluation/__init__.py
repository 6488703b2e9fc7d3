"""Scoring policies: episodes, metrics, the two-world gap and the paper's tables."""
