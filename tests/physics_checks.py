"""Checks shared by the asset and world tests (Menagerie's noisy-controls test)."""

from __future__ import annotations

import mujoco
import numpy as np


def warnings(data: mujoco.MjData) -> dict[str, int]:
    """MuJoCo's warning counters that fired, by name."""
    return {mujoco.mjtWarning(i).name: int(n) for i, n in enumerate(data.warning.number) if n}


def step_under_noisy_controls(model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator,
                              seconds: float = 1.0) -> None:
    """Step ``seconds`` of physics with uniform random controls in each actuator's range,
    then assert no warning fired and the state stayed finite."""
    low, high = model.actuator_ctrlrange.T
    for _ in range(round(seconds / model.opt.timestep)):
        data.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data)
    assert warnings(data) == {}
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
