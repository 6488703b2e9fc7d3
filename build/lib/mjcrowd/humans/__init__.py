"""Humans: their body constants and the ORCA crowd that moves them."""
