"""Social-force humans who react to the robot (the ``Crowd`` "social-force").

The social force model of Helbing & Molnár (1995, Phys. Rev. E 51:4282) with
the anisotropic interaction of Moussaïd et al. (2009, Proc. R. Soc. B
276:2755), in the form PySocialForce (Gao & Kreiss, github.com/yuxiang-gao/
PySocialForce, ``default.toml``) uses and with its defaults
(``mjcrowd.config.SocialForceConfig``). Human i, per unit mass::

    a_i = (v⁰_i − v_i) / τ                       driven to its goal
        + Σ_j f_ij                                 repelled by the other humans and the robot
        + Σ_w A_w exp(−(d_iw − r_i) / σ) n_iw      repelled by each wall segment w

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
  at a tenth of the model's rate.
- **Determinism**: no randomness at all; the same case plays the same way.
- ir-sim's ``SocialForceModelBatch`` (installed with pyrvo) was not used:
  its module can only be imported through ``irsim``'s package, which
  switches matplotlib's backend (TkAgg, then Qt) on import, takes ~3 s, and
  prints warnings; and its robot is a circular neighbour at its centre.
"""

from __future__ import annotations

import numpy as np

from mjcrowd.config import CONTROL_DT, KINEMATIC_WORLDS, SocialForceConfig
from mjcrowd.humans.base import Crowd
from mjcrowd.obstacles import CAPSULE_SIZE

NO_WALLS = np.zeros((0, CAPSULE_SIZE))
_TINY = 1e-9  # below this a distance or an interaction vector has no direction


def _limit_norm(vectors: np.ndarray, limit: float) -> np.ndarray:
    """Rows longer than ``limit`` scaled down to it, direction kept."""
    norm = np.hypot(vectors[:, 0], vectors[:, 1])
    scale = np.where(norm > limit, limit / np.maximum(norm, _TINY), 1.0)
    return vectors * scale[:, None]


def desired_force(velocities: np.ndarray, desired: np.ndarray, config: SocialForceConfig) -> np.ndarray:
    """(v⁰ − v) / τ for every human, (N, 2)."""
    return (desired - velocities) / config.relaxation_time


def interaction_force(positions: np.ndarray, velocities: np.ndarray, radius: float, other_positions: np.ndarray,
                      other_velocities: np.ndarray, other_radii: np.ndarray, config: SocialForceConfig,
                      self_index: bool = True) -> np.ndarray:
    """Σ_j f_ij (Moussaïd et al. 2009) on each of the N humans (of ``radius``)
    from M others (``other_radii`` (M,)), (N, 2); d is the gap between the
    bodies. With ``self_index`` the first N others are the humans themselves
    and the diagonal is left out.
    """
    n = len(positions)
    offset = other_positions[None, :, :] - positions[:, None, :]  # (N, M, 2): from i to j
    centre = np.hypot(offset[..., 0], offset[..., 1])
    valid = centre > _TINY
    if self_index:
        valid[np.arange(n), np.arange(n)] = False
    e = offset / np.where(valid, centre, 1.0)[..., None]
    t = config.lambda_importance * (velocities[:, None, :] - other_velocities[None, :, :]) + e
    t_norm = np.hypot(t[..., 0], t[..., 1])
    valid &= t_norm > _TINY
    t_hat = t / np.where(valid, t_norm, 1.0)[..., None]
    b = config.gamma * np.where(valid, t_norm, 1.0)
    theta = np.arctan2(t_hat[..., 0] * e[..., 1] - t_hat[..., 1] * e[..., 0],
                       t_hat[..., 0] * e[..., 0] + t_hat[..., 1] * e[..., 1])
    distance = np.maximum(centre - radius - other_radii[None, :], 0.0)
    slowing = -np.exp(-distance / b - (config.n_velocity * b * theta) ** 2)
    sideways = -np.sign(theta) * np.exp(-distance / b - (config.n_angular * b * theta) ** 2)
    # slowing along t̂, sideways along its left normal (−t̂y, t̂x)
    fx = np.where(valid, slowing * t_hat[..., 0] - sideways * t_hat[..., 1], 0.0)
    fy = np.where(valid, slowing * t_hat[..., 1] + sideways * t_hat[..., 0], 0.0)
    return config.social_strength * np.stack((fx.sum(axis=1), fy.sum(axis=1)), axis=1)


def as_capsules(walls) -> np.ndarray:
    """Wall rows as capsules (K, 5) ``x1, y1, x2, y2, r``; segments (K, 4) get r = 0."""
    walls = np.asarray(walls, dtype=float)
    if walls.size == 0:
        return np.zeros((0, CAPSULE_SIZE))
    if walls.ndim != 2 or walls.shape[1] not in (4, CAPSULE_SIZE) or not np.isfinite(walls).all():
        raise ValueError(f"walls must be finite (K, 4) segments or (K, 5) capsules, got shape {walls.shape}")
    return walls if walls.shape[1] == CAPSULE_SIZE else np.column_stack((walls, np.zeros(len(walls))))


def _wall_geometry(positions: np.ndarray, walls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each human's distance to each wall's axis (N, K) and the unit vector
    from the axis's nearest point to the human (N, K, 2); on the axis, the
    segment's left normal (a pillar's: none)."""
    walls = as_capsules(walls)
    a, ab = walls[:, 0:2], walls[:, 2:4] - walls[:, 0:2]
    length2 = np.einsum("kj,kj->k", ab, ab)
    along = np.einsum("nkj,kj->nk", positions[:, None, :] - a[None], ab) / np.maximum(length2, _TINY)[None]
    nearest = a[None] + np.clip(along, 0.0, 1.0)[..., None] * ab[None]
    away = positions[:, None, :] - nearest  # (N, K, 2)
    centre = np.hypot(away[..., 0], away[..., 1])
    normal = np.stack((-ab[:, 1], ab[:, 0]), axis=1) / np.sqrt(np.maximum(length2, _TINY))[:, None]
    direction = np.where((centre > _TINY)[..., None], away / np.maximum(centre, _TINY)[..., None], normal[None])
    return centre, direction


def wall_force(positions: np.ndarray, radius: float, walls: np.ndarray, config: SocialForceConfig) -> np.ndarray:
    """Σ_w A_w exp(−(d_iw − r) / σ) n_iw (Helbing & Molnár 1995) from walls
    (capsules (K, 5), or segments (K, 4) of no thickness), each from its
    nearest point; d_iw − r is the gap from the human's disc to the wall's
    surface (at least 0); (N, 2). A human whose centre is on a wall's axis
    is pushed along its left normal."""
    if len(walls) == 0:
        return np.zeros_like(positions)
    walls = as_capsules(walls)
    centre, direction = _wall_geometry(positions, walls)
    gap = np.maximum(centre - radius - walls[None, :, 4], 0.0)
    amount = config.obstacle_strength * np.exp(-gap / config.obstacle_sigma)
    return (amount[..., None] * direction).sum(axis=1)


def keep_out_of_walls(positions: np.ndarray, velocities: np.ndarray, step: float, radius: float,
                      walls: np.ndarray) -> np.ndarray:
    """The step velocities (N, 2) less their component into each wall whose
    surface the step ``positions + step·v`` would bring the disc of
    ``radius`` into (judged at the end of the step, against the nearest
    point from the start); unchanged where no wall is that close. A last
    resort (see the module docstring), not part of the model."""
    if len(walls) == 0:
        return velocities
    walls = as_capsules(walls)
    velocities = velocities.copy()
    end_centre, _ = _wall_geometry(positions + step * velocities, walls)
    for k in np.flatnonzero((end_centre < radius + walls[None, :, 4]).any(axis=0)):
        _, direction = _wall_geometry(positions, walls[k:k + 1])
        outward = direction[:, 0]  # (N, 2): from the wall to the human
        inward = np.minimum(np.einsum("nj,nj->n", velocities, outward), 0.0)
        hits = end_centre[:, k] < radius + walls[k, 4]
        velocities[hits] -= inward[hits, None] * outward[hits]
    return velocities


class SocialForceCrowd(Crowd):
    """N social-force humans and a robot they always see (see the module docstring).

    ``walls``: fixed walls the humans keep away from besides the scenario's
    obstacles (capsules (K, 5) or segments (K, 4); none by default). ``tick_dt``: the control tick of a physical world
    that calls ``tick_velocities``.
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
        self.walls = walls  # the fixed walls and, after reset, the scenario's obstacles
        self.max_speed = config.max_speed_factor * self.v_pref
        # The bodies that push: the humans first, the robot last.
        self._radii = np.append(np.full(n_humans, self.human_radius), self.robot_radius)
        self._tick_velocity = np.zeros((n_humans, 2))  # the model's velocities in a physical world

    def reset(self, scenario, rng: np.random.Generator) -> None:
        obstacles = NO_WALLS if scenario is None else scenario.obstacle_map.capsules
        self.walls = np.vstack((self._fixed_walls, obstacles)) if len(obstacles) else self._fixed_walls
        self._tick_velocity = np.zeros((self.n_humans, 2))  # every body starts at rest

    def desired_velocities(self, human_pos: np.ndarray, human_goals: np.ndarray) -> np.ndarray:
        """v⁰: ORCA's preferred velocity towards the goal, at most v_pref."""
        # orca.preferred_velocity for all at once: towards the goal, unit length beyond 1 m.
        offset = human_goals - human_pos
        length = np.hypot(offset[:, 0], offset[:, 1])
        desired = offset / np.maximum(length, 1.0)[:, None]
        return _limit_norm(desired, self.v_pref)

    def accelerations(self, human_pos, human_vel, human_goals, robot_pos, robot_vel) -> np.ndarray:
        """The model's total force per unit mass on each human (N, 2), limited."""
        config = self.config
        others_pos = np.vstack((human_pos, np.reshape(robot_pos, (1, 2))))
        others_vel = np.vstack((human_vel, np.reshape(robot_vel, (1, 2))))
        total = (desired_force(human_vel, self.desired_velocities(human_pos, human_goals), config)
                 + interaction_force(human_pos, human_vel, self.human_radius, others_pos, others_vel, self._radii,
                                     config)
                 + wall_force(human_pos, self.human_radius, self.walls, config))
        return _limit_norm(total, config.max_acceleration)

    def advance(self, step: float, human_pos, human_vel, human_goals, robot_pos, robot_vel) -> np.ndarray:
        """One Euler step of ``step`` seconds: v + step·a, speed limited."""
        human_pos = np.asarray(human_pos, dtype=float).reshape(-1, 2)
        human_vel = np.asarray(human_vel, dtype=float).reshape(-1, 2)
        acceleration = self.accelerations(human_pos, human_vel, np.asarray(human_goals, dtype=float),
                                          np.asarray(robot_pos, dtype=float), np.asarray(robot_vel, dtype=float))
        velocity = _limit_norm(human_vel + step * acceleration, self.max_speed)
        return keep_out_of_walls(human_pos, velocity, step, self.human_radius, self.walls)

    def velocities(self, human_pos, human_vel, human_goals, robot_pos, robot_vel) -> np.ndarray:
        # Changes no state: in a physical world tick_velocities replaces it before the physics runs.
        return self.advance(self.dt, human_pos, human_vel, human_goals, robot_pos, robot_vel)

    def tick_velocities(self, time, human_pos, human_vel, human_goals, robot_pos, robot_vel) -> np.ndarray:
        self._tick_velocity = self.advance(self.tick_dt, human_pos, self._tick_velocity, human_goals,
                                           robot_pos, robot_vel)
        return self._tick_velocity.copy()


__all__ = ["NO_WALLS", "SocialForceCrowd", "as_capsules", "desired_force", "interaction_force", "keep_out_of_walls",
           "wall_force"]
