"""Static obstacles: walls (segments, polygons) and pillars (circles), and their geometry.

Every obstacle is stored as a *capsule*, a segment (x1, y1, x2, y2) swept by
a radius r: a wall is a segment with half its thickness as r, a polygon its
edges, a pillar a zero-length segment with its radius. One shape gives one
formula for each question the worlds, the crowd and the LiDAR ask:

- ``ObstacleMap.clearance(points)``: surface distance of points;
- ``ObstacleMap.swept_clearance(start, end)``: smallest surface distance of
  a point moving straight from ``start`` to ``end`` (the continuous
  robot–obstacle check, the robot's disc radius subtracted by the caller);
- ``ObstacleMap.ray_ranges(origin, directions)``: exact ray casting;
- ``ObstacleMap.rvo_polygons()``: counter-clockwise polygons for RVO2.

World frame, metres. numpy and math only (the bottom of the package).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from mjcrowd.few_capsules import FEW_CAPSULES, FewCapsules

# A wall's default thickness (m): an interior partition. Walls are capsules
# of half this radius in every world, the MuJoCo boxes included.
WALL_THICKNESS = 0.1
# Columns of a capsule row and of the observation's ``obstacles`` entry.
CAPSULE_SIZE = 5  # x1, y1, x2, y2, r
# Sides of the polygon RVO2 gets for a pillar (circumscribing it).
PILLAR_SIDES = 12


def _point(value, what: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be an (x, y) pair, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{what} must be finite, got {value!r}")
    return x, y


def _positive(value, what: str) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{what} must be a positive number of metres, got {value!r}")
    return value


@dataclasses.dataclass(frozen=True)
class Segment:
    """A straight wall from ``start`` to ``end``, ``thickness`` thick."""

    start: tuple[float, float]
    end: tuple[float, float]
    thickness: float = WALL_THICKNESS

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _point(self.start, "segment start"))
        object.__setattr__(self, "end", _point(self.end, "segment end"))
        object.__setattr__(self, "thickness", _positive(self.thickness, "segment thickness"))
        if self.start == self.end:
            raise ValueError(f"a segment needs two distinct ends, got {self.start} twice (a pillar is a Circle)")

    def capsules(self) -> list[tuple[float, ...]]:
        return [(*self.start, *self.end, 0.5 * self.thickness)]


@dataclasses.dataclass(frozen=True)
class Polygon:
    """A closed outline of walls through ``vertices`` (a solid block, a room's
    border), ``thickness`` thick; either orientation."""

    vertices: tuple[tuple[float, float], ...]
    thickness: float = WALL_THICKNESS

    def __post_init__(self) -> None:
        vertices = tuple(_point(v, f"polygon vertex {i}") for i, v in enumerate(self.vertices))
        if len(vertices) < 3:
            raise ValueError(f"a polygon needs at least 3 vertices, got {len(vertices)}")
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "thickness", _positive(self.thickness, "polygon thickness"))

    def capsules(self) -> list[tuple[float, ...]]:
        v = self.vertices
        r = 0.5 * self.thickness
        return [(*v[i], *v[(i + 1) % len(v)], r) for i in range(len(v)) if v[i] != v[(i + 1) % len(v)]]


@dataclasses.dataclass(frozen=True)
class Circle:
    """A round pillar (or a standing object) at ``centre``."""

    centre: tuple[float, float]
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _point(self.centre, "circle centre"))
        object.__setattr__(self, "radius", _positive(self.radius, "circle radius"))

    def capsules(self) -> list[tuple[float, ...]]:
        return [(*self.centre, *self.centre, self.radius)]


OBSTACLE_TYPES = (Segment, Polygon, Circle)


def _point_segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(M, K) distance from each point (M, 2) to each segment a[k] → b[k]."""
    ab = b - a  # (K, 2)
    length_sq = np.einsum("ij,ij->i", ab, ab)
    ap = points[:, None, :] - a[None, :, :]  # (M, K, 2)
    u = np.einsum("mkj,kj->mk", ap, ab) / np.maximum(length_sq, 1e-300)
    np.clip(u, 0.0, 1.0, out=u)
    closest = ap - u[..., None] * ab
    return np.hypot(closest[..., 0], closest[..., 1])


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


class ObstacleMap:
    """The obstacles of one scenario as capsules (K, 5): [x1, y1, x2, y2, r]."""

    def __init__(self, obstacles=()) -> None:
        rows = []
        for obstacle in obstacles:
            if not isinstance(obstacle, OBSTACLE_TYPES):
                raise ValueError(f"an obstacle must be a Segment, Polygon or Circle, got {type(obstacle).__name__}")
            rows.extend(obstacle.capsules())
        self.__init_arrays(np.array(rows, dtype=float).reshape(-1, CAPSULE_SIZE))

    @classmethod
    def from_capsules(cls, capsules) -> "ObstacleMap":
        """A map of capsule rows (K, 5), as the observation carries them."""
        self = cls(())
        self.__init_arrays(np.asarray(capsules, dtype=float).reshape(-1, CAPSULE_SIZE).copy())
        return self

    def __init_arrays(self, capsules: np.ndarray) -> None:
        self.capsules = capsules
        self.capsules.flags.writeable = False
        self._a, self._b = self.capsules[:, 0:2], self.capsules[:, 2:4]
        self._r = self.capsules[:, 4]
        # For _piece_clearance: the axes and their squared lengths, as _point_segment_distance computes them.
        self._ab = self._b - self._a
        self._length_sq = self._ab[:, 0] * self._ab[:, 0] + self._ab[:, 1] * self._ab[:, 1]
        # A few capsules (a corridor's two walls): the one-piece check in Python floats, same bits.
        self._few = (FewCapsules(self.capsules.tolist(), self._length_sq.tolist())
                     if 0 < len(capsules) <= FEW_CAPSULES else None)

    def __len__(self) -> int:
        return len(self.capsules)

    def clearance(self, points) -> np.ndarray:
        """(M,) smallest surface distance of each point (M, 2); negative
        inside an obstacle, ``inf`` without obstacles."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        if not len(self):
            return np.full(len(points), np.inf)
        return (_point_segment_distance(points, self._a, self._b) - self._r).min(axis=1)

    def swept_clearance(self, start, end) -> float:
        """Smallest surface distance of a point moving straight from ``start``
        to ``end`` (2,): the segment–segment distance to every capsule's axis,
        less its radius (zero distance where the motion crosses an axis)."""
        if self._few is not None:  # the holonomic world's every step: no arrays to build
            return self._few.clearance(start, end)
        return self.swept_clearance_path(np.stack([np.asarray(start, dtype=float), np.asarray(end, dtype=float)]))

    def swept_clearance_path(self, path) -> float:
        """The smallest ``swept_clearance`` over a polyline (T, 2) of straight
        pieces (a step's ticks), all pieces against all capsules at once."""
        path = np.asarray(path, dtype=float).reshape(-1, 2)
        if not len(self):
            return math.inf
        if len(path) < 2:
            return float(self.clearance(path).min())
        if len(path) == 2:
            if self._few is not None:
                (px, py), (qx, qy) = path.tolist()
                return self._few.piece_clearance(px, py, qx, qy)
            return self._piece_clearance(path[0], path[1])
        return self._polyline_clearance(path)

    def _polyline_clearance(self, path: np.ndarray) -> float:
        """``swept_clearance_path`` of two or more points, the general way."""
        a, b, r = self._a, self._b, self._r
        p, q = path[:-1], path[1:]  # (S, 2) pieces
        # Segment–segment distance: the smallest end-to-other-segment distance,
        # or zero where the two cross properly (opposite sides both ways).
        d = np.minimum(_point_segment_distance(path, a, b).min(axis=0),  # (K,)
                       _point_segment_distance(np.concatenate([a, b]), p, q).reshape(2, len(a), -1)
                       .min(axis=(0, 2)))
        pq, ab = (q - p)[:, None, :], (b - a)[None, :, :]  # (S, 1, 2), (1, K, 2)
        side_a, side_b = _cross(pq, a[None] - p[:, None]), _cross(pq, b[None] - p[:, None])
        side_p, side_q = _cross(ab, p[:, None] - a[None]), _cross(ab, q[:, None] - a[None])
        crossing = ((side_a * side_b < 0.0) & (side_p * side_q < 0.0)).any(axis=0)  # (K,)
        return float((np.where(crossing, 0.0, d) - r).min())

    def _piece_clearance(self, p: np.ndarray, q: np.ndarray) -> float:
        """``swept_clearance_path`` of the one piece p → q (the holonomic
        world's step beyond FEW_CAPSULES) with the same arithmetic, bit for bit, in a third of
        the numpy calls: the piece's ends against every axis and every
        axis's ends against the piece in one pass, and the crossing test
        from the same offsets."""
        k = len(self)
        pq = q - p
        points = np.concatenate([p[None], q[None], self._a, self._b])  # (2 + 2K, 2)
        starts = np.concatenate([self._a, p[None]])  # K axes, then the piece
        axes = np.concatenate([self._ab, pq[None]])
        length_sq = np.append(self._length_sq, pq[0] * pq[0] + pq[1] * pq[1])
        offset = points[:, None, :] - starts[None, :, :]  # (2 + 2K, K + 1, 2)
        u = (offset[..., 0] * axes[:, 0] + offset[..., 1] * axes[:, 1]) / np.maximum(length_sq, 1e-300)
        np.minimum(np.maximum(u, 0.0, out=u), 1.0, out=u)
        closest = offset - u[..., None] * axes
        distance = np.hypot(closest[..., 0], closest[..., 1])
        d = np.minimum(distance[:2, :k].min(axis=0), distance[2:, k].reshape(2, k).min(axis=0))
        ends = offset[2:, k]  # a - p, then b - p
        side_ends = pq[0] * ends[:, 1] - pq[1] * ends[:, 0]
        piece = offset[:2, :k]  # p - a, then q - a
        side_piece = self._ab[:, 0] * piece[..., 1] - self._ab[:, 1] * piece[..., 0]
        crossing = (side_ends[:k] * side_ends[k:] < 0.0) & (side_piece[0] * side_piece[1] < 0.0)
        return float((np.where(crossing, 0.0, d) - self._r).min())

    def ray_ranges(self, origin, directions: np.ndarray) -> np.ndarray:
        """(B,) distance along each unit direction (B, 2) from ``origin`` to the
        first capsule surface, ``inf`` where none is hit. A capsule is its two
        end discs and its two sides (the axis offset by ±r)."""
        directions = np.asarray(directions, dtype=float)
        if not len(self):
            return np.full(len(directions), np.inf)
        origin = np.asarray(origin, dtype=float)
        t = np.minimum(self._ray_discs(origin, directions, self._a), self._ray_discs(origin, directions, self._b))
        axis = self._b - self._a
        length = np.hypot(axis[:, 0], axis[:, 1])
        sided = (length > 0.0) & (self._r > 0.0)
        normal = np.zeros_like(axis)
        normal[sided] = np.stack([-axis[sided, 1], axis[sided, 0]], axis=1) / length[sided, None]
        offsets = (self._r[:, None] * normal, -self._r[:, None] * normal) if sided.any() else (np.zeros_like(axis),)
        for offset in offsets:
            t = np.minimum(t, self._ray_segments(origin, directions, self._a + offset, self._b + offset, length > 0.0))
        return t.min(axis=1)

    def _ray_discs(self, origin, directions, centres) -> np.ndarray:
        relative = centres - origin  # (K, 2)
        b = directions @ relative.T  # (B, K)
        c = np.einsum("ij,ij->i", relative, relative) - self._r**2
        disc = b * b - c
        with np.errstate(invalid="ignore"):
            root = np.sqrt(disc)
        near, far = b - root, b + root
        t = np.where(near >= 0.0, near, far)
        return np.where((disc >= 0.0) & (t >= 0.0) & (self._r > 0.0), t, np.inf)

    @staticmethod
    def _ray_segments(origin, directions, a, b, valid) -> np.ndarray:
        # origin + t·d = a + s·(b - a), t >= 0, 0 <= s <= 1 (Cramer's rule).
        ab = b - a  # (K, 2)
        ao = a - origin  # (K, 2)
        denominator = _cross(directions[:, None, :], ab[None, :, :])  # (B, K)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = _cross(ao[None, :, :], ab[None, :, :]) / denominator
            s = _cross(ao[None, :, :], directions[:, None, :]) / denominator
        hit = (np.abs(denominator) > 1e-12) & (t >= 0.0) & (s >= 0.0) & (s <= 1.0) & valid[None, :]
        return np.where(hit, t, np.inf)

    def rvo_polygons(self) -> list[list[tuple[float, float]]]:
        """Counter-clockwise polygons covering every capsule, for RVO2's
        ``add_obstacle``: a rectangle around a wall (its caps included), a
        circumscribed ``PILLAR_SIDES``-gon around a pillar."""
        polygons = []
        for x1, y1, x2, y2, r in self.capsules.tolist():
            length = math.hypot(x2 - x1, y2 - y1)
            if length == 0.0:
                outer = r / math.cos(math.pi / PILLAR_SIDES)
                polygons.append([(x1 + outer * math.cos(2 * math.pi * k / PILLAR_SIDES),
                                  y1 + outer * math.sin(2 * math.pi * k / PILLAR_SIDES)) for k in range(PILLAR_SIDES)])
                continue
            ux, uy = (x2 - x1) / length, (y2 - y1) / length
            nx, ny = -uy * r, ux * r  # left of the axis
            sx, sy, ex, ey = x1 - ux * r, y1 - uy * r, x2 + ux * r, y2 + uy * r
            # start-right, end-right, end-left, start-left: counter-clockwise.
            polygons.append([(sx - nx, sy - ny), (ex - nx, ey - ny), (ex + nx, ey + ny), (sx + nx, sy + ny)])
        return polygons

    def observation(self, slots: int) -> tuple[np.ndarray, np.ndarray]:
        """The observation's ``obstacles`` (slots, 5) and ``obstacles_mask``
        (slots,): the capsules first, zeros after them."""
        if len(self) > slots:
            raise ValueError(f"the scenario has {len(self)} obstacle capsules, the env's observation {slots} slots")
        rows = np.zeros((slots, CAPSULE_SIZE))
        rows[:len(self)] = self.capsules
        mask = np.zeros(slots, dtype=bool)
        mask[:len(self)] = True
        return rows, mask


@functools.lru_cache(maxsize=64)
def obstacle_map(obstacles: tuple) -> ObstacleMap:
    """The map of a scenario's obstacles (cached: cases of a family share walls)."""
    return ObstacleMap(obstacles)


EMPTY_MAP = ObstacleMap(())


def capsule_count(obstacles) -> int:
    return sum(len(o.capsules()) for o in obstacles)


__all__ = ["CAPSULE_SIZE", "Circle", "EMPTY_MAP", "OBSTACLE_TYPES", "ObstacleMap", "Polygon", "Segment",
           "WALL_THICKNESS", "capsule_count", "obstacle_map"]
