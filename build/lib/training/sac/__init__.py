"""SH-SACGNN and its ablations: ORCA imitation, then SAC (``python -m training.train``)."""
