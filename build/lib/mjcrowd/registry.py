"""Named factories that users can extend without changing mjcrowd.

A name resolves, in this order, as Gymnasium resolves env ids:

1. a built-in name (``"orca"``, ``"scout_mini"``);
2. ``"package.module:attr"``: the attribute of an importable module;
3. a name registered by an installed package in the entry-point group
   ``mjcrowd.<kind>`` (for policies ``mjcrowd.policies``), e.g. in its
   ``pyproject.toml``::

       [project.entry-points."mjcrowd.policies"]
       my-planner = "mypkg.planner:MyPlanner"

One ``Registry`` per kind (policies, crowds, robots, worlds) lives beside the
things it builds; built-ins are given as ``"module:attr"`` strings so that a
registry imports nothing until a name is resolved.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import re
from collections.abc import Callable, Mapping
from typing import Any


class RegistryError(ValueError):
    """A name that resolves to nothing, or to something that cannot be imported."""


def load_attr(path: str) -> Any:
    """The object at ``"package.module:attr"`` (``attr`` may be dotted)."""
    module_name, sep, attr = path.partition(":")
    if not sep or not module_name or not attr:
        raise RegistryError(f"{path!r} is not of the form 'package.module:attr'")
    try:
        target = importlib.import_module(module_name)
    except ImportError as error:
        raise RegistryError(f"cannot import {module_name!r} for {path!r}: {error}") from None
    for part in attr.split("."):
        try:
            target = getattr(target, part)
        except AttributeError:
            raise RegistryError(f"module {module_name!r} has no attribute {attr!r}") from None
    return target


def is_import_path(name: str) -> bool:
    return ":" in name


def slug(name: str) -> str:
    """A file-name-safe form of a name or import path: ``mypkg.mod:MyPolicy`` ->
    ``mypkg.mod-MyPolicy`` (sweep cells, default output folders)."""
    return re.sub(r"[^A-Za-z0-9_.+@-]+", "-", name).strip("-") or "unnamed"


def distribution_of(name: str) -> dict | None:
    """``{"distribution": ..., "version": ...}`` of the installed package that
    provides an import path's top-level module, or None (a module on the path)."""
    if not is_import_path(name):
        return None
    top = name.partition(":")[0].split(".")[0]
    names = importlib.metadata.packages_distributions().get(top) or []
    for dist in names:
        try:
            return {"distribution": dist, "version": importlib.metadata.version(dist)}
        except importlib.metadata.PackageNotFoundError:
            continue
    return None


class Registry:
    """Built-in names, then import paths, then the entry points of ``group``."""

    def __init__(self, kind: str, group: str, builtins: Mapping[str, str | Callable]):
        self.kind = kind
        self.group = group
        self._builtins = dict(builtins)

    def builtin_names(self) -> tuple[str, ...]:
        return tuple(sorted(self._builtins))

    def entry_point_names(self) -> tuple[str, ...]:
        return tuple(sorted(ep.name for ep in importlib.metadata.entry_points(group=self.group)))

    def names(self) -> tuple[str, ...]:
        """Every name that resolves without an import path."""
        return tuple(sorted({*self._builtins, *self.entry_point_names()}))

    def is_builtin(self, name: str) -> bool:
        return name in self._builtins

    def source(self, name: str) -> str:
        """Where ``name`` comes from: ``"builtin"``, ``"import"`` or ``"entry-point"``
        (raises RegistryError for a name that resolves to nothing)."""
        if name in self._builtins:
            return "builtin"
        if is_import_path(name):
            return "import"
        if self._entry_point(name) is not None:
            return "entry-point"
        raise self._unknown(name)

    def target_path(self, name: str) -> str | None:
        """The ``module:attr`` behind a name that is not built in (None for built-ins)."""
        if name in self._builtins:
            return None
        if is_import_path(name):
            return name
        ep = self._entry_point(name)
        if ep is None:
            raise self._unknown(name)
        return ep.value

    def resolve(self, name: str) -> Callable:
        """The factory (a class or function) that ``name`` stands for."""
        if not isinstance(name, str) or not name:
            raise RegistryError(f"a {self.kind} name must be a non-empty string, got {name!r}")
        if name in self._builtins:
            target = self._builtins[name]
            return load_attr(target) if isinstance(target, str) else target
        if is_import_path(name):
            factory = load_attr(name)
        else:
            ep = self._entry_point(name)
            if ep is None:
                raise self._unknown(name)
            try:
                factory = ep.load()
            except Exception as error:  # a plugin's own import error, named
                raise RegistryError(f"entry point {name!r} ({ep.value}) of group {self.group} "
                                    f"cannot be loaded: {error}") from None
        if not callable(factory):
            raise RegistryError(f"{self.kind} {name!r} resolves to {factory!r}, which cannot be called")
        return factory

    def _entry_point(self, name: str):
        matches = [ep for ep in importlib.metadata.entry_points(group=self.group) if ep.name == name]
        return matches[0] if matches else None

    def _unknown(self, name: str) -> RegistryError:
        plugins = self.entry_point_names()
        more = f"; installed plugins ({self.group}): {', '.join(plugins)}" if plugins else ""
        return RegistryError(f"unknown {self.kind} {name!r}; choose one of {', '.join(self.builtin_names())}"
                             f"{more}, or give 'package.module:attr'")
