"""The policy interface: observation in, displacement out, nothing else.

A policy sees only the env's observation dict (see ``CrowdNavEnv``) and
returns the displacement (Δx, Δy) to the robot's next position point. It
never holds a reference to the env or the world. Human slots whose
``humans_mask`` is False hold no human and must be ignored.
"""

from __future__ import annotations

import abc

import numpy as np

from mjcrowd.env.observation import POS_X, POS_Y, RADIUS, VEL_X, VEL_Y


class Policy(abc.ABC):
    """What every tool of mjcrowd calls: ``reset(rng)`` and ``act(observation)``.

    A policy need not subclass this: any object with these two methods plays
    (``mjcrowd eval --policy mypkg.mod:MyPolicy``). The attributes below are
    optional; the tools read them through ``policy_attribute``, which falls
    back to these defaults, so a plain class that declares none still runs
    through every command (docs/custom-policy.md).

    The action is always the next position point (Δx, Δy). That is the
    paper's interface, and the tracking layer that turns next points into
    wheel commands on the physical rungs is part of what the ladder measures,
    so a policy cannot bypass it with (v, ω) or wheel commands.
    """

    name: str = "policy"
    """Display name in tables and progress bars."""

    trained_radius: float | None = None
    """The robot body radius (m) the policy was trained with; None for a
    policy that was not trained (it plays at the radius the env gives it)."""

    trained_footprint: bool | None = None
    """Whether it was trained at the chassis's circumscribed radius (the
    ``footprint`` factor). None: not trained, so the ladder's footprint rungs
    give it the true radius; True/False: the rungs keep the radius it knows."""

    reads_humans_mask: bool = False
    """Whether it honours ``observation["humans_mask"]``. One that does not
    sees an empty slot as a far human at rest (``EMPTY_SLOT_POSITION``),
    which only happens on rungs with perception."""

    last_decision: dict | None = None
    """After ``act``: what the decision looked at (e.g. ``attention``,
    ``samples``), for the paper-style figures; None where it keeps nothing."""

    def reset(self, rng: np.random.Generator) -> None:
        """Start of an episode; stochastic policies draw from ``rng`` only."""

    @abc.abstractmethod
    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """The displacement (2,) in metres for this control step."""


# The optional attributes above, by name: what a policy that declares none has.
OPTIONAL_ATTRIBUTES = ("name", "trained_radius", "trained_footprint", "reads_humans_mask", "last_decision")


def policy_attribute(policy, name: str):
    """An optional ``Policy`` attribute of any policy object, or its default."""
    if name not in OPTIONAL_ATTRIBUTES:
        raise AttributeError(f"{name!r} is not an optional Policy attribute ({', '.join(OPTIONAL_ATTRIBUTES)})")
    return getattr(policy, name, getattr(Policy, name))


def check_policy_object(policy, source: str) -> None:
    """Refuse an object that cannot play: it needs callable ``reset`` and ``act``."""
    missing = [m for m in ("reset", "act") if not callable(getattr(policy, m, None))]
    if missing:
        raise TypeError(f"{source} built {type(policy).__name__!r}, which has no {' or '.join(missing)} method; "
                        f"a policy needs reset(rng) and act(observation) (mjcrowd.policies.base.Policy)")


def latest_states(observation: dict[str, np.ndarray]):
    """Current positions, velocities and radii: robot (2,), (2,), float and
    humans (N, 2), (N, 2), (N,) from the newest history vectors."""
    robot = observation["robot"][-1]
    humans = observation["humans"][:, -1]
    return (
        robot[POS_X:POS_Y + 1], robot[VEL_X:VEL_Y + 1], float(robot[RADIUS]),
        humans[:, POS_X:POS_Y + 1], humans[:, VEL_X:VEL_Y + 1], humans[:, RADIUS],
    )


def humans_mask(observation: dict[str, np.ndarray]) -> np.ndarray:
    """(N,) bool, True where a human fills the slot (all True without a mask)."""
    mask = observation.get("humans_mask")
    n = observation["humans"].shape[0]
    return np.ones(n, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)


def visible_states(observation: dict[str, np.ndarray]):
    """``latest_states`` with the humans of masked slots left out."""
    robot_p, robot_v, robot_r, human_p, human_v, human_r = latest_states(observation)
    mask = humans_mask(observation)
    if mask.all():
        return robot_p, robot_v, robot_r, human_p, human_v, human_r
    return robot_p, robot_v, robot_r, human_p[mask], human_v[mask], human_r[mask]
