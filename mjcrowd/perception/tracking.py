"""Multi-target tracking of detected humans: constant-velocity Kalman filters.

The leg_tracker setting (angusleigh/leg_tracker, ``joint_leg_tracker.py``):

- state [x, y, vx, vy], dt = the scan period, F the constant-velocity model;
- process noise Q = σ_q²·I on all four states, with σ_q hand-tuned per scan
  rate: 0.0667 at 7.5 Hz, 0.05 at 10 Hz, 0.0333 at 15 Hz, i.e. σ_q = 0.5·dt,
  which this module extends to any rate (0.025 at 20 Hz);
- measurement σ 0.1 m for the update but an inflated σ (0.1 + 0.4 m) for
  association, so a detection a few decimetres off still joins its track;
- P₀ = 0.5·I at birth, with zero velocity;
- global nearest neighbour: ``linear_sum_assignment`` on the squared
  Mahalanobis distance, pairs beyond a chi-square gate dropped;
- deletion when a position σ exceeds 0.9 m.

Added here: with leg_tracker's small Q a coasting track takes tens of seconds
to reach 0.9 m, so a track is also deleted after ``max_coast_time`` without a
detection. Births: every unassigned detection starts a tentative track; it is
confirmed after ``confirm_hits`` associated scans and deleted at its first
miss until then, so one-scan clutter never becomes a track.

The filter is vectorised over tracks ((K, 4) states, (K, 4, 4) covariances):
at 5-10 humans and 5 scans per control step the cost is numpy's per-call
overhead, which a per-track loop would multiply by K.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from mjcrowd.validation import at_least, positive, require

# Chi-square quantiles, 2 degrees of freedom: -2·ln(1 - p).
CHI2_2DOF_99 = 9.2103


@functools.cache
def _assignment():
    """``scipy.optimize.linear_sum_assignment``, imported on first use: scipy
    costs ~0.3 s to import, and ``mjcrowd.config`` imports this package
    (cached: the import statement itself costs a microsecond a scan)."""
    from scipy.optimize import linear_sum_assignment

    return linear_sum_assignment


@dataclasses.dataclass(frozen=True)
class TrackerConfig:
    scan_period: float = 0.05  # s, dt of the filter (LidarConfig.scan_period)
    process_sigma: float | None = None  # None: leg_tracker's 0.5·dt
    measurement_sigma: float = 0.1  # m, for the update
    association_sigma: float = 0.5  # m, for the gate and the assignment cost
    initial_variance: float = 0.5  # P₀ = initial_variance·I
    gate: float = CHI2_2DOF_99  # on the squared Mahalanobis distance
    max_position_sigma: float = 0.9  # m
    max_coast_time: float = 2.0  # s without a detection before deletion
    confirm_hits: int = 3

    def __post_init__(self) -> None:
        positive("scan_period", self.scan_period)
        if self.process_sigma is not None:
            positive("process_sigma", self.process_sigma)
        positive("measurement_sigma", self.measurement_sigma)
        positive("association_sigma", self.association_sigma)
        positive("initial_variance", self.initial_variance)
        positive("gate", self.gate)
        positive("max_position_sigma", self.max_position_sigma)
        require(
            self.initial_variance < self.max_position_sigma**2,
            f"initial_variance {self.initial_variance!r} must be below max_position_sigma² "
            f"({self.max_position_sigma**2:g}), or a new track is deleted at birth",
        )
        positive("max_coast_time", self.max_coast_time)
        at_least("confirm_hits", self.confirm_hits, 1)

    @property
    def q_sigma(self) -> float:
        return 0.5 * self.scan_period if self.process_sigma is None else self.process_sigma


@dataclasses.dataclass(frozen=True)
class Tracks:
    """K tracks (world frame); row i of every array is track ``ids[i]``."""

    ids: np.ndarray  # (K,) int, persistent for a track's life, never reused
    positions: np.ndarray  # (K, 2)
    velocities: np.ndarray  # (K, 2)
    position_sigmas: np.ndarray  # (K,) the larger of the x and y standard deviations

    def __len__(self) -> int:
        return len(self.ids)

    def as_array(self) -> np.ndarray:
        """(K, 6) rows of (id, x, y, vx, vy, position σ)."""
        return np.column_stack((self.ids, self.positions, self.velocities, self.position_sigmas))


# The adjugate of [[a, b], [c, d]] is [[d, -b], [-c, a]]: flattened, entries
# 3, 1, 2, 0 with these signs.
_ADJUGATE_ORDER = np.array([3, 1, 2, 0])
_ADJUGATE_SIGNS = np.array([1.0, -1.0, -1.0, 1.0])


def _inverse_2x2(m: np.ndarray) -> np.ndarray:
    """Inverses of a stack of 2x2 matrices (K, 2, 2), by the adjugate, on the
    flattened (K, 4) rows: a few whole-array calls (np.stack of the four
    entries, as before, cost ~40 µs)."""
    flat = m.reshape(-1, 4)
    a, b, c, d = flat[:, 0], flat[:, 1], flat[:, 2], flat[:, 3]
    det = a * d
    det -= b * c
    inverse = flat.take(_ADJUGATE_ORDER, axis=1)
    inverse *= _ADJUGATE_SIGNS
    inverse /= det[:, None]
    return inverse.reshape(m.shape)


class Tracker:
    """Call ``step`` once per scan with that scan's detections."""

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config = config or TrackerConfig()
        dt = config.scan_period
        self._F = np.array([[1, 0, dt, 0], [0, 1, 0, dt], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=float)
        self._Q = config.q_sigma**2 * np.eye(4)
        self._R = config.measurement_sigma**2 * np.eye(2)
        self._R_gate = config.association_sigma**2 * np.eye(2)
        # Both innovation covariances from one addition: [0] to gate, [1] to update.
        self._R_both = np.stack((self._R_gate, self._R))[:, None]  # (2, 1, 2, 2)
        self._max_coast = int(np.floor(config.max_coast_time / dt + 1e-9))
        self._P0 = config.initial_variance * np.eye(4)
        self._no_pairs = np.empty(0, dtype=int)
        self._kernels = None  # mjcrowd.perception.kernels once use_kernels() is called
        self.reset()

    def use_kernels(self, kernels) -> None:
        """Step with the compiled bookkeeping (``kernels``:
        ``mjcrowd.perception.kernels``, passed in, which imports this module)
        around the same numpy products: the same tracks, bit for bit."""
        self._kernels = kernels
        self._no_rows = np.empty((0, 4)), np.empty((0, 4, 4)), np.empty((0, 2, 2)), np.empty((0, 2))

    def reset(self) -> None:
        """No tracks; ids start again from 0."""
        self._x = np.empty((0, 4))
        self._P = np.empty((0, 4, 4))
        self._ids = np.empty(0, dtype=int)
        self._hits = np.empty(0, dtype=int)
        self._misses = np.empty(0, dtype=int)  # consecutive scans without a detection
        self._next_id = 0

    def step(self, detections: np.ndarray) -> Tracks:
        """Predict, associate ``detections`` (M, 2), update, delete, give birth;
        returns the confirmed tracks."""
        z = np.asarray(detections, dtype=float).reshape(-1, 2)
        if self._kernels is not None:
            return self._compiled_step(z)
        k = len(self._x)
        if k:
            self._predict()
            rows, cols, S_inv = self._associate(z)
            if len(rows):
                self._update(rows, z.take(cols, axis=0), S_inv)
                self._hits[rows] += 1
            missed = np.empty(k, dtype=bool)
            missed.fill(True)
            missed[rows] = False
            self._misses = (self._misses + 1) * missed  # consecutive: 0 after a detection
            self._delete(missed)
            if len(cols) < len(z):
                unassigned = np.ones(len(z), dtype=bool)
                unassigned[cols] = False
                self._birth(z.compress(unassigned, axis=0))
        else:
            self._birth(z)
        return self.tracks()

    def _compiled_step(self, z: np.ndarray) -> Tracks:
        """``step`` with the kernels: numpy (BLAS) keeps the filter's matrix
        products and einsums, scipy the assignment; the rest is 4 calls."""
        kernels, c = self._kernels, self.config
        x, P, rows = self._x, self._P, self._no_pairs
        cols, (xs, Ps, S_inv, residual) = rows, self._no_rows
        if len(x):
            x = x @ self._F.T
            P = self._F @ P @ self._F.T
            if len(z):
                gate_inv, update_inv, innovation = kernels.gate_inputs(P, self._Q, self._R_gate, self._R, x, z)
                d2 = np.einsum("kmi,kij,kmj->km", innovation, gate_inv, innovation)
                rows, cols = _assignment()(kernels.costs(d2, c.gate))
                rows, cols, xs, Ps, S_inv, residual = kernels.select(rows, cols, d2, c.gate, x, P, update_inv, z)
            else:
                P += self._Q
        correction = Ps
        if len(rows):
            gain = Ps[:, :, :2] @ S_inv  # as _update computes them
            xs = xs + np.einsum("nij,nj->ni", gain, residual)
            correction = gain @ Ps[:, :2, :]
        (self._x, self._P, self._ids, self._hits, self._misses, self._next_id, ids, positions, velocities,
         sigmas) = kernels.finish(x, P, rows, cols, xs, Ps, correction, self._ids, self._hits, self._misses, z,
                                  self._next_id, self._P0, c.max_position_sigma**2, self._max_coast, c.confirm_hits)
        return Tracks(ids, positions, velocities, sigmas)

    def tracks(self, include_tentative: bool = False) -> Tracks:
        P = self._P
        sigma = np.sqrt(np.maximum(P[:, 0, 0], P[:, 1, 1]))
        confirmed = self._hits >= self.config.confirm_hits
        if include_tentative or np.count_nonzero(confirmed) == len(confirmed):
            return Tracks(self._ids.copy(), self._x[:, :2].copy(), self._x[:, 2:].copy(), sigma)
        x = self._x.compress(confirmed, axis=0)
        return Tracks(self._ids.compress(confirmed), x[:, :2].copy(), x[:, 2:].copy(), sigma.compress(confirmed))

    # -- the filter ------------------------------------------------------------
    # numpy's C entry points (take, compress, count_nonzero) where they do: at
    # 5 scans per control step, the number of calls is the cost.

    def _predict(self) -> None:
        self._x = self._x @ self._F.T
        self._P = self._F @ self._P @ self._F.T + self._Q

    def _associate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Track rows and detection columns of the gated optimal assignment,
        and every track's S⁻¹ for the update (None without detections)."""
        if len(z) == 0:
            return self._no_pairs, self._no_pairs, None
        k = len(self._x)
        # (P + R_gate)⁻¹ and (P + R)⁻¹ of every track, in one go.
        both = _inverse_2x2((self._P[:, :2, :2] + self._R_both).reshape(2 * k, 2, 2))
        S_inv, update_S_inv = both[:k], both[k:]  # (K, 2, 2) each
        innovation = z[None, :, :] - self._x[:, None, :2]  # (K, M, 2)
        d2 = np.einsum("kmi,kij,kmj->km", innovation, S_inv, innovation)
        # Out-of-gate pairs get a cost above any in-gate one, then are dropped:
        # the assignment must not trade a gated pair for an impossible one.
        gated = d2 <= self.config.gate
        rows, cols = _assignment()(np.where(gated, d2, 1e6))
        inside = gated[rows, cols]
        if np.count_nonzero(inside) == len(inside):
            return rows, cols, update_S_inv
        return rows.compress(inside), cols.compress(inside), update_S_inv

    def _update(self, rows: np.ndarray, z: np.ndarray, S_inv: np.ndarray) -> None:
        """The Kalman update of tracks ``rows`` with detections ``z``; ``S_inv``
        (K, 2, 2) is (P + R)⁻¹ of every track."""
        every = len(rows) == len(self._x)  # rows are sorted and distinct: then 0..K-1
        if every:
            x, P = self._x, self._P
        else:
            x, P, S_inv = self._x.take(rows, axis=0), self._P.take(rows, axis=0), S_inv.take(rows, axis=0)
        gain = P[:, :, :2] @ S_inv  # (n, 4, 2): P Hᵀ S⁻¹ with H = [I 0]
        x = x + np.einsum("nij,nj->ni", gain, z - x[:, :2])
        P = P - gain @ P[:, :2, :]  # (I - K H) P
        P = P + P.transpose(0, 2, 1)
        P *= 0.5
        if every:
            self._x, self._P = x, P
        else:
            self._x[rows], self._P[rows] = x, P

    def _delete(self, missed: np.ndarray) -> None:
        c = self.config
        P = self._P
        dead = np.maximum(P[:, 0, 0], P[:, 1, 1]) > c.max_position_sigma**2
        dead |= self._misses > self._max_coast
        missed &= self._hits < c.confirm_hits  # a tentative track dies at its first miss
        dead |= missed
        if np.count_nonzero(dead):
            alive = ~dead
            self._x, self._P = self._x.compress(alive, axis=0), P.compress(alive, axis=0)
            self._ids, self._hits, self._misses = (a.compress(alive) for a in (self._ids, self._hits, self._misses))

    def _birth(self, z: np.ndarray) -> None:
        n = len(z)
        if n == 0:
            return
        x = np.zeros((n, 4))
        x[:, :2] = z
        self._x = np.concatenate((self._x, x))
        self._P = np.concatenate((self._P, np.broadcast_to(self._P0, (n, 4, 4))))
        self._ids = np.concatenate((self._ids, np.arange(self._next_id, self._next_id + n)))
        self._next_id += n
        self._hits = np.concatenate((self._hits, np.ones(n, dtype=int)))
        self._misses = np.concatenate((self._misses, np.zeros(n, dtype=int)))
