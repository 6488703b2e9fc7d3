"""A simulated 2D LiDAR: one horizontal slice of a VLP-16-like scanner.

The VLP-16 has no beam at 0° elevation (its nearest are ±1°), so the slice is
an idealisation: a plane at ``mount_height`` above the robot's root body, swept over
360° in ``n_beams`` equal steps. Beam k points at ``heading - π + k·Δ``
(Δ = 2π / n_beams): beam 0 looks backwards, so the seam of the sweep, where
segmentation must wrap around, lies behind the robot.

Two ray casters return the same thing, ranges (n_beams,) with ``inf`` where a
beam hits nothing within ``max_range``:

- ``scan_discs``: exact ray–disc intersection in numpy, for kinematic worlds
  whose humans are discs;
- ``MujocoLidar``: ``mujoco.mj_multiRay`` on a compiled scene.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from mjcrowd.validation import non_negative, positive, require


@dataclasses.dataclass(frozen=True)
class LidarConfig:
    """The scanner. Defaults: VLP-16 at 20 Hz. Its azimuth step follows the
    rate: 0.1° at 5 Hz, 0.2° at 10 Hz, 0.4° at 20 Hz (Velodyne's manual).

    20 Hz (0.4°, 900 beams) because 0.05 s divides the 0.25 s control step
    into 5 whole scans; 10 Hz would give 2.5 scans a step and 5 Hz 1.25. A
    person 10 m away (0.6 m wide) still gets ~8 beams.
    """

    scan_rate: float = 20.0  # Hz, rotations per second
    azimuth_step_deg: float = 0.4
    max_range: float = 100.0  # m, the VLP-16's rated range
    # "Accuracy ±3 cm (typical)" read as one standard deviation: the
    # pessimistic reading (±3 cm as a 2σ bound would give 0.015 m).
    range_sigma: float = 0.03  # m
    # m above the robot's root body; None (default): the robot's own sensor
    # mount (RobotSpec.sensor_mount_height; the SCOUT MINI's 0.45 m).
    mount_height: float | None = None

    def __post_init__(self) -> None:
        positive("scan_rate", self.scan_rate)
        positive("azimuth_step_deg", self.azimuth_step_deg)
        positive("max_range", self.max_range)
        non_negative("range_sigma", self.range_sigma)
        if self.mount_height is not None:
            non_negative("mount_height", self.mount_height)
        beams = 360.0 / self.azimuth_step_deg
        require(
            abs(beams - round(beams)) < 1e-6,
            f"azimuth_step_deg must divide 360, got {self.azimuth_step_deg!r}",
        )

    @property
    def n_beams(self) -> int:
        return int(round(360.0 / self.azimuth_step_deg))

    @property
    def scan_period(self) -> float:
        return 1.0 / self.scan_rate

    def scans_per(self, control_dt: float) -> int:
        """Whole scans in one control step; a ValueError if they are not whole."""
        scans = control_dt * self.scan_rate
        require(
            abs(scans - round(scans)) < 1e-9 and round(scans) >= 1,
            f"scan_rate {self.scan_rate:g} Hz gives {scans:g} scans per {control_dt:g} s step, not a whole number",
        )
        return int(round(scans))

    def beam_angles(self) -> np.ndarray:
        """Beam directions relative to the heading, (n_beams,) rad, from -π."""
        return -math.pi + np.arange(self.n_beams) * (2.0 * math.pi / self.n_beams)


@functools.lru_cache(maxsize=8)
def unit_directions(n_beams: int) -> np.ndarray:
    """(n_beams, 2) beam directions at heading 0 (read-only, shared)."""
    angles = -math.pi + np.arange(n_beams) * (2.0 * math.pi / n_beams)
    directions = np.stack((np.cos(angles), np.sin(angles)), axis=1)
    directions.flags.writeable = False
    return directions


def beam_directions(heading: float, config: LidarConfig) -> np.ndarray:
    """(n_beams, 2) world-frame unit direction of every beam."""
    c, s = math.cos(heading), math.sin(heading)
    return unit_directions(config.n_beams) @ np.array([[c, s], [-s, c]])


def add_range_noise(ranges: np.ndarray, config: LidarConfig, rng: np.random.Generator | None) -> np.ndarray:
    """Gaussian range noise on the finite hits, in place; ``rng=None`` is noise-free."""
    if rng is None or config.range_sigma == 0.0:
        return ranges
    hit = np.isfinite(ranges)
    ranges[hit] += rng.normal(0.0, config.range_sigma, int(hit.sum()))
    np.maximum(ranges, 0.0, out=ranges)
    return ranges


def scan_discs(
    origin: np.ndarray,
    heading: float,
    centres: np.ndarray,
    radii: np.ndarray,
    config: LidarConfig,
    rng: np.random.Generator | None,
    obstacles=None,
) -> np.ndarray:
    """Ranges (n_beams,) from ``origin`` (2,) to discs ``centres`` (N, 2) of
    ``radii`` (N,); ``inf`` where a beam hits nothing within ``max_range``.

    Each beam keeps its nearest hit, so a disc hidden behind another gets no
    beam: occlusion is exact. A sensor inside a disc sees its far wall (as
    ``mj_ray`` does). Noise is drawn from ``rng`` after the nearest hit is
    chosen; ``rng=None`` gives the noise-free scan. ``obstacles`` (an
    ``mjcrowd.obstacles.ObstacleMap``) adds the static obstacles, cast
    exactly too (``ObstacleMap.ray_ranges``) and occluding as the discs do.
    """
    directions = beam_directions(heading, config)  # (B, 2)
    relative = np.asarray(centres, dtype=float).reshape(-1, 2) - np.asarray(origin, dtype=float)
    radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(relative),))
    # Ray p = t·d meets |p - c| = r where t² - 2bt + (|c|² - r²) = 0, b = d·c.
    b = directions @ relative.T  # (B, N)
    c = np.einsum("ij,ij->i", relative, relative) - radii**2  # (N,)
    discriminant = b * b - c
    with np.errstate(invalid="ignore"):
        root = np.sqrt(discriminant)
    near, far = b - root, b + root
    t = np.where(near >= 0.0, near, far)  # far root when the origin is inside
    t = np.where((discriminant >= 0.0) & (t >= 0.0), t, np.inf)
    ranges = t.min(axis=1) if len(relative) else np.full(config.n_beams, np.inf)
    if obstacles is not None and len(obstacles):
        np.minimum(ranges, obstacles.ray_ranges(origin, directions), out=ranges)
    ranges[ranges > config.max_range] = np.inf
    return add_range_noise(ranges, config, rng)


def beam_points(ranges: np.ndarray, origin: np.ndarray, heading: float, config: LidarConfig) -> np.ndarray:
    """World-frame hit point of every beam, (n_beams, 2), NaN where it missed.
    Kept in beam order: jump segmentation needs the neighbours."""
    finite = np.where(np.isfinite(ranges), ranges, np.nan)
    return np.asarray(origin, dtype=float) + finite[:, None] * beam_directions(heading, config)


def scan_points(ranges: np.ndarray, origin: np.ndarray, heading: float, config: LidarConfig) -> np.ndarray:
    """World-frame points (M, 2) of the finite hits, in beam order."""
    points = beam_points(ranges, origin, heading, config)
    return points[np.isfinite(ranges)]


class MujocoLidar:
    """The slice cast with ``mj_multiRay`` from a body of a compiled model.

    The sensor sits ``mount_height`` above ``body_id``'s origin (the
    config's, else the ``robot``'s sensor mount, by default the default
    robot's; along its z
    axis) and its rays follow the body's full orientation, so a pitching
    chassis tilts the slice as on the robot. ``ranges`` are along the tilted
    rays; the 2D helpers (``scan_points``) treat them as planar, an error
    below 0.1 % for tilts under 2.5°. ``origin`` and ``heading`` give the
    sensor's planar pose at the latest scan.

    Exclusions: ``body_id``'s own geoms (``bodyexclude``), and every geom
    outside ``geom_groups``. By default (None) those are the solid geoms
    (``mjcrowd.worlds.scene.LIDAR_GROUPS``): static obstacles (walls,
    pillars) and the bodies' collision geoms. The floor (``FLOOR_GROUP``) is
    never scanned, and neither are the visuals: a human's lie inside its
    collision cylinder, so they never held a first hit, and skipping them
    saves ``mj_multiRay`` their intersection tests (1.1-1.2x faster,
    ``benchmarks/lidar_groups.py``) for the same ranges and geom ids
    (tests/test_perceived_env.py casts both). ``bodyexclude`` does not cover
    child bodies (the wheels), but at 0.45 m no robot geom is in the slice.

    ``cull`` (default): only beams that can meet a geom are cast. Every
    candidate geom's bounding sphere (``geom_rbound``) cuts the scan plane in
    a disc, which spans an interval of azimuths from the sensor; the beams
    outside every interval (widened by one beam each side) cannot hit and
    are left as misses. A beam's result does not depend on the other beams,
    so the scan is the same as casting all of them (a test checks it), for a
    fraction of the cost when the humans cover a fraction of the sweep. An
    upright capsule or cylinder (a human) gets the tighter disc of its radius
    around its axis: its bounding sphere also covers its height.

    Arrays are allocated once; ``scan`` returns a view that the next scan
    overwrites (copy it to keep it).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        config: LidarConfig,
        body_id: int,
        geom_groups: tuple[int, ...] | None = None,
        cull: bool = True,
        robot=None,
    ) -> None:
        import mujoco  # here, not at module level: the kinematic worlds' perception does without it

        require(0 <= body_id < model.nbody, f"body_id must name a body of the model, got {body_id!r}")
        self._multi_ray = mujoco.mj_multiRay
        self.model, self.data, self.config, self.body_id = model, data, config, int(body_id)
        n = config.n_beams
        angles = config.beam_angles()
        self._local_directions = np.stack((np.cos(angles), np.sin(angles), np.zeros(n)), axis=1)
        self.mount_height = config.mount_height
        if self.mount_height is None:
            from mjcrowd.robots import robot_spec

            self.mount_height = (robot or robot_spec()).sensor_mount_height
        self._mount = np.array([0.0, 0.0, self.mount_height])
        self._vec = np.empty((n, 3))
        self._pnt = np.empty(3)
        self._dist = np.empty(n)  # mj_multiRay's outputs for the beams cast
        self._ids = np.empty(n, dtype=np.int32)
        self._every_beam = np.arange(n)
        self.geom_ids = np.empty(n, dtype=np.int32)  # hit geom per beam, -1 for none
        from mjcrowd.worlds.scene import FLOOR_GROUP, LIDAR_GROUPS

        if geom_groups is None:
            geom_groups = LIDAR_GROUPS
        require(all(0 <= g < 6 for g in geom_groups), f"geom_groups must lie in 0..5, got {geom_groups!r}")
        geom_groups = tuple(g for g in geom_groups if g != FLOOR_GROUP)
        self._groups = np.zeros(6, dtype=np.uint8)
        self._groups[list(geom_groups)] = 1
        self._ranges = np.empty(n)
        self.origin = np.zeros(2)
        self.heading = 0.0
        # Geoms a beam could hit: in the groups (not the floor), not the excluded body's.
        bodies = model.geom_bodyid
        candidate = (bodies != self.body_id) & np.isin(model.geom_group, geom_groups)
        self._candidates = np.flatnonzero(candidate)
        types = model.geom_type[self._candidates]
        self._round = np.isin(types, (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER))
        self._any_round = bool(self._round.any())
        self._unbounded = np.full(len(self._candidates), np.inf)
        # A zero rbound means unbounded (planes, height fields): no culling then.
        self.cull = bool(cull) and bool((model.geom_rbound[self._candidates] > 0).all())
        self._kernels = None  # mjcrowd.perception.kernels once use_kernels() is called
        self._hit_beams = np.empty(n, dtype=np.int64)  # the compiled scan's hits, in beam order
        self._hit_ranges = np.empty(n)
        self._hit_count = 0
        self._cast_beams = np.empty(n, dtype=np.int64)
        self._cast_vec = np.empty((n, 3))

    def use_kernels(self, kernels) -> None:
        """Scan with the compiled cull and bookkeeping (``kernels``:
        ``mjcrowd.perception.kernels``): the same ranges, hits and geom ids."""
        self._kernels = kernels

    def hits(self) -> tuple[np.ndarray, np.ndarray]:
        """The latest scan's hits: their beams and ranges, in beam order (copies)."""
        if self._kernels is not None:
            count = self._hit_count
            return self._hit_beams[:count].copy(), self._hit_ranges[:count].copy()
        beams = np.isfinite(self._ranges).nonzero()[0]
        return beams, self._ranges.take(beams)

    def scan(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """Ranges (n_beams,) at the current ``data`` (positions as of the
        latest ``mj_forward``/``mj_step``); ``inf`` where nothing is hit."""
        rotation = self.data.xmat[self.body_id].reshape(3, 3)
        np.matmul(rotation, self._mount, out=self._pnt)
        self._pnt += self.data.xpos[self.body_id]
        np.matmul(self._local_directions, rotation.T, out=self._vec)
        if self._kernels is not None:
            return self._compiled_scan(rotation, rng)
        ranges = self._ranges
        ranges.fill(np.inf)
        beams = self._beams_to_cast(rotation) if self.cull else None
        if beams is None:
            beams, vec = self._every_beam, self._vec
        else:
            vec = self._vec.take(beams, axis=0)
            self.geom_ids.fill(-1)
        cast = len(beams)
        if cast:
            dist, ids = self._dist[:cast], self._ids[:cast]
            self._multi_ray(self.model, self.data, self._pnt, vec.reshape(-1), self._groups, True, self.body_id,
                            ids, dist, None, cast, self.config.max_range)
            self.geom_ids[beams] = ids
            # mj_multiRay writes -1 for a miss; the noise goes on the hits in beam order.
            hit = ids >= 0
            hit &= dist <= self.config.max_range
            found = dist.compress(hit)
            if rng is not None and self.config.range_sigma != 0.0:
                found += rng.normal(0.0, self.config.range_sigma, len(found))
                np.maximum(found, 0.0, out=found)
            ranges[beams.compress(hit)] = found
        self.origin[:] = self._pnt[:2]
        self.heading = math.atan2(rotation[1, 0], rotation[0, 0])
        return ranges

    def _compiled_scan(self, rotation: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        """``scan`` with the kernels: the cull and the hits' bookkeeping each one call."""
        kernels, data, model, n = self._kernels, self.data, self.model, self.config.n_beams
        cast = -1
        if self.cull:
            cast = kernels.cull_beams(data.geom_xpos, data.geom_xmat, model.geom_rbound, model.geom_size,
                                      self._candidates, self._round, self._pnt, rotation, self._vec,
                                      self._cast_beams, self._cast_vec)
        beams, vec = (self._every_beam, self._vec) if cast < 0 else (self._cast_beams, self._cast_vec)
        cast = n if cast < 0 else cast
        if cast:
            self._multi_ray(self.model, self.data, self._pnt, vec[:cast].reshape(-1), self._groups, True,
                            self.body_id, self._ids[:cast], self._dist[:cast], None, cast, self.config.max_range)
        self._hit_count = count = kernels.gather_hits(beams, self._ids, self._dist, cast, self.config.max_range,
                                                      self.geom_ids, self._ranges, self._hit_beams,
                                                      self._hit_ranges)
        if rng is not None and self.config.range_sigma != 0.0:
            kernels.add_noise(self._hit_beams, self._hit_ranges, rng.normal(0.0, self.config.range_sigma, count),
                              self._ranges)
        self.origin[:] = self._pnt[:2]
        self.heading = math.atan2(rotation[1, 0], rotation[0, 0])
        return self._ranges

    def _beams_to_cast(self, rotation: np.ndarray) -> np.ndarray | None:
        """Indices of the beams that may hit a candidate geom; None: all of them.

        Whole-array calls over the candidates in numpy's C entry points
        (``take``, ``compress``, ``count_nonzero``, ``nonzero``): at 5 scans
        per control step the number of calls is the cost, not the arithmetic.
        """
        data, model, candidates = self.data, self.model, self._candidates
        relative = data.geom_xpos.take(candidates, axis=0)
        relative -= self._pnt  # (C, 3)
        up = rotation[:, 2]
        height = relative @ up  # above the scan plane
        # Read at every scan: a scene's obstacle pool is resized at reset.
        rbound = model.geom_rbound.take(candidates)
        rbound *= 1.0 + 1e-9
        rbound += 1e-9
        cut = np.abs(height) < rbound
        cuts = np.count_nonzero(cut)
        if not cuts:
            return self._every_beam[:0]
        reach = rbound * rbound
        reach -= height * height
        np.maximum(reach, 0.0, out=reach)
        np.sqrt(reach, out=reach)  # radius of the cut disc
        if self._any_round:
            # A round geom lies within its radius of its axis, so its cut lies
            # within radius / cos(tilt) of where the axis meets the plane.
            axes = data.geom_xmat.take(candidates, axis=0)[:, 2::3]  # each geom's z axis
            cos_tilt = axes @ up
            upright = np.abs(cos_tilt) > 0.5
            upright &= self._round
            shift = np.divide(height, cos_tilt, out=np.zeros(len(height)), where=upright)
            relative -= axes * shift[:, None]  # 0 for the others: unchanged
            radius = model.geom_size[:, 0].take(candidates)
            radius *= 1.0 + 1e-9
            radius += 1e-9
            np.abs(cos_tilt, out=cos_tilt)
            tight = np.divide(radius, cos_tilt, out=self._unbounded.copy(), where=upright)
            np.minimum(reach, tight, out=reach)
        if cuts < len(cut):
            relative, reach = relative.compress(cut, axis=0), reach.compress(cut)
        planar = relative @ rotation[:, :2]
        x, y = planar[:, 0], planar[:, 1]
        distance = np.hypot(x, y)
        if np.count_nonzero(distance <= reach):  # the sensor is inside one: every beam may hit
            return None
        n = self.config.n_beams
        per_radian = n / (2.0 * math.pi)
        half = np.arcsin(reach / distance)
        half *= per_radian  # in beams
        centre = np.arctan2(y, x)
        centre += math.pi
        centre *= per_radian  # beam k points at -π + k·step
        low = np.floor(centre - half).astype(int)
        low -= 1
        high = np.ceil(centre + half).astype(int)
        high += 1
        if np.count_nonzero(high - low >= n - 1):
            return None
        # The union of the intervals [lo, hi] (mod n) by a difference array: +1
        # where one starts, -1 past its end; a wrapping one also covers beam 0 on.
        lo, hi = low % n, high % n
        marks = np.bincount(lo, minlength=n + 1)
        marks -= np.bincount(hi + 1, minlength=n + 1)
        marks[0] += np.count_nonzero(lo > hi)
        return (marks[:n].cumsum() > 0).nonzero()[0]
