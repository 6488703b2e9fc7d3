"""Checkpoint files: written atomically, read with ``weights_only=True``.

A checkpoint is a dict of tensors and plain Python values:
``format``, ``network`` (NetworkConfig fields), ``env`` (EnvConfig keyword
arguments it was trained with), ``model`` (state dict) and, for training
checkpoints, the optimiser and counter state under ``training``.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import torch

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


def save_checkpoint(path: str | Path, payload: dict) -> None:
    """Write to a temporary file beside ``path``, then rename: a crash leaves
    the previous checkpoint intact, never half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save({"format": FORMAT, **payload}, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: str | Path, map_location="cpu") -> dict:
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        payload = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as error:  # torch raises several types for bad files
        raise CheckpointError(f"checkpoint {path} is corrupt or not a torch file: {error}") from error
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not an mjcrowd checkpoint (expected format {FORMAT!r})")
    for key in ("network", "model"):
        if key not in payload:
            raise CheckpointError(f"checkpoint {path} has no {key!r} entry")
    return payload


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
