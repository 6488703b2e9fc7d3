"""Checkpoint files: written atomically, read with ``weights_only=True``.

A checkpoint is a dict of tensors and plain Python values:
``format``, ``network`` (NetworkConfig fields), ``env`` (EnvConfig keyword
arguments it was trained with), ``model`` (state dict) and, for training
checkpoints, the optimiser and counter state under ``training``.
"""

from __future__ import annotations

import dataclasses
import re
import warnings
from pathlib import Path

import torch

from mjcrowd.atomic import atomic_write
from mjcrowd.policies.networks import NetworkConfig

FORMAT = "mjcrowd-sacgnn-v1"


class CheckpointError(ValueError):
    """A checkpoint that cannot be used: corrupt, foreign or mismatched."""


def network_config_to_dict(config: NetworkConfig) -> dict:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(config).items()}


def network_config_from_dict(values: dict) -> NetworkConfig:
    fields = {f.name for f in dataclasses.fields(NetworkConfig)}
    unknown = set(values) - fields
    if unknown:
        raise CheckpointError(f"checkpoint network config has unknown fields {sorted(unknown)}")
    return NetworkConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


def trained_body_radius(env_kwargs: dict) -> tuple[float, bool]:
    """(robot body radius in m, footprint on) a checkpoint's ``env`` kwargs
    were trained with: the chassis's circumscribed radius with ``footprint``,
    else ``robot.radius`` (CrowdNav's 0.3 m where unrecorded, as in every
    checkpoint written before the footprint factor)."""
    from mjcrowd.config import AgentConfig, EnvConfig

    footprint = bool(env_kwargs.get("footprint", False))
    robot = env_kwargs.get("robot", AgentConfig())
    radius = robot.get("radius", AgentConfig.radius) if isinstance(robot, dict) else robot.radius
    return EnvConfig(footprint=footprint, robot=AgentConfig(radius=radius)).robot_body_radius, footprint


def save_checkpoint(path: str | Path, payload: dict, format: str = FORMAT) -> None:
    """Atomically: a crash leaves the previous checkpoint intact, never half a file.
    ``format``: FORMAT (the SACGNN family) or value_networks.VALUE_FORMAT (SARL, RGL)."""
    atomic_write(path, lambda tmp: torch.save({"format": format, **payload}, tmp))


def _read(path: Path, map_location="cpu"):
    if path.is_dir():
        raise CheckpointError(f"checkpoint {path} is a directory, not a checkpoint file")
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        with warnings.catch_warnings():  # torch's note on foreign pickle protocols
            warnings.filterwarnings("ignore", message="Detected pickle protocol")
            return torch.load(path, map_location=map_location, weights_only=True)
    except Exception as error:  # torch raises several types for bad files
        # Not chained: torch's own message advises loading without
        # weights_only, which would run whatever code the file holds.
        raise CheckpointError(
            f"checkpoint {path} is corrupt or not an mjcrowd checkpoint (only tensors and plain values are "
            f"loaded): {_load_failure_reason(error)}"
        ) from None


def load_checkpoint(path: str | Path, map_location="cpu", expected_format: str = FORMAT) -> dict:
    path = Path(path)
    payload = _read(path, map_location)
    if not isinstance(payload, dict) or payload.get("format") != expected_format:
        found = payload.get("format") if isinstance(payload, dict) else None
        if isinstance(found, str) and found.startswith("mjcrowd-"):
            raise CheckpointError(f"{path} is a {found!r} checkpoint, not {expected_format!r} "
                                  f"(a checkpoint of another policy family)")
        raise CheckpointError(f"{path} is not an mjcrowd checkpoint (expected format {expected_format!r})")
    for key in ("network", "model"):
        if key not in payload:
            raise CheckpointError(f"checkpoint {path} has no {key!r} entry")
    return payload


def checkpoint_env(path: str | Path) -> dict:
    """The EnvConfig keyword arguments a checkpoint (of either family) was
    trained with: its header, read without building a network."""
    payload = _read(Path(path))
    if not isinstance(payload, dict) or not str(payload.get("format", "")).startswith("mjcrowd-"):
        raise CheckpointError(f"{path} is not an mjcrowd checkpoint (no mjcrowd format record)")
    env = payload.get("env", {})
    return env if isinstance(env, dict) else {}


def checkpoint_format(path: str | Path) -> str | None:
    """The ``format`` a checkpoint file declares (None where it declares none);
    a missing or corrupt file raises ``CheckpointError`` as ``load_checkpoint``."""
    payload = _read(Path(path))
    found = payload.get("format") if isinstance(payload, dict) else None
    return found if isinstance(found, str) else None


# Sentences of torch's load errors that give advice rather than the reason.
_ADVICE = re.compile(r"weights.only|safe_globals|trusted source|file an issue|documentation|internal miniz|"
                     r"high likelihood|can happen if", re.IGNORECASE)


def _load_failure_reason(error: Exception) -> str:
    """The reason in a torch.load error, without its advice: the first
    sentence that is not advice (e.g. "Trying to load unsupported GLOBAL
    posix.system ...", "Unsupported operand 110")."""
    text = str(error).replace("WeightsUnpickler error:", "\n")
    sentences = (s.strip() for line in text.splitlines() for s in re.split(r"(?<=\.)\s+", line))
    reason = next((s for s in sentences if s and not _ADVICE.search(s)), None)
    # A refused pickle GLOBAL is a reason in itself; the rest ("101",
    # "[Errno 22] Invalid argument", "Unsupported operand 0") say nothing to a
    # user without the likely cause in front of them.
    if reason is not None and "GLOBAL" in reason:
        return reason
    return f"not a torch checkpoint file, or one cut short ({type(error).__name__}: {reason or 'no message'})"


def load_model(path: str | Path, map_location="cpu"):
    """The trained model in a checkpoint, with its configs."""
    from mjcrowd.policies.networks import SacgnnModel

    payload = load_checkpoint(path, map_location)
    config = network_config_from_dict(payload["network"])
    model = SacgnnModel(config)
    try:
        missing, unexpected = model.load_state_dict(payload["model"], strict=False)
    except RuntimeError as error:  # shape mismatches
        raise CheckpointError(f"checkpoint {path} does not match its network config: {error}") from error
    # Shipped checkpoints leave the critics out: inference does not use them.
    missing = [k for k in missing if not k.startswith("critic.")]
    if missing or unexpected:
        raise CheckpointError(
            f"checkpoint {path} does not match its network config: missing {missing[:4]}, unexpected {unexpected[:4]}"
        )
    model.eval()
    return model, payload
