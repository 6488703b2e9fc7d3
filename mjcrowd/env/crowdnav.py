"""The gymnasium env ``mjcrowd/CrowdNav-v0``."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mjcrowd.config import MAX_CASE_SEED, OBSERVATION_BOUND, SPLIT_SEED_START, EnvConfig
from mjcrowd.env import events
from mjcrowd.env.observation import VECTOR_SIZE
from mjcrowd.env.perceived import Sensing
from mjcrowd.env.rewards import reward_terms
from mjcrowd.geometry import distance
from mjcrowd.env.routes import HumanRoutes
from mjcrowd.humans.base import crowd_rng, has_tick_hook, make_crowd
from mjcrowd.obstacles import CAPSULE_SIZE
from mjcrowd.scenarios import Scenario
from mjcrowd.scenes import check_config, make_case, obstacle_slots
from mjcrowd.worlds import make_world


# What reset(options=...) understands: a hand-made case, or a case seed.
RESET_OPTIONS = ("case_seed", "scenario")


def _checked_options(options) -> dict:
    """``reset``'s options, refused when a key is unknown (a typo would
    otherwise play a random case) or a case seed is not an integer."""
    options = {} if options is None else options
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict, got {type(options).__name__}")
    unknown = sorted(str(key) for key in options if key not in RESET_OPTIONS)
    if unknown:
        raise ValueError(f"unknown reset option{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}; "
                         f"the options are {', '.join(RESET_OPTIONS)}")
    if "case_seed" in options:
        case_seed = options["case_seed"]
        if isinstance(case_seed, (bool, np.bool_)) or not isinstance(case_seed, (int, np.integer)):
            raise ValueError(f"options['case_seed'] must be an integer, got {case_seed!r}")
    return options


class CrowdNavEnv(gym.Env):
    """A robot crosses a crowd of ORCA humans to reach its goal (CrowdNav protocol).

    ## Frame
    Everything is in the world frame: metres, origin at the centre of the
    arena, x to the right, y up (the robot starts at (0, -4) facing +y and its
    goal is (0, 4) in ``circle_crossing``). Angles are radians, CCW from +x.
    Policies that want a robot-centric frame transform it themselves.

    ## Observation (``spaces.Dict``, float64, entries within ±1000)
    - ``robot``: (H, 7) history vectors of the robot, oldest first;
    - ``humans``: (N, H, 7) the same for every human slot;
    - ``humans_mask``: (N,) bool, True where a human fills the slot (always
      with ground truth; with ``perception``, where a track does: an empty
      slot holds a far human at rest, ``observation.EMPTY_SLOT_POSITION``);
    - ``goal``: (2,) goal position;
    - ``v_pref``: (1,) the robot's preferred (and maximum) speed;
    - ``heading``: (1,) the robot's heading (in the holonomic world: the
      direction of its last non-zero velocity);
    - ``yaw_rate``: (1,) rad/s, CCW, the robot's heading change over the
      control step before the observation, / Δt (0 at the first one);
    - ``obstacles``: (K, 5) the static obstacles as capsules, world frame:
      [x1, y1, x2, y2, r], a segment swept by radius r (a wall: its axis and
      half its thickness; a pillar: x1 = x2, y1 = y2 and its radius;
      ``mjcrowd.obstacles``); the robot knows them as it knows its map, so
      they are exact, undelayed, with or without perception;
    - ``obstacles_mask``: (K,) bool, True where a row holds an obstacle. K is
      the scenario family's number of capsules (``mjcrowd.scenes.obstacle_slots``).
      Both entries are always there: in CrowdNav's families K = 0, so they
      are empty, (0, 5) and (0,), and every other entry is what it was.
    A history vector is [P_{t-1}x, P_{t-1}y, V_t x, V_t y, r, P_t x, P_t y]
    (paper eq. 3); H = ``history_len`` (3 in the paper, 1 for SACGNN). Before
    H steps have passed the missing vectors repeat the start state at rest.
    With ``perception`` the humans (and the robot's pose) are what the
    simulated LiDAR, detector, tracker and AMCL-like pose error give
    (``mjcrowd.env.perceived``); with ``observation_delay`` everything but
    the goal is as it was that long ago.

    ## Action (``spaces.Box``, shape (2,), metres)
    The displacement (Δx, Δy) from the robot's position to its next position
    point. The box is [-v_pref·Δt, v_pref·Δt]²; a displacement longer than
    v_pref·Δt (a corner of the box) is scaled down along its direction to
    that length, so the robot never exceeds v_pref. There is no other
    scaling: a policy with outputs in [-1, 1] multiplies by v_pref·Δt. A
    non-finite action raises ``ValueError``.

    ## Transition
    Each step the humans' velocities are computed from the current state by
    the crowd (``crowd``, ``mjcrowd.humans.base.Crowd``; ORCA by default:
    humans see each other, and the robot only if ``robot_visible``), then
    the world advances Δt = 0.25 s: the holonomic world puts the robot on
    the point (V = ΔP/Δt); other worlds track it.

    ## Reward (named terms in ``info["reward_terms"]``, reward = their sum)
    ``reward="paper"`` (default, SH-SACGNN eq. 2): +2 success, -0.4 collision,
    gap - 0.2 when the surface gap is under 0.2 m, otherwise progress
    1.6·(‖P_t - P_g‖ - ‖P_{t+1} - P_g‖). ``reward="crowdnav"``: +1 success,
    -0.25 collision, (gap - 0.2)·0.5·Δt in discomfort, else 0.

    ## Episode end
    ``terminated`` on collision (the robot and human discs overlap at some
    time during the step, or the robot's disc enters a static obstacle, or,
    in the MuJoCo world with the default ``collision_source``, their geoms
    touch; ``info["collision_with"]`` says "human" or "obstacle"; ``collision_check="crowdnav"`` reproduces
    CrowdNav's check, which moves the humans with their previous step's
    velocity instead of the one they actually take) or success (the robot ends the step within its
    radius of the goal); collision wins when both happen. ``truncated`` when
    the clock reaches ``time_limit`` (24 s by default, which is CrowdNav's
    configured 25 s: it stops at t >= 25 - 1).

    ## Info
    ``event`` ("success", "collision", "timeout" or "running"), ``d_min``
    (smallest robot–human surface gap in the step), ``discomfort`` (d_min <
    0.2 without collision or success), ``human_collisions`` (human pairs
    overlapping after the step; only counted), ``disc_collision`` and
    ``contact`` (the two kinds of robot–human collision;
    ``collision_with``: "human", "obstacle" or None; ``obstacle_gap``: the
    smallest robot–obstacle surface gap of the step, ``inf`` without obstacles; ``collision_source``
    picks which ends the episode: by default the disc in the holonomic world,
    which has no contacts, and either of them in the MuJoCo world), ``reward_terms``, ``time``, ``case_seed``,
    ``perception`` (None with ground truth; else the episode's running
    tracking totals, ``TrackingMetrics.totals``: add them over episodes and
    ``mjcrowd.perception.metrics.summarise`` the sum).

    ## Starting state
    ``reset(seed=s)`` plays the case drawn from seed ``s``: test case i is
    ``seed=1000 + i``, validation case i is ``seed=i``. ``options={"case_seed":
    s}`` does the same without reseeding (an integer; numpy integers too). ``reset()`` without either draws a
    training case seed (>= 2000) from the env's generator.
    ``options={"scenario": mjcrowd.scenarios.Scenario(...)}`` plays a
    hand-made case (its ``seed`` is only a label). Any other option is
    refused (``RESET_OPTIONS``).

    ## Arguments
    Keyword arguments are the fields of ``mjcrowd.config.EnvConfig``:
    ``n_humans``, ``scenario``, ``world``, ``robot_model`` (``mjcrowd.robots``),
    ``crowd`` (``mjcrowd.humans.base``), ``robot_visible``, ``reward``,
    ``time_limit``, ``history_len``, ``collision_check``, ``perception``,
    ``observation_delay`` and the agent/ORCA sub-configs. Rendering: ``render_mode="rgb_array"`` (MuJoCo world only; a
    ``ValueError`` otherwise) makes ``render()`` return the current state as
    one (``render_height``, ``render_width``, 3) uint8 frame from
    ``render_camera`` (``top_down`` or ``chase``), with the goal, the trails
    and the tracked point drawn in (``mjcrowd.viz.render.CrowdRenderer``).

    ## Version history
    - v0: first release; ``humans_mask``, ``perception`` and
      ``observation_delay`` added (all-True mask and the same episodes with
      their defaults); ``obstacles``/``obstacles_mask``, ``scenario_file``
      and the scenario families (docs/scenarios.md) added: empty entries and
      the same episodes in CrowdNav's families.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}  # render_fps = 1/dt, set per env

    def __init__(self, render_mode: str | None = None, render_camera: str = "top_down",
                 render_width: int = 640, render_height: int = 480, **kwargs) -> None:
        self.config = config = EnvConfig(**kwargs)
        check_config(config)  # a scenario family's file, read and checked now
        self._scenario_config = config.scenario_config()
        n, h = config.n_humans, config.history_len
        bound = config.max_step_length
        self.action_space = spaces.Box(-bound, bound, shape=(2,), dtype=np.float64)
        big = OBSERVATION_BOUND
        self.observation_space = spaces.Dict(
            {
                "robot": spaces.Box(-big, big, (h, VECTOR_SIZE), np.float64),
                "humans": spaces.Box(-big, big, (n, h, VECTOR_SIZE), np.float64),
                "humans_mask": spaces.Box(0, 1, (n,), np.bool_),
                "goal": spaces.Box(-big, big, (2,), np.float64),
                "v_pref": spaces.Box(0.0, big, (1,), np.float64),
                "heading": spaces.Box(-np.pi, np.pi, (1,), np.float64),
                "yaw_rate": spaces.Box(-np.pi / config.dt, np.pi / config.dt, (1,), np.float64),
            }
        )
        self._obstacle_slots = k = obstacle_slots(config)
        # Always there (0 rows in CrowdNav's families), so a policy reads walls the same way everywhere.
        self.observation_space["obstacles"] = spaces.Box(-big, big, (k, CAPSULE_SIZE), np.float64)
        self.observation_space["obstacles_mask"] = spaces.Box(0, 1, (k,), np.bool_)
        self.world = make_world(config.world, config)
        self.crowd = make_crowd(config)
        if has_tick_hook(self.crowd):
            self._hook_crowd_ticks()
        self._collision_source = config.effective_collision_source
        # Read once: config properties recompute on every access.
        self._max_steps = config.max_steps
        self._max_step_length = config.max_step_length
        self._sensing = Sensing(config, self.world)
        self._count_human_overlaps = events.HumanOverlapCounter(n)
        self._goal = np.zeros(2)
        self._v_pref = np.array([config.robot.v_pref])
        self._steps = 0
        self._case_seed = -1
        self._reset_done = False
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / config.dt}
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self._renderer = None
        if render_mode is not None:
            from mjcrowd.viz.render import CrowdRenderer  # GL only when rendering is asked for

            self._renderer = CrowdRenderer(self, render_camera, width=render_width, height=render_height)

    # -- gymnasium API -----------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        options = _checked_options(options)
        super().reset(seed=seed)
        if "scenario" in options:
            return self._start(self._checked_scenario(options["scenario"]))
        if "case_seed" in options:
            case_seed = int(options["case_seed"])
        elif seed is not None:
            case_seed = int(seed)
        else:
            case_seed = int(self.np_random.integers(SPLIT_SEED_START["train"], MAX_CASE_SEED))
        config = self.config
        return self._start(make_case(case_seed, self._scenario_config, config.robot, config.human))

    def _start(self, scenario: Scenario):
        self.scenario = scenario
        self._case_seed = scenario.seed
        self._routes = HumanRoutes(scenario)
        self._human_goals = self._routes.targets
        self._obstacles, self._obstacles_mask = scenario.obstacle_map.observation(self._obstacle_slots)
        self._goal = scenario.robot_goal.copy()
        self.crowd.reset(scenario, crowd_rng(scenario.seed))
        self._sensing.begin(scenario.seed, scenario.obstacle_map)
        self._count_human_overlaps.reset()
        state = self.world.reset(scenario)
        self._sensing.started(state)
        self._steps = 0
        self._reset_done = True
        # Nothing has moved yet: the same keys as a step's info, at rest.
        self._obstacle_gap = float(scenario.obstacle_map.clearance(state.robot_position).min()) - state.robot_radius \
            if len(scenario.obstacle_map) else math.inf
        start = self._judge(events.current_gap(state), contact=False, state=state)
        terms = {k: 0.0 for k in reward_terms(self.config, False, False, np.inf, 0.0)}
        return self._observation(), self._info(state, start, terms, "running")

    def step(self, action):
        if not self._reset_done:
            raise RuntimeError("call reset() before step()")
        displacement = self._clip_action(action)
        world = self.world
        before = world.state
        report = world.step(before.robot_position + displacement, self._human_velocities(before))
        after = world.state
        self._routes.advance(after.human_positions)
        self._human_goals = self._routes.targets
        self._steps += 1
        self._sensing.stepped(before, after)
        config = self.config
        gap = events.step_gap(report, config.collision_check, before, displacement, config.dt)
        step = self._judge(gap, report.contact, after, report.obstacle_gap, report.obstacle_contact)
        self._obstacle_gap = report.obstacle_gap
        progress = distance(before.robot_position, self._goal) - distance(after.robot_position, self._goal)
        terms = reward_terms(config, step.collided, step.succeeded, gap, progress)
        terminated = step.terminated
        truncated = not terminated and self._steps >= self._max_steps
        if terminated or truncated:
            self._reset_done = False
        info = self._info(after, step, terms, events.event_name(step, truncated))
        return self._observation(), sum(terms.values()), terminated, truncated, info

    def render(self):
        """The current state as an (H, W, 3) uint8 frame; None without a render mode."""
        return None if self._renderer is None else self._renderer.render()

    def seen(self):
        """What the robot perceived at its latest scan (``perceived.SeenView``:
        LiDAR hits, tracks, slots and mask), for drawing; None with ground
        truth. Policies get only the observation."""
        return self._sensing.seen()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
        self._sensing.close()
        self.world.close()

    # -- helpers -----------------------------------------------------------

    def _checked_scenario(self, scenario) -> Scenario:
        """A hand-made case checks itself (``Scenario.__post_init__``); here
        only that it fits this env."""
        if not isinstance(scenario, Scenario):
            raise ValueError(f"options['scenario'] must be a Scenario, got {type(scenario).__name__}")
        n = self.config.n_humans
        if scenario.n_humans != n:
            raise ValueError(f"the scenario has {scenario.n_humans} humans, the env {n}")
        return scenario

    def _clip_action(self, action) -> np.ndarray:
        displacement = np.asarray(action, dtype=float).reshape(-1)
        if displacement.shape != (2,):
            raise ValueError(f"action must be a displacement (dx, dy), got shape {np.shape(action)}")
        dx, dy = displacement.tolist()  # two Python floats: cheaper than numpy's checks on a 2-vector
        if not (math.isfinite(dx) and math.isfinite(dy)):
            raise ValueError(f"action must be finite, got {[dx, dy]}")
        length = math.hypot(dx, dy)
        bound = self._max_step_length
        if length > bound:
            displacement = displacement * (bound / length)
        return displacement

    def _hook_crowd_ticks(self) -> None:
        """A crowd with a per-tick hook (``Crowd.tick_velocities``) is asked
        at every tick by a world that can (the MuJoCo world); elsewhere its
        step velocities hold for the step, as the protocol says."""
        if not hasattr(self.world, "human_tick"):
            return

        def tick(time, human_pos, human_vel, robot_pos, robot_vel):
            return self.crowd.tick_velocities(time, human_pos, human_vel, self._human_goals, robot_pos, robot_vel)

        self.world.human_tick = tick

    def _human_velocities(self, state) -> np.ndarray:
        return self.crowd.velocities(
            state.human_positions, state.human_velocities, self._human_goals,
            state.robot_position, state.robot_velocity,
        )

    def _judge(self, gap: float, contact: bool, state, obstacle_gap: float = math.inf,
               obstacle_contact: bool = False) -> events.StepEvents:
        # Success within the protocol's robot.radius of the goal, with or without footprint.
        return events.judge(gap, contact, self._collision_source, state.robot_position, self.config.robot.radius,
                            self._goal, obstacle_gap, obstacle_contact)

    def _info(self, state, step: events.StepEvents, terms: dict[str, float], event: str) -> dict:
        return {
            "event": event,
            "d_min": step.gap,
            "discomfort": events.is_discomfort(step),
            "human_collisions": self._count_human_overlaps(state),
            "disc_collision": step.disc_collision,
            "contact": step.contact,
            "collision_with": step.collision_with,
            "obstacle_gap": self._obstacle_gap,
            "reward_terms": terms,
            "time": state.time,
            "case_seed": self._case_seed,
            "perception": self._sensing.info(),
        }

    def _observation(self) -> dict[str, np.ndarray]:
        return {**self._sensing.observation(), "goal": self._goal.copy(), "v_pref": self._v_pref.copy(),
                "obstacles": self._obstacles.copy(), "obstacles_mask": self._obstacles_mask.copy()}


