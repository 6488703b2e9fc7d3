"""Social-force humans who react to the robot (the ``Crowd`` "social-force").

The social force model of Helbing & Molnár (1995, Phys. Rev. E 51:4282) with
the anisotropic interaction of Moussaïd et al. (2009, Proc. R. Soc. B
276:2755), in the form PySocialForce (Gao & Kreiss, github.com/yuxiang-gao/
PySocialForce, ``default.toml``) uses and with its defaults
(``mjcrowd.config.SocialForceConfig``). Human i, per unit mass::

    a_i = (v⁰_i − v_i) / τ                       driven to its goal
        + Σ_j f_ij                                 repelled by the other humans and the robot
        + Σ_w A_w exp(−(d_iw − r_i − r_w) / σ) n_iw  repelled by each wall w (its axis d_iw away)
        [+ the group terms, where the scenario has groups]

    f_ij = A [−exp(−d/B − (n′Bθ)²) t̂ − sign(θ) exp(−d/B − (nBθ)²) n̂]

with e = the unit vector from i to j, t = λ(v_i − v_j) + e, B = γ|t|, θ the
signed angle from t̂ to e, n̂ the left normal of t̂, and d the gap between
the two bodies, ``|p_i − p_j| − r_i − r_j`` (at least 0): for the robot, to
its true body. PySocialForce measures d between centres instead; then a
human that its goal presses against another comes to rest where
A·exp(−d/γ) = v⁰/τ, d ≈ 0.33 m between centres, inside a 0.3 m neighbour.
Measured from the surfaces the same balance holds 0.33 m clear of it (as
ir-sim's ``safety_radius`` does for its agents). The total is limited to ``max_acceleration`` (its direction kept) and
the speed to ``max_speed_factor · v_pref``; one explicit Euler step
``v ← v + h·a`` per update, every pair in one numpy pass.

- **The robot is always visible** to these humans (that is the point; the
  ``robot_visible`` flag is ORCA's). Its body is the one that collides in
  the world: the benchmark disc (``robot_body_radius``) in the kinematic
  worlds, the chassis's circumscribed disc (``RobotSpec.footprint_radius``)
  in a physical world.
- **Groups** (off unless the scenario has ``human_groups``; Moussaïd et
  al. 2010, PLoS ONE 5:e10047, the "paper version" of PySocialForce's
  group forces and its defaults): a member is pulled towards its group's
  centre of mass with ``group_coherence`` (m/s², along the unit vector)
  while it is farther from it than (size − 1)/2 m, and pushed with
  ``group_repulsion`` along the unit vector away from each member whose
  centre is closer than ``group_repulsion_distance``. The gaze term
  (turning the head towards the group) is left out: these humans have no
  head to turn, and their desired direction is their route's.
- **Slower walkers.** A scenario's ``human_speed_scale`` scales each
  human's v_pref and top speed, as it does ORCA's.
- **The goal.** v⁰ is ORCA's preferred velocity (``orca.preferred_velocity``,
  capped at v_pref), so these humans do at the end what ORCA's do in every
  scenario: slow down within 1 m of the goal and stay there, still pushed
  by the others. No scenario gives new goals.
- **Walls** are the scenario's obstacles as capsules ``(K, 5)`` rows
  ``x1, y1, x2, y2, r`` (``mjcrowd.obstacles``: a wall's axis and half its
  thickness, a pillar a point and its radius), taken at every ``reset``
  from ``scenario.obstacle_map`` in every world; ``walls=`` adds fixed ones
  (``(K, 4)`` segments have r = 0). Each pushes from its nearest surface
  point (Helbing & Molnár's form, as ir-sim's; PySocialForce sums points
  sampled at 10/m).
- **No walking through walls.** The force alone cannot promise it: at the
  force limit a human walking at 1.3 v_pref into a wall, or squeezed
  against a door post by others, can end a step inside it. So, as a last
  resort after the force, a human's step velocity loses its component
  into any wall whose surface the step would bring its disc into
  (``keep_out_of_walls``); away from walls it changes nothing.
- **Rate.** In the kinematic worlds one update per control step (h = dt):
  the world holds velocities for the step, so a finer rate would have
  nothing to act on. In the MuJoCo world the model runs at every control
  tick (h = the tick, 10 ms; ``tick_velocities``) from the bodies' measured
  positions and the model's own velocities, which become the servos'
  targets. Why per tick: the interaction decays over B ≈ 0.35 m, and a
  human at 1 m/s walks 0.25 m in a control step, so reacting only every
  0.25 s would let it walk most of the way into the robot's repulsion
  before feeling it, and a contact that stops a body would not be felt
  until the next step. The model's velocities are kept (not re-read from
  the bodies) because a servo lags its target by 0.1 s: re-read, each tick
  would add only h·a to a lagging velocity and the humans would accelerate
  at a tenth of the model's rate. (Integrating the kinematic worlds' step
  in ten substeps instead, with the robot moved on at its last velocity,
  halves the corridor's human–human overlaps but barely changes the
  robot's collisions: docs/social-metrics.md.)
- **In a narrow space** (the corridor families) these humans give a robot
  on the centreline little room: the walls' force holds them near the
  middle, and a robot closing fast pushes them aside only from afar
  (Moussaïd's cone narrows as B = γ|t| grows). That is the model with
  these parameters, measured and explained in docs/social-metrics.md
  ("Social-force humans in a corridor").
- **Determinism**: no randomness at all; the same case plays the same way.
- ir-sim's ``SocialForceModelBatch`` (installed with pyrvo) was not used:
  its module can only be imported through ``irsim``'s package, which
  switches matplotlib's backend (TkAgg, then Qt) on import, takes ~3 s, and
  prints warnings; and its robot is a circular neighbour at its centre.
"""

from __future__ import annotations

import numpy as np

from mjcrowd.config import CONTROL_DT, KINEMATIC_WORLDS, SocialForceConfig
from mjcrowd.humans import wall_kernels
from mjcrowd.humans.base import Crowd
from mjcrowd.obstacles import CAPSULE_SIZE

NO_WALLS = np.zeros((0, CAPSULE_SIZE))
_TINY = wall_kernels.TINY  # below this a distance or an interaction vector has no direction

# Every 2-vector below is a complex number x + iy: one array operation where
# x and y would take two, and the left normal of u is i·u. The per-step cost
# of a crowd of 10 is numpy's per-call overhead, not arithmetic
# (benchmarks/crowd_step_cost.py).


def _complex(xy) -> np.ndarray:
    """(N, 2) rows (or one (2,) point) as N complex numbers, without a copy
    where they are contiguous float64 already."""
    return np.ascontiguousarray(xy, dtype=float).view(np.complex128).reshape(-1)


def _real(z: np.ndarray) -> np.ndarray:
    """Complex numbers (N,) as (N, 2) rows x, y (a view)."""
    return np.ascontiguousarray(z).view(np.float64).reshape(-1, 2)


def _limit(z: np.ndarray, limit: float) -> np.ndarray:
    """Vectors longer than ``limit`` scaled down to it, direction kept."""
    return z * np.minimum(1.0, limit / np.maximum(np.abs(z), _TINY))


def desired_force(velocities: np.ndarray, desired: np.ndarray, config: SocialForceConfig) -> np.ndarray:
    """(v⁰ − v) / τ for every human, (N, 2)."""
    return (desired - velocities) / config.relaxation_time


def _interaction(z, zv, other_z, other_zv, reach_radii, config: SocialForceConfig) -> np.ndarray:
    """``interaction_force`` on complex positions and velocities, (N,)
    complex; ``reach_radii`` (M,) the humans' radius plus each other's. A
    pair whose centres coincide (a human and itself) is left out."""
    offset = other_z[None, :] - z[:, None]  # (N, M): from i to j
    centre = np.abs(offset)
    e = offset * (1.0 / np.maximum(centre, _TINY))
    t = config.lambda_importance * (zv[:, None] - other_zv[None, :]) + e
    t_norm = np.abs(t)
    valid = (centre > _TINY) & (t_norm > _TINY)
    t_norm = np.maximum(t_norm, _TINY)
    b = config.gamma * t_norm
    turn = e * t.conjugate()
    theta = np.arctan2(turn.imag, turn.real)  # signed, from t̂ to e
    # d / B, and infinite (no force at all) for the pairs left out
    reach = np.where(valid, np.maximum(centre - reach_radii[None, :], 0.0) / b, np.inf)
    b_theta2 = (b * theta) ** 2
    slowing = np.exp(-(reach + config.n_velocity ** 2 * b_theta2))
    sideways = np.sign(theta) * np.exp(-(reach + config.n_angular ** 2 * b_theta2))  # none head-on
    # −A·slowing along t̂, −A·sign(θ)·sideways along its left normal i·t̂
    force = ((slowing + 1j * sideways) * t / t_norm).sum(axis=1)
    return -config.social_strength * force


def interaction_force(positions: np.ndarray, velocities: np.ndarray, radius: float, other_positions: np.ndarray,
                      other_velocities: np.ndarray, other_radii: np.ndarray, config: SocialForceConfig,
                      self_index: bool = True) -> np.ndarray:
    """Σ_j f_ij (Moussaïd et al. 2009) on each of the N humans (of ``radius``)
    from M others (``other_radii`` (M,)), (N, 2); d is the gap between the
    bodies. With ``self_index`` the first N others are the humans themselves
    and the diagonal is left out. All N×M pairs in one numpy pass.
    """
    others = _complex(other_positions)
    if self_index:  # exactly zero offsets on the diagonal, left out as coinciding
        others = np.concatenate((_complex(positions), others[len(positions):]))
    force = _interaction(_complex(positions), _complex(velocities), others, _complex(other_velocities),
                         radius + np.asarray(other_radii, dtype=float), config)
    return _real(force)


def as_capsules(walls) -> np.ndarray:
    """Wall rows as capsules (K, 5) ``x1, y1, x2, y2, r``; segments (K, 4) get r = 0."""
    walls = np.asarray(walls, dtype=float)
    if walls.size == 0:
        return np.zeros((0, CAPSULE_SIZE))
    if walls.ndim != 2 or walls.shape[1] not in (4, CAPSULE_SIZE) or not np.isfinite(walls).all():
        raise ValueError(f"walls must be finite (K, 4) segments or (K, 5) capsules, got shape {walls.shape}")
    return walls if walls.shape[1] == CAPSULE_SIZE else np.column_stack((walls, np.zeros(len(walls))))


class Walls:
    """Capsules (K, 5) with what every step asks of them precomputed (a
    layout's walls are fixed for an episode). Positions are complex (N,).
    The two terms run as loops over (human, wall) pairs
    (``mjcrowd.humans.wall_kernels``): compiled where numba may run, else
    in plain Python, the same doubles either way."""

    def __init__(self, walls) -> None:
        self.capsules = as_capsules(walls)
        self._a = _complex(self.capsules[:, 0:2])
        self._ab = _complex(self.capsules[:, 2:4]) - self._a
        length2 = np.abs(self._ab) ** 2
        self._inverse_length2 = 1.0 / np.maximum(length2, _TINY)
        self._normal = 1j * self._ab / np.sqrt(np.maximum(length2, _TINY))  # left normal; 0 for a pillar
        self.radius = self.capsules[:, 4]
        self._compiled = None  # the compiled kernels once loaded (mjcrowd.jit: after a warm-up)
        self._lists = (self._a.tolist(), self._ab.tolist(), self._inverse_length2.tolist(),
                       self._normal.tolist(), self.radius.tolist())

    def __len__(self) -> int:
        return len(self.capsules)

    def _kernels(self):
        """The compiled (wall_terms, keep_out), or None while the plain Python runs."""
        if self._compiled is None:
            self._compiled = wall_kernels.compiled()
        return self._compiled

    def force_and_outward(self, z: np.ndarray, radius: float, config: SocialForceConfig) -> tuple[np.ndarray, np.ndarray]:
        """``wall_force`` (N,) complex, and the unit vectors (N, K) from each
        wall's nearest axis point to each human (on an axis, its left normal)."""
        kernels = self._kernels()
        n, k = len(z), len(self)
        strength, sigma = config.obstacle_strength, config.obstacle_sigma
        if kernels is not None:
            outward, force = np.empty((n, k), dtype=complex), np.empty(n, dtype=complex)
            kernels[0](z, radius, self._a, self._ab, self._inverse_length2, self._normal, self.radius, strength, sigma,
                       outward, force)
            return force, outward
        a, ab, inverse_length2, normal, wall_radius = self._lists
        outward, force = [[0j] * k for _ in range(n)], [0j] * n
        wall_kernels.PYTHON[0](z.tolist(), radius, a, ab, inverse_length2, normal, wall_radius, strength, sigma,
                               outward, force)
        return np.array(force, dtype=complex), np.array(outward, dtype=complex).reshape(n, k)

    def force(self, z: np.ndarray, radius: float, config: SocialForceConfig) -> np.ndarray:
        """``wall_force``, (N,) complex."""
        return self.force_and_outward(z, radius, config)[0]

    def keep_out(self, z: np.ndarray, zv: np.ndarray, step: float, radius: float, outward=None) -> np.ndarray:
        """``keep_out_of_walls``, (N,) complex; ``outward``: ``force_and_outward``'s
        unit vectors at ``z`` where already known (they depend on ``z`` only)."""
        if outward is None:
            outward = self.force_and_outward(z, radius, SocialForceConfig())[1]
        kernels = self._kernels()
        if kernels is not None:
            velocity = np.empty(len(z), dtype=complex)
            kernels[1](z, zv, step, radius, self._a, self._ab, self._inverse_length2, self.radius, outward, velocity)
            return velocity
        a, ab, inverse_length2, _, wall_radius = self._lists
        velocity = [0j] * len(z)
        wall_kernels.PYTHON[1](z.tolist(), zv.tolist(), step, radius, a, ab, inverse_length2, wall_radius,
                               outward.tolist(), velocity)
        return np.array(velocity, dtype=complex)


def group_force(positions: np.ndarray, groups, config: SocialForceConfig) -> np.ndarray:
    """Moussaïd et al. (2010)'s cohesion and in-group repulsion on each
    human (N, 2); ``groups`` (N,) labels, -1 alone (see the module docstring)."""
    groups = np.asarray(groups)
    together = (groups[:, None] == groups[None, :]) & (groups[:, None] >= 0)
    np.fill_diagonal(together, False)
    return _real(_group_force(_complex(positions), together, config))


def _group_force(z: np.ndarray, together: np.ndarray, config: SocialForceConfig) -> np.ndarray:
    """``group_force`` on complex positions; ``together`` (N, N) bool: i and
    k in one group, i != k."""
    others = together.sum(axis=1)
    size = others + 1.0
    centre = (z + together @ z) / size  # each member's group's centre of mass, itself included
    to_centre = centre - z
    distance = np.abs(to_centre)
    pull = (others > 0) & (distance > (size - 1.0) / 2.0)
    force = np.where(pull, config.group_coherence * to_centre / np.maximum(distance, _TINY), 0.0)
    away = z[:, None] - z[None, :]  # (N, N): from k to i
    apart = np.abs(away)
    push = together & (apart < config.group_repulsion_distance) & (apart > _TINY)
    return force + config.group_repulsion * np.where(push, away / np.maximum(apart, _TINY), 0.0).sum(axis=1)


def wall_force(positions: np.ndarray, radius: float, walls, config: SocialForceConfig) -> np.ndarray:
    """Σ_w A_w exp(−(d_iw − r) / σ) n_iw (Helbing & Molnár 1995) from walls
    (capsules (K, 5), or segments (K, 4) of no thickness), each from its
    nearest point; d_iw − r is the gap from the human's disc to the wall's
    surface (at least 0); (N, 2). A human whose centre is on a wall's axis
    is pushed along its left normal."""
    walls = Walls(walls)
    if not len(walls):
        return np.zeros_like(np.asarray(positions, dtype=float))
    return _real(walls.force(_complex(positions), radius, config))


def keep_out_of_walls(positions: np.ndarray, velocities: np.ndarray, step: float, radius: float,
                      walls) -> np.ndarray:
    """The step velocities (N, 2) less their component into each wall whose
    surface the step ``positions + step·v`` would bring the disc of
    ``radius`` into (judged at the end of the step, along the direction
    from the wall's nearest point at the start); unchanged where no wall is
    that close. A last resort (see the module docstring), not part of the
    model."""
    walls = Walls(walls)
    if not len(walls):
        return np.asarray(velocities, dtype=float)
    return _real(walls.keep_out(_complex(positions), _complex(velocities), step, radius))


class SocialForceCrowd(Crowd):
    """N social-force humans and a robot they always see (see the module docstring).

    ``walls``: fixed walls the humans keep away from besides the scenario's
    obstacles (capsules (K, 5) or segments (K, 4); none by default). ``tick_dt``:
    the control tick of a physical world that calls ``tick_velocities``.
    """

    @classmethod
    def from_env_config(cls, config) -> "SocialForceCrowd":
        """The crowd an ``EnvConfig`` asks for (the crowd registry's "social-force")."""
        physical = config.world not in KINEMATIC_WORLDS
        robot_radius = config.robot_spec.footprint_radius if physical else config.robot_body_radius
        return cls(
            n_humans=config.n_humans,
            human_radius=config.human.radius,
            human_v_pref=config.human.v_pref,
            robot_radius=robot_radius,
            config=config.social_force,
            dt=config.dt,
            tick_dt=config.tracking.dt,
        )

    def __init__(self, n_humans: int, human_radius: float, human_v_pref: float, robot_radius: float,
                 config: SocialForceConfig = SocialForceConfig(), dt: float = CONTROL_DT,
                 tick_dt: float = 0.01, walls=NO_WALLS) -> None:
        walls = as_capsules(walls)
        self.n_humans = n_humans
        self.human_radius = float(human_radius)
        self.v_pref = float(human_v_pref)
        self.robot_radius = float(robot_radius)
        self.config = config
        self.dt = float(dt)
        self.tick_dt = float(tick_dt)
        self._fixed_walls = walls
        self._set_walls(walls)
        self._set_speeds(None)
        self._together = None  # (N, N) bool where the scenario has walking groups
        # The bodies that push: the humans first, the robot last.
        self._radii = np.append(np.full(n_humans, self.human_radius), self.robot_radius)
        self._reach_radii = self.human_radius + self._radii
        self._others = np.zeros(n_humans + 1, dtype=complex)  # positions of the bodies that push
        self._others_velocity = np.zeros(n_humans + 1, dtype=complex)
        self._tick_velocity = np.zeros((n_humans, 2))  # the model's velocities in a physical world

    def _set_speeds(self, scale) -> None:
        """Each human's v_pref and top speed (a scenario's ``human_speed_scale``)."""
        self._v_pref = np.full(self.n_humans, self.v_pref) * (1.0 if scale is None else np.asarray(scale, float))
        self.max_speed = self.config.max_speed_factor * self._v_pref

    def _set_walls(self, walls: np.ndarray) -> None:
        self.walls = walls  # the fixed walls and, after reset, the scenario's obstacles
        self._walls = Walls(walls)

    def reset(self, scenario, rng: np.random.Generator) -> None:
        obstacles = NO_WALLS if scenario is None else scenario.obstacle_map.capsules
        walls = np.vstack((self._fixed_walls, obstacles)) if len(obstacles) else self._fixed_walls
        if not np.array_equal(walls, self.walls):
            self._set_walls(walls)
        self._set_speeds(None if scenario is None else scenario.human_speed_scale)
        groups = None if scenario is None else scenario.human_groups
        self._together = None
        if groups is not None and (np.bincount(np.asarray(groups) + 1)[1:] > 1).any():
            groups = np.asarray(groups)
            self._together = (groups[:, None] == groups[None, :]) & (groups[:, None] >= 0)
            np.fill_diagonal(self._together, False)
        self._tick_velocity = np.zeros((self.n_humans, 2))  # every body starts at rest

    def _desired(self, z: np.ndarray, goals: np.ndarray) -> np.ndarray:
        # orca.preferred_velocity for all at once: towards the goal, unit
        # length beyond 1 m; then at most v_pref.
        offset = goals - z
        length = np.abs(offset)
        return offset * (np.minimum(np.minimum(length, 1.0), self._v_pref) / np.maximum(length, _TINY))

    def desired_velocities(self, human_pos: np.ndarray, human_goals: np.ndarray) -> np.ndarray:
        """v⁰: ORCA's preferred velocity towards the goal, at most v_pref, (N, 2)."""
        return _real(self._desired(_complex(human_pos), _complex(human_goals)))

    def _accelerations(self, z, zv, goals, robot_pos, robot_vel, wall_force=None) -> np.ndarray:
        config = self.config
        n = self.n_humans
        others, others_velocity = self._others, self._others_velocity
        others[:n], others[n] = z, complex(robot_pos[0], robot_pos[1])
        others_velocity[:n], others_velocity[n] = zv, complex(robot_vel[0], robot_vel[1])
        total = ((self._desired(z, goals) - zv) / config.relaxation_time
                 + _interaction(z, zv, others, others_velocity, self._reach_radii, config))
        if len(self._walls):
            total = total + (self._walls.force(z, self.human_radius, config) if wall_force is None else wall_force)
        if self._together is not None:
            total = total + _group_force(z, self._together, config)
        return _limit(total, config.max_acceleration)

    def accelerations(self, human_pos, human_vel, human_goals, robot_pos, robot_vel) -> np.ndarray:
        """The model's total force per unit mass on each human (N, 2), limited."""
        return _real(self._accelerations(_complex(human_pos), _complex(human_vel), _complex(human_goals),
                                         np.asarray(robot_pos, dtype=float).reshape(2),
                                         np.asarray(robot_vel, dtype=float).reshape(2)))

    def advance(self, step: float, human_pos, human_vel, human_goals, robot_pos, robot_vel) -> np.ndarray:
        """One Euler step of ``step`` seconds: v + step·a, speed limited, kept out of walls; (N, 2)."""
        z, zv = _complex(human_pos), _complex(human_vel)
        walls = self._walls
        # The force's unit vectors are the keep-out's: found once.
        force, outward = walls.force_and_outward(z, self.human_radius, self.config) if len(walls) else (None, None)
        acceleration = self._accelerations(z, zv, _complex(human_goals), np.asarray(robot_pos, dtype=float).reshape(2),
                                           np.asarray(robot_vel, dtype=float).reshape(2), force)
        velocity = _limit(zv + step * acceleration, self.max_speed)
        if outward is not None:
            velocity = walls.keep_out(z, velocity, step, self.human_radius, outward)
        return _real(velocity)

    def velocities(self, human_pos, human_vel, human_goals, robot_pos, robot_vel) -> np.ndarray:
        # Changes no state: in a physical world tick_velocities replaces it before the physics runs.
        return self.advance(self.dt, human_pos, human_vel, human_goals, robot_pos, robot_vel)

    def tick_velocities(self, time, human_pos, human_vel, human_goals, robot_pos, robot_vel) -> np.ndarray:
        self._tick_velocity = self.advance(self.tick_dt, human_pos, self._tick_velocity, human_goals,
                                           robot_pos, robot_vel)
        return self._tick_velocity.copy()


__all__ = ["NO_WALLS", "SocialForceCrowd", "Walls", "as_capsules", "desired_force", "group_force", "interaction_force",
           "keep_out_of_walls", "wall_force"]
