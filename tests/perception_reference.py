"""The perception pipeline as it was before issue 26's speed-up (commit
adb404c), op for op: the reference that tests/test_perception_fast.py holds
the fast code to, bit for bit. It lives here, not in ``mjcrowd``: it exists
only to show the fast code computes the same thing.

Copied from ``mjcrowd/perception/{lidar,detection,tracking}.py``: the jump
detector (``detect``), the map filter, ``beam_points``, the range noise, the
``Tracker`` and ``MujocoLidar.scan`` with its beam culling (a subclass, so it
reads the same model and data).
"""

from __future__ import annotations

import math

import numpy as np

from mjcrowd.perception.detection import DetectionConfig, Detections
from mjcrowd.perception.lidar import LidarConfig, MujocoLidar
from mjcrowd.perception.tracking import TrackerConfig, Tracks, _assignment


def _beam_directions(heading: float, config: LidarConfig) -> np.ndarray:
    c, s = math.cos(heading), math.sin(heading)
    angles = -math.pi + np.arange(config.n_beams) * (2.0 * math.pi / config.n_beams)
    return np.stack((np.cos(angles), np.sin(angles)), axis=1) @ np.array([[c, s], [-s, c]])


def _compact(labels: np.ndarray, min_points: int) -> np.ndarray:
    """Labels 0..K-1 for clusters of at least ``min_points``, -1 elsewhere."""
    out = np.full(labels.shape, -1)
    members = labels >= 0
    if not members.any():
        return out
    counts = np.bincount(labels[members])
    keep = counts >= min_points
    new_id = np.cumsum(keep) - 1
    kept = members.copy()
    kept[members] = keep[labels[members]]
    out[kept] = new_id[labels[kept]]
    return out


def segment_jumps(points: np.ndarray, jump_distance: float, min_points: int) -> np.ndarray:
    """Cluster label per beam, (n_beams,), -1 for misses and small clusters.

    ``points`` (n_beams, 2) in beam order, NaN rows for misses. Two hits
    link when their beams are neighbours (the last beam's neighbour is the
    first) and their points lie within ``jump_distance``. Only the hits are
    looked at: a few dozen to a few hundred of the 900 beams.
    """
    n = len(points)
    labels = np.full(n, -1)
    hits = np.flatnonzero(~np.isnan(points[:, 0]))
    m = len(hits)
    if m == 0:
        return labels
    p = points[hits]
    step = np.empty((m, 2))  # hit j to hit j+1, the last to the first
    step[:-1] = p[1:] - p[:-1]
    step[-1] = p[0] - p[-1]
    neighbour = np.empty(m, dtype=bool)
    neighbour[:-1] = hits[1:] - hits[:-1] == 1
    neighbour[-1] = hits[0] + n - hits[-1] == 1
    link = neighbour & (step[:, 0] ** 2 + step[:, 1] ** 2 <= jump_distance**2)
    starts = np.empty(m, dtype=bool)
    starts[0] = not link[-1]
    starts[1:] = ~link[:-1]
    if not starts.any():  # one closed ring
        labels[hits] = 0
        return _compact(labels, min_points)
    # Number the segments from the first start, so one that wraps past the
    # last beam keeps the label it began with.
    first = int(np.argmax(starts))
    numbered = np.cumsum(starts) - 1  # hits before the first start belong to the wrapping last segment
    numbered = np.where(np.arange(m) < first, numbered[-1], numbered)
    labels[hits] = numbered
    return _compact(labels, min_points)


def cluster_centres(points: np.ndarray, labels: np.ndarray, origin: np.ndarray, radius: float) -> Detections:
    """Bias-corrected centre and half-width of every cluster 0..K-1 of ``points``."""
    member = labels >= 0
    points, labels = points[member], labels[member]
    k = int(labels.max()) + 1 if len(labels) else 0
    if k == 0:
        return Detections(np.empty((0, 2)), np.empty(0), np.empty(0, dtype=int))
    counts = np.bincount(labels, minlength=k)
    centroid = np.stack([np.bincount(labels, points[:, j], k) for j in (0, 1)], axis=1) / counts[:, None]
    bearing = centroid - origin
    bearing /= np.linalg.norm(bearing, axis=1, keepdims=True)
    across = np.stack((-bearing[:, 1], bearing[:, 0]), axis=1)
    relative = points - origin
    along = np.einsum("ij,ij->i", relative, bearing[labels])  # range along the cluster's bearing
    lateral = np.einsum("ij,ij->i", points - centroid[labels], across[labels])
    behind = along + np.sqrt(np.maximum(radius**2 - lateral**2, 0.0))
    depth = np.bincount(labels, behind, k) / counts
    centres = origin + bearing * depth[:, None]
    order = np.argsort(labels, kind="stable")
    first = np.searchsorted(labels[order], np.arange(k))
    half_widths = 0.5 * (np.maximum.reduceat(lateral[order], first) - np.minimum.reduceat(lateral[order], first))
    return Detections(centres, half_widths, counts)


def drop_map_hits(points: np.ndarray, obstacles, distance: float, origin=None, per_metre: float = 0.0) -> np.ndarray:
    """``points`` (n_beams, 2) with the hits within ``distance`` (plus
    ``per_metre`` times their range from ``origin``) of a known obstacle (an
    ``ObstacleMap``) turned into misses (NaN), beam order kept."""
    if (distance <= 0.0 and per_metre <= 0.0) or obstacles is None or not len(obstacles):
        return points
    hit = ~np.isnan(points[:, 0])
    near = np.zeros(len(points), dtype=bool)
    tolerance = distance
    if per_metre > 0.0:
        offset = points[hit] - np.asarray(origin, dtype=float)
        tolerance = distance + per_metre * np.hypot(offset[:, 0], offset[:, 1])
    near[hit] = obstacles.clearance(points[hit]) < tolerance
    if near.any():
        points = points.copy()
        points[near] = np.nan
    return points


def detect(points: np.ndarray, origin: np.ndarray, config: DetectionConfig) -> Detections:
    """Candidate humans in a scan.

    ``points`` (n_beams, 2): every beam's world-frame hit in beam order, NaN
    for misses (``lidar.beam_points``); ``origin`` (2,): the sensor position.
    """
    origin = np.asarray(origin, dtype=float)
    labels = segment_jumps(points, config.jump_distance, config.min_points)  # the default "jump" method only
    return cluster_centres(points, labels, origin, config.human_radius)


def add_range_noise(ranges: np.ndarray, config: LidarConfig, rng: np.random.Generator | None) -> np.ndarray:
    """Gaussian range noise on the finite hits, in place; ``rng=None`` is noise-free."""
    if rng is None or config.range_sigma == 0.0:
        return ranges
    hit = np.isfinite(ranges)
    ranges[hit] += rng.normal(0.0, config.range_sigma, int(hit.sum()))
    np.maximum(ranges, 0.0, out=ranges)
    return ranges


def beam_points(ranges: np.ndarray, origin: np.ndarray, heading: float, config: LidarConfig) -> np.ndarray:
    """World-frame hit point of every beam, (n_beams, 2), NaN where it missed.
    Kept in beam order: jump segmentation needs the neighbours."""
    finite = np.where(np.isfinite(ranges), ranges, np.nan)
    return np.asarray(origin, dtype=float) + finite[:, None] * _beam_directions(heading, config)


def _inverse_2x2(m: np.ndarray) -> np.ndarray:
    a, b, c, d = m[..., 0, 0], m[..., 0, 1], m[..., 1, 0], m[..., 1, 1]
    det = a * d - b * c
    return np.stack((np.stack((d, -b), -1), np.stack((-c, a), -1)), -2) / det[..., None, None]


class ReferenceTracker:
    """Call ``step`` once per scan with that scan's detections."""

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config = config or TrackerConfig()
        dt = config.scan_period
        self._F = np.array([[1, 0, dt, 0], [0, 1, 0, dt], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=float)
        self._Q = config.q_sigma**2 * np.eye(4)
        self._R = config.measurement_sigma**2 * np.eye(2)
        self._R_gate = config.association_sigma**2 * np.eye(2)
        self._max_coast = int(np.floor(config.max_coast_time / dt + 1e-9))
        self.reset()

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
        self._predict()
        rows, cols = self._associate(z)
        self._update(rows, z[cols])
        missed = np.ones(len(self._x), dtype=bool)
        missed[rows] = False
        self._hits[rows] += 1
        self._misses[rows] = 0
        self._misses[missed] += 1
        self._delete(missed)
        unassigned = np.ones(len(z), dtype=bool)
        unassigned[cols] = False
        self._birth(z[unassigned])
        return self.tracks()

    def tracks(self, include_tentative: bool = False) -> Tracks:
        keep = slice(None) if include_tentative else self._hits >= self.config.confirm_hits
        sigma = np.sqrt(np.maximum(self._P[:, 0, 0], self._P[:, 1, 1]))
        return Tracks(
            self._ids[keep].copy(), self._x[keep, :2].copy(), self._x[keep, 2:].copy(), sigma[keep],
        )

    # -- the filter ------------------------------------------------------------

    def _predict(self) -> None:
        self._x = self._x @ self._F.T
        self._P = self._F @ self._P @ self._F.T + self._Q

    def _associate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Track rows and detection columns of the gated optimal assignment."""
        if len(self._x) == 0 or len(z) == 0:
            return np.empty(0, dtype=int), np.empty(0, dtype=int)
        S_inv = _inverse_2x2(self._P[:, :2, :2] + self._R_gate)  # (K, 2, 2)
        innovation = z[None, :, :] - self._x[:, None, :2]  # (K, M, 2)
        d2 = np.einsum("kmi,kij,kmj->km", innovation, S_inv, innovation)
        # Out-of-gate pairs get a cost above any in-gate one, then are dropped:
        # the assignment must not trade a gated pair for an impossible one.
        cost = np.where(d2 <= self.config.gate, d2, 1e6)
        rows, cols = _assignment()(cost)
        inside = d2[rows, cols] <= self.config.gate
        return rows[inside], cols[inside]

    def _update(self, rows: np.ndarray, z: np.ndarray) -> None:
        if len(rows) == 0:
            return
        x, P = self._x[rows], self._P[rows]
        S_inv = _inverse_2x2(P[:, :2, :2] + self._R)
        gain = P[:, :, :2] @ S_inv  # (n, 4, 2): P Hᵀ S⁻¹ with H = [I 0]
        self._x[rows] = x + np.einsum("nij,nj->ni", gain, z - x[:, :2])
        P = P - gain @ P[:, :2, :]  # (I - K H) P
        self._P[rows] = 0.5 * (P + P.transpose(0, 2, 1))

    def _delete(self, missed: np.ndarray) -> None:
        c = self.config
        sigma2 = np.maximum(self._P[:, 0, 0], self._P[:, 1, 1])
        tentative = self._hits < c.confirm_hits
        dead = (sigma2 > c.max_position_sigma**2) | (self._misses > self._max_coast) | (tentative & missed)
        if dead.any():
            alive = ~dead
            self._x, self._P, self._ids = self._x[alive], self._P[alive], self._ids[alive]
            self._hits, self._misses = self._hits[alive], self._misses[alive]

    def _birth(self, z: np.ndarray) -> None:
        n = len(z)
        if n == 0:
            return
        x = np.zeros((n, 4))
        x[:, :2] = z
        self._x = np.concatenate((self._x, x))
        self._P = np.concatenate((self._P, np.broadcast_to(self.config.initial_variance * np.eye(4), (n, 4, 4))))
        self._ids = np.concatenate((self._ids, self._next_id + np.arange(n)))
        self._next_id += n
        self._hits = np.concatenate((self._hits, np.ones(n, dtype=int)))
        self._misses = np.concatenate((self._misses, np.zeros(n, dtype=int)))


class ReferenceMujocoLidar(MujocoLidar):
    """``MujocoLidar`` with the old ``scan`` (full-size buffers, culling in numpy)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        n = self.config.n_beams
        angles = self.config.beam_angles()
        self._local_directions = np.stack((np.cos(angles), np.sin(angles), np.zeros(n)), axis=1)
        self._vec = np.empty((n, 3))
        self._pnt = np.empty(3)
        self._dist = np.empty(n)
        self.geom_ids = np.empty(n, dtype=np.int32)
        self._ranges = np.empty(n)
        self.origin = np.zeros(2)
        self.heading = 0.0
        import mujoco

        from mjcrowd.worlds.scene import FLOOR_GROUP

        self._multi_ray = mujoco.mj_multiRay
        groups = [g for g in range(6) if g != FLOOR_GROUP] if kwargs.get("geom_groups") is None else \
            [g for g in kwargs["geom_groups"] if g != FLOOR_GROUP]
        self._groups = np.zeros(6, dtype=np.uint8)
        self._groups[groups] = 1
        model = self.model
        candidate = (model.geom_bodyid != self.body_id) & np.isin(model.geom_group, groups)
        self._candidates = np.flatnonzero(candidate)
        types = model.geom_type[self._candidates]
        self._round = np.isin(types, (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER))
        self.cull = bool(kwargs.get("cull", True)) and bool((model.geom_rbound[self._candidates] > 0).all())

    def scan(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """Ranges (n_beams,) at the current ``data`` (positions as of the
        latest ``mj_forward``/``mj_step``); ``inf`` where nothing is hit."""
        rotation = self.data.xmat[self.body_id].reshape(3, 3)
        np.matmul(rotation, self._mount, out=self._pnt)
        self._pnt += self.data.xpos[self.body_id]
        np.matmul(self._local_directions, rotation.T, out=self._vec)
        ranges = self._ranges
        beams = self._beams_to_cast(rotation) if self.cull else None
        if beams is None:
            self._multi_ray(
                self.model, self.data, self._pnt, self._vec.reshape(-1), self._groups, True,
                self.body_id, self.geom_ids, self._dist, None, self.config.n_beams, self.config.max_range,
            )
            ranges[:] = self._dist
        else:
            ranges[:] = np.inf
            self.geom_ids[:] = -1
            if len(beams):
                dist, ids = np.empty(len(beams)), np.empty(len(beams), dtype=np.int32)
                self._multi_ray(
                    self.model, self.data, self._pnt, self._vec[beams].reshape(-1), self._groups, True,
                    self.body_id, ids, dist, None, len(beams), self.config.max_range,
                )
                ranges[beams] = dist
                self.geom_ids[beams] = ids
        ranges[self.geom_ids < 0] = np.inf  # mj_multiRay writes -1 for a miss
        ranges[ranges > self.config.max_range] = np.inf
        self.origin[:] = self._pnt[:2]
        self.heading = math.atan2(rotation[1, 0], rotation[0, 0])
        return add_range_noise(ranges, self.config, rng)

    def _beams_to_cast(self, rotation: np.ndarray) -> np.ndarray | None:
        """Indices of the beams that may hit a candidate geom; None: all of them."""
        relative = self.data.geom_xpos[self._candidates] - self._pnt  # (C, 3)
        height = relative @ rotation[:, 2]  # above the scan plane
        # Read at every scan: a scene's obstacle pool is resized at reset.
        model = self.model
        rbound = model.geom_rbound[self._candidates] * (1.0 + 1e-9) + 1e-9
        radius = model.geom_size[self._candidates, 0] * (1.0 + 1e-9) + 1e-9
        cut = np.abs(height) < rbound
        if not cut.any():
            return np.empty(0, dtype=int)
        reach = np.sqrt(np.maximum(rbound**2 - height**2, 0.0))  # radius of the cut disc
        if self._round.any():
            # A round geom lies within its radius of its axis, so its cut lies
            # within radius / cos(tilt) of where the axis meets the plane.
            axes = self.data.geom_xmat[self._candidates].reshape(-1, 3, 3)[:, :, 2]
            cos_tilt = axes @ rotation[:, 2]
            upright = self._round & (np.abs(cos_tilt) > 0.5)
            relative = relative.copy()
            relative[upright] -= axes[upright] * (height[upright] / cos_tilt[upright])[:, None]
            reach[upright] = np.minimum(reach[upright], radius[upright] / np.abs(cos_tilt[upright]))
        relative, reach = relative[cut], reach[cut]
        x, y = (relative @ rotation[:, :2]).T
        distance = np.hypot(x, y)
        if (distance <= reach).any():  # the sensor is inside one: every beam may hit
            return None
        half = np.arcsin(reach / distance)
        n, step = self.config.n_beams, 2.0 * math.pi / self.config.n_beams
        centre = (np.arctan2(y, x) + math.pi) / step  # beam k points at -π + k·step
        low = np.floor(centre - half / step).astype(int) - 1
        high = np.ceil(centre + half / step).astype(int) + 1
        if (high - low + 1 >= n).any():
            return None
        # The union of the intervals [lo, hi] (mod n) by a difference array: +1
        # where one starts, -1 past its end; a wrapping one also covers beam 0 on.
        lo, hi = low % n, high % n
        marks = np.bincount(lo, minlength=n + 1) - np.bincount(hi + 1, minlength=n + 1)
        marks[0] += np.count_nonzero(lo > hi)
        selected = np.cumsum(marks[:n]) > 0
        return np.flatnonzero(selected)


# -- scans from real rollouts --------------------------------------------------


def python_kernels():
    """``mjcrowd.perception.kernels`` as plain Python (what runs without numba):
    a fresh copy of the module, loaded with ``mjcrowd.jit.njit`` the identity."""
    import importlib.util
    from unittest import mock

    import mjcrowd.jit

    spec = importlib.util.find_spec("mjcrowd.perception.kernels")
    module = importlib.util.module_from_spec(spec)
    with mock.patch.object(mjcrowd.jit, "njit", lambda function: function):
        spec.loader.exec_module(module)
    return module


def record_scans(n_humans: int, scenario: str | None, steps: int, seed: int = 1000) -> dict:
    """Scans of ORCA-robot episodes on the ``real`` rung, taken by a frame hook
    of its own at every scan time (after the env's): ``states`` the
    (rotation, sensor point) of each, ``ranges`` (S, n_beams) of the
    reference scan with a per-scan generator, ``fast`` the fast scan's with the
    same, ``origins`` (S, 2) and ``headings`` (S,) the sensor's planar pose;
    ``obstacles`` the episode's ``ObstacleMap`` per scan (None: none);
    ``kernels`` per kernel set ("compiled", "python": ``python_kernels``) the
    (ranges, hits, geom ids, origin, heading) of a ``MujocoLidar`` scanning with them."""
    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.policies import make_policy
    from mjcrowd.rungs import RUNGS

    kwargs = RUNGS["real"].env_kwargs()
    if scenario is not None:
        kwargs["scenario"] = scenario
    env = CrowdNavEnv(n_humans=n_humans, **kwargs)
    scene, lidar = env.world.scene, env._sensing._lidar
    reference = ReferenceMujocoLidar(scene.model, scene.data, lidar.config, scene.robot_body_id, robot=scene.robot)
    fast = MujocoLidar(scene.model, scene.data, lidar.config, scene.robot_body_id, robot=scene.robot)
    out = {"ranges": [], "fast": [], "origins": [], "headings": [], "fast_poses": [], "obstacles": [],
           "config": lidar.config, "geom_ids": [], "kernels": {"compiled": [], "python": []}}
    from mjcrowd.perception import kernels

    with_kernels = {}
    for name, module in (("compiled", kernels), ("python", python_kernels())):
        with_kernels[name] = MujocoLidar(scene.model, scene.data, lidar.config, scene.robot_body_id,
                                         robot=scene.robot)
        with_kernels[name].use_kernels(module)
    obstacles = [None]

    def on_frame(_time: float) -> None:
        k = len(out["ranges"])
        out["ranges"].append(reference.scan(np.random.default_rng(k)).copy())
        out["origins"].append(reference.origin.copy())
        out["headings"].append(reference.heading)
        out["fast"].append(fast.scan(np.random.default_rng(k)).copy())
        out["fast_poses"].append((fast.origin.copy(), fast.heading))
        out["geom_ids"].append(fast.geom_ids.copy())
        for name, other in with_kernels.items():
            ranges = other.scan(np.random.default_rng(k)).copy()
            out["kernels"][name].append((ranges, other.hits(), other.geom_ids.copy(), other.origin.copy(),
                                         other.heading))
        out["obstacles"].append(obstacles[0])

    env.world.add_frame_hook(on_frame, lidar.config.scan_period)
    policy = make_policy("orca")
    done = True
    for _ in range(steps):
        if done:
            obs, _ = env.reset(seed=seed)
            obstacles[0] = env.scenario.obstacle_map if len(env.scenario.obstacle_map) else None
            out["obstacles"][-1] = obstacles[0]  # the reset's own scan came before the map was read
            policy.reset(np.random.default_rng(seed))
            seed += 1
        obs, _, terminated, truncated, _ = env.step(policy.act(obs))
        done = terminated or truncated
    env.close()
    return out
