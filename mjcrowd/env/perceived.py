"""What the policy knows of the world: the sensing pipeline behind the observation.

``Sensing`` samples the world every ``sample_period`` into a
``ViewTimeline`` (``mjcrowd.env.observation``) and builds the observation's
``robot``, ``humans``, ``humans_mask``, ``heading`` and ``yaw_rate`` from the view
``observation_delay`` seconds old.

Ground truth (``EnvConfig.perception=None``): a sample is the world's state,
every slot holds its human and the mask is all True. Samples are taken once
per control step, or every LiDAR scan period when the delay is not a whole
number of control steps.

Perception (``EnvConfig.perception=PerceptionConfig(...)``), one sample per
LiDAR scan (20 Hz by default, 5 per control step):

1. the robot's pose estimate drifts (``PoseError``: AMCL-like error, an OU
   process per axis and for the heading);
2. the LiDAR slice is cast from the true sensor pose (humans and the
   scenario's static obstacles): ``MujocoLidar``
   (``mj_multiRay``) in the MuJoCo world, from a ``MujocoWorld`` frame hook
   (``add_frame_hook``, added when the env is built, so it runs before a
   video recorder's) every scan period inside the step; ``scan_discs`` on the human discs in
   the kinematic worlds, at the scan times of the step just taken (humans
   there move at constant velocity within a step, so human i is at
   p_i + k·τ·v_i at scan k; the robot is interpolated: linearly in the
   holonomic world, whose robot moves at constant velocity, from the per-tick
   trace in the unicycle world);
3. the hits are placed in the world with the *estimated* sensor pose, so
   the pose error moves the humans as it would on the robot; hits within
   ``DetectionConfig.map_filter_distance`` of a known obstacle are dropped
   (the robot has the map, as AMCL does); detections (``detect``) feed the
   ``Tracker``;
4. slots: a confirmed track keeps its slot while it lives and is among the
   N nearest to the robot's estimate; farther tracks are dropped; a new
   track takes the lowest free slot, nearest first; empty slots are masked.
   A human's vector is its track's estimate (position, velocity; P_{t-1} the
   same track's estimate one control step earlier), its radius the known
   human radius. The robot's vectors carry the pose estimate and its true
   velocity (odometry).

Before the first observation the start state (everything at rest) is
scanned ``warmup_scans`` times, so the humans in view are already tracked.
All noise comes from one generator seeded from the case seed: an episode is
reproducible and independent of the policy's stream. ``info`` gets the
episode's running tracking totals (``TrackingMetrics.totals``: additive over
episodes), scored at the end of every control step against the truth.

Cost (issue 26): a scan is cast, and its noise drawn, at its own time (in
the MuJoCo world inside the step, from the frame hook); steps 3-4 wait until
the control step ends (``_flush``), so a step's 5 scans are placed and
detected in one batch (``detect_scans``: numpy's per-call cost, not its
arithmetic, is what a scan costs), then tracked one by one. Same floats as
one scan at a time (tests/test_perception_fast.py, the episode fingerprints).

``Sensing.seen()`` is what the robot perceived at its latest scan (hits,
tracks, slots; ``SeenView``), for drawing (``mjcrowd.viz.render``); called
inside a step (a video's frame hook) it first detects and tracks the scans
taken so far.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mjcrowd import jit
from mjcrowd.config import EnvConfig
from mjcrowd.env.observation import EMPTY, RollingHistory, ViewTimeline
from mjcrowd.geometry import wrap_angle
from mjcrowd.perception.config import PoseErrorConfig, whole_periods
from mjcrowd.perception.detection import detect, detect_scans, drop_map_hits
from mjcrowd.perception.lidar import scan_discs, unit_directions
from mjcrowd.perception.metrics import TrackingMetrics, in_range
from mjcrowd.perception.tracking import Tracker, Tracks

# Mixed with the case seed for the perception generator (distinct from any
# other stream drawn from the case seed).
PERCEPTION_STREAM = 0x70657263


@dataclasses.dataclass(frozen=True)
class Moment:
    """The true state at one sample time."""

    robot_position: np.ndarray
    robot_velocity: np.ndarray
    robot_heading: float
    human_positions: np.ndarray
    human_velocities: np.ndarray


def _moment(state) -> Moment:
    return Moment(state.robot_position, state.robot_velocity, state.robot_heading, state.human_positions,
                  state.human_velocities)


def kinematic_moments(world, before, after, samples: int) -> list[Moment]:
    """The true state at the ``samples`` equally spaced times of the step just
    taken (the last is ``after`` itself) in a kinematic world."""
    moments = []
    trace = world.last_step_trace if hasattr(world, "last_step_trace") else None
    if trace is not None:
        ticks = whole_periods(len(trace) - 1, samples, "control ticks per sample")
    human_step = after.human_velocities * (world.dt / samples)
    for k in range(1, samples):
        humans = before.human_positions + k * human_step
        if trace is None:  # holonomic: the robot moves at constant velocity
            fraction = k / samples
            robot = before.robot_position + fraction * (after.robot_position - before.robot_position)
            moments.append(Moment(robot, after.robot_velocity, after.robot_heading, humans, after.human_velocities))
        else:
            x, y, theta, v, _ = trace[k * ticks]
            moments.append(Moment(np.array([x, y]), np.array([v * math.cos(theta), v * math.sin(theta)]),
                                  wrap_angle(theta), humans, after.human_velocities))
    moments.append(_moment(after))
    return moments


@dataclasses.dataclass(frozen=True)
class SeenView:
    """What the robot perceived at its latest scan, in the world frame as it
    believes it (placed with the pose estimate, like everything downstream):

    ``scan_origin`` (2,) and ``scan_heading`` the estimated sensor pose;
    ``hits`` (M, 2) the finite LiDAR hits; ``tracks`` the confirmed tracks
    (``Tracks``: ids, positions, velocities); ``slots`` (N,) the track id in
    each observation slot (``EMPTY`` when masked) and ``mask`` (N,) the slots
    that hold one. This is the newest sample: with an observation delay the
    policy acts on an older one. Read-only views: copy to keep.
    """

    scan_origin: np.ndarray
    scan_heading: float
    hits: np.ndarray
    tracks: Tracks
    slots: np.ndarray
    mask: np.ndarray


class PoseError:
    """Error (x, y, θ) of the robot's pose estimate: each component a
    stationary OU process, sampled every ``period`` seconds."""

    def __init__(self, config: PoseErrorConfig, period: float) -> None:
        self.sigma = np.array([config.position_sigma, config.position_sigma, config.heading_sigma])
        self.decay = math.exp(-period / config.correlation_time)
        self._innovation = (math.sqrt(1.0 - self.decay * self.decay) * self.sigma).tolist()  # σ of each step's noise
        self.value = np.zeros(3)

    def reset(self, rng: np.random.Generator) -> np.ndarray:
        self.value = self.sigma * rng.standard_normal(3)  # from the stationary distribution
        return self.value

    def advance(self, rng: np.random.Generator) -> np.ndarray:
        # In Python floats: numpy's elementwise arithmetic, without its per-call cost.
        a, fresh = self.decay, rng.standard_normal(3).tolist()
        self.value = np.array([a * v + s * z for v, s, z in zip(self.value.tolist(), self._innovation, fresh)])
        return self.value


def assign_slots(slots: np.ndarray, track_ids: np.ndarray, track_positions: np.ndarray,
                 robot_position: np.ndarray) -> np.ndarray:
    """New slot contents (track id or EMPTY) from the previous ``slots`` (N,)
    and the live tracks: the N nearest tracks stay, in their slots if they had
    one; newcomers take the lowest free slots, nearest first. (Python sets:
    a dozen tracks are cheaper so than with numpy's set routines.)"""
    n = len(slots)
    d = track_positions - robot_position
    d *= d
    kept = track_ids.take((d[:, 0] + d[:, 1]).argsort(kind="stable")[:n]).tolist()  # nearest first
    keep = set(kept)
    new = [slot if slot in keep else EMPTY for slot in slots.tolist()]
    placed = set(new)
    free = iter([i for i, slot in enumerate(new) if slot == EMPTY])
    for track in kept:
        if track not in placed:
            new[next(free)] = track
    return np.array(new, dtype=np.int64)


class Sensing:
    """The observation's view of the world for one env (see the module doc).

    Call ``begin(case_seed)`` before the world's reset, ``started(state)``
    after it, ``stepped(before, after)`` after each world step; then
    ``observation()`` and ``info()``.
    """

    def __init__(self, config: EnvConfig, world) -> None:
        self.config = config
        self.world = world
        self.perception = perception = config.perception
        dt, scan = config.dt, config.scan_period
        delay_scans = whole_periods(config.observation_delay, scan, "observation_delay")
        steps = config.observation_delay / dt
        fine = perception is not None or abs(steps - round(steps)) > 1e-9
        if fine:
            self.samples_per_step = whole_periods(dt, scan, "dt")
            delay = delay_scans
        else:
            self.samples_per_step, delay = 1, round(config.observation_delay / dt)
        self.sample_period = dt / self.samples_per_step
        n = config.n_humans
        radii = np.concatenate([[config.robot_body_radius], np.full(n, config.human.radius)])
        # Ground truth once per control step without delay (the protocol):
        # the plain rolling history, and the step's state recorded as it is.
        self._truth_per_step = perception is None and self.samples_per_step == 1 and delay == 0
        if self._truth_per_step:
            self.timeline = RollingHistory(n, config.history_len, radii, dt)
        else:
            self.timeline = ViewTimeline(n, config.history_len, self.samples_per_step, delay, dt, radii,
                                         fixed_identities=perception is None)
        self._truth_ids = np.arange(n)
        self._hooked = fine and hasattr(world, "add_frame_hook")
        self._hook = None  # the world's handle, while hooked
        self._lidar = None
        self._last_scan = None  # (origin, heading, hit points) of the latest scan, estimated frame
        # Scans cast and not yet detected and tracked (``_flush``): (beams hit,
        # their points, origin, heading, (moment, pose error) where the scan
        # ends a sample, else None).
        self._pending = []
        if perception is not None:
            self.lidar_config = perception.lidar
            self.detection_config = dataclasses.replace(perception.detection, human_radius=config.human.radius)
            self.tracker = Tracker(perception.tracker)
            self.metrics = TrackingMetrics(perception.match_radius)
            self.pose_error = PoseError(perception.pose_error, self.sample_period)
            self._radii = np.full(n, config.human.radius)
            self._slots = np.full(n, EMPTY)
            self._slotted = None  # the track ids the slots hold, all of them, while they are at most N
            self._tracks = None
            if self._hooked:
                from mjcrowd.perception.lidar import MujocoLidar

                scene = world.scene
                self._lidar = MujocoLidar(scene.model, scene.data, perception.lidar, scene.robot_body_id,
                                          robot=scene.robot)
        # The compiled pipeline (mjcrowd.perception.kernels): loaded at an
        # episode's start with MJCROWD_JIT=1, else once the process has run
        # enough control steps with perception (jit.worth_compiling).
        self._kernels = None
        self._compilable = perception is not None and jit.enabled()
        self.rng = np.random.default_rng(0)
        self._obstacles = None
        self._warming = False
        self._due = 0
        if self._hooked:  # now, so that hooks added later (a video) run after the scan
            self._hook = world.add_frame_hook(self._on_frame, self.sample_period)

    # -- episode ---------------------------------------------------------------

    def begin(self, case_seed: int, obstacles=None) -> None:
        """A new episode: the case seed's noise stream and the scenario's
        static obstacles (an ``ObstacleMap``, or None: none), which the scan
        sees and the robot's map filters out of the detections."""
        self._obstacles = obstacles if obstacles is not None and len(obstacles) else None
        if self._compilable and jit.worth_compiling("perception"):
            self._load_kernels()
        self.timeline.reset()
        self.rng = np.random.default_rng([PERCEPTION_STREAM, int(case_seed) % 2**64])
        if self.perception is not None:
            self.tracker.reset()
            self.metrics.reset()
            self._slots[:] = EMPTY
            self._slotted = None  # the track ids the slots hold, all of them, while they are at most N
            self._tracks = None
            self._last_scan = None
            self._pending = []
            self.pose_error.reset(self.rng)
            self._first_scan = True
        if self._hooked and self._hook is None:  # after close()
            self._hook = self.world.add_frame_hook(self._on_frame, self.sample_period)
        self._warming = True

    def _load_kernels(self) -> None:
        """Switch the scan, detection and tracker to their kernels (imports numba,
        loads or compiles them) if they pass their self-check."""
        from mjcrowd.perception import kernels

        self._compilable = False  # decided once
        if not kernels.self_check():
            return
        self.tracker.use_kernels(kernels)
        if self._lidar is not None:
            self._lidar.use_kernels(kernels)
        self._kernels = kernels

    def started(self, state) -> None:
        """After the world's reset: sample 0 (in the MuJoCo world the hook took it)."""
        if not self._hooked:
            self._sample(_moment(state))
        if self._pending:
            self._flush()
        self._warming = False
        self._due = 1
        self._expect()

    def stepped(self, before, after) -> None:
        self._due += self.samples_per_step
        if self._compilable:
            jit.STEPS["perception"] += 1
        if self._truth_per_step:
            self.timeline.record(after.robot_position, after.robot_velocity, after.robot_heading,
                                 after.human_positions, after.human_velocities, self._truth_ids)
        elif not self._hooked:
            if self.samples_per_step == 1:
                self._sample(_moment(after))
            else:
                for moment in kinematic_moments(self.world, before, after, self.samples_per_step):
                    self._sample(moment)
        if self._pending:
            self._flush()
        self._expect()
        if self.perception is not None:
            sensor = after.robot_position  # the slice's origin, within mm of it
            self.metrics.update(after.human_positions, after.human_velocities,
                                in_range(sensor, after.human_positions, self.lidar_config.max_range), self._tracks)

    def observation(self) -> dict[str, np.ndarray]:
        vectors, mask, heading = self.timeline.vectors()
        return {"robot": vectors[0], "humans": vectors[1:], "humans_mask": mask,
                "heading": np.array([wrap_angle(heading)]), "yaw_rate": np.array([self.timeline.yaw_rate()])}

    def info(self) -> dict | None:
        """The episode's tracking totals so far (None with ground truth)."""
        return None if self.perception is None else self.metrics.totals()

    def seen(self) -> SeenView | None:
        """What the robot perceived at its latest scan (``SeenView``); None
        with ground truth or before the first scan since ``begin``."""
        if self.perception is None:
            return None
        self._flush()  # mid-step (a video's frame hook): the scans so far
        if self._last_scan is None or self._tracks is None:
            return None
        origin, heading, points = self._last_scan
        return SeenView(origin, heading, points, self._tracks, self._slots,
                        self._slots != EMPTY)

    def close(self) -> None:
        if self._hook is not None:
            self.world.remove_frame_hook(self._hook)
            self._hook = None

    # -- samples ---------------------------------------------------------------

    def _expect(self) -> None:
        if self.timeline.count != self._due:
            raise RuntimeError(
                f"perception took {self.timeline.count} samples where {self._due} were due: was its MuJoCo "
                "frame hook (which feeds the LiDAR) removed from the world?"
            )

    def _on_frame(self, _time: float) -> None:
        scene = self.world.scene
        if self.perception is None:
            self._sample(Moment(scene.robot_position(), scene.robot_velocity(), scene.robot_heading(),
                                scene.human_positions(), scene.human_velocities()))
        else:  # the truth of the humans is only needed to score, at the step's end
            self._sample(Moment(scene.robot_position(), scene.robot_velocity(), scene.robot_heading(), None, None))

    def _sample(self, moment: Moment) -> None:
        if self.perception is None:
            self.timeline.record(moment.robot_position, moment.robot_velocity, moment.robot_heading,
                                 moment.human_positions, moment.human_velocities, self._truth_ids)
            return
        scans = self.perception.warmup_scans if self._warming else 1
        for k in range(scans):
            error = self.pose_error.value if self._first_scan else self.pose_error.advance(self.rng)
            self._first_scan = False
            self._scan(moment, error, ends_sample=k == scans - 1)

    def _scan(self, moment: Moment, error: np.ndarray, ends_sample: bool) -> None:
        """Cast the scan now (the noise is drawn now, in stream order) and
        queue its hits for ``_flush``."""
        lidar = self.lidar_config
        if self._lidar is not None:
            self._lidar.scan(self.rng)
            origin, heading = self._lidar.origin, self._lidar.heading
            beams, values = self._lidar.hits()
        else:
            origin, heading = moment.robot_position, moment.robot_heading
            ranges = scan_discs(origin, heading, moment.human_positions, self._radii, lidar, self.rng,
                                self._obstacles)
            beams = np.isfinite(ranges).nonzero()[0]
            values = ranges.take(beams)
        self._pending.append((beams, values, origin + error[:2], float(heading + error[2]),
                              (moment, error) if ends_sample else None))

    def _flush(self) -> None:
        """Detect and track the queued scans, in order, and record their
        samples: the detection of a control step's scans is one batch (its
        numpy calls are the cost, not its arithmetic); the tracker takes
        them one by one."""
        pending, self._pending = self._pending, []
        if not pending:
            return
        n = self.lidar_config.n_beams
        counts = [len(scan[0]) for scan in pending]
        scans = np.arange(len(pending)).repeat(counts)
        beams = np.concatenate([scan[0] for scan in pending])
        origins = np.array([scan[2] for scan in pending])
        # beam_points' floats at the hits, every scan at once: the directions
        # are beam_directions' matrix product, one slice per scan.
        turns = np.array([[[c, s], [-s, c]] for c, s in ((math.cos(scan[3]), math.sin(scan[3])) for scan in pending)])
        directions = np.matmul(unit_directions(n), turns).reshape(-1, 2)
        values = np.concatenate([scan[1] for scan in pending])
        if self._kernels is not None:
            points = self._kernels.place_points(values, beams, scans, directions, origins, n)
        else:
            points = values[:, None] * directions.take(scans * n + beams, axis=0)
            points += origins.take(scans, axis=0)
        detection = self.detection_config
        if detection.method == "jump":
            # The map's walls are not people: their hits never reach the clusterer.
            found = detect_scans(beams, points, scans, origins, n, detection, self._obstacles,
                                 kernels=self._kernels)
        else:
            bounds = np.cumsum([0, *counts]).tolist()
            found = [detect(drop_map_hits(points[a:b], self._obstacles, detection.map_filter_distance, origin,
                                          detection.map_filter_per_metre), origin, detection)
                     for a, b, origin in zip(bounds[:-1], bounds[1:], origins)]
        for (*_, sample), detections in zip(pending, found):
            tracks = self.tracker.step(detections.centres)
            if sample is not None:
                self._record(*sample, tracks)
        self._last_scan = (origins[-1], pending[-1][3], points[len(points) - counts[-1]:])

    def _record(self, moment: Moment, error: np.ndarray, tracks: Tracks) -> None:
        """The sample of ``moment`` as perceived: pose estimate and tracks in slots."""
        self._tracks = tracks
        ids = tracks.ids.tolist()
        if ids != self._slotted:
            # The tracks changed (or more than N compete for the slots by distance):
            # assign anew. Otherwise every track keeps its slot, as assign_slots would.
            self._slots = slots = assign_slots(self._slots, tracks.ids, tracks.positions,
                                               moment.robot_position + error[:2])
            self._filled = filled = slots != EMPTY
            self._rows = tracks.ids.searchsorted(slots[filled])  # track ids are increasing
            self._slotted = ids if len(ids) <= len(slots) else None
        slots, filled, rows = self._slots, self._filled, self._rows
        positions = np.zeros((len(slots), 2))
        velocities = np.zeros((len(slots), 2))
        if len(rows):
            positions[filled] = tracks.positions.take(rows, axis=0)
            velocities[filled] = tracks.velocities.take(rows, axis=0)
        self.timeline.record(moment.robot_position + error[:2], moment.robot_velocity,
                             moment.robot_heading + error[2], positions, velocities, slots)
