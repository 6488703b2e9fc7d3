"""A run's identity: what produced its files, so that nothing is resumed
into, or reported as, the run of something else.

``run_identity`` is recorded in every ``spec.json`` (and so in ``gap.json``,
``ladder.json`` and a sweep's cells): mjcrowd's version, where the policy
came from (built in, or the import path and distribution version of a user
policy) and the sha256 of the checkpoint file it plays. A run directory
whose recorded identity differs from the one asked for is refused, naming the
field: a checkpoint replaced under the same name is another run.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path


@functools.lru_cache(maxsize=64)
def _digest(path: str, size: int, mtime_ns: int) -> str:
    sha = hashlib.sha256()
    with open(path, "rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            sha.update(block)
    return sha.hexdigest()


def file_sha256(path: str | Path) -> str:
    """The file's sha256 (cached per path, size and modification time)."""
    path = Path(path)
    stat = path.stat()
    return _digest(str(path.resolve()), stat.st_size, stat.st_mtime_ns)


def _checkpoint_file(policy: str, policy_kwargs: dict) -> Path | None:
    from mjcrowd.policies.footprint import trained_checkpoint_path

    path = trained_checkpoint_path(policy, policy_kwargs)
    if path is None and isinstance(policy_kwargs.get("checkpoint"), str):
        path = Path(policy_kwargs["checkpoint"])  # a user policy's
    return path


def run_identity(policy: str, policy_kwargs: dict) -> dict:
    """``{"mjcrowd": version, "policy": {...}, "checkpoint_sha256": ...}``
    (no digest where the policy plays no checkpoint file, or the file is not
    there: building the policy then says why)."""
    from mjcrowd import __version__
    from mjcrowd.policies import policy_source

    identity = {"mjcrowd": __version__, "policy": policy_source(policy)}
    path = _checkpoint_file(policy, policy_kwargs)
    if path is not None and path.is_file():
        identity["checkpoint_sha256"] = file_sha256(path)
    return identity
