"""How well the tracks describe the humans: per-step matching and a summary.

Each step humans and tracks are matched one-to-one by ``linear_sum_assignment``
on the centre distance, pairs farther than ``match_radius`` dropped. Every
human takes part (so a track on a human out of range is not false), but only
humans flagged ``in_range`` count towards recall:

- recall: matched in-range humans / in-range humans, pooled over steps;
- position and velocity RMSE over all matched pairs;
- identity switches: a human matched to a track id other than the one it
  was last matched to (CLEAR-MOT's count; a gap in between does not reset it);
- false tracks: tracks matched to no human, summed over steps.

``totals()`` gives the raw counts and sums (finite, and additive over
episodes: add the dicts of many episodes key by key and ``summarise`` the
sum to pool them); ``summary()`` is ``summarise(totals())``.
"""

from __future__ import annotations

import numpy as np

from mjcrowd.perception.tracking import Tracks, _assignment
from mjcrowd.validation import positive


def in_range(sensor_position: np.ndarray, human_positions: np.ndarray, max_range: float) -> np.ndarray:
    """(N,) bool: humans whose centre lies within ``max_range`` of the sensor
    (hidden or not: occlusion is the perception's failure to score)."""
    return np.linalg.norm(np.asarray(human_positions) - np.asarray(sensor_position), axis=1) <= max_range


class TrackingMetrics:
    def __init__(self, match_radius: float = 0.5) -> None:
        positive("match_radius", match_radius)
        self.match_radius = match_radius
        self.reset()

    def reset(self) -> None:
        self.steps = 0
        self.in_range = 0
        self.recalled = 0
        self.matches = 0
        self.position_sq = 0.0
        self.velocity_sq = 0.0
        self.id_switches = 0
        self.false_tracks = 0
        self._last_id: dict[int, int] = {}

    def update(
        self,
        human_positions: np.ndarray,
        human_velocities: np.ndarray,
        human_in_range: np.ndarray,
        tracks: Tracks,
    ) -> None:
        """One step: truth (N, 2), (N, 2), (N,) bool, and that step's tracks."""
        positions = np.asarray(human_positions, dtype=float).reshape(-1, 2)
        velocities = np.asarray(human_velocities, dtype=float).reshape(-1, 2)
        human_in_range = np.asarray(human_in_range, dtype=bool)
        self.steps += 1
        self.in_range += int(human_in_range.sum())
        humans, track_rows = np.empty(0, dtype=int), np.empty(0, dtype=int)
        if len(positions) and len(tracks):
            distance = np.linalg.norm(positions[:, None, :] - tracks.positions[None, :, :], axis=2)
            humans, track_rows = _assignment()(np.where(distance <= self.match_radius, distance, 1e6))
            close = distance[humans, track_rows] <= self.match_radius
            humans, track_rows = humans[close], track_rows[close]
        self.recalled += int(human_in_range[humans].sum())
        self.matches += len(humans)
        self.position_sq += float(np.sum((positions[humans] - tracks.positions[track_rows]) ** 2))
        self.velocity_sq += float(np.sum((velocities[humans] - tracks.velocities[track_rows]) ** 2))
        self.false_tracks += len(tracks) - len(track_rows)
        for human, row in zip(humans.tolist(), track_rows.tolist()):
            track_id = int(tracks.ids[row])
            if self._last_id.get(human, track_id) != track_id:
                self.id_switches += 1
            self._last_id[human] = track_id

    def totals(self) -> dict[str, float]:
        """Counts and sums so far; add those of several episodes to pool them."""
        return {key: getattr(self, key) for key in TOTALS}

    def summary(self) -> dict[str, float]:
        return summarise(self.totals())


# The additive quantities behind the summary.
TOTALS = ("steps", "in_range", "recalled", "matches", "position_sq", "velocity_sq", "id_switches", "false_tracks")


def summarise(totals: dict[str, float]) -> dict[str, float]:
    """Recall, RMSEs and counts from ``TrackingMetrics.totals()`` (or a key-by-key
    sum of several); NaN where nothing was counted."""
    nan = float("nan")
    steps, matches = totals["steps"], totals["matches"]
    return {
        "steps": steps,
        "recall": totals["recalled"] / totals["in_range"] if totals["in_range"] else nan,
        # Root of the mean squared 2D error (m, m/s) over matched pairs.
        "position_rmse": float(np.sqrt(totals["position_sq"] / matches)) if matches else nan,
        "velocity_rmse": float(np.sqrt(totals["velocity_sq"] / matches)) if matches else nan,
        "id_switches": totals["id_switches"],
        "false_tracks": totals["false_tracks"],
        "false_tracks_per_step": totals["false_tracks"] / steps if steps else nan,
    }
