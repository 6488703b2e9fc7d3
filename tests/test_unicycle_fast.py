"""The fast unicycle ticks (issue 26) against today's ticks, bit for bit: the
reference is the code before the rewrite, op for op (tests/unicycle_reference.py).

Two levels: ``PointTracker.command`` call by call over random poses, twists,
targets and references (every branch: point and trajectory mode, forward and
reverse, the stop inside the goal tolerance, saturated integrals), and the
unicycle world's per-tick trace over random episodes of next points, for
both robots, with and without an actuation delay.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import dataclasses
import json
import math
import os
import struct
import subprocess
import sys

import numpy as np
import pytest

from mjcrowd.config import DEFAULT_ACTUATION_DELAY, EnvConfig
from mjcrowd.robots.kobuki.drive import tracking_config as kobuki_tracking
from mjcrowd.robots.scout_mini.tracking import TRACKER_OPTIONS, PidGains, PointTracker, TrackingConfig
from mjcrowd.scenarios import Scenario
from mjcrowd.worlds import make_world
from unicycle_reference import ReferencePointTracker, ReferenceUnicycle

SCOUT = TrackingConfig()
# Integrals on and clamped small, so the anti-windup and the clamp both act.
WITH_INTEGRALS = dataclasses.replace(
    SCOUT,
    distance=PidGains(kp=4.0, ki=3.0, kd=0.1, integral_limit=0.05),
    heading=PidGains(kp=8.0, ki=5.0, kd=0.1, integral_limit=0.2),
)
CONFIGS = {
    "scout_mini": SCOUT,
    "kobuki": kobuki_tracking(),
    "no-reverse": dataclasses.replace(SCOUT, allow_reverse=False),
    "turn-in-place": dataclasses.replace(SCOUT, **TRACKER_OPTIONS["turn-in-place"]),
    "integrals": WITH_INTEGRALS,
    "kobuki-integrals": dataclasses.replace(kobuki_tracking(), distance=WITH_INTEGRALS.distance,
                                            heading=WITH_INTEGRALS.heading),
    # No integral term and a zero clamp: the one case where the update still runs (a -0.0 can appear).
    "zero-limits": dataclasses.replace(SCOUT, distance=PidGains(kp=4.0, kd=0.1, integral_limit=0.0),
                                       heading=PidGains(kp=8.0, kd=0.1, integral_limit=0.0)),
}


def _bits(*values: float) -> bytes:
    """The floats' IEEE bytes: unlike ==, tells -0.0 from 0.0."""
    return struct.pack(f"{len(values)}d", *values)


def _random_calls(rng: np.random.Generator, calls: int):
    """(pose, twist, target, reference, speed) tuples of Python floats: a
    robot wandering near a target that jumps now and then, so the calls see
    the point ahead, behind, abeam, within the heading radius and within the
    goal tolerance, in point mode (reference None) and trajectory mode."""
    target = rng.uniform(-2.0, 2.0, 2)
    for k in range(calls):
        if k % 40 == 0:
            target = rng.uniform(-2.0, 2.0, 2)
        scale = rng.choice([0.005, 0.05, 0.5, 2.0])  # within tolerance .. far
        pose = (*(target + rng.uniform(-scale, scale, 2)), rng.uniform(-4.0, 4.0))
        twist = tuple(rng.uniform(-2.5, 2.5, 2))
        if rng.random() < 0.5:
            reference, speed = None, 0.0
        else:
            reference = tuple(map(float, target + rng.uniform(-0.3, 0.3, 2)))
            speed = float(rng.uniform(0.0, 1.5))
        yield tuple(map(float, pose)), tuple(map(float, twist)), tuple(map(float, target)), reference, speed


@pytest.mark.parametrize("name", list(CONFIGS))
def test_point_tracker_commands_are_the_references_bit_for_bit(name):
    config = CONFIGS[name]
    fast, reference = PointTracker(config), ReferencePointTracker(config)
    rng = np.random.default_rng(sum(map(ord, name)))
    stops = reversing = 0
    for k, (pose, twist, target, ref, speed) in enumerate(_random_calls(rng, 4000)):
        if k % 500 == 0:  # restart from a carried-in twist now and then
            fast.reset(twist)
            reference.reset(twist)
        got = fast.command(pose, twist, target, ref, speed)
        want = reference.command(pose, twist, target, ref, speed)
        assert _bits(*got) == _bits(*want) and all(type(value) is float for value in got), (k, got, want)
        assert fast.direction == reference.direction and _bits(*fast.last_command) == _bits(*want)
        # The loop state too: a 1-ulp integral can hide under a large command for a while.
        assert _bits(fast._distance_integral, fast._heading_integral) == _bits(
            reference._distance_integral, reference._heading_integral), k
        stops += ref is None and math.dist(pose[:2], target) <= config.goal_tolerance
        reversing += reference.direction < 0
    # Not vacuous: the stop and both directions were exercised.
    assert stops > 50
    assert 500 < reversing < 3500 if config.allow_reverse else reversing == 0


def test_point_tracker_takes_numpy_inputs_as_before():
    """test_control.py hands it numpy arrays: the same numbers as the reference."""
    fast, reference = PointTracker(SCOUT), ReferencePointTracker(SCOUT)
    rng = np.random.default_rng(3)
    for _ in range(500):
        pose, twist, target = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2)
        ref = rng.uniform(-3, 3, 2)
        assert _bits(*fast.command(pose, twist, target)) == _bits(*reference.command(pose, twist, target))
        assert _bits(*fast.command(pose, twist, target, ref, 0.7)) == _bits(
            *reference.command(pose, twist, target, ref, 0.7))


def _next_points(rng: np.random.Generator, start: np.ndarray, steps: int) -> list[tuple[float, float]]:
    """A policy's next points: mostly the env's 0.25 m reach in a drifting
    direction, sometimes a long jump (the limits bind) or standing still."""
    points, here, angle = [], np.array(start, dtype=float), 0.0
    for _ in range(steps):
        angle += rng.normal(0.0, 0.8)
        kind = rng.random()
        reach = 0.0 if kind < 0.1 else (rng.uniform(0.5, 1.5) if kind < 0.25 else rng.uniform(0.0, 0.25))
        here = here + reach * np.array([math.cos(angle), math.sin(angle)])
        points.append((float(here[0]), float(here[1])))
    return points


@pytest.mark.parametrize("robot", ["scout_mini", "kobuki"])
@pytest.mark.parametrize("delay", [0.0, DEFAULT_ACTUATION_DELAY])
@pytest.mark.parametrize("feedforward", [True, False])
def test_unicycle_world_trajectories_are_the_references_bit_for_bit(robot, delay, feedforward):
    base = EnvConfig(n_humans=1, world="unicycle", robot_model=robot)
    config = dataclasses.replace(base, tracking=dataclasses.replace(base.tracking, feedforward=feedforward),
                                 actuation_delay=delay)
    world = make_world("unicycle", config)
    rng = np.random.default_rng(11 + 7 * (robot == "kobuki") + 3 * bool(delay) + feedforward)
    speeds = []
    for episode in range(4):
        start, heading = rng.uniform(-3.0, 3.0, 2), float(rng.uniform(-math.pi, math.pi))
        world.reset(Scenario.from_positions(tuple(start), (5.0, 5.0), [(8.0, 8.0)], robot_heading=heading))
        reference = ReferenceUnicycle(ReferencePointTracker(config.tracking), config.tracking, world.dt,
                                      world.control_ticks, world.delay_ticks, (*map(float, start), heading))
        for point in _next_points(rng, start, 60):
            world.step(np.array(point), np.zeros((1, 2)))
            want = np.array(reference.step(point))
            assert world.last_step_trace.tobytes() == want.tobytes()  # bit for bit, signed zeros too
            speeds.append(want[:, 3])
        state = world.state
        x, y, theta = reference._pose
        assert _bits(*state.robot_position, state.robot_heading) == _bits(x, y, theta)
    # Not vacuous: the base drove both ways.
    speeds = np.concatenate(speeds)
    assert speeds.max() > 0.2 and speeds.min() < -0.2


# The compiled ticks (mjcrowd.jit, numba): the same numbers as the Python
# ticks above, bit for bit, and a build whose floats cannot depend on the CPU.

jit = pytest.importorskip("mjcrowd.jit")


@pytest.fixture
def eager(monkeypatch):
    """MJCROWD_JIT=1: a world loads its kernels at once (by default it waits
    for jit.WARM_STEPS steps in the process)."""
    monkeypatch.setenv(jit.ENV_VAR, "1")


def test_the_compiled_ticks_run_here(eager):
    """numba is a dependency: with MJCROWD_JIT=1 the worlds run the compiled ticks from the start."""
    from mjcrowd.jit_math import self_check

    assert jit.enabled() and self_check()
    assert make_world("unicycle", EnvConfig(n_humans=1, world="unicycle"))._kernels is not None


def test_by_default_a_world_switches_to_its_kernels_after_the_warm_steps(monkeypatch):
    """MJCROWD_JIT unset: the Python ticks (no numba) until the process has
    run jit.WARM_STEPS steps of the kind, then the kernels from the next
    episode's start; the episodes are the same either way."""
    if not jit.enabled():
        pytest.skip("the compiled ticks are off here (mjcrowd.jit.enabled)")
    monkeypatch.delenv(jit.ENV_VAR, raising=False)
    monkeypatch.setitem(jit.STEPS, "unicycle", jit.WARM_STEPS["unicycle"] - 3)
    config = EnvConfig(n_humans=2, world="unicycle")
    world, reference = make_world("unicycle", config), make_world("unicycle", config)
    reference._compilable = False  # the Python ticks throughout
    case = Scenario.from_positions((0.0, 0.0), (5.0, 5.0), [(1.0, 1.0), (-1.0, 2.0)])
    for episode in range(2):
        for w in (world, reference):
            w.reset(case)
        assert (world._kernels is not None) == (episode == 1)  # 3 steps short at the first start
        for step in range(5):
            point, velocities = np.array([0.2 * step, 0.15 * step]), np.full((2, 2), 0.1)
            got, want = world.step(point, velocities), reference.step(point, velocities)
            assert got.min_gap.tobytes() == want.min_gap.tobytes()
            assert world.last_step_trace.tobytes() == reference.last_step_trace.tobytes()
    assert reference._kernels is None


def _compiled():
    if not jit.enabled():
        pytest.skip("the compiled ticks are off here (mjcrowd.jit.enabled)")
    from mjcrowd.jit_math import hypot_many, self_check

    assert self_check()
    from mjcrowd.robots.scout_mini import tracking_kernels
    from mjcrowd.worlds import unicycle_kernels

    return hypot_many, tracking_kernels, unicycle_kernels


def test_compiled_hypot_is_math_hypot_bit_for_bit(eager):
    """CPython's hypot (not libm's, which differs in the last bit for ~0.6 % of these)."""
    hypot_many, _, _ = _compiled()
    rng = np.random.default_rng(5)
    pairs = [rng.uniform(-scale, scale, (20_000, 2)) for scale in (1e-320, 1e-310, 1e-6, 0.02, 1.0, 4.0, 30.0,
                                                                   1e200)]
    special = [0.0, -0.0, 1.0, -1.0, 5e-324, 1e-308, 1.7976931348623157e308, math.inf, -math.inf, math.nan]
    pairs.append(np.array([(a, b) for a in special for b in special]))
    pairs = np.concatenate(pairs)
    want = np.array([math.hypot(a, b) for a, b in pairs.tolist()])
    assert hypot_many(pairs).tobytes() == want.tobytes()


@pytest.mark.parametrize("name", list(CONFIGS))
def test_compiled_point_tracker_is_the_reference_bit_for_bit(name, eager):
    """``point_command`` call by call against the reference tracker, state included."""
    _, tracking_kernels, _ = _compiled()
    config = CONFIGS[name]
    reference = ReferencePointTracker(config)
    constants = tracking_kernels.tracker_constants(PointTracker(config))
    state = np.zeros(tracking_kernels.TRACKER_STATE)
    rng = np.random.default_rng(100 + sum(map(ord, name)))
    calls = list(_random_calls(rng, 4000))
    for chunk in range(0, len(calls), 500):  # restart from a carried-in twist now and then
        twist = calls[chunk][1]
        reference.reset(twist)
        tracking_kernels.read_state(reference, state)
        rows = np.array([(*pose, *tw, *target, ref is not None, *(ref or (0.0, 0.0)), speed)
                         for pose, tw, target, ref, speed in calls[chunk:chunk + 500]])
        got, states = tracking_kernels.point_commands(constants, state, rows)
        for k, (pose, tw, target, ref, speed) in enumerate(calls[chunk:chunk + 500]):
            want = reference.command(pose, tw, target, ref, speed)
            assert _bits(*got[k]) == _bits(*want), (chunk + k, got[k], want)
            assert _bits(*states[k]) == _bits(*want, reference._distance_integral, reference._heading_integral,
                                              float(reference.direction)), chunk + k


def _worlds(config):
    """The same world twice: the compiled ticks and the Python ones."""
    compiled, python = make_world("unicycle", config), make_world("unicycle", config)
    python._kernels, python._compilable = None, False
    return compiled, python


@pytest.mark.parametrize("robot, delay, feedforward, extras", [
    *[(robot, delay, feedforward, "") for robot in ("scout_mini", "kobuki")
      for delay in (0.0, DEFAULT_ACTUATION_DELAY) for feedforward in (True, False)],
    ("scout_mini", 0.0, True, "footprint shape"),  # the gaps from the chassis's box (numpy, the same trace)
    ("kobuki", DEFAULT_ACTUATION_DELAY, True, "obstacles"),  # the swept wall check on the trace
])
def test_compiled_unicycle_world_is_the_python_one_bit_for_bit(robot, delay, feedforward, extras, eager):
    """Trace, state, tracker and every robot-human (and wall) gap of random
    episodes with humans around the robot, and the episodes' poses against
    the reference ticks (tests/unicycle_reference.py) within 1e-9 m (they are equal)."""
    _compiled()
    from mjcrowd.obstacles import Circle, Segment

    base = EnvConfig(n_humans=4, world="unicycle", robot_model=robot, footprint=extras == "footprint shape",
                     footprint_shape=extras == "footprint shape")
    config = dataclasses.replace(base, tracking=dataclasses.replace(base.tracking, feedforward=feedforward),
                                 actuation_delay=delay)
    obstacles = (Segment((-4.0, -1.0), (4.0, -1.0)), Circle((1.0, 1.5), 0.3)) if extras == "obstacles" else ()
    compiled, python = _worlds(config)
    assert compiled._kernels is not None
    rng = np.random.default_rng(41 + 7 * (robot == "kobuki") + 3 * bool(delay) + feedforward)
    for episode in range(3):
        start, heading = rng.uniform(-3.0, 3.0, 2), float(rng.uniform(-math.pi, math.pi))
        humans = [tuple(start + rng.uniform(-1.5, 1.5, 2)) for _ in range(4)]
        scenario = Scenario.from_positions(tuple(start), (5.0, 5.0), humans, robot_heading=heading,
                                           obstacles=obstacles)
        for world in (compiled, python):
            world.reset(scenario)
        reference = ReferenceUnicycle(ReferencePointTracker(config.tracking), config.tracking, compiled.dt,
                                      compiled.control_ticks, compiled.delay_ticks, (*map(float, start), heading))
        for point in _next_points(rng, start, 40):
            velocities = rng.normal(0.0, 0.7, (4, 2))
            got = compiled.step(np.array(point), velocities)
            want = python.step(np.array(point), velocities)
            assert got.min_gap.tobytes() == want.min_gap.tobytes()
            assert _bits(got.obstacle_gap) == _bits(want.obstacle_gap) and got.contact == want.contact
            assert compiled.last_step_trace.tobytes() == python.last_step_trace.tobytes()
            assert compiled.last_step_targets.tobytes() == python.last_step_targets.tobytes()
            rows = np.array(reference.step(point))
            assert np.abs(compiled.last_step_trace[:, :2] - rows[:, :2]).max() <= 1e-9  # the bound
            for a, b in ((compiled.state, python.state),):
                assert a.robot_position.tobytes() == b.robot_position.tobytes()
                assert a.robot_velocity.tobytes() == b.robot_velocity.tobytes()
                assert _bits(a.robot_heading) == _bits(b.robot_heading)
                assert a.human_positions.tobytes() == b.human_positions.tobytes()
            ct, pt = compiled.tracker, python.tracker
            assert _bits(*ct.last_command, ct._distance_integral, ct._heading_integral) == _bits(
                *pt.last_command, pt._distance_integral, pt._heading_integral)
            assert ct.direction == pt.direction and type(ct.direction) is int


def test_compiled_min_gaps_are_closest_approach_bit_for_bit(eager):
    """The gap kernel against the world's numpy (closest_approach, the minimum over ticks),
    touching and crossing paths included."""
    _, _, unicycle_kernels = _compiled()
    from mjcrowd.geometry import closest_approach

    rng = np.random.default_rng(8)
    ticks = 25
    fractions = np.arange(ticks + 1) / ticks
    for n in (0, 1, 5, 10):
        for _ in range(50):
            trace = np.cumsum(rng.normal(0.0, 0.01, (ticks + 1, 5)), axis=0)
            positions = rng.uniform(-0.5, 0.5, (n, 2))
            step = rng.normal(0.0, 0.3, (n, 2))
            if n:
                step[0] = 0.0  # a human standing still
            reach = np.full(n, 0.6)
            humans = positions + fractions[:, None, None] * step
            relative = humans - trace[:, None, :2]
            centre = closest_approach(relative[:-1].reshape(-1, 2), relative[1:].reshape(-1, 2))
            want = np.minimum.reduce(centre.reshape(ticks, n)) - reach
            assert unicycle_kernels.min_gaps(trace, positions, step, fractions, reach).tobytes() == want.tobytes()


_ASM_CHECK = """
import json, re, sys
import numpy as np
from mjcrowd.config import EnvConfig
from mjcrowd.jit_math import hypot_many
from mjcrowd.scenarios import Scenario
from mjcrowd.worlds import make_world, mujoco_kernels, unicycle_kernels
for name in ("unicycle", "mujoco"):
    world = make_world(name, EnvConfig(n_humans=2, world=name))
    world.reset(Scenario.from_positions((0.0, 0.0), (5.0, 5.0), [(1.0, 1.0), (2.0, 0.0)]))
    world.step(np.array([0.2, 0.1]), np.zeros((2, 2)))
    assert world._kernels is not None, name
from mjcrowd import few_capsules
from mjcrowd.config import SocialForceConfig
from mjcrowd.humans.social_force import Walls
walls = Walls([[-2.0, 1.0, 2.0, 1.0, 0.05], [0.0, -1.0, 0.0, -1.0, 0.2]])
z = np.array([0.1 + 0.5j, 1.0 - 0.2j])
walls.keep_out(z, z, 0.25, 0.3, walls.force_and_outward(z, 0.3, SocialForceConfig())[1])
wall_terms, keep_out = walls._kernels()
swept = few_capsules._load_kernel()
swept(np.ones((1, 8)), 0.0, 0.0, 1.0, 1.0)
from mjcrowd.env.crowdnav import CrowdNavEnv
from mjcrowd.perception import kernels as perception_kernels
from mjcrowd.rungs import RUNGS
env = CrowdNavEnv(n_humans=5, **RUNGS["real"].env_kwargs())  # every perception kernel: the scan's and the tracker's
env.reset(seed=1000)
for _ in range(8):
    env.step(np.array([0.2, 0.1]))
assert env._sensing._kernels is not None
perception = [k for k in vars(perception_kernels).values() if getattr(k, "signatures", None)]
out = {}
for kernel in (hypot_many, unicycle_kernels.drive_step, unicycle_kernels.min_gaps, mujoco_kernels.controller_tick,
               wall_terms, keep_out, swept, *perception):
    assert kernel.signatures, kernel
    asm = "".join(kernel.inspect_asm().values())
    ir = "".join(kernel.inspect_llvm().values())
    assert "ret" in asm and "define" in ir, kernel
    out[kernel.__name__] = {
        "fma": len(re.findall(r"\\bvf(?:n)?m(?:add|sub)", asm)),
        "fast_flags": len(re.findall(r"\\b(?:fast|contract|reassoc|afn|nnan|ninf|arcp)\\b", ir)),
        "fmuladd": ir.count("llvm.fmuladd") + ir.count("llvm.fma."),
        "symbols": sorted(set(re.findall(r"movabsq\\s+\\$([A-Za-z_][\\w.]*)", asm))),
        "fastmath": kernel.targetoptions.get("fastmath", False),
    }
print(json.dumps(out))
"""

# What the kernels may call besides numba's runtime and the CPython API: scalar libm only.
_LIBM = {"sin", "cos", "sincos", "atan2", "asin", "pow", "fmod", "hypot", "sqrt", "exp"}


def test_compiled_kernels_hold_no_fma_and_no_vector_maths(tmp_path, eager):
    """What could make the compiled floats depend on the CPU: a multiply and
    an add contracted into an FMA (AVX2 and AVX-512 both have it), fast-math
    flags, or a vectorised maths library (SVML, libmvec). numba compiles
    without fastmath and LLVM's default fuses only fmuladd intrinsics, which
    numba never emits: no FMA, no flag, only scalar libm calls, in the IR and
    in this CPU's machine code. Compiled afresh in a subprocess (numba shows
    no assembly for kernels loaded from its cache)."""
    _compiled()
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), jit.ENV_VAR: "1"}
    done = subprocess.run([sys.executable, "-c", _ASM_CHECK], env=env, capture_output=True, text=True,
                          timeout=300, check=True)
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert set(report) >= {"hypot_many", "drive_step", "min_gaps", "controller_tick", "wall_terms", "keep_out",
                           "_piece_clearance", "cull_beams", "gather_hits", "place_points", "segment_centres",
                           "gate_inputs", "select", "finish"}
    for name, found in report.items():
        assert found["fma"] == found["fast_flags"] == found["fmuladd"] == 0 and not found["fastmath"], (name, found)
        # numba's runtime and its error paths: a shape mismatch's message formats integers (log10 counts digits).
        maths = {symbol for symbol in found["symbols"]
                 if not symbol.startswith(("NRT_", "Py", "_Py", "numba_", "_ZN", "__excinfo"))} - {"log10"}
        assert maths <= _LIBM | {"memcpy", "memset"}, (name, maths)
        assert not any("svml" in symbol or symbol.startswith("_ZGV") for symbol in found["symbols"]), name


def test_libm_sincos_is_sin_and_cos_bit_for_bit():
    """LLVM merges a sin and a cos of the same angle into one libm sincos call
    (the arc's mid-tick heading in ``drive_step``): glibc's sincos must give
    math.sin's and math.cos's doubles (the same code, the same CPU variant)."""
    libm = ctypes.CDLL(ctypes.util.find_library("m"))
    out_sin, out_cos = ctypes.c_double(), ctypes.c_double()
    libm.sincos.argtypes = [ctypes.c_double, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)]
    libm.sincos.restype = None
    rng = np.random.default_rng(9)
    angles = np.concatenate([rng.uniform(-scale, scale, 30_000) for scale in (1e-9, 0.02, 4.0, 100.0, 1e6)])
    for angle in [*angles.tolist(), 0.0, -0.0, math.pi, -math.pi, 1e300]:
        libm.sincos(angle, ctypes.byref(out_sin), ctypes.byref(out_cos))
        assert _bits(out_sin.value, out_cos.value) == _bits(math.sin(angle), math.cos(angle)), angle


_NO_CACHE_CHECK = """
import numpy as np
from mjcrowd import jit, jit_math
from mjcrowd.config import EnvConfig
from mjcrowd.scenarios import Scenario
from mjcrowd.worlds import make_world, unicycle_kernels
assert jit.enabled() and jit_math.self_check()
world = make_world("unicycle", EnvConfig(n_humans=1, world="unicycle"))
assert world._kernels is not None and unicycle_kernels.drive_step._cache.__class__.__name__ == "NullCache"
world.reset(Scenario.from_positions((0.0, 0.0), (5.0, 5.0), [(1.0, 1.0)]))
world.step(np.array([0.2, 0.1]), np.zeros((1, 2)))
print(world.last_step_trace[-1].tolist())
"""


def test_compiled_ticks_without_a_writable_cache(tmp_path, eager):
    """Installed where numba can write no cache (a read-only site-packages
    and home): numba refuses ``cache=True`` ("no locator available"), and
    the kernels compile in each process instead. Simulated by leaving numba
    only a locator that never applies (the zip-file one)."""
    _compiled()
    env = {**os.environ, "NUMBA_CACHE_LOCATOR_CLASSES": "ZipCacheLocator", jit.ENV_VAR: "1"}
    env.pop("NUMBA_CACHE_DIR", None)
    done = subprocess.run([sys.executable, "-c", _NO_CACHE_CHECK], env=env, capture_output=True, text=True,
                          timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert len(json.loads(done.stdout.strip().splitlines()[-1])) == 5


@pytest.mark.parametrize("mode, imported", [("auto", "False"), ("1", "True")])
def test_numba_loads_in_the_holonomic_world_only_when_asked(mode, imported):
    """The holonomic world, the env and the CLI do not import numba (≈ 1 s
    to import and initialise in a process) by default: its protocol kernels
    wait for jit.WARM_STEPS steps; with MJCROWD_JIT=1 they load at once."""
    script = ("import sys; import mjcrowd, mjcrowd.cli, mjcrowd.env; from mjcrowd.env import CrowdNavEnv; "
              "env = CrowdNavEnv(n_humans=2, world='holonomic'); env.reset(seed=1); "
              "env.step(env.action_space.sample()); print('numba' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300, check=True,
                          env={**os.environ, jit.ENV_VAR: mode})
    assert done.stdout.split()[-1] == imported
