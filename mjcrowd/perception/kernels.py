"""Perception's per-scan bookkeeping, compiled (``mjcrowd.jit``; issue 26).

At 5 scans per control step the numpy pipeline's cost is its number of
calls, not its arithmetic, so the loops around them are numba kernels:

- ``cull_beams``: ``MujocoLidar._beams_to_cast`` (the beams that may meet a
  geom, and their directions for ``mj_multiRay``), ``gather_hits`` and
  ``add_noise`` the rest of ``MujocoLidar.scan``;
- ``place_points``: the hits placed in the world, a control step's scans at once;
- ``map_hits``: ``detect_scans``' map filter (the hits near a known wall);
- ``segment_centres``: ``detect_scans``' jump segmentation and cluster centres;
- ``gate_inputs``, ``costs``, ``select`` and ``finish``: ``Tracker.step``
  around the calls that stay numpy's (below).

The floats are the Python path's bit for bit: the same operations in the
same order on doubles, no fastmath, sums in numpy's order where numpy's is
sequential (``bincount``'s weighted sums). What numpy or BLAS compute in an
order a loop cannot promise to reproduce stays theirs: the Kalman filter's
matrix products (BLAS, FMA kernels chosen by the CPU), its two ``einsum``
contractions (their summation order follows numpy's iterator and changes
with the shapes), ``linear_sum_assignment`` and the random draws. The beam
cull need not be exact (a beam it keeps or drops at the margin is a miss
either way: each interval is widened by a beam), but is the same arithmetic
anyway. tests/test_perception_fast.py holds the kernels, compiled and as
plain Python, to the Python path; ``self_check`` compares them on a fixed
synthetic batch before a process uses them.
"""

from __future__ import annotations

import functools
import math
import sys

import numpy as np

from mjcrowd.jit import njit

_MARGIN = 1e-9  # relative and absolute widening of every bound the cull reads (lidar.MujocoLidar)


# -- the scan --------------------------------------------------------------------


@njit
def _larger(a, b):
    """``np.maximum(a, b)`` of two floats (NaN from ``a`` kept)."""
    return a if (a >= b or math.isnan(a)) else b


@njit
def cull_beams(geom_xpos, geom_xmat, geom_rbound, geom_size, candidates, round_, pnt, rotation, every_vec, beams,
               vec):
    """``MujocoLidar._beams_to_cast``: the beams that may hit a candidate geom
    into ``beams`` (n,), in increasing order, and their rows of ``every_vec``
    (n, 3) (the directions ``scan`` turned with numpy's product) into ``vec``;
    returns how many, or -1: every beam may hit."""
    n = every_vec.shape[0]
    c = candidates.shape[0]
    ux, uy, uz = rotation[0, 2], rotation[1, 2], rotation[2, 2]
    relative = np.empty((c, 3))
    reach = np.empty(c)
    cuts = 0
    for i in range(c):
        g = candidates[i]
        rx, ry, rz = geom_xpos[g, 0] - pnt[0], geom_xpos[g, 1] - pnt[1], geom_xpos[g, 2] - pnt[2]
        height = rx * ux + ry * uy + rz * uz  # above the scan plane
        rbound = geom_rbound[g] * (1.0 + _MARGIN) + _MARGIN
        if not abs(height) < rbound:
            continue
        cut = rbound * rbound - height * height
        cut = math.sqrt(_larger(cut, 0.0))  # radius of the cut disc
        if round_[i]:  # an upright capsule or cylinder: within its radius of its axis
            ax, ay, az = geom_xmat[g, 2], geom_xmat[g, 5], geom_xmat[g, 8]
            cos_tilt = ax * ux + ay * uy + az * uz
            if abs(cos_tilt) > 0.5:
                shift = height / cos_tilt
                rx, ry, rz = rx - ax * shift, ry - ay * shift, rz - az * shift
                tight = (geom_size[g, 0] * (1.0 + _MARGIN) + _MARGIN) / abs(cos_tilt)
                cut = cut if (cut <= tight or math.isnan(cut)) else tight  # np.minimum
        relative[cuts, 0], relative[cuts, 1], relative[cuts, 2] = rx, ry, rz
        reach[cuts] = cut
        cuts += 1
    if cuts == 0:
        return 0
    per_radian = n / (2.0 * math.pi)
    marks = np.zeros(n + 1, dtype=np.int64)
    for i in range(cuts):
        rx, ry, rz = relative[i, 0], relative[i, 1], relative[i, 2]
        x = rx * rotation[0, 0] + ry * rotation[1, 0] + rz * rotation[2, 0]
        y = rx * rotation[0, 1] + ry * rotation[1, 1] + rz * rotation[2, 1]
        distance = math.hypot(x, y)
        if distance <= reach[i]:  # the sensor is inside one: every beam may hit
            return -1
        half = math.asin(reach[i] / distance) * per_radian  # in beams
        centre = (math.atan2(y, x) + math.pi) * per_radian  # beam k points at -π + k·step
        low = int(math.floor(centre - half)) - 1
        high = int(math.ceil(centre + half)) + 1
        if high - low >= n - 1:
            return -1
        # The union of the intervals [lo, hi] (mod n) by a difference array;
        # a wrapping one also covers beam 0 on.
        lo, hi = low % n, high % n
        marks[lo] += 1
        marks[hi + 1] -= 1
        if lo > hi:
            marks[0] += 1
    count = 0
    running = 0
    for k in range(n):
        running += marks[k]
        if running > 0:
            beams[count] = k
            vec[count, 0], vec[count, 1], vec[count, 2] = every_vec[k, 0], every_vec[k, 1], every_vec[k, 2]
            count += 1
    return count


@njit
def gather_hits(beams, ids, dist, cast, max_range, geom_ids, ranges, hit_beams, hit_ranges):
    """After ``mj_multiRay`` on ``beams[:cast]``: each beam's geom into
    ``geom_ids`` (-1 elsewhere), the hits (a geom within ``max_range``), in
    beam order, into ``hit_beams``, ``hit_ranges`` and ``ranges`` (inf
    elsewhere); returns how many."""
    geom_ids[:] = -1
    ranges[:] = np.inf
    count = 0
    for i in range(cast):
        beam = beams[i]
        geom_ids[beam] = ids[i]
        if ids[i] >= 0 and dist[i] <= max_range:
            hit_beams[count] = beam
            hit_ranges[count] = dist[i]
            ranges[beam] = dist[i]
            count += 1
    return count


@njit
def add_noise(hit_beams, hit_ranges, noise, ranges):
    """``noise`` (count,) on the hits, clipped at 0 (``np.maximum``'s: NaN kept)."""
    for i in range(noise.shape[0]):
        value = hit_ranges[i] + noise[i]
        value = _larger(value, 0.0)
        hit_ranges[i] = value
        ranges[hit_beams[i]] = value


@njit
def place_points(values, beams, scans, directions, origins, n_beams):
    """World points (M, 2) of hits at range ``values`` (M,) along beam
    ``beams`` of scan ``scans``: ``directions`` (S·n_beams, 2) each scan's
    beam directions, ``origins`` (S, 2) its sensor position."""
    points = np.empty((values.shape[0], 2))
    for i in range(values.shape[0]):
        row, scan = scans[i] * n_beams + beams[i], scans[i]
        points[i, 0] = values[i] * directions[row, 0] + origins[scan, 0]
        points[i, 1] = values[i] * directions[row, 1] + origins[scan, 1]
    return points


# -- the map filter -------------------------------------------------------------


@njit
def map_hits(points, scans, origins, capsules, distance, per_metre):
    """``detection._map_hits`` of a batch: (M,) True where a hit (M, 2) of scan
    ``scans[m]`` lies within ``distance`` (plus ``per_metre`` times its range
    from ``origins[scans[m]]``) of a capsule (K, 5) ``[x1, y1, x2, y2, r]``.

    ``obstacles._point_segment_distance``'s arithmetic per (hit, capsule),
    its two-term einsums as x·x' + y·y', less the radius, then ``min <
    tolerance`` as any(clearance < tolerance), and False where a clearance
    is NaN (``np.min`` passes a NaN on). A corridor's wall hits are most of
    a scan, so the hypot is taken only where the squared distance cannot
    rule the capsule out: the bound is 1e-9 wider than what the rounding of
    the squares, the hypot and the subtraction can move. ``np.hypot`` is
    libm's, compiled and as plain Python (CPython's ``math.hypot`` is not)."""
    m, k = points.shape[0], capsules.shape[0]
    near = np.zeros(m, dtype=np.bool_)
    for i in range(m):
        px, py = points[i, 0], points[i, 1]
        tolerance = distance
        if per_metre > 0.0:
            s = scans[i]
            tolerance = distance + per_metre * np.hypot(px - origins[s, 0], py - origins[s, 1])
        hit, undefined = False, False
        for c in range(k):  # every capsule, as np.min reads them all
            ax, ay, r = capsules[c, 0], capsules[c, 1], capsules[c, 4]
            abx, aby = capsules[c, 2] - ax, capsules[c, 3] - ay
            length_sq = abx * abx + aby * aby
            apx, apy = px - ax, py - ay
            u = (apx * abx + apy * aby) / _larger(length_sq, 1e-300)
            u = _larger(u, 0.0)  # np.clip(u, 0, 1): a NaN stays NaN
            u = u if (u <= 1.0 or math.isnan(u)) else 1.0
            cx, cy = apx - u * abx, apy - u * aby
            reach = (tolerance + r) * (1.0 + 1e-9) + 1e-300
            if tolerance + r >= 0.0 and cx * cx + cy * cy > reach * reach:
                continue  # hypot - r >= tolerance for certain (a NaN fails the test)
            clearance = np.hypot(cx, cy) - r
            if math.isnan(clearance):
                undefined = True
            elif clearance < tolerance:
                hit = True
        near[i] = hit and not undefined
    return near


# -- detection -------------------------------------------------------------------


@njit
def _segments(beams, points, scans, n_beams, jump2):
    """``detection._hit_segments``' segment number per hit, before the small
    ones are dropped (the same starts, wraps and rings)."""
    m = beams.shape[0]
    starts = np.empty(m, dtype=np.bool_)
    starts[0] = True
    first = np.empty(m, dtype=np.int64)  # each scan's first hit
    first[0] = 0
    present = 1
    for j in range(m - 1):
        dx, dy = points[j + 1, 0] - points[j, 0], points[j + 1, 1] - points[j, 1]
        link = dx * dx + dy * dy <= jump2 and beams[j + 1] - beams[j] == 1 and scans[j + 1] == scans[j]
        starts[j + 1] = not link
        if scans[j + 1] != scans[j]:
            first[present] = j + 1
            present += 1
    # The sweep wraps: a scan's last hit links to its first across the seam.
    wraps = np.zeros(present, dtype=np.bool_)
    for s in range(present):
        i, j = first[s], (first[s + 1] - 1 if s + 1 < present else m - 1)
        dx, dy = points[i, 0] - points[j, 0], points[i, 1] - points[j, 1]
        wraps[s] = beams[i] == 0 and beams[j] == n_beams - 1 and dx * dx + dy * dy <= jump2
    ring = np.zeros(present, dtype=np.bool_)
    for s in range(present):
        if wraps[s]:
            i, j = first[s], (first[s + 1] - 1 if s + 1 < present else m - 1)
            starts[i] = False
            ring[s] = True
            for t in range(i, j + 1):
                if starts[t]:
                    ring[s] = False
                    break
            if ring[s]:
                starts[i] = True  # one closed ring: one segment
    segment = np.empty(m, dtype=np.int64)
    number = -1
    for t in range(m):
        if starts[t]:
            number += 1
        segment[t] = number
    # A wrapping segment keeps the label it began with: the hits before their
    # scan's first start belong to the scan's last segment.
    for s in range(present):
        if wraps[s] and not ring[s]:
            i, j = first[s], (first[s + 1] - 1 if s + 1 < present else m - 1)
            before, last = segment[i], segment[j]
            for t in range(i, j + 1):
                if segment[t] == before:
                    segment[t] = last
    return segment


@njit
def segment_labels(beams, points, scans, n_beams, jump2, min_points):
    """``detection._hit_segments``: the cluster label per hit (-1 for the
    hits of clusters under ``min_points``) and the number of clusters K."""
    m = beams.shape[0]
    labels = np.full(m, -1, dtype=np.int64)
    if m == 0:
        return labels, 0
    segment = _segments(beams, points, scans, n_beams, jump2)
    sizes = np.zeros(segment.max() + 1, dtype=np.int64)
    for t in range(m):
        sizes[segment[t]] += 1
    renumbered = np.empty(sizes.shape[0], dtype=np.int64)  # the kept segments numbered 0..K-1
    k = 0
    for g in range(sizes.shape[0]):
        renumbered[g] = k if sizes[g] >= min_points else -1
        if sizes[g] >= min_points:
            k += 1
    for t in range(m):
        labels[t] = renumbered[segment[t]]
    return labels, k


@njit
def segment_centres(beams, points, scans, origins, n_beams, jump2, min_points, radius2):
    """``detect_scans`` after the map filter (jump method): centres (K, 2),
    half-widths (K,), point counts (K,) of the clusters of ``min_points`` or
    more, numbered scan by scan, and each scan's first cluster (S + 1,).
    ``jump2`` and ``radius2`` are the squares Python computed."""
    n_scans = origins.shape[0]
    m = beams.shape[0]
    label, k = segment_labels(beams, points, scans, n_beams, jump2, min_points)
    counts = np.zeros(k, dtype=np.int64)
    sums = np.zeros((k, 2))
    cluster_scan = np.empty(k, dtype=np.int64)
    for t in range(m):  # bincount's sums: in point order
        c = label[t]
        if c >= 0:
            counts[c] += 1
            sums[c, 0] += points[t, 0]
            sums[c, 1] += points[t, 1]
            cluster_scan[c] = scans[t]
    centroid = np.empty((k, 2))
    bearing = np.empty((k, 2))
    for c in range(k):
        centroid[c, 0], centroid[c, 1] = sums[c, 0] / counts[c], sums[c, 1] / counts[c]
        o = cluster_scan[c]
        bx, by = centroid[c, 0] - origins[o, 0], centroid[c, 1] - origins[o, 1]
        norm = math.sqrt(bx * bx + by * by)
        bearing[c, 0], bearing[c, 1] = bx / norm, by / norm
    depth = np.zeros(k)
    high = np.empty(k)
    low = np.empty(k)
    seen = np.zeros(k, dtype=np.bool_)
    for t in range(m):
        c = label[t]
        if c < 0:
            continue
        bx, by = bearing[c, 0], bearing[c, 1]
        o = scans[t]
        along = (points[t, 0] - origins[o, 0]) * bx + (points[t, 1] - origins[o, 1]) * by
        lateral = (points[t, 0] - centroid[c, 0]) * (by * -1.0) + (points[t, 1] - centroid[c, 1]) * bx
        behind = _larger(radius2 - lateral * lateral, 0.0)
        depth[c] += math.sqrt(behind) + along
        # np.maximum / np.minimum.reduceat, in point order.
        if not seen[c]:
            high[c] = low[c] = lateral
            seen[c] = True
        else:
            if not (high[c] >= lateral or math.isnan(high[c])):
                high[c] = lateral
            if not (low[c] <= lateral or math.isnan(low[c])):
                low[c] = lateral
    centres = np.empty((k, 2))
    half_widths = np.empty(k)
    for c in range(k):
        d = depth[c] / counts[c]
        o = cluster_scan[c]
        centres[c, 0] = origins[o, 0] + bearing[c, 0] * d
        centres[c, 1] = origins[o, 1] + bearing[c, 1] * d
        half_widths[c] = 0.5 * (high[c] - low[c])
    bounds = np.zeros(n_scans + 1, dtype=np.int64)
    for s in range(n_scans + 1):  # clusters are numbered scan by scan
        b = 0
        while b < k and cluster_scan[b] < s:
            b += 1
        bounds[s] = b
    return centres, half_widths, counts, bounds


# -- the tracker -----------------------------------------------------------------


@njit
def _inverse(a, b, c, d, out):
    """``tracking._inverse_2x2`` of [[a, b], [c, d]] into ``out`` (2, 2)."""
    det = a * d
    det -= b * c
    out[0, 0], out[0, 1] = d * 1.0 / det, b * -1.0 / det
    out[1, 0], out[1, 1] = c * -1.0 / det, a * 1.0 / det


@njit
def gate_inputs(P, Q, R_gate, R, x, z):
    """After the prediction's products: ``P`` (K, 4, 4) += ``Q`` in place;
    returns (P + R_gate)⁻¹ and (P + R)⁻¹ of its position block (K, 2, 2)
    each, and the innovations (K, M, 2) of detections ``z`` (M, 2)."""
    k, m = P.shape[0], z.shape[0]
    gate_inv = np.empty((k, 2, 2))
    update_inv = np.empty((k, 2, 2))
    innovation = np.empty((k, m, 2))
    for t in range(k):
        for i in range(4):
            for j in range(4):
                P[t, i, j] += Q[i, j]
        _inverse(P[t, 0, 0] + R_gate[0, 0], P[t, 0, 1] + R_gate[0, 1], P[t, 1, 0] + R_gate[1, 0],
                 P[t, 1, 1] + R_gate[1, 1], gate_inv[t])
        _inverse(P[t, 0, 0] + R[0, 0], P[t, 0, 1] + R[0, 1], P[t, 1, 0] + R[1, 0], P[t, 1, 1] + R[1, 1],
                 update_inv[t])
        for d in range(m):
            innovation[t, d, 0] = z[d, 0] - x[t, 0]
            innovation[t, d, 1] = z[d, 1] - x[t, 1]
    return gate_inv, update_inv, innovation


@njit
def costs(d2, gate):
    """The assignment's costs: ``d2`` inside the gate, 1e6 (above any in-gate one) outside."""
    cost = np.empty(d2.shape)
    for t in range(d2.shape[0]):
        for d in range(d2.shape[1]):
            cost[t, d] = d2[t, d] if d2[t, d] <= gate else 1e6
    return cost


@njit
def select(rows, cols, d2, gate, x, P, update_inv, z):
    """The assigned pairs inside the gate: their rows and columns, and the
    updated tracks' x, P, (P + R)⁻¹ and innovations, contiguous."""
    inside = 0
    for p in range(rows.shape[0]):
        if d2[rows[p], cols[p]] <= gate:
            inside += 1
    kept_rows, kept_cols = np.empty(inside, dtype=np.int64), np.empty(inside, dtype=np.int64)
    xs, Ps, Ss, residual = np.empty((inside, 4)), np.empty((inside, 4, 4)), np.empty((inside, 2, 2)), \
        np.empty((inside, 2))
    n = 0
    for p in range(rows.shape[0]):
        r, c = rows[p], cols[p]
        if d2[r, c] <= gate:
            kept_rows[n], kept_cols[n] = r, c
            xs[n] = x[r]
            Ps[n] = P[r]
            Ss[n] = update_inv[r]
            residual[n, 0], residual[n, 1] = z[c, 0] - x[r, 0], z[c, 1] - x[r, 1]
            n += 1
    return kept_rows, kept_cols, xs, Ps, Ss, residual


@njit
def finish(x, P, rows, cols, updated_x, Ps, correction, ids, hits, misses, z, next_id, P0, max_variance, max_coast,
           confirm_hits):
    """``Tracker.step`` after the update's products: tracks ``rows`` take
    ``updated_x`` and the symmetrised ``Ps - correction`` ((I - K H) P),
    then misses, deletion and births as ``Tracker`` does them. Returns the
    new state (x, P, ids, hits, misses, next id) and the confirmed tracks
    (ids, positions, velocities, position σ)."""
    k = x.shape[0]
    missed = np.ones(k, dtype=np.bool_)
    for p in range(rows.shape[0]):
        r = rows[p]
        x[r] = updated_x[p]
        for i in range(4):
            for j in range(4):
                P[r, i, j] = ((Ps[p, i, j] - correction[p, i, j]) + (Ps[p, j, i] - correction[p, j, i])) * 0.5
        hits[r] += 1
        missed[r] = False
    alive = np.empty(k, dtype=np.bool_)
    survivors = 0
    for t in range(k):
        misses[t] = (misses[t] + 1) * missed[t]  # consecutive: 0 after a detection
        dead = _larger(P[t, 0, 0], P[t, 1, 1]) > max_variance or misses[t] > max_coast
        dead = dead or (missed[t] and hits[t] < confirm_hits)  # a tentative track dies at its first miss
        alive[t] = not dead
        survivors += not dead
    unassigned = np.ones(z.shape[0], dtype=np.bool_)
    for p in range(cols.shape[0]):
        unassigned[cols[p]] = False
    born = 0
    for d in range(z.shape[0]):
        born += unassigned[d]
    total = survivors + born
    new_x, new_P = np.empty((total, 4)), np.empty((total, 4, 4))
    new_ids, new_hits, new_misses = (np.empty(total, dtype=np.int64), np.empty(total, dtype=np.int64),
                                     np.empty(total, dtype=np.int64))
    n = 0
    for t in range(k):
        if alive[t]:
            new_x[n], new_P[n], new_ids[n], new_hits[n], new_misses[n] = x[t], P[t], ids[t], hits[t], misses[t]
            n += 1
    for d in range(z.shape[0]):
        if unassigned[d]:  # a new tentative track at rest
            new_x[n, 0], new_x[n, 1], new_x[n, 2], new_x[n, 3] = z[d, 0], z[d, 1], 0.0, 0.0
            new_P[n] = P0
            new_ids[n], new_hits[n], new_misses[n] = next_id, 1, 0
            next_id += 1
            n += 1
    confirmed = 0
    for t in range(total):
        confirmed += new_hits[t] >= confirm_hits
    track_ids, positions, velocities, sigmas = (np.empty(confirmed, dtype=np.int64), np.empty((confirmed, 2)),
                                                np.empty((confirmed, 2)), np.empty(confirmed))
    n = 0
    for t in range(total):
        if new_hits[t] >= confirm_hits:
            track_ids[n] = new_ids[t]
            positions[n, 0], positions[n, 1] = new_x[t, 0], new_x[t, 1]
            velocities[n, 0], velocities[n, 1] = new_x[t, 2], new_x[t, 3]
            sigmas[n] = math.sqrt(_larger(new_P[t, 0, 0], new_P[t, 1, 1]))
            n += 1
    return new_x, new_P, new_ids, new_hits, new_misses, next_id, track_ids, positions, velocities, sigmas


# -- the check a process runs before using them -------------------------------------


@functools.cache
def self_check() -> bool:
    """The compiled detection and tracker against the Python path on a fixed
    synthetic batch of scans (people as noisy arcs, one across the seam):
    True when every detection and track is the same double."""
    from mjcrowd.perception.detection import DetectionConfig, detect_scans
    from mjcrowd.perception.tracking import Tracker

    rng = np.random.default_rng(26)
    config, n_beams = DetectionConfig(), 360
    python, compiled = Tracker(), Tracker()
    compiled.use_kernels(sys.modules[__name__])
    people = rng.uniform(-4.0, 4.0, (6, 2))
    for step in range(12):
        beams, points, scans, origins = [], [], [], []
        for scan in range(5):
            origin = rng.normal(0.0, 0.05, 2)
            angles = -math.pi + np.arange(n_beams) * (2.0 * math.pi / n_beams)
            ranges = np.full(n_beams, np.inf)
            for centre in people + 0.05 * (5 * step + scan):
                offset = centre - origin
                bearing, distance = math.atan2(offset[1], offset[0]), math.hypot(*offset)
                near = np.abs(np.angle(np.exp(1j * (angles - bearing)))) < math.asin(min(1.0, 0.3 / distance))
                ranges[near] = np.minimum(ranges[near], distance - 0.25 + rng.normal(0.0, 0.03, near.sum()))
            ranges[0] = ranges[-1] = 3.0  # a segment across the seam
            hit = np.flatnonzero(np.isfinite(ranges))
            beams.append(hit)
            points.append(origin + ranges[hit, None] * np.stack((np.cos(angles[hit]), np.sin(angles[hit])), 1))
            scans.append(np.full(len(hit), scan))
            origins.append(origin)
        batch = (np.concatenate(beams), np.concatenate(points), np.concatenate(scans), np.array(origins), n_beams,
                 config)
        for want, got in zip(detect_scans(*batch), detect_scans(*batch, kernels=sys.modules[__name__])):
            if any(getattr(want, f).tobytes() != getattr(got, f).tobytes()
                   for f in ("centres", "half_widths", "n_points")):
                return False
            a, b = python.step(want.centres), compiled.step(got.centres)
            if a.as_array().tobytes() != b.as_array().tobytes():
                return False
    return _map_filter_checks(rng)


def _map_filter_checks(rng: np.random.Generator) -> bool:
    """``map_hits`` against ``detection._map_hits``: two walls and a pillar,
    hits around them and at the tolerance's edge."""
    from mjcrowd.obstacles import ObstacleMap
    from mjcrowd.perception.detection import _map_hits

    obstacles = ObstacleMap.from_capsules([[-5.0, 2.0, 5.0, 2.0, 0.1], [-5.0, -2.0, 5.0, -2.1, 0.1],
                                           [1.0, 0.5, 1.0, 0.5, 0.3]])
    origins = rng.uniform(-1.0, 1.0, (5, 2))
    scans = np.repeat(np.arange(5), 200)
    points = rng.uniform(-5.0, 5.0, (1000, 2))
    points[::2, 1] = rng.choice([2.0, -2.05], 500) + rng.normal(0.0, 0.2, 500)  # about the walls
    for distance, per_metre in ((0.25, 0.0), (0.25, 0.03)):
        want = _map_hits(points, origins.take(scans, axis=0), obstacles, distance, per_metre)
        got = map_hits(points, scans, origins, obstacles.capsules, distance, per_metre)
        if not (want.any() and (~want).any() and np.array_equal(want, got)):
            return False
    return True
