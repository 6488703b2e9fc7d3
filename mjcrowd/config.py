"""Frozen configuration dataclasses: the one place for every tunable.

Defaults reproduce the CrowdNav protocol (vita-epfl/CrowdNav, env.config) and
the SH-SACGNN paper. Each dataclass validates itself on construction so a bad
value fails early with a message that names the field.
"""

from __future__ import annotations

import dataclasses

from typing import Any

from mjcrowd.humans.base import CROWDS
from mjcrowd.perception.config import PerceptionConfig, whole_periods
from mjcrowd.robots import DEFAULT_ROBOT, RobotSpec, robot_spec
from mjcrowd.robots.scout_mini.tracking import TRACKER_OPTIONS, with_tracker_option
from mjcrowd.validation import MAX_EPISODE_STEPS
from mjcrowd.validation import check_ranges as _check_ranges
from mjcrowd.validation import choice as _choice
from mjcrowd.validation import non_negative as _non_negative
from mjcrowd.validation import positive as _positive
from mjcrowd.validation import require as _require

CONTROL_DT = 0.25  # s, one control step (CrowdNav time_step, paper Δt)
DISCOMFORT_DIST = 0.2  # m, surface gap under which a human is uncomfortable
HISTORY_LEN = 3  # history vectors per agent: t-2, t-1, t (paper section III)
V_PREF = 1.0  # m/s, preferred speed of robot and humans (CrowdNav)
# |value| bound of positions (m) and velocities (m/s) in the observation
# space: far beyond any arena, so leaving it means something went wrong.
OBSERVATION_BOUND = 1000.0
# Sim-to-real ladder, +delay rung: how old the policy's view is. A spinning
# LiDAR publishes after a revolution (0.1 s at the VLP-16's default 10 Hz) and
# its driver stamps ~0.02 s late (DESIGN.md): 0.12 s, rounded to whole 0.05 s
# scan periods of the simulated 20 Hz LiDAR, the granularity of observation_delay.
DEFAULT_OBSERVATION_DELAY = 0.1  # s

# Seed splits of the CrowdNav protocol: case i of a split uses seed start + i.
SPLIT_SEED_START = {"val": 0, "test": 1000, "train": 2000}
SPLIT_SIZE = {"val": 100, "test": 500}
# Training case seeds are drawn from [SPLIT_SEED_START["train"], MAX_CASE_SEED).
MAX_CASE_SEED = 2**31 - 1


@dataclasses.dataclass(frozen=True)
class AgentConfig:
    """Body of one agent (robot or human)."""

    radius: float = 0.3
    v_pref: float = V_PREF

    def __post_init__(self) -> None:
        _positive("radius", self.radius)
        _positive("v_pref", self.v_pref)


# CrowdNav's generators (mjcrowd.scenarios), case for case as CrowdNav draws them.
CROWDNAV_SCENARIOS = ("circle_crossing", "square_crossing")
# The shipped scenario families: mjcrowd/scenes/<name>.toml (mjcrowd.scenes).
SCENE_FAMILIES = ("corridor", "doorway", "intersection", "parallel", "groups")
SCENARIOS = CROWDNAV_SCENARIOS + SCENE_FAMILIES


@dataclasses.dataclass(frozen=True)
class ScenarioConfig:
    """Where agents start and where they go (CrowdNav's generators)."""

    name: str = "circle_crossing"
    n_humans: int = 5
    circle_radius: float = 4.0
    square_width: float = 10.0
    # Draws allowed per human before the scenario is declared impossible.
    max_draws_per_human: int = 10_000
    # A user's scenario file (TOML, mjcrowd.scenes); when set it replaces ``name``.
    scenario_file: str = ""

    def __post_init__(self) -> None:
        _choice("scenario", self.name, SCENARIOS)
        _require(isinstance(self.scenario_file, str), f"scenario_file must be a path string, got {self.scenario_file!r}")
        _require(
            isinstance(self.n_humans, int) and self.n_humans >= 1,
            f"n_humans must be an integer >= 1, got {self.n_humans!r}",
        )
        _positive("circle_radius", self.circle_radius)
        _positive("square_width", self.square_width)
        _require(self.max_draws_per_human >= 1, "max_draws_per_human must be >= 1")

    @property
    def is_family(self) -> bool:
        """Drawn from a scenario file (a shipped family or the user's), not by CrowdNav's generators."""
        return bool(self.scenario_file) or self.name not in CROWDNAV_SCENARIOS

    @property
    def family_source(self) -> str:
        """What ``mjcrowd.scenes.load_family`` reads: the user's file, else the shipped family's name."""
        return self.scenario_file or self.name


@dataclasses.dataclass(frozen=True)
class OrcaConfig:
    """RVO2 parameters, as CrowdNav's ORCA policy sets them."""

    neighbor_dist: float = 10.0
    max_neighbors: int = 10
    time_horizon: float = 5.0
    time_horizon_obst: float = 5.0
    # RVO2 agent radius = body radius + radius_margin + safety_space.
    radius_margin: float = 0.01
    safety_space: float = 0.0

    def __post_init__(self) -> None:
        _positive("neighbor_dist", self.neighbor_dist)
        _require(self.max_neighbors >= 1, "max_neighbors must be >= 1")
        _positive("time_horizon", self.time_horizon)
        _positive("time_horizon_obst", self.time_horizon_obst)
        _non_negative("radius_margin", self.radius_margin)
        _non_negative("safety_space", self.safety_space)


@dataclasses.dataclass(frozen=True)
class SocialForceConfig:
    """The social force crowd's parameters (``mjcrowd.humans.social_force``).

    PySocialForce's ``default.toml`` (Gao & Kreiss; Moussaïd et al. 2009's
    interaction) unless said otherwise: relaxation time τ, the social
    strength A with λ, γ, n and n′ of the anisotropic interaction, the
    obstacle strength and σ, and the top speed as a multiple of the
    preferred speed (its ``max_speed_multiplier``).
    """

    relaxation_time: float = 0.5  # s, τ
    social_strength: float = 5.1  # m/s², A
    lambda_importance: float = 2.0  # λ, weight of the relative velocity
    gamma: float = 0.35  # γ: B = γ·|t|
    n_angular: float = 2.0  # n, sharpness of the sideways (angular) force
    n_velocity: float = 3.0  # n′, sharpness of the slowing (velocity) force
    obstacle_strength: float = 10.0  # m/s² at a wall's surface
    obstacle_sigma: float = 0.2  # m, decay length of the wall force
    max_speed_factor: float = 1.3  # top speed / preferred speed
    # m/s², the limit on the total force (per unit mass). Ours, not
    # PySocialForce's (which has none): above the desired force from rest
    # (v_pref / τ = 2 m/s²), so walking is never clipped, and near what the
    # MuJoCo humans' servos deliver (300 N per axis on 70 kg: 4.3 m/s²).
    max_acceleration: float = 5.0
    # Walking groups (a scenario's ``human_groups``; Moussaïd et al. 2010,
    # PLoS ONE 5:e10047, as PySocialForce's ``group_coherence_force`` and
    # ``group_repulsive_force``): m/s² towards the group's centre of mass
    # while farther from it than (size − 1)/2 m, and m/s² away from a member
    # whose centre is closer than ``group_repulsion_distance``. No gaze term.
    group_coherence: float = 3.0
    group_repulsion: float = 1.0
    group_repulsion_distance: float = 0.55  # m, between centres

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            _positive(f"social_force.{field.name}", getattr(self, field.name))
        _require(self.max_speed_factor >= 1.0,
                 f"social_force.max_speed_factor must be >= 1, got {self.max_speed_factor!r}")


REWARDS = ("paper", "crowdnav")


def _finite_weights(config) -> None:
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        _require(
            isinstance(value, (int, float)) and value == value and abs(value) != float("inf"),
            f"reward weight {field.name} must be a finite number, got {value!r}",
        )


@dataclasses.dataclass(frozen=True)
class PaperReward:
    """SH-SACGNN reward (paper eq. 2): goal, collision, discomfort, progress."""

    success: float = 2.0
    collision: float = -0.4
    progress_scale: float = 1.6

    def __post_init__(self) -> None:
        _finite_weights(self)


@dataclasses.dataclass(frozen=True)
class CrowdNavReward:
    """CrowdNav's reward (env.config): goal, collision, scaled discomfort."""

    success: float = 1.0
    collision: float = -0.25
    discomfort_dist: float = DISCOMFORT_DIST
    discomfort_penalty_factor: float = 0.5

    def __post_init__(self) -> None:
        _finite_weights(self)
        _non_negative("crowdnav_reward.discomfort_dist", self.discomfort_dist)


# Sim-to-real ladder, +delay rung: actuation delay (s) from a new next point
# to the tracking layer (mjcrowd.worlds.delay). Assumed: one CAN motion frame
# period (20 ms: the SCOUT MINI takes a motion frame every 20 ms, so a new
# command waits up to one frame) plus ~10 ms for the policy's decision
# (benchmarks/policy_latency.py targets <= 3 ms) and ROS/SDK transport to the
# base driver. A whole number of 10 ms tracking ticks: 3.
DEFAULT_ACTUATION_DELAY = 0.03


def _range(name: str, value, minimum: float = 0.0, strict: bool = False) -> None:
    """A (low, high) pair of finite numbers, minimum <= low <= high (low > minimum if strict)."""
    ok = isinstance(value, tuple) and len(value) == 2 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and v == v and abs(v) != float("inf")
        for v in value
    )
    ok = ok and value[0] <= value[1] and (value[0] > minimum if strict else value[0] >= minimum)
    bound = ">" if strict else ">="
    _require(ok, f"randomisation.{name} must be a (low, high) tuple with {minimum:g} {bound} low <= high, got {value!r}")


@dataclasses.dataclass(frozen=True)
class RandomisationConfig:
    """+randomised rung: uniform ranges (low, high) of the physics drawn per
    case from the case seed (mjcrowd.worlds.randomisation). low == high pins
    a value. MuJoCo world only."""

    # Wheel-floor sliding friction, set on the wheels and the floor alike (MuJoCo
    # takes the larger of the two). DESIGN.md's rubber figures: wet concrete
    # 0.45-0.75, dry concrete 0.6-0.85, >= 0.6 advised for floors, carpet
    # 1.0-1.3: from wet concrete's low end to carpet's low end.
    friction: tuple[float, float] = (0.45, 1.0)
    # Payload on the top plate (kg): up to the SCOUT MINI's rated 10 kg (AgileX's
    # figure as quoted in the ladder issue; not re-checked here). Another
    # robot's ranges: for_robot (up to its RobotSpec.payload_mass_max).
    payload_mass: tuple[float, float] = (0.0, 10.0)
    # Horizontal offset (m) of the payload's centre from the chassis centre,
    # uniform over a disc of this radius. Assumption: a load placed by hand
    # on the 0.54 x 0.36 m top plate, within 0.1 m of its middle.
    payload_offset: float = 0.1
    # Scale of the wheel motors' torque limit (the actuators' forcerange,
    # 8 N·m), one for all four (one battery). Assumption: ±20 % for battery
    # charge and motor spread; no published figure.
    wheel_torque_scale: tuple[float, float] = (0.8, 1.2)
    # Per-human body mass (kg), nominal 70. Assumption: the range of adult
    # body mass; the servo gain follows the mass (0.1 s time constant kept).
    human_mass: tuple[float, float] = (50.0, 100.0)
    # Per-human scale of the servo force limit (300 N per axis): how hard a
    # human pushes and how well it resists a push. Assumption: ±30 %.
    human_force_scale: tuple[float, float] = (0.7, 1.3)

    def __post_init__(self) -> None:
        _range("friction", self.friction, strict=True)
        _range("payload_mass", self.payload_mass)
        _non_negative("randomisation.payload_offset", self.payload_offset)
        _range("wheel_torque_scale", self.wheel_torque_scale, strict=True)
        _range("human_mass", self.human_mass, strict=True)
        _range("human_force_scale", self.human_force_scale, strict=True)

    @classmethod
    def for_robot(cls, robot: RobotSpec) -> "RandomisationConfig":
        """The default ranges with the payload up to ``robot``'s rated one
        (the +randomised rung and --randomised on that robot; for the SCOUT
        MINI equal to the defaults)."""
        return cls(payload_mass=(0.0, float(robot.payload_mass_max)))


# The built-in worlds (mjcrowd.worlds.WORLDS, the world registry, resolves
# these and user worlds alike); the CLI offers these as choices.
WORLDS = ("holonomic", "unicycle", "mujoco")
# Worlds without contact physics: the robot is a disc that moves by a rule.
KINEMATIC_WORLDS = ("holonomic", "unicycle")
# "continuous": the robot and human discs over the motion they actually make
# in the step. "crowdnav": CrowdNav's check, which moves each human with its
# previous velocity (kept to reproduce CrowdNav's numbers exactly).
COLLISION_CHECKS = ("continuous", "crowdnav")
# What ends an episode as a collision: "disc" (the benchmark discs overlap),
# "contact" (MuJoCo geoms touch; physical worlds only), "either", or "auto":
# "disc" in a kinematic world, "either" in a physical one. In MuJoCo a human
# that walks into the robot is stopped by the chassis (whose corners reach
# 0.42 m, past the 0.3 m disc) before the discs overlap, so the disc alone
# would miss most real collisions.
COLLISION_SOURCES = ("auto", "disc", "contact", "either")


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """Everything `mjcrowd/CrowdNav-v0` takes as keyword arguments.

    time_limit: the episode is truncated once the clock reaches it. CrowdNav
    configures 25 s but ends at ``t >= time_limit - 1``, i.e. after 24 s of
    motion; the default 24.0 here gives the same outcomes.
    """

    n_humans: int = 5
    scenario: str = "circle_crossing"
    # A scenario file (TOML; docs/scenarios.md): a user's family of cases with
    # walls and regions; when set it replaces ``scenario``. "" = none.
    scenario_file: str = ""
    world: str = "holonomic"
    # The robot (mjcrowd.robots.ROBOTS): a built-in name, "package.module:attr"
    # or an entry point of mjcrowd.robots, giving a RobotSpec.
    robot_model: str = DEFAULT_ROBOT
    # How the humans move (mjcrowd.humans.base.CROWDS), resolved like robot_model.
    crowd: str = "orca"
    robot_visible: bool = False
    # Which reward, and its weights (only the chosen one's are used).
    reward: str = "paper"
    paper_reward: PaperReward = PaperReward()
    crowdnav_reward: CrowdNavReward = CrowdNavReward()
    time_limit: float = 24.0
    history_len: int = HISTORY_LEN
    collision_check: str = "continuous"
    collision_source: str = "auto"
    dt: float = CONTROL_DT
    # The robot's body in the protocol: None (the default) is CrowdNav's 0.3 m
    # disc with v_pref = the protocol's 1 m/s capped at the robot's top speed
    # (RobotSpec.top_speed: the Kobuki is told 0.7 m/s), set on construction.
    robot: AgentConfig | None = None
    human: AgentConfig = AgentConfig()
    orca: OrcaConfig = OrcaConfig()
    # The "social-force" crowd's parameters (used only with crowd="social-force").
    social_force: SocialForceConfig = SocialForceConfig()
    circle_radius: float = ScenarioConfig.circle_radius
    square_width: float = ScenarioConfig.square_width
    # Unicycle and physical worlds: the tracking layer of the robot; None (the
    # default) is the robot's own (RobotSpec.tracking), set here on construction.
    tracking: Any = None
    # A named tracker option (mjcrowd.robots.scout_mini.tracking.TRACKER_OPTIONS)
    # set over ``tracking``: "default" leaves it as it is. Unicycle and physical
    # worlds only.
    tracker: str = "default"
    # Ladder holonomic+footprint: the robot's body is its chassis's
    # circumscribed disc (RobotSpec.footprint_radius; the SCOUT MINI's ≈ 0.42 m) instead of robot.radius,
    # wherever the body matters: the observation's r, the humans' ORCA, the
    # disc collision check and the discomfort gap (robot_body_radius). Not in
    # scenario generation (the same cases) nor the success tolerance (within
    # robot.radius of the goal, the protocol's 0.3 m).
    footprint: bool = False
    # With footprint, kinematic worlds: the collision check and the discomfort
    # gap use the robot's shape (RobotSpec.footprint: the SCOUT MINI's box,
    # the Kobuki's circle; mjcrowd.worlds.shape_gap), sampled over the step,
    # instead of its circumscribed disc. The observation keeps the disc's
    # radius (robot_body_radius) for policies that read one. A named option:
    # off by default, so the default is the disc, bit for bit.
    footprint_shape: bool = False
    # Ladder +delay (s): a new next point reaches the tracking layer this late
    # and the previous one runs meanwhile (unicycle and MuJoCo worlds; 0 = off;
    # whole tracking ticks, under one control step). Rung value: DEFAULT_ACTUATION_DELAY.
    actuation_delay: float = 0.0
    # Ladder +randomised: physics ranges drawn per case (MuJoCo world); None = off.
    randomisation: RandomisationConfig | None = None

    # Ladder +perception / real: the humans only through a simulated 2D LiDAR,
    # detector and tracker, the robot's pose with AMCL-like error
    # (mjcrowd.env.perceived); None = ground truth, every slot filled.
    perception: PerceptionConfig | None = None
    # Ladder +delay (s): the policy sees the world as it was this long ago; a
    # whole number of LiDAR scan periods (0.05 s; perception's lidar if set).
    # Rung value: DEFAULT_OBSERVATION_DELAY.
    observation_delay: float = 0.0

    def __post_init__(self) -> None:
        self._check_world()
        robot = self.robot_spec
        CROWDS.source(self.crowd)  # a name that resolves to nothing fails here, naming the choices
        if self.tracking is None:
            object.__setattr__(self, "tracking", robot.tracking)
        if self.robot is None:
            object.__setattr__(self, "robot", AgentConfig(v_pref=min(V_PREF, robot.top_speed)))
        _choice("collision_source", self.collision_source, COLLISION_SOURCES)
        _require(
            self.world not in KINEMATIC_WORLDS or self.collision_source in ("auto", "disc"),
            f"collision_source {self.collision_source!r} needs a physical world; the {self.world} world has no contacts",
        )
        tracking_type = type(robot.tracking)
        _require(isinstance(self.tracking, tracking_type),
                 f"tracking must be a {tracking_type.__module__}.{tracking_type.__name__} (robot {self.robot_model!r}'s)")
        _choice("tracker", self.tracker, tuple(TRACKER_OPTIONS))
        if self.tracker != "default":
            _require(self.world != "holonomic",
                     f"tracker {self.tracker!r} needs a world with a tracking layer (unicycle or mujoco)")
            object.__setattr__(self, "tracking", with_tracker_option(self.tracking, self.tracker))
        _choice("reward", self.reward, REWARDS)
        _require(isinstance(self.paper_reward, PaperReward), "paper_reward must be a mjcrowd.config.PaperReward")
        _require(isinstance(self.crowdnav_reward, CrowdNavReward),
                 "crowdnav_reward must be a mjcrowd.config.CrowdNavReward")
        _choice("collision_check", self.collision_check, COLLISION_CHECKS)
        _require(isinstance(self.robot, AgentConfig), "robot must be an AgentConfig")
        _require(isinstance(self.human, AgentConfig), "human must be an AgentConfig")
        _require(isinstance(self.orca, OrcaConfig), "orca must be an OrcaConfig")
        _require(isinstance(self.social_force, SocialForceConfig), "social_force must be a SocialForceConfig")
        _require(isinstance(self.robot_visible, bool), "robot_visible must be a bool")
        _require(isinstance(self.footprint, bool), "footprint must be a bool")
        _require(isinstance(self.footprint_shape, bool), "footprint_shape must be a bool")
        _require(not self.footprint_shape or (self.footprint and self.world in KINEMATIC_WORLDS),
                 "footprint_shape needs footprint and a kinematic world (holonomic or unicycle); "
                 "a physical world has the shape's contacts already")
        _positive("time_limit", self.time_limit)
        _positive("dt", self.dt)
        _require(
            isinstance(self.history_len, int) and self.history_len >= 1,
            f"history_len must be an integer >= 1, got {self.history_len!r}",
        )
        _require(self.time_limit >= self.dt, "time_limit must be at least one control step")
        _non_negative("actuation_delay", self.actuation_delay)
        delay_ticks = self.actuation_delay * self.tracking.control_rate_hz
        _require(
            abs(delay_ticks - round(delay_ticks)) <= 1e-9 * max(1.0, delay_ticks),
            f"actuation_delay must be a whole number of tracking ticks ({self.tracking.dt:g} s), "
            f"got {self.actuation_delay!r}",
        )
        _require(self.actuation_delay < self.dt, f"actuation_delay must be shorter than dt ({self.dt:g} s)")
        _require(self.actuation_delay == 0 or self.world != "holonomic",
                 "actuation_delay needs a world with a tracking layer (unicycle or mujoco)")
        _require(self.randomisation is None or isinstance(self.randomisation, RandomisationConfig),
                 "randomisation must be None or a mjcrowd.config.RandomisationConfig")
        _require(self.randomisation is None or self.world == "mujoco",
                 f"randomisation needs the mujoco world (physics to randomise), got world {self.world!r}")
        _require(self.perception is None or isinstance(self.perception, PerceptionConfig),
                 "perception must be None or a mjcrowd.perception.PerceptionConfig")
        if self.perception is not None:
            self.perception.lidar.scans_per(self.dt)  # whole scans per control step
        _non_negative("observation_delay", self.observation_delay)
        self._check_bounds()
        whole_periods(self.observation_delay, self.scan_period, "observation_delay")
        # Builds (and so validates) the scenario part now, not at first reset.
        # (A family's file is read and checked by mjcrowd.scenes.check_config,
        # which the env and the runners call: the scenes import this module.)
        self.scenario_config()

    def _check_world(self) -> None:
        if self.world in WORLDS:
            return
        from mjcrowd.worlds import WORLDS as WORLD_REGISTRY  # the registry alone: the worlds import this module

        WORLD_REGISTRY.source(self.world)

    def _check_bounds(self) -> None:
        """Every scalar within its documented range (validation.ENV_RANGES),
        then the episode's length: at most MAX_EPISODE_STEPS control steps,
        and no delay longer than the episode."""
        _check_ranges(self)
        _require(self.time_limit / self.dt <= MAX_EPISODE_STEPS,
                 f"time_limit / dt must be at most {MAX_EPISODE_STEPS} control steps per episode, got "
                 f"{self.time_limit:g} s / {self.dt:g} s = {self.time_limit / self.dt:.3g} steps")
        _require(self.observation_delay <= self.time_limit,
                 f"observation_delay must be at most time_limit ({self.time_limit:g} s), got {self.observation_delay:g} s")

    def scenario_config(self) -> ScenarioConfig:
        return ScenarioConfig(
            name=self.scenario,
            n_humans=self.n_humans,
            circle_radius=self.circle_radius,
            square_width=self.square_width,
            scenario_file=self.scenario_file,
        )

    @property
    def effective_collision_source(self) -> str:
        if self.collision_source != "auto":
            return self.collision_source
        return "disc" if self.world in KINEMATIC_WORLDS else "either"

    @property
    def robot_body_radius(self) -> float:
        """m, the robot's disc for collisions, discomfort, ORCA and the
        observation: the chassis's circumscribed radius with ``footprint``
        (``RobotSpec.footprint_radius``), else ``robot.radius``. Scenario
        placement and the success tolerance keep ``robot.radius``."""
        return self.robot_spec.footprint_radius if self.footprint else self.robot.radius

    @property
    def robot_spec(self) -> RobotSpec:
        """The ``RobotSpec`` that ``robot_model`` names."""
        return robot_spec(self.robot_model)

    @property
    def scan_period(self) -> float:
        """s, of the (simulated) LiDAR: the clock of perception and of observation_delay."""
        return (self.perception or PerceptionConfig()).lidar.scan_period

    @property
    def max_steps(self) -> int:
        return int(round(self.time_limit / self.dt))

    @property
    def max_step_length(self) -> float:
        """The action bound: v_pref · Δt metres per control step."""
        return self.robot.v_pref * self.dt
