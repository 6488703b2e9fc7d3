"""How the humans move: the ``Crowd`` protocol, the crowd registry and ``make_crowd``.

The env asks its crowd for the humans' velocities once per control step
(``velocities``) and hands them to the world, which moves the humans with
them for the step. A crowd that must react faster (a force model at the
tick rate) also implements ``tick_velocities``: the MuJoCo world then asks it
again at every control tick and re-sets the humans' servos with the answer.
The kinematic worlds move the humans at constant velocity over a step and
never call it.

``make_crowd(config)`` resolves ``EnvConfig.crowd`` as every registry does
(``mjcrowd.registry``): a built-in (``"orca"``), ``"package.module:attr"`` or
an entry point in the group ``mjcrowd.crowds``. Built in: ``"orca"``
(``mjcrowd.humans.orca``) and ``"social-force"`` (``mjcrowd.humans.social_force``:
humans who always see the robot and react to it). The name stands for a factory
that takes the ``EnvConfig`` and returns a ``Crowd``.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from mjcrowd.registry import Registry

CROWDS = Registry("crowd", "mjcrowd.crowds", {
    "orca": "mjcrowd.humans.orca:OrcaCrowd.from_env_config",
    "social-force": "mjcrowd.humans.social_force:SocialForceCrowd.from_env_config",
})
# Stream key of a crowd's per-case generator: np.random.default_rng([case_seed, this]).
CROWD_STREAM = 0x43524F57  # "CROW"


def crowd_rng(case_seed: int) -> np.random.Generator:
    """The generator a crowd gets at reset for a case: its own stream of the
    case seed, so a stochastic crowd plays the same case the same way and
    draws nothing from the env's or the policy's generators."""
    return np.random.default_rng([int(case_seed) % 2**64, CROWD_STREAM])


@runtime_checkable
class Crowd(Protocol):
    """The humans' motion model. Arrays are world-frame, metres and m/s; N humans.

    Subclassing is optional (any object with ``reset`` and ``velocities``
    will do); a subclass inherits the no-op ``reset`` and ``tick_velocities``.
    """

    def reset(self, scenario, rng: np.random.Generator) -> None:
        """A new episode starts from ``scenario`` (``mjcrowd.scenarios.Scenario``:
        starts, goals, radii). ``rng`` is the case's own generator
        (``crowd_rng``): the one source of randomness a crowd may use."""

    def velocities(self, human_pos: np.ndarray, human_vel: np.ndarray, human_goals: np.ndarray,
                   robot_pos: np.ndarray, robot_vel: np.ndarray) -> np.ndarray:
        """The humans' velocities (N, 2) for the coming control step, from
        their positions and velocities (N, 2), goals (N, 2) and the robot's
        position and velocity (2,). Called once per control step, before the
        world steps."""
        ...

    def tick_velocities(self, time: float, human_pos: np.ndarray, human_vel: np.ndarray, human_goals: np.ndarray,
                        robot_pos: np.ndarray, robot_vel: np.ndarray) -> np.ndarray | None:
        """Optional per-tick hook of physical worlds: new velocities (N, 2) at
        simulated ``time`` inside a step (every control tick, before the
        physics advances), or None to keep the step's. The default keeps
        them, and a crowd that keeps this default is never called per tick."""
        return None


def has_tick_hook(crowd) -> bool:
    """Whether ``crowd`` overrides the per-tick hook (the worlds call it only then)."""
    hook = getattr(type(crowd), "tick_velocities", None)
    return hook is not None and hook is not Crowd.tick_velocities


def make_crowd(config) -> Crowd:
    """The crowd that ``config.crowd`` names, built for an ``EnvConfig``."""
    crowd = CROWDS.resolve(config.crowd)(config)
    missing = [name for name in ("reset", "velocities") if not callable(getattr(crowd, name, None))]
    if missing:
        raise TypeError(f"crowd {config.crowd!r} gives {type(crowd).__name__}, which lacks {', '.join(missing)}")
    return crowd


__all__ = ["CROWDS", "CROWD_STREAM", "Crowd", "crowd_rng", "has_tick_hook", "make_crowd"]
