"""Where the installed package data lives: the MJCF assets and the shipped
checkpoints.

Both stay at the top of the repository (``assets/``, ``training/checkpoints/``)
and ``pyproject.toml`` installs them as the data packages ``mjcrowd.assets``
and ``mjcrowd.checkpoints``. They are found through the import system, so the
same code works in a checkout (editable install) and from a wheel.

``MJCROWD_ASSETS_DIR`` (an environment variable, read at import) points the
assets elsewhere: a second checkout's ``assets/`` (a git worktree, whose
package data the editable install does not see) or a folder of one's own
robots. Unset, the installed package data is used.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path


def _package_dir(name: str) -> Path:
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError(f"mjcrowd's package data {name!r} is not installed; reinstall mjcrowd")
    return Path(next(iter(spec.submodule_search_locations)))


ASSETS_ENV = "MJCROWD_ASSETS_DIR"


def _assets_dir() -> Path:
    override = os.environ.get(ASSETS_ENV)
    if not override:
        return _package_dir("mjcrowd.assets")
    folder = Path(override).expanduser().resolve()
    if not folder.is_dir():
        raise FileNotFoundError(f"{ASSETS_ENV}={override!r} is not a folder")
    return folder


ASSETS_DIR = _assets_dir()
CHECKPOINT_DIR = _package_dir("mjcrowd.checkpoints")
