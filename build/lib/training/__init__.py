"""Training of the SACGNN family: imitation warm start, then SAC."""
