"""Which mjcrowd version wrote each run below a directory (``identity.mjcrowd``
in its spec.json or ladder.json), so runs of different versions put side by
side in one report are named instead of compared silently."""

from __future__ import annotations

import json
from pathlib import Path

from mjcrowd.evaluation.records import LADDER_FILE, SPEC_FILE

UNRECORDED = "unrecorded"  # written before runs recorded their identity


def _version(path: Path) -> str:
    try:
        content = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return f"unreadable {path.name}"
    identity = content.get("identity") if isinstance(content, dict) else None
    version = identity.get("mjcrowd") if isinstance(identity, dict) else None
    return version if isinstance(version, str) else UNRECORDED


def run_versions(directory: str | Path) -> dict[str, list[str]]:
    """{version: the run folders (one level below ``directory``) it wrote}.
    A run is an eval's spec.json, a gap's worlds' spec.json or a ladder.json."""
    directory = Path(directory)
    found: dict[str, set[str]] = {}
    for path in [*directory.glob(f"*/{SPEC_FILE}"), *directory.glob(f"*/*/{SPEC_FILE}"),
                 *directory.glob(f"*/{LADDER_FILE}")]:
        run = path.relative_to(directory).parts[0]
        found.setdefault(_version(path), set()).add(run)
    return {version: sorted(runs) for version, runs in sorted(found.items())}


def mixed_versions(directory: str | Path) -> str | None:
    """A sentence naming the versions when the runs below ``directory`` come
    from more than one, else None."""
    versions = run_versions(directory)
    if len(versions) < 2:
        return None
    parts = "; ".join(f"{version}: {', '.join(runs)}" for version, runs in versions.items())
    return (f"the runs under {directory} were written by different mjcrowd versions ({parts}); "
            f"their numbers may not be comparable")
