"""Randomised physics (sim-to-real ladder, +randomised): per-case draws of the
MuJoCo world's physical parameters.

What is drawn (ranges: ``mjcrowd.config.RandomisationConfig``, each with its
source or assumption there), uniformly, in this order:

1. wheel-floor sliding friction µ, written on the four wheel collision
   spheres *and* the floor: MuJoCo takes the larger friction of the two
   geoms, so both are set and µ is the contact's friction for any draw
   (also below the floor's nominal 0.5). The floor touches only the wheels;
   a wheel's contact with a human then has max(µ, 0.5);
2. payload mass, and its centre uniform over a disc of radius
   ``payload_offset`` around the chassis centre, resting on the top plate: a
   solid ``PAYLOAD_HALF_SIZE`` box merged into ``base_link``'s mass, centre of
   mass and inertia (parallel-axis theorem, then re-diagonalised into
   ``body_inertia``/``body_iquat``), exactly what compiling the box in as a
   geom of ``base_link`` gives (tests/test_randomisation.py);
3. wheel torque limit scale (one for the four actuators' forcerange);
4. per human i: body mass (inertia scaled with it; the velocity servo's gain
   too, so the 0.1 s time constant m / kv is kept) and servo force-limit scale.

After the writes ``mujoco.mj_setConst`` recomputes what the compiler derives
from masses (``body_subtreemass``, ``body_invweight0``, ``dof_invweight0``,
``actuator_acc0``, ...): the constraint solver's regularisation uses them,
so a runtime edit without it would not be the model it claims to be.
mj_setConst leaves ``stat.meaninertia`` (trace of M at qpos0 / nv, which
scales the solver's tolerance) and ``stat.meanmass`` alone, so they are
recomputed here as the compiler does. On the nominal model mj_setConst is an
exact no-op (checked bit for bit); ``NominalPhysics.restore`` writes the
nominal values back, calls it and puts the two statistics back: the compiled
model exactly (tests/test_randomisation.py compares every array).

The draw comes from ``randomisation_rng(case_seed)``: a generator of its own,
seeded by the case seed and ``RANDOMISATION_STREAM``, so every policy faces
the same physics on the same case and no other stream (scenario, ORCA noise,
the env's generator) is disturbed. Robot draws come first and each human's
two draws are consecutive, so human i's values do not depend on the crowd size.

``draw_physics`` is pure (config, crowd size, generator -> ``PhysicsDraw``);
``apply_physics`` writes a draw into an ``MjModel``; ``domain_randomize`` is
the two together (the mujoco_playground-style entry point).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from mjcrowd.config import RandomisationConfig
from mjcrowd.robots import robot_spec

# Stream key of the physics draw: np.random.default_rng([case_seed, this]).
RANDOMISATION_STREAM = 0x52414E44  # "RAND"
# The payload: a solid box (assumption: a 0.3 x 0.3 x 0.1 m load) resting on
# the robot's top plate (RobotSpec.payload_height above its root body).
PAYLOAD_HALF_SIZE = (0.15, 0.15, 0.05)
# The default robot's plate (the SCOUT MINI's 0.165 m), kept importable; the
# physics uses the scene's robot.
PAYLOAD_REST_HEIGHT = robot_spec().payload_height


def randomisation_rng(case_seed: int) -> np.random.Generator:
    """The physics draw's generator for a case (any integer seed)."""
    return np.random.default_rng([int(case_seed) % 2**64, RANDOMISATION_STREAM])


@dataclasses.dataclass(frozen=True)
class PhysicsDraw:
    """One case's physics. ``payload_offset``: (x, y) of the payload's centre
    in the robot frame (m, x forward); human tuples in human order."""

    friction: float
    payload_mass: float
    payload_offset: tuple[float, float]
    wheel_torque_scale: float
    human_mass: tuple[float, ...]
    human_force_scale: tuple[float, ...]

    def as_dict(self) -> dict:
        """Plain floats and lists (JSON-ready, e.g. for an env's ``info``)."""
        return {
            "friction": self.friction,
            "payload_mass": self.payload_mass,
            "payload_offset": list(self.payload_offset),
            "wheel_torque_scale": self.wheel_torque_scale,
            "human_mass": list(self.human_mass),
            "human_force_scale": list(self.human_force_scale),
        }


def _uniform(bounds: tuple[float, float], u: float) -> float:
    low, high = bounds
    return float(low + (high - low) * u)


def draw_physics(config: RandomisationConfig, n_humans: int, rng: np.random.Generator) -> PhysicsDraw:
    """Draw one case's physics (pure: the result depends only on the arguments)."""
    u = rng.random(5)
    radius = config.payload_offset * math.sqrt(u[2])  # uniform over the disc
    angle = 2.0 * math.pi * u[3]
    humans = rng.random((n_humans, 2))  # per human: mass, force scale
    return PhysicsDraw(
        friction=_uniform(config.friction, u[0]),
        payload_mass=_uniform(config.payload_mass, u[1]),
        payload_offset=(radius * math.cos(angle), radius * math.sin(angle)),
        wheel_torque_scale=_uniform(config.wheel_torque_scale, u[4]),
        human_mass=tuple(_uniform(config.human_mass, v) for v in humans[:, 0]),
        human_force_scale=tuple(_uniform(config.human_force_scale, v) for v in humans[:, 1]),
    )


def _inertia_tensor(diagonal: np.ndarray, quat: np.ndarray) -> np.ndarray:
    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, np.asarray(quat, dtype=float))
    rotation = rotation.reshape(3, 3)
    return rotation @ np.diag(diagonal) @ rotation.T


def _point_inertia(mass: float, offset: np.ndarray) -> np.ndarray:
    """Parallel-axis term of ``mass`` at ``offset`` from the reference point."""
    return mass * (float(offset @ offset) * np.eye(3) - np.outer(offset, offset))


def merge_payload(mass: float, com: np.ndarray, inertia: np.ndarray, iquat: np.ndarray,
                  payload_mass: float, payload_centre: np.ndarray,
                  half_size=PAYLOAD_HALF_SIZE) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """A body's (mass, ipos, inertia, iquat) with a solid box of
    ``payload_mass`` centred at ``payload_centre`` (body frame, axes aligned
    with the body) added: the body's new mass, centre of mass, principal
    inertia and principal-axes orientation, as MuJoCo's compiler combines geoms."""
    com, payload_centre = np.asarray(com, dtype=float), np.asarray(payload_centre, dtype=float)
    total = mass + payload_mass
    centre = (mass * com + payload_mass * payload_centre) / total
    a, b, c = (2.0 * h for h in half_size)
    box = payload_mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    tensor = (
        _inertia_tensor(inertia, iquat) + _point_inertia(mass, com - centre)
        + box + _point_inertia(payload_mass, payload_centre - centre)
    )
    principal, axes = np.linalg.eigh(0.5 * (tensor + tensor.T))
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, axes.reshape(-1))
    return total, centre, principal, quat


class NominalPhysics:
    """The compiled (nominal) values of every field ``apply_physics`` writes,
    with the ids it writes at; ``restore`` puts them back."""

    FIELDS = ("geom_friction", "body_mass", "body_ipos", "body_inertia", "body_iquat",
              "actuator_forcerange", "actuator_gainprm", "actuator_biasprm")

    def __init__(self, scene) -> None:
        model = scene.model
        self.n_humans = scene.n_humans
        self.floor_geom = int(scene.floor_geom_id)
        self.wheel_geoms = np.asarray(scene.wheel_geom_ids)
        self.robot_body = int(scene.robot_body_id)
        self.payload_height = float(scene.robot.payload_height)
        self.wheel_actuators = np.asarray(scene.wheel_actuator_ids)
        self.human_bodies = np.asarray(scene.human_body_ids)
        self.human_actuators = np.asarray(scene.human_actuator_ids)  # (N, 2)
        self.values = {name: getattr(model, name).copy() for name in self.FIELDS}
        self.mean_inertia, self.mean_mass = float(model.stat.meaninertia), float(model.stat.meanmass)
        self._scratch = mujoco.MjData(model)  # mj_setConst's workspace
        self._mass_matrix = np.zeros((model.nv, model.nv))

    def restore(self, model: mujoco.MjModel) -> None:
        """Back to the nominal model, bit for bit (derived constants included)."""
        self._write_nominal(model)
        mujoco.mj_setConst(model, self._scratch)
        model.stat.meaninertia, model.stat.meanmass = self.mean_inertia, self.mean_mass

    def _write_nominal(self, model: mujoco.MjModel) -> None:
        for name, value in self.values.items():
            getattr(model, name)[:] = value

    def set_const(self, model: mujoco.MjModel) -> None:
        """The compiler's mass-derived constants for the edited model:
        mj_setConst's, plus the two statistics it leaves alone (the mean
        body mass, and stat.meaninertia = trace(M(qpos0)) / nv, which scales
        the constraint solver's tolerance)."""
        data = self._scratch
        mujoco.mj_setConst(model, data)
        mujoco.mj_resetData(model, data)  # qpos0
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, self._mass_matrix)
        model.stat.meaninertia = float(np.trace(self._mass_matrix)) / model.nv
        model.stat.meanmass = float(model.body_mass[1:].mean())


def apply_physics(model: mujoco.MjModel, nominal: NominalPhysics, draw: PhysicsDraw) -> None:
    """Write ``draw`` into ``model`` (starting from the nominal values), then
    recompute the derived constants. Call before ``mj_resetData*``."""
    if len(draw.human_mass) != nominal.n_humans:
        raise ValueError(f"the draw is for {len(draw.human_mass)} humans, the model has {nominal.n_humans}")
    nominal._write_nominal(model)
    values = nominal.values
    model.geom_friction[nominal.wheel_geoms, 0] = draw.friction
    model.geom_friction[nominal.floor_geom, 0] = draw.friction

    body = nominal.robot_body
    if draw.payload_mass > 0.0:
        centre = np.array([draw.payload_offset[0], draw.payload_offset[1],
                           nominal.payload_height + PAYLOAD_HALF_SIZE[2]])
        mass, ipos, inertia, iquat = merge_payload(
            float(values["body_mass"][body]), values["body_ipos"][body], values["body_inertia"][body],
            values["body_iquat"][body], draw.payload_mass, centre,
        )
        model.body_mass[body] = mass
        model.body_ipos[body] = ipos
        model.body_inertia[body] = inertia
        model.body_iquat[body] = iquat

    wheels = nominal.wheel_actuators
    model.actuator_forcerange[wheels] = values["actuator_forcerange"][wheels] * draw.wheel_torque_scale

    for i, (human_body, actuators) in enumerate(zip(nominal.human_bodies, nominal.human_actuators)):
        ratio = draw.human_mass[i] / values["body_mass"][human_body]
        model.body_mass[human_body] = draw.human_mass[i]
        model.body_inertia[human_body] = values["body_inertia"][human_body] * ratio
        model.actuator_gainprm[actuators, 0] = values["actuator_gainprm"][actuators, 0] * ratio
        model.actuator_biasprm[actuators, 2] = values["actuator_biasprm"][actuators, 2] * ratio
        model.actuator_forcerange[actuators] = values["actuator_forcerange"][actuators] * draw.human_force_scale[i]
    nominal.set_const(model)


def domain_randomize(model: mujoco.MjModel, nominal: NominalPhysics, config: RandomisationConfig,
                     rng: np.random.Generator) -> PhysicsDraw:
    """Draw a case's physics from ``rng`` and write it into ``model``; returns the draw."""
    draw = draw_physics(config, nominal.n_humans, rng)
    apply_physics(model, nominal, draw)
    return draw
