"""How a trained policy computes its decision: precision and action grid.

Outcomes of learned policies in the MuJoCo world are chaotic in the last bits
of the network's output, and those bits depend on which CPU kernels torch
picks (AVX-512 or AVX2 GEMMs, vectorised reductions of different widths). So
an evaluation run on another machine moves the README's numbers.

``portable`` removes that dependence in two steps:

1. the network runs in float64, so kernel-dependent differences shrink from
   ~1e-7 (float32) to ~1e-16 of the output;
2. the action (metres) is snapped to a 1e-4 m grid, far below the PID
   tracking error (centimetres), so those 1e-16 differences round to the
   same number unless the raw action lies within ~1e-16 m of a grid midpoint.

``fast`` is the float32 path the networks were trained with, unchanged.
``benchmarks/cross_isa_reproducibility.py`` measures both, and the other
candidates, against each other.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch


@dataclasses.dataclass(frozen=True)
class Numerics:
    """``dtype`` of the network at inference; ``action_grid`` in metres, or
    None to return the raw action."""

    dtype: torch.dtype = torch.float32
    action_grid: float | None = None

    def __post_init__(self) -> None:
        if self.dtype not in (torch.float32, torch.float64):
            raise ValueError(f"dtype must be torch.float32 or torch.float64, got {self.dtype}")
        if self.action_grid is not None and not self.action_grid > 0:
            raise ValueError(f"action_grid must be positive or None, got {self.action_grid}")


PRESETS = {
    "fast": Numerics(torch.float32, None),
    "portable": Numerics(torch.float64, 1e-4),
}
DEFAULT = "portable"


def resolve(numerics: str | Numerics) -> Numerics:
    if isinstance(numerics, Numerics):
        return numerics
    if numerics not in PRESETS:
        raise ValueError(f"unknown numerics {numerics!r}; choose one of {', '.join(PRESETS)}")
    return PRESETS[numerics]


def snap_to_grid(action: np.ndarray, grid: float | None) -> np.ndarray:
    """The nearest point of the ``grid``-spaced lattice (float64), or the action
    itself when ``grid`` is None."""
    action = np.asarray(action, dtype=np.float64)
    if grid is None:
        return action
    return np.round(action / grid) * grid
