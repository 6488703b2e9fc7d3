"""The robot radius a policy was trained with, without building its network.

The ladder's footprint rungs give a policy that was never trained the
chassis's true radius, and a trained one the radius of its checkpoint. For a
built-in trained policy that radius is in the checkpoint's ``env`` record,
read once per file; a user policy declares it (``Policy.trained_footprint``).
"""

from __future__ import annotations

import functools
from pathlib import Path


def trained_checkpoint_path(policy: str, policy_kwargs: dict) -> Path | None:
    """The checkpoint file a built-in trained policy plays (given or shipped);
    None for the others."""
    from mjcrowd.policies import TRAINED
    from mjcrowd.policies.shipped import shipped_checkpoint

    if policy not in TRAINED:
        return None
    given = policy_kwargs.get("checkpoint")
    if given is not None:
        return Path(given)
    return shipped_checkpoint(policy, policy_kwargs.get("n_humans", 5), policy_kwargs.get("trained_world", "holonomic"))


@functools.lru_cache(maxsize=64)
def _checkpoint_footprint(path: str, size: int, mtime_ns: int) -> tuple[float, bool]:
    from mjcrowd.policies.checkpoint import checkpoint_env, trained_body_radius

    return trained_body_radius(checkpoint_env(path))


def checkpoint_footprint(path: str | Path) -> tuple[float, bool]:
    """(radius in m, footprint on) of a checkpoint file's training env."""
    path = Path(path)
    from mjcrowd.policies.checkpoint import CheckpointError

    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} {'is a directory' if path.is_dir() else 'does not exist'}")
    stat = path.stat()
    return _checkpoint_footprint(str(path.resolve()), stat.st_size, stat.st_mtime_ns)


def policy_footprint(policy: str, policy_kwargs: dict, footprint: bool | None = None) -> tuple[bool, str]:
    """Whether the policy's rungs use the true footprint, and why."""
    if footprint is not None:
        return footprint, "forced on (--footprint)" if footprint else "forced off (--no-footprint)"
    path = trained_checkpoint_path(policy, policy_kwargs)
    if path is not None:
        radius, trained = checkpoint_footprint(path)
    else:
        from mjcrowd.policies import POLICY_REGISTRY, make_policy
        from mjcrowd.policies.base import policy_attribute

        if POLICY_REGISTRY.is_builtin(policy):  # orca, straight: nothing trained
            trained = None
        else:
            built = make_policy(policy, **policy_kwargs)
            trained, radius = policy_attribute(built, "trained_footprint"), policy_attribute(built, "trained_radius")
    if trained is None:
        return True, "the true radius from holonomic+footprint on (not a trained policy)"
    shown = f"{radius:.3f} m" if radius is not None else ("the footprint" if trained else "0.3 m")
    return bool(trained), f"the checkpoint's {shown} radius"
