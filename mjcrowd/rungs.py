"""The sim-to-real ladder's rungs: named presets of the env, one frozen dataclass each.

A ``Rung`` is the ladder's part of an ``EnvConfig``: the world and the four
factors. ``Rung.env_kwargs()`` gives the ``EnvConfig`` overrides; everything
else (humans, ``robot_visible``, scenario) is the run's. The presets, in
ladder order, each add one factor to the one before::

    holonomic             today's kinematic world (the 0.3 m disc)
    holonomic+footprint   the chassis's circumscribed radius (≈ 0.42 m)
    unicycle              the tracking layer on an ideal no-slip unicycle
    mujoco                the skid-steer base in MuJoCo
    +delay                actuation and observation delay
    +randomised           per-case physics
    real                  humans through LiDAR, detector and tracker; AMCL-like pose

The ladder is cumulative, so ``unicycle`` and later rungs keep the
footprint. A policy trained on the 0.3 m disc runs them without it unless
asked (``for_policy``): see ``mjcrowd.evaluation.ladder``.

Single factors go on ``bare-mujoco`` (today's MuJoCo world, every factor
off) one at a time: ``factor_rungs(("delay", "perception"))`` gives
``mujoco+delay`` and ``mujoco+perception``. ``DIAGNOSTIC_RUNGS`` take one part
of ``real`` away again (``real-true-pose``: the robot's own pose exact), to
say what that part costs. A new rung is a new ``Rung``::

    from mjcrowd.rungs import RUNGS, Rung
    heavy = RUNGS["mujoco"].with_factors(name="mujoco+slow-lidar", observation_delay=0.2)

and ``mjcrowd.evaluation.ladder.run_ladder(..., rungs=[..., heavy])`` runs it.
No module here imports the evaluation package.
"""

from __future__ import annotations

import dataclasses

from mjcrowd.config import (
    DEFAULT_ACTUATION_DELAY,
    DEFAULT_OBSERVATION_DELAY,
    WORLDS,
    RandomisationConfig,
)
from mjcrowd.perception.config import PerceptionConfig, PoseErrorConfig
from mjcrowd.validation import require

# A factor and the Rung fields it sets; "delay" is both delays (one rung).
FACTORS = {
    "footprint": ("footprint",),
    "delay": ("actuation_delay", "observation_delay"),
    "randomised": ("randomisation",),
    "perception": ("perception",),
}
# What a rung's parts are compared by: the world, then each factor.
PARTS = {"world": ("world",), **FACTORS}


@dataclasses.dataclass(frozen=True)
class Rung:
    """One rung: a world and the factors on in it (all off by default).

    ``adds`` says in a few words what this rung adds to the one before.
    """

    name: str
    world: str = "holonomic"
    footprint: bool = False
    actuation_delay: float = 0.0  # s (EnvConfig.actuation_delay)
    observation_delay: float = 0.0  # s (EnvConfig.observation_delay)
    randomisation: RandomisationConfig | None = None
    perception: PerceptionConfig | None = None
    adds: str = ""

    def __post_init__(self) -> None:
        require(isinstance(self.name, str) and self.name.strip() == self.name and self.name != ""
                and "/" not in self.name and self.name not in (".", ".."),
                f"a rung's name must be a non-empty folder name without '/', got {self.name!r}")
        require(self.world in WORLDS, f"rung {self.name}: world must be one of {', '.join(WORLDS)}, got {self.world!r}")
        require(isinstance(self.footprint, bool), f"rung {self.name}: footprint must be a bool")

    def env_kwargs(self) -> dict:
        """The ``EnvConfig`` keyword arguments this rung sets (always all of them)."""
        return {
            "world": self.world,
            "footprint": self.footprint,
            "actuation_delay": self.actuation_delay,
            "observation_delay": self.observation_delay,
            "randomisation": self.randomisation,
            "perception": self.perception,
        }

    def with_factors(self, **changes) -> "Rung":
        """A copy with some fields changed (``name``, ``adds``, ``world`` or factor fields)."""
        return dataclasses.replace(self, **changes)

    def parts_on(self) -> dict[str, object]:
        """The world and each factor's value: what two rungs are compared by."""
        return {part: tuple(getattr(self, f) for f in fields) for part, fields in PARTS.items()}

    def differences(self, other: "Rung") -> list[str]:
        """The parts (world or factor names) in which ``other`` differs from this rung."""
        mine, theirs = self.parts_on(), other.parts_on()
        return [part for part in PARTS if mine[part] != theirs[part]]

    def for_robot(self, robot) -> "Rung":
        """The rung on ``robot`` (a ``RobotSpec``): the default physics ranges
        become the robot's own (``RandomisationConfig.for_robot``: its rated
        payload); custom ranges stay. For the SCOUT MINI the rung itself."""
        if self.randomisation != RandomisationConfig():
            return self
        return self.with_factors(randomisation=RandomisationConfig.for_robot(robot))

    @property
    def factors(self) -> tuple[str, ...]:
        """The factors that are on."""
        off = Rung("off").parts_on()
        on = self.parts_on()
        return tuple(f for f in FACTORS if on[f] != off[f])


def _factor_fields(factor: str) -> dict:
    """The Rung fields that switch ``factor`` on, at their rung values."""
    return {
        "footprint": {"footprint": True},
        "delay": {"actuation_delay": DEFAULT_ACTUATION_DELAY, "observation_delay": DEFAULT_OBSERVATION_DELAY},
        "randomised": {"randomisation": RandomisationConfig()},
        "perception": {"perception": PerceptionConfig()},
    }[factor]


def _ladder() -> tuple[Rung, ...]:
    holonomic = Rung("holonomic", adds="today's kinematic world (CrowdNav's 0.3 m disc jumps to the point)")
    footprint = holonomic.with_factors(name="holonomic+footprint", **_factor_fields("footprint"),
                                       adds="the chassis's circumscribed radius instead of the 0.3 m disc")
    unicycle = footprint.with_factors(name="unicycle", world="unicycle",
                                      adds="the tracking layer drives an ideal no-slip unicycle (the base must turn)")
    mujoco = unicycle.with_factors(name="mujoco", world="mujoco",
                                   adds="the skid-steer base in MuJoCo (mass, slip, contacts)")
    delay = mujoco.with_factors(name="+delay", **_factor_fields("delay"),
                                adds=f"actuation delay {DEFAULT_ACTUATION_DELAY:g} s, observation delay "
                                     f"{DEFAULT_OBSERVATION_DELAY:g} s")
    randomised = delay.with_factors(name="+randomised", **_factor_fields("randomised"),
                                    adds="per-case physics from the case seed (friction, payload, torque, humans)")
    real = randomised.with_factors(name="real", **_factor_fields("perception"),
                                   adds="humans through a 2D LiDAR, detector and tracker; AMCL-like pose error")
    return holonomic, footprint, unicycle, mujoco, delay, randomised, real


LADDER = _ladder()
# Every preset by name, in ladder order; "+perception" is another name of "real".
RUNGS: dict[str, Rung] = {rung.name: rung for rung in LADDER}
# Rungs off the ladder to train on: ``real``'s delays and perception on the
# unicycle world, whose step costs about a tenth of a MuJoCo one, so a policy
# can learn from tracked humans from scratch within a session.
TRAINING_RUNGS = {
    "unicycle+delay+perception": RUNGS["unicycle"].with_factors(
        name="unicycle+delay+perception", **_factor_fields("delay"), **_factor_fields("perception"),
        adds="real's delays and perception (LiDAR, tracker, pose error) on the unicycle world"),
}
# Where a shipped checkpoint can have been trained: a world (training's --world)
# or a rung (training's --rung); ``--trained-world`` picks among them.
TRAINED_ON = tuple(dict.fromkeys((*WORLDS, *RUNGS, *TRAINING_RUNGS)))
ALIASES = {"+perception": "real"}
# The base of single factors: today's MuJoCo world, every factor off.
BARE_MUJOCO = Rung("bare-mujoco", world="mujoco", adds="today's MuJoCo world, every factor off (the 0.3 m disc)")


def factor_rung(factor: str) -> Rung:
    """``bare-mujoco`` with one factor on: ``mujoco+<factor>``."""
    if factor not in FACTORS:
        raise ValueError(f"unknown factor {factor!r}; choose from {', '.join(FACTORS)}")
    return BARE_MUJOCO.with_factors(name=f"mujoco+{factor}", **_factor_fields(factor),
                                    adds=f"{factor} alone on bare-mujoco")


FACTOR_RUNGS = {f"mujoco+{factor}": factor_rung(factor) for factor in FACTORS}
# Rungs that take one part of ``real`` away again, to say which part costs
# what: with the robot's own pose exact, what is left of ``real``'s cost
# (over ``+randomised``, where the humans are known exactly) is the humans'
# perception, LiDAR to tracker.
DIAGNOSTIC_RUNGS = {
    "real-true-pose": RUNGS["real"].with_factors(
        name="real-true-pose",
        perception=PerceptionConfig(pose_error=PoseErrorConfig(position_sigma=0.0, heading_sigma=0.0)),
        adds="real with the robot's own pose exact: humans through LiDAR and tracker only"),
}


def parse_factors(text: str | None) -> tuple[str, ...]:
    """``"delay,perception"`` as factor names (each once, in the order given)."""
    if text is None:
        return ()
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise ValueError(f"--factors needs at least one of {', '.join(FACTORS)}, got {text!r}")
    unknown = [name for name in names if name not in FACTORS]
    if unknown:
        raise ValueError(f"unknown factor{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}; "
                         f"choose from {', '.join(FACTORS)}")
    return tuple(dict.fromkeys(names))


def factor_rungs(factors) -> tuple[Rung, ...]:
    """``bare-mujoco`` and each factor alone on it."""
    return (BARE_MUJOCO, *(factor_rung(f) for f in factors))


def rung_names() -> list[str]:
    return [*RUNGS, *ALIASES, BARE_MUJOCO.name, *FACTOR_RUNGS, *DIAGNOSTIC_RUNGS, *TRAINING_RUNGS]


def get_rung(name: str) -> Rung:
    """A preset by name: a ladder rung, ``bare-mujoco``, ``mujoco+<factor>``, a diagnostic or a training rung."""
    name = ALIASES.get(name, name)
    if name in RUNGS:
        return RUNGS[name]
    if name == BARE_MUJOCO.name:
        return BARE_MUJOCO
    if name in FACTOR_RUNGS:
        return FACTOR_RUNGS[name]
    if name in DIAGNOSTIC_RUNGS:
        return DIAGNOSTIC_RUNGS[name]
    if name in TRAINING_RUNGS:
        return TRAINING_RUNGS[name]
    raise ValueError(f"unknown rung {name!r}; choose one of {', '.join(rung_names())}")


def for_policy(rung: Rung, footprint: bool) -> Rung:
    """The rung as a policy runs it: its footprint only where the policy takes
    the true radius (``footprint``; see ``mjcrowd.evaluation.ladder``)."""
    return rung if footprint or not rung.footprint else rung.with_factors(footprint=False)


__all__ = ["ALIASES", "BARE_MUJOCO", "DIAGNOSTIC_RUNGS", "FACTORS", "FACTOR_RUNGS", "LADDER", "RUNGS", "Rung", "TRAINED_ON",
           "TRAINING_RUNGS", "factor_rung", "factor_rungs", "for_policy", "get_rung", "parse_factors", "rung_names"]
