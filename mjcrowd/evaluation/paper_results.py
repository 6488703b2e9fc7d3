"""The SH-SACGNN paper's Tables I and II (500 test cases, robot invisible).

Success, collision and timeout as fractions; time is the mean navigation time
of successful episodes in seconds. The paper has no ORCA row at 10 humans.
"""

PAPER_TABLES: dict[int, dict[str, tuple[float, float, float, float]]] = {
    5: {
        "orca": (0.434, 0.566, 0.000, 10.91),
        "rgl": (0.930, 0.040, 0.030, 9.98),
        "sacgnn": (0.978, 0.018, 0.004, 10.51),
        "h-sacgnn": (0.984, 0.016, 0.000, 11.49),
        "sh-sacgnn": (0.994, 0.006, 0.000, 10.98),
    },
    10: {
        "rgl": (0.886, 0.056, 0.058, 12.55),
        "sacgnn": (0.951, 0.039, 0.010, 12.51),
        "h-sacgnn": (0.968, 0.030, 0.002, 12.82),
        "sh-sacgnn": (0.984, 0.016, 0.000, 12.15),
    },
}

DISPLAY_NAMES = {"orca": "ORCA", "sarl": "SARL", "rgl": "RGL", "sacgnn": "SACGNN", "h-sacgnn": "H-SACGNN",
                 "sh-sacgnn": "SH-SACGNN", "straight": "straight to goal"}
