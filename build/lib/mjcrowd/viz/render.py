"""Off-screen frames and videos of the MuJoCo world, with overlays.

Three layers:

- ``VideoRecorder``: any ``MjModel``/``MjData``, one camera (looked up by name
  or by suffix: ``chase`` finds ``scout_mini/chase``), frames on request,
  optionally encoded to H.264 as they come (imageio-ffmpeg ships its own ffmpeg).
- ``CrowdRenderer``: frames of a ``CrowdNavEnv``'s MuJoCo world at the
  physics' current time, overlays included: robot and human trails (capsules
  through points at least ``TRAIL_SPACING`` apart, a sphere at every whole
  second and at the newest point), the goal (a disc of the success radius and
  a flag) and the point the robot is tracking (a pin joined to the robot).
  With perception in the loop (``EnvConfig.perception``) also what the robot
  sees (``Perceived``): the latest scan's LiDAR hits, its tracks with their
  velocity, and the humans it has lost.
  ``CrowdNavEnv(render_mode="rgb_array").render()`` returns its frames.
- ``record_episode``: plays one case with
  ``mjcrowd.evaluation.rollout.run_episode`` and takes a frame every 1/fps
  seconds of simulated time from inside the steps, through a frame hook of
  the world (``MujocoWorld.add_frame_hook``; it runs after perception's, so
  a frame shows the scan of its own time when one is due): 25 frames per
  second of real time by default, although a control step lasts 0.25 s.

Importing this module selects the off-screen GL backend (``mjcrowd.viz.gl``)
before ``mujoco`` is imported. Quality presets (measured with
``benchmarks/render_fps.py``):

- ``"fast"`` (default): no multisampling (``offsamples = 0``), no shadows, no
  reflections, built-in meshes with 16 × 8 instead of 28 × 16 facets (the
  overlay geoms dominate the frame time in llvmpipe). Edges are aliased; Mesa's
  multisampling is both slow and the source of stray one-pixel dark lines
  (``assets/scout_mini/README.md``).
- ``"smooth"``: ``"fast"`` rendered at 2× and averaged down 2 × 2.
- ``"default"``: the model's own settings (multisampling, shadows, reflections).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path
from typing import Sequence

from mjcrowd.viz import gl

gl.select()

import mujoco  # noqa: E402  (after the backend is chosen)
import numpy as np  # noqa: E402

from mjcrowd.evaluation.rollout import run_episode  # noqa: E402
from mjcrowd.policies.base import Policy  # noqa: E402
from mjcrowd.viz.plots import HUMAN_COLORS, ROBOT_COLOR  # noqa: E402

QUALITIES = ("fast", "smooth", "default")
_SUPERSAMPLE = {"fast": 1, "smooth": 2, "default": 1}
VIDEO_FPS = 25.0  # record_episode's default: a frame every 40 ms of simulated time

# Overlay look (metres, RGBA).
TRAIL_HEIGHT = 0.02  # above the floor
TRAIL_SPACING = 0.2  # s: a frame at least this long after the trail's last point adds one
ROBOT_TRAIL_RADIUS = 0.05
HUMAN_TRAIL_RADIUS = 0.03
MARK_SCALE = 1.6  # time-mark spheres on the trails: this × the trail radius
# Built-in meshes for the "fast"/"smooth" presets (MuJoCo's defaults: 28, 16).
# Overlay spheres and capsules dominate the frame time in llvmpipe (~0.1 ms
# each at the defaults); 16 × 8 halves it and still looks round at 640×480.
FAST_SLICES, FAST_STACKS = 16, 8
GOAL_RGBA = (0.9, 0.1, 0.1, 0.45)
GOAL_FLAG_RGBA = (0.9, 0.1, 0.1, 1.0)
GOAL_FLAG_HEIGHT = 1.0
TARGET_RGBA = (0.0, 0.85, 1.0, 1.0)
TARGET_RADIUS = 0.07
# The target is a pin: the robot covers its next point (0.25 m ahead, inside
# the 0.6 m chassis), so the head floats this far above the robot's top
# (RobotSpec.height; the SCOUT MINI's 0.245 m puts it at 0.4 m).
TARGET_CLEARANCE = 0.155
TARGET_HEIGHT = 0.4  # the pin's default height (an Overlay without a robot)
# What the robot sees (perception on): one layer above the humans' heads
# (1.79 m), where the top-down camera sees all of it, in the world frame as
# the robot believes it (the pose estimate's error shifts it).
SEEN_HEIGHT = 1.85
# Colours apart from the humans' (tab10) and the robot's (amber).
HIT_RADIUS = 0.03
HIT_RGBA = (1.0, 1.0, 1.0, 1.0)
SCAN_ORIGIN_RGBA = (1.0, 1.0, 1.0, 1.0)
TRACK_RADIUS = 0.1
TRACK_RGBA = (1.0, 0.0, 1.0, 1.0)  # a track in one of the policy's slots
UNSLOTTED_TRACK_RGBA = (0.6, 0.6, 0.6, 1.0)  # confirmed, but not among the N nearest
VELOCITY_ARROW_SECONDS = 1.0  # the arrow ends where the track will be in this long
ARROW_WIDTH = 0.07  # MuJoCo's arrow shaft is thinner: narrower ones lose it at 640 × 480
LOST_RADIUS = 0.42  # a ring around the human (0.3 m disc), of LOST_SEGMENTS capsules
LOST_SEGMENTS = 12
LOST_RGBA = (1.0, 0.0, 0.0, 1.0)
_EPS = 1e-9  # s, for comparing accumulated physics times
_IDENTITY = np.eye(3).ravel()


def find_camera(model: mujoco.MjModel, name: str) -> int:
    """Camera id by exact name, else by the suffix ``/name`` (dm_control
    prefixes attached models' names, e.g. ``scout_mini/chase``)."""
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) or "" for i in range(model.ncam)]
    if name in names:
        return names.index(name)
    matches = [i for i, n in enumerate(names) if n.endswith("/" + name)]
    if len(matches) == 1:
        return matches[0]
    if matches:
        raise ValueError(f"camera {name!r} is ambiguous: {', '.join(names[i] for i in matches)}")
    raise ValueError(f"no camera {name!r} in the model; it has: {', '.join(names) or 'none'}")


def _rgba(color) -> np.ndarray:
    rgba = np.ones(4, dtype=np.float32)
    rgba[: len(color)] = color
    return rgba


@dataclasses.dataclass
class Perceived:
    """What the robot perceived at its latest scan (world frame as it
    believes it, metres): ``scan_origin`` (2,), LiDAR ``hits`` (M, 2),
    ``tracks`` (K, 2) and ``track_velocities`` (K, 2) of the confirmed
    tracks, ``in_view`` (K,) those in the policy's slots, and ``lost`` (L, 2)
    the true positions of the humans no track in view is within the match
    radius of (``PerceptionConfig.match_radius``)."""

    scan_origin: np.ndarray
    hits: np.ndarray
    tracks: np.ndarray
    track_velocities: np.ndarray
    in_view: np.ndarray
    lost: np.ndarray

    @classmethod
    def of(cls, seen, human_positions: np.ndarray, match_radius: float) -> Perceived:
        """From a ``mjcrowd.env.perceived.SeenView`` and the true human positions (N, 2)."""
        tracks = seen.tracks
        in_view = np.isin(tracks.ids, seen.slots[seen.mask])
        positions = tracks.positions[in_view]
        d = human_positions[:, None, :] - positions[None, :, :]
        tracked = ((d ** 2).sum(axis=2) <= match_radius ** 2).any(axis=1)
        return cls(seen.scan_origin.copy(), seen.hits.copy(), tracks.positions.copy(), tracks.velocities.copy(),
                   in_view, human_positions[~tracked].copy())


@dataclasses.dataclass
class Overlay:
    """What to draw on top of the scene in one frame (world frame, metres).

    ``robot_trail``: (K, 2) past robot positions, oldest first.
    ``human_trails``: (K, N, 2) past human positions.
    ``marks``: indices of the trail points that get a sphere (the newest
    always does).
    ``goal``: (2,) robot goal, drawn as a disc of radius ``goal_radius``.
    ``target``: (2,) the next position point the robot is heading to, joined
    to ``robot_position`` when that is given.
    ``perceived``: what the robot sees (``Perceived``), with perception on.
    """

    robot_trail: np.ndarray | None = None
    human_trails: np.ndarray | None = None
    marks: Sequence[int] = ()
    goal: np.ndarray | None = None
    goal_radius: float = 0.3
    target: np.ndarray | None = None
    robot_position: np.ndarray | None = None
    human_colors: Sequence = HUMAN_COLORS
    robot_color: Sequence = ROBOT_COLOR
    label: str = ""  # text stamped in the top-left corner, e.g. the time
    perceived: Perceived | None = None
    target_height: float = TARGET_HEIGHT  # m; CrowdRenderer: the robot's top + TARGET_CLEARANCE


class VideoRecorder:
    """Renders frames of ``model``/``data`` from one camera; writes an MP4.

    With ``path`` every ``add_frame`` is encoded straight to the file (H.264,
    yuv420p, ``fps`` frames per second); without it frames are kept in
    ``frames``. Always ``close()`` (or use ``with``): it frees the GL context
    and finishes the file. The model's visual settings are changed only while
    the GL context is made, and restored.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        camera: str | int = "top_down",
        *,
        width: int = 640,
        height: int = 480,
        path: str | Path | None = None,
        fps: float = VIDEO_FPS,
        quality: str = "fast",
        max_geom: int = 10_000,
    ) -> None:
        if quality not in QUALITIES:
            raise ValueError(f"unknown quality {quality!r}; choose one of {', '.join(QUALITIES)}")
        if width < 16 or height < 16 or width % 2 or height % 2:
            raise ValueError(f"width and height must be even and >= 16 (H.264), got {width}×{height}")
        if not (fps > 0 and math.isfinite(fps)):
            raise ValueError(f"fps must be positive, got {fps!r}")
        self.model, self.data = model, data
        self.width, self.height, self.fps, self.quality = width, height, float(fps), quality
        self.camera_id = camera if isinstance(camera, int) else find_camera(model, camera)
        self.camera_name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, self.camera_id)
        self._supersample = s = _SUPERSAMPLE[quality]
        self.frames: list[np.ndarray] = []
        self.frames_written = 0
        self.path = Path(path) if path is not None else None
        self._writer = self._canvas = self._font = None
        self._warned_full = False

        self._scene = mujoco.MjvScene(model, maxgeom=max_geom)
        self._option = mujoco.MjvOption()
        self._camera = mujoco.MjvCamera()
        self._camera.type, self._camera.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, self.camera_id
        # Read when the GL context is made: set them for its creation only.
        q = model.vis.quality
        saved = (q.offsamples, q.numslices, q.numstacks)
        try:
            if quality != "default":
                q.offsamples, q.numslices, q.numstacks = 0, FAST_SLICES, FAST_STACKS
            self._canvas = gl.Canvas(model, width * s, height * s)
        finally:
            q.offsamples, q.numslices, q.numstacks = saved
        self.backend = self._canvas.backend
        self.gl_renderer = self._canvas.renderer_name()
        if quality != "default":
            self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
            self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False

        if self.path is not None:
            import imageio_ffmpeg

            self.path.parent.mkdir(parents=True, exist_ok=True)
            try:
                self._writer = imageio_ffmpeg.write_frames(
                    str(self.path), (width, height), fps=self.fps, codec="libx264",
                    pix_fmt_in="rgb24", pix_fmt_out="yuv420p", quality=8, macro_block_size=16,
                )
                self._writer.send(None)  # start ffmpeg
            except Exception:
                self.close()
                raise

    # -- frames --------------------------------------------------------------

    def render(self, overlay: Overlay | None = None) -> np.ndarray:
        """The current state as an (height, width, 3) uint8 image."""
        if self._canvas is None:
            raise RuntimeError("VideoRecorder is closed")
        scene = self._scene
        mujoco.mjv_updateScene(self.model, self.data, self._option, None, self._camera,
                               mujoco.mjtCatBit.mjCAT_ALL, scene)
        if overlay is not None:
            self._draw(scene, overlay)
        image = self._canvas.render(scene)
        s = self._supersample
        if s > 1:
            h, w = self.height, self.width
            total = image.reshape(h, s, w, s, 3).sum(axis=(1, 3), dtype=np.uint32)
            image = ((total + s * s // 2) // (s * s)).astype(np.uint8)
        if overlay is not None and overlay.label:
            image = self._stamp(image, overlay.label)
        return image

    def add_frame(self, overlay: Overlay | None = None) -> np.ndarray:
        """Render a frame and write it (or keep it in ``frames``)."""
        image = self.render(overlay)
        if self._writer is not None:
            self._writer.send(np.ascontiguousarray(image))
        else:
            self.frames.append(image)
        self.frames_written += 1
        return image

    def close(self) -> None:
        if self._canvas is not None:
            self._canvas.close()
            self._canvas = None
        if self._writer is not None:
            writer, self._writer = self._writer, None
            writer.close()

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass

    # -- overlays ------------------------------------------------------------

    def _geom(self, scene, type_, size, pos, rgba, mat=None):
        if scene.ngeom >= scene.maxgeom:
            if not self._warned_full:
                warnings.warn(f"scene is full ({scene.maxgeom} geoms); overlay geoms dropped", stacklevel=3)
                self._warned_full = True
            return None
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom, type_, np.asarray(size, dtype=float), np.asarray(pos, dtype=float),
            _IDENTITY if mat is None else mat, _rgba(rgba),
        )
        geom.category = mujoco.mjtCatBit.mjCAT_DECOR
        scene.ngeom += 1
        return geom

    def _segment(self, scene, a, b, radius, rgba) -> None:
        if (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2 < 1e-12:
            return
        geom = self._geom(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, (radius, 0, 0), a, rgba)
        if geom is not None:
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, np.asarray(a, float), np.asarray(b, float))

    def _trail(self, scene, points: np.ndarray, radius: float, rgba, marks: Sequence[int]) -> None:
        z = TRAIL_HEIGHT + radius
        xyz = [(float(x), float(y), z) for x, y in points]
        for a, b in zip(xyz[:-1], xyz[1:]):
            self._segment(scene, a, b, radius, rgba)
        mark = radius * MARK_SCALE
        for k in sorted(set(marks) | {len(xyz) - 1}):
            if 0 <= k < len(xyz):
                self._geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, (mark, mark, mark), xyz[k], rgba)

    def _arrow(self, scene, a, b, width, rgba) -> None:
        if (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2 < 1e-6:
            return
        geom = self._geom(scene, mujoco.mjtGeom.mjGEOM_ARROW, (width, width, 1.0), a, rgba)
        if geom is not None:
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, width, np.asarray(a, float), np.asarray(b, float))

    def _draw_perceived(self, scene, seen: Perceived) -> None:
        sphere, cylinder = mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CYLINDER
        z = SEEN_HEIGHT
        angles = np.linspace(0.0, 2 * math.pi, LOST_SEGMENTS + 1)
        ring = (LOST_RADIUS * np.column_stack((np.cos(angles), np.sin(angles)))).tolist()
        for x, y in np.asarray(seen.lost, dtype=float).tolist():
            points = [(x + dx, y + dy, z) for dx, dy in ring]
            for a, b in zip(points[:-1], points[1:]):
                self._segment(scene, a, b, 0.03, LOST_RGBA)
        ox, oy = (float(v) for v in seen.scan_origin)
        self._geom(scene, cylinder, (0.06, 0.01, 0), (ox, oy, z), SCAN_ORIGIN_RGBA)
        hit = (HIT_RADIUS,) * 3
        for x, y in np.asarray(seen.hits, dtype=float).tolist():
            self._geom(scene, sphere, hit, (x, y, z), HIT_RGBA)
        tracks = np.asarray(seen.tracks, dtype=float).tolist()
        ahead = np.asarray(seen.tracks) + VELOCITY_ARROW_SECONDS * np.asarray(seen.track_velocities)
        for (x, y), (ex, ey), in_view in zip(tracks, ahead.tolist(), np.asarray(seen.in_view).tolist()):
            rgba = TRACK_RGBA if in_view else UNSLOTTED_TRACK_RGBA
            self._geom(scene, cylinder, (TRACK_RADIUS, 0.01, 0), (x, y, z + 0.01), rgba)
            self._arrow(scene, (x, y, z + 0.02), (ex, ey, z + 0.02), ARROW_WIDTH, rgba)

    def _draw(self, scene, overlay: Overlay) -> None:
        sphere, cylinder = mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CYLINDER
        if overlay.goal is not None:
            gx, gy = (float(v) for v in overlay.goal)
            # mjv_initGeom takes MJCF-style sizes: a cylinder is (radius, half-height).
            self._geom(scene, cylinder, (overlay.goal_radius, 0.004, 0), (gx, gy, 0.006), GOAL_RGBA)
            self._geom(scene, cylinder, (0.015, GOAL_FLAG_HEIGHT / 2, 0), (gx, gy, GOAL_FLAG_HEIGHT / 2), GOAL_FLAG_RGBA)
            self._geom(scene, sphere, (0.08, 0.08, 0.08), (gx, gy, GOAL_FLAG_HEIGHT), GOAL_FLAG_RGBA)
        if overlay.human_trails is not None:
            trails = np.asarray(overlay.human_trails, dtype=float)
            colors = overlay.human_colors
            for i in range(trails.shape[1]):
                self._trail(scene, trails[:, i], HUMAN_TRAIL_RADIUS, colors[i % len(colors)], overlay.marks)
        if overlay.robot_trail is not None:
            self._trail(scene, np.asarray(overlay.robot_trail, dtype=float), ROBOT_TRAIL_RADIUS,
                        overlay.robot_color, overlay.marks)
        if overlay.target is not None:
            tx, ty = (float(v) for v in overlay.target)
            z = overlay.target_height
            self._geom(scene, sphere, (TARGET_RADIUS,) * 3, (tx, ty, z), TARGET_RGBA)
            self._geom(scene, cylinder, (0.012, z / 2, 0), (tx, ty, z / 2), TARGET_RGBA)
            if overlay.robot_position is not None:
                rx, ry = (float(v) for v in overlay.robot_position)
                self._segment(scene, (rx, ry, z), (tx, ty, z), 0.02, TARGET_RGBA)
        if overlay.perceived is not None:
            self._draw_perceived(scene, overlay.perceived)

    def _stamp(self, image: np.ndarray, text: str) -> np.ndarray:
        from PIL import Image, ImageDraw, ImageFont

        if self._font is None:
            self._font = ImageFont.load_default(size=max(12, self.height // 24))
        picture = Image.fromarray(image)
        draw = ImageDraw.Draw(picture)
        margin = max(4, self.height // 60)
        draw.text((margin, margin), text, fill=(255, 255, 255), font=self._font,
                  stroke_width=2, stroke_fill=(0, 0, 0))
        return np.asarray(picture)


def _human_colors(model: mujoco.MjModel, n: int) -> list:
    """Each human's clothes colour from the model (``human_<i>/clothes``, as
    ``mjcrowd.worlds.scene`` builds it), else the plots' palette."""
    colors = []
    for i in range(n):
        material = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, f"human_{i}/clothes")
        if material < 0:
            return list(HUMAN_COLORS)
        colors.append(tuple(float(c) for c in model.mat_rgba[material][:3]) + (1.0,))
    return colors


def mujoco_world(env):
    """The env's world, which must be the MuJoCo one (it has a scene to render)."""
    world = env.unwrapped.world
    if not (hasattr(world, "model") and hasattr(world, "scene")):
        raise ValueError(
            f"rendering needs the MuJoCo world (world='mujoco'); {type(world).__name__} has no scene to "
            "render. For the holonomic world plot the trajectory with mjcrowd.viz.plots.plot_trajectory."
        )
    return world


def _seen(env):
    """What the env's robot perceived at its latest scan (``SeenView``), None
    without perception."""
    seen = getattr(env, "seen", None)
    return None if seen is None else seen()


class CrowdRenderer:
    """Frames of a ``CrowdNavEnv``'s MuJoCo world with the overlays, at the
    physics' current time (after a reset or a step, or inside a step from the
    world's frame hook). With perception on (and ``show_perception``) the
    frames also show what the robot sees at its latest scan (``Perceived``).

    Each frame adds the current positions to the trails when at least
    ``TRAIL_SPACING`` has passed since their last point; a new episode (a new
    scenario, or time going back) starts them afresh. ``trail_seconds`` keeps
    only that much of them (None: the whole episode). Other arguments as for
    ``VideoRecorder``; with ``path`` use ``add_frame`` to write.
    """

    def __init__(self, env, camera: str = "top_down", *, width: int = 640, height: int = 480,
                 quality: str = "fast", path: str | Path | None = None, fps: float = VIDEO_FPS,
                 trail_seconds: float | None = None, show_target: bool = True,
                 show_perception: bool = True) -> None:
        self._env = env.unwrapped
        self._world = world = mujoco_world(env)
        self.recorder = VideoRecorder(world.model, world.data, camera, width=width, height=height, path=path,
                                      fps=fps, quality=quality)
        self._colors = _human_colors(world.model, world.n_humans)
        self._trail_seconds, self._show_target = trail_seconds, show_target
        perception = self._env.config.perception
        self._match_radius = None if perception is None or not show_perception else float(perception.match_radius)
        self._scenario = None
        self._times: list[float] = []
        self._robot: list[np.ndarray] = []
        self._humans: list[np.ndarray] = []

    @property
    def frames_written(self) -> int:
        return self.recorder.frames_written

    def render(self, caption: str = "") -> np.ndarray:
        """The current state as an (height, width, 3) uint8 frame."""
        return self.recorder.render(self.overlay(caption))

    def add_frame(self, caption: str = "") -> np.ndarray:
        """Render the current state and write it."""
        return self.recorder.add_frame(self.overlay(caption))

    def close(self) -> None:
        self.recorder.close()

    def __enter__(self) -> CrowdRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def overlay(self, caption: str = "") -> Overlay:
        """What a frame of the current state draws; updates the trails."""
        env, world = self._env, self._world
        scenario = getattr(env, "scenario", None)
        if scenario is None:
            raise RuntimeError("call reset() before rendering")
        time = float(world.data.time)
        robot, humans = world.scene.robot_position(), world.scene.human_positions()
        if scenario is not self._scenario or (self._times and time < self._times[-1] - _EPS):
            self._scenario = scenario
            self._times, self._robot, self._humans = [], [], []
        newest = not self._times or time >= self._times[-1] + TRAIL_SPACING - _EPS
        if newest:
            self._times.append(time)
            self._robot.append(robot)
            self._humans.append(humans)
        first = 0
        if self._trail_seconds is not None:
            start = time - self._trail_seconds - _EPS
            first = next((k for k, t in enumerate(self._times) if t >= start), len(self._times) - 1)
        times = self._times[first:]
        robot_trail, human_trails = self._robot[first:], self._humans[first:]
        if not newest:  # the trails end where the agents are now
            robot_trail, human_trails = robot_trail + [robot], human_trails + [humans]
        # A sphere on the first point at or after each whole second.
        marks = [k for k, t in enumerate(times)
                 if k + first == 0 or math.floor(t + _EPS) > math.floor(self._times[k + first - 1] + _EPS)]
        target = world.target if self._show_target else None
        seen = None if self._match_radius is None else _seen(env)
        return Overlay(
            robot_trail=np.array(robot_trail), human_trails=np.array(human_trails), marks=marks,
            goal=scenario.robot_goal, goal_radius=float(env.config.robot.radius),
            target=None if target is None else np.array(target), robot_position=robot,
            human_colors=self._colors, label=f"t = {time:.2f} s{caption}",
            perceived=None if seen is None else Perceived.of(seen, humans, self._match_radius),
            target_height=world.robot.height + TARGET_CLEARANCE,
        )


@dataclasses.dataclass
class Recording:
    """What ``record_episode`` made: the video, its frame count and rate, the
    episode's metrics record and the (WorldState, action) trajectory."""

    path: Path
    frames: int
    fps: float
    record: object  # mjcrowd.evaluation.metrics.EpisodeRecord
    trajectory: list


def frame_period(fps: float, tick_dt: float) -> float:
    """1/fps, checked to be a whole number of control ticks (frames come from between two ticks)."""
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps must be positive, got {fps!r}")
    ticks = 1.0 / (fps * tick_dt)
    if abs(ticks - round(ticks)) > 1e-6 or round(ticks) < 1:
        rates = ", ".join(f"{1 / (k * tick_dt):g}" for k in (1, 2, 4, 5, 10, 25))
        raise ValueError(f"fps must give a frame every whole number of {tick_dt * 1000:g} ms control ticks "
                         f"(e.g. {rates}); got {fps:g}")
    return round(ticks) * tick_dt


def record_episode(
    env,
    policy: Policy,
    seed: int,
    path: str | Path,
    camera: str = "top_down",
    fps: float | None = None,
    *,
    case: int = 0,
    width: int = 640,
    height: int = 480,
    quality: str = "fast",
    trail_seconds: float | None = None,
    show_target: bool = True,
    show_perception: bool = True,
) -> Recording:
    """Play the case drawn from ``seed`` (``run_episode``) and write an MP4.

    Frames are ``CrowdRenderer`` frames taken every 1/``fps`` seconds of
    simulated time: at the reset and then from inside the steps (the world's
    frame hook), plus the final state with the outcome. The video plays in
    real time: ``fps`` frames per second, ``VIDEO_FPS`` (25) by default; it
    must give a whole number of 10 ms control ticks per frame. ``camera`` is
    ``top_down`` or ``chase`` (found by suffix), or any camera of the model.
    With perception on (``EnvConfig.perception``) the frames show what the
    robot sees (``show_perception``; the frame hook runs after the LiDAR's).
    The episode is the same as without recording (the hook only reads).
    """
    world = mujoco_world(env)
    fps = VIDEO_FPS if fps is None else float(fps)
    period = frame_period(fps, world.tick_dt)
    path = Path(path)
    trajectory: list = []
    with CrowdRenderer(env, camera, width=width, height=height, quality=quality, path=path, fps=fps,
                       trail_seconds=trail_seconds, show_target=show_target,
                       show_perception=show_perception) as renderer:
        hook = world.add_frame_hook(lambda _time: renderer.add_frame(), period)
        try:
            record = run_episode(env, policy, seed, case=case, trajectory=trajectory)
        finally:
            world.remove_frame_hook(hook)
        renderer.add_frame(caption=f"  {record.outcome}")
        frames = renderer.frames_written
    return Recording(path=path, frames=frames, fps=fps, record=record, trajectory=trajectory)
