"""Colours shared by the MuJoCo scene, the video overlays and the plots.

Human i wears HUMAN_COLOURS[i % len]: matplotlib's tab10 without its olive,
which renders as yellow from above and reads as the robot's gold trail.
"""

HUMAN_COLOURS = (
    (0.12, 0.47, 0.71, 1), (1.00, 0.50, 0.05, 1), (0.17, 0.63, 0.17, 1),
    (0.84, 0.15, 0.16, 1), (0.58, 0.40, 0.74, 1), (0.55, 0.34, 0.29, 1),
    (0.89, 0.47, 0.76, 1), (0.20, 0.20, 0.45, 1), (0.09, 0.75, 0.81, 1),
)
