"""World backends behind one interface (see ``base.World``), and the world registry.

``make_world(name, config)`` resolves ``name`` as every registry does
(``mjcrowd.registry``): a built-in (``holonomic``, ``unicycle``, ``mujoco``),
``"package.module:attr"`` or an entry point in the group ``mjcrowd.worlds``.
The name stands for a factory that takes the ``EnvConfig`` and returns a ``World``.
"""

# Only the registry here, so that EnvConfig can check a world's name without
# importing the worlds (they import the config); the interface is worlds.base.
from mjcrowd.registry import Registry, RegistryError

WORLDS = Registry("world", "mjcrowd.worlds", {
    "holonomic": "mjcrowd.worlds.holonomic:HolonomicWorld",
    "unicycle": "mjcrowd.worlds.unicycle:UnicycleWorld",
    "mujoco": "mjcrowd.worlds.mujoco:MujocoWorld",
})

__all__ = ["WORLDS", "make_world"]


def make_world(name: str, config):
    """The world backend (a ``worlds.base.World``) called ``name`` for an ``EnvConfig``."""
    try:
        factory = WORLDS.resolve(name)
    except RegistryError as error:
        if WORLDS.is_builtin(name):  # e.g. mujoco missing from this install
            raise ValueError(f"world {name!r} is not available: {error}") from error
        raise
    return factory(config)
