"""Where the installed package data lives: the MJCF assets and the shipped
checkpoints.

Both stay at the top of the repository (``assets/``, ``training/checkpoints/``)
and ``pyproject.toml`` installs them as the data packages ``mjcrowd.assets``
and ``mjcrowd.checkpoints``. They are found through the import system, so the
same code works in a checkout (editable install) and from a wheel.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path


def _package_dir(name: str) -> Path:
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError(f"mjcrowd's package data {name!r} is not installed; reinstall mjcrowd")
    return Path(next(iter(spec.submodule_search_locations)))


ASSETS_DIR = _package_dir("mjcrowd.assets")
CHECKPOINT_DIR = _package_dir("mjcrowd.checkpoints")
