"""Today's episodes, bit for bit: ORCA and every shipped checkpoint in every
world (holonomic, unicycle, mujoco and the ``real`` rung), each on test case 0
for its first PREFIX control steps.

The fingerprints were recorded before the robot, crowd and world seams
(``RobotSpec``, ``Crowd``, the registries) existed; a refactor that changes a
single bit of an action or an observation fails here. To re-record after a
change that is *meant* to change episodes, run ``python tests/test_episode_hashes.py``
and paste its output over REFERENCE (and say why in the commit).
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from mjcrowd.env import CrowdNavEnv
from mjcrowd.policies import make_policy
from mjcrowd.policies.shipped import manifest
from mjcrowd.rungs import RUNGS

pytestmark = pytest.mark.usefixtures("one_torch_thread")

PREFIX = 25  # control steps played per episode
CASE_SEED = 1000  # test case 0
WORLDS = {
    "holonomic": {"world": "holonomic"},
    "unicycle": {"world": "unicycle"},
    "mujoco": {"world": "mujoco"},
    "real": RUNGS["real"].env_kwargs(),
}


def _policies() -> list[tuple[str, int, str | None]]:
    """(policy, humans, trained world): ORCA at 5 and 10 humans, then every
    shipped checkpoint."""
    shipped = [(e["variant"], e["humans"], e["world"]) for e in manifest()]
    return [("orca", 5, None), ("orca", 10, None), *sorted(shipped)]


# ``yaw_rate`` is the heading's change over the last step / dt: the hashed headings fix it.
DERIVED_KEYS = frozenset({"yaw_rate"})


def fingerprint(env: CrowdNavEnv, policy, seed: int = CASE_SEED, steps: int = PREFIX) -> tuple:
    """(event after the prefix, steps played, sha256 of the float64 actions,
    sha256 of every observation's arrays in key order), digests cut to 16 hex.
    Empty entries (``obstacles`` (0, 5) on a floor without walls) carry no
    value and are left out, so adding one does not read as a changed episode;
    so are entries added after the reference and derived from what it hashes
    (``DERIVED_KEYS``)."""
    obs, _ = env.reset(seed=seed)
    policy.reset(np.random.default_rng(seed))
    actions, seen, event = [], hashlib.sha256(), "running"
    for _ in range(steps):
        for key in sorted(obs):
            if np.size(obs[key]) == 0 or key in DERIVED_KEYS:
                continue
            seen.update(key.encode())
            seen.update(np.ascontiguousarray(obs[key]).tobytes())
        actions.append(np.asarray(policy.act(obs), dtype=np.float64))
        obs, _, terminated, truncated, info = env.step(actions[-1])
        event = info["event"]
        if terminated or truncated:
            break
    digest = hashlib.sha256(np.array(actions).tobytes()).hexdigest()[:16]
    return event, len(actions), digest, seen.hexdigest()[:16]


def _policy(name: str, humans: int, trained: str | None):
    return make_policy(name) if trained is None else make_policy(name, n_humans=humans, trained_world=trained)


def record() -> dict:
    out = {}
    for world, kwargs in WORLDS.items():
        envs = {n: CrowdNavEnv(n_humans=n, **kwargs) for n in (5, 10)}
        for name, humans, trained in _policies():
            out[(world, name, humans, trained)] = fingerprint(envs[humans], _policy(name, humans, trained))
        for env in envs.values():
            env.close()
    return out


# Recorded at dda5e65 (before the seams): (event, steps, actions, observations).
REFERENCE = {
    ('holonomic', 'orca', 5, None): ('collision', 24, '04888f2362e7b5fe', 'cac633c3c58070bc'),
    ('holonomic', 'orca', 10, None): ('collision', 23, '68c69e7132b7fff3', '4c999e20ccc10480'),
    ('holonomic', 'h-sacgnn', 5, 'holonomic'): ('running', 25, '21b8d3057c85ede0', '734c4238b3a4f8ae'),
    ('holonomic', 'h-sacgnn', 10, 'holonomic'): ('running', 25, 'd1d25ca33b9a03c1', '4f659d9a267f5faa'),
    ('holonomic', 'rgl', 5, 'holonomic'): ('running', 25, '18290b03660acd96', '86f15676c94facd5'),
    ('holonomic', 'rgl', 10, 'holonomic'): ('running', 25, '5e3da035fcb5232a', '39cffcf086908b49'),
    ('holonomic', 'sacgnn', 5, 'holonomic'): ('running', 25, 'd1eaeeb209fe07a1', '0189adc36e27ce11'),
    ('holonomic', 'sacgnn', 5, 'holonomic+footprint'): ('running', 25, '547c47843084b14d', 'a95005dca557e2a5'),
    ('holonomic', 'sacgnn', 10, 'holonomic'): ('running', 25, 'b640acb380a78778', 'd08572b96c18e7a9'),
    ('holonomic', 'sacgnn', 10, 'holonomic+footprint'): ('running', 25, '68c542e8cb4d21ad', '9f7ab33913540a52'),
    ('holonomic', 'sarl', 5, 'holonomic'): ('running', 25, '2dd3070ae8a719aa', '9f677f3b268d603b'),
    ('holonomic', 'sarl', 10, 'holonomic'): ('running', 25, 'a954ebf8c25fed7d', '8e411571b84ee683'),
    ('holonomic', 'sh-sacgnn', 5, 'holonomic'): ('running', 25, '9fb3ef9902d17500', 'b65cf471fa26d3e4'),
    ('holonomic', 'sh-sacgnn', 5, 'holonomic+footprint'): ('running', 25, '83f2057274a9fc4c', 'c4e51157db33d14a'),
    ('holonomic', 'sh-sacgnn', 5, 'mujoco'): ('running', 25, '1fd3a395e146f0c6', '69983293b07abd6f'),
    ('holonomic', 'sh-sacgnn', 5, 'real'): ('running', 25, 'ada98d3094fdc183', '031a890440ce824f'),
    ('holonomic', 'sh-sacgnn', 5, 'unicycle'): ('running', 25, '4dcdf47bee328e72', 'f029438ad1cd4eab'),
    ('holonomic', 'sh-sacgnn', 10, 'holonomic'): ('running', 25, 'c71a4f912c440061', '066f723e2740aeeb'),
    ('holonomic', 'sh-sacgnn', 10, 'holonomic+footprint'): ('running', 25, 'f9d30b587d8b2825', '67782986a36c8ef3'),
    ('holonomic', 'sh-sacgnn', 10, 'mujoco'): ('running', 25, '4e88b92e05c76aa5', '442aa29d3d03c8e8'),
    ('holonomic', 'sh-sacgnn', 10, 'unicycle'): ('running', 25, '671d9812a94e8709', 'b27a814fa21e64bf'),
    ('unicycle', 'orca', 5, None): ('running', 25, 'f7edef9f606103bd', '7da52400b62ae7c4'),
    ('unicycle', 'orca', 10, None): ('running', 25, '04b856058a02e21a', 'b82fe24b8ae0a211'),
    ('unicycle', 'h-sacgnn', 5, 'holonomic'): ('running', 25, 'fb6c521f8d5b09cc', 'cfd2b0b37ca97829'),
    ('unicycle', 'h-sacgnn', 10, 'holonomic'): ('running', 25, '044bfbd30d37ba02', '9a8c9a37e33594f9'),
    ('unicycle', 'rgl', 5, 'holonomic'): ('running', 25, 'bdbe886b489db528', '439fe810462498ff'),
    ('unicycle', 'rgl', 10, 'holonomic'): ('running', 25, '6a87dff9f480e532', '5f71268d0bbcee1c'),
    ('unicycle', 'sacgnn', 5, 'holonomic'): ('running', 25, '9f61104100c0ea40', '92f0fce0d1d52c77'),
    ('unicycle', 'sacgnn', 5, 'holonomic+footprint'): ('running', 25, 'e9745e0436c94eee', '196f3930d3b3dbdc'),
    ('unicycle', 'sacgnn', 10, 'holonomic'): ('running', 25, '3e27775fec5982b0', '5a96160750307210'),
    ('unicycle', 'sacgnn', 10, 'holonomic+footprint'): ('running', 25, 'd2b322612b304fae', '773f8df0b7058495'),
    ('unicycle', 'sarl', 5, 'holonomic'): ('running', 25, '35449fb0378d9b6e', '5fd7ca3a6067173d'),
    ('unicycle', 'sarl', 10, 'holonomic'): ('running', 25, 'ce816fa7d67de662', 'e9d6de876740c642'),
    ('unicycle', 'sh-sacgnn', 5, 'holonomic'): ('running', 25, 'f3751ef046c0b74b', 'ae66a565e0423a21'),
    ('unicycle', 'sh-sacgnn', 5, 'holonomic+footprint'): ('running', 25, 'ed6eeaa836e58c0a', 'e6af7b76f6b9bf3b'),
    ('unicycle', 'sh-sacgnn', 5, 'mujoco'): ('running', 25, 'f15ac65edad443ce', '35992e225ed5be91'),
    ('unicycle', 'sh-sacgnn', 5, 'real'): ('running', 25, '1f110c782fcb58b3', '475ae19f28267a13'),
    ('unicycle', 'sh-sacgnn', 5, 'unicycle'): ('running', 25, '7c57ca9eb1af0b95', 'd79a2f8a514d4bfd'),
    ('unicycle', 'sh-sacgnn', 10, 'holonomic'): ('running', 25, 'f7ac31a8c60fdbc4', '045306a57a9cd44b'),
    ('unicycle', 'sh-sacgnn', 10, 'holonomic+footprint'): ('running', 25, '10dfcde69f6c7a79', '9629aff89d554bee'),
    ('unicycle', 'sh-sacgnn', 10, 'mujoco'): ('running', 25, '62e9f135fcd0c8f8', 'e7b006956614758e'),
    ('unicycle', 'sh-sacgnn', 10, 'unicycle'): ('running', 25, 'c5ff60357f75b3a7', 'bb907e21522f37b3'),
    ('mujoco', 'orca', 5, None): ('collision', 25, 'a002e8a51c15dc7c', '5104a6ba9d5c3600'),
    ('mujoco', 'orca', 10, None): ('running', 25, '21dc013baeb8e5dd', '38c3f83e8fc1b792'),
    ('mujoco', 'h-sacgnn', 5, 'holonomic'): ('running', 25, '600f79a9516297e4', 'b03ed901479dc026'),
    ('mujoco', 'h-sacgnn', 10, 'holonomic'): ('running', 25, 'cb353f8dd0adec9f', '5ad09dd728289076'),
    ('mujoco', 'rgl', 5, 'holonomic'): ('running', 25, 'e9df542f17136375', 'd31c0c9bc60d616e'),
    ('mujoco', 'rgl', 10, 'holonomic'): ('running', 25, '8d0dc96421c15489', 'f2ae0d90bbe71679'),
    ('mujoco', 'sacgnn', 5, 'holonomic'): ('running', 25, '2904c385235b71d8', 'c423bc3e268e97d2'),
    ('mujoco', 'sacgnn', 5, 'holonomic+footprint'): ('running', 25, '953af6fd73226514', '1ba4e4fdd43e6132'),
    ('mujoco', 'sacgnn', 10, 'holonomic'): ('running', 25, '91319af1678749c7', 'ce3aa78860f3fceb'),
    ('mujoco', 'sacgnn', 10, 'holonomic+footprint'): ('running', 25, 'ff856b8de1bb0098', '0bf381cc16a9b6f4'),
    ('mujoco', 'sarl', 5, 'holonomic'): ('running', 25, '1ba85b3ee9b0a2de', '1fb9c6f3fcb9bb3f'),
    ('mujoco', 'sarl', 10, 'holonomic'): ('running', 25, 'a0686dc97f617374', '2dc7053d3979f311'),
    ('mujoco', 'sh-sacgnn', 5, 'holonomic'): ('running', 25, '6d2511d7312f4edf', '3453cea6b72f815a'),
    ('mujoco', 'sh-sacgnn', 5, 'holonomic+footprint'): ('running', 25, '60043ea98ff5cd06', '48c4d07d349fcdac'),
    ('mujoco', 'sh-sacgnn', 5, 'mujoco'): ('running', 25, '701631d6ec18116e', 'e27a662557dabf21'),
    ('mujoco', 'sh-sacgnn', 5, 'real'): ('running', 25, 'aa32dbe8fe1fb731', 'd21d12ac897f765b'),
    ('mujoco', 'sh-sacgnn', 5, 'unicycle'): ('running', 25, 'f939e5c0c7ea4390', '1b497b1be4f2bbb8'),
    ('mujoco', 'sh-sacgnn', 10, 'holonomic'): ('running', 25, 'c7c36bad85e39dea', 'fec51f47c4a8414b'),
    ('mujoco', 'sh-sacgnn', 10, 'holonomic+footprint'): ('running', 25, 'ea04cc4883abe14e', 'f6ff0020e1284790'),
    ('mujoco', 'sh-sacgnn', 10, 'mujoco'): ('running', 25, '7d5deeb9b0c4de5d', 'fab08bc7bb4d14a6'),
    ('mujoco', 'sh-sacgnn', 10, 'unicycle'): ('running', 25, 'dc92019c9e41cec1', '22c1ba5499aab5a3'),
    ('real', 'orca', 5, None): ('running', 25, '8bd214909620fbb4', '7650f7b6ad2725a5'),
    ('real', 'orca', 10, None): ('running', 25, 'b30b40c5bc6bb8c1', '2a03bf282e7b1548'),
    ('real', 'h-sacgnn', 5, 'holonomic'): ('running', 25, '3b5a1010b71dbab1', '5b22a698b953f79e'),
    ('real', 'h-sacgnn', 10, 'holonomic'): ('collision', 10, '78b78b7de0a76305', '4aeb7bef781ec4f6'),
    ('real', 'rgl', 5, 'holonomic'): ('running', 25, '45987483a56016b1', 'f2a2aa82d5a59c53'),
    ('real', 'rgl', 10, 'holonomic'): ('running', 25, 'd424e28f8576fee8', 'bd7e26f87617d779'),
    ('real', 'sacgnn', 5, 'holonomic'): ('running', 25, 'ea24173af6e8e095', 'a39d5fe3add21104'),
    ('real', 'sacgnn', 5, 'holonomic+footprint'): ('running', 25, 'dbc09e45b6c1f191', 'cb64cbd8c3238b78'),
    ('real', 'sacgnn', 10, 'holonomic'): ('running', 25, 'dc283c3f8f82d39d', 'fdf32c2ebad89afe'),
    ('real', 'sacgnn', 10, 'holonomic+footprint'): ('running', 25, 'd8046bc77cbb4f10', '7d1c097d572e713a'),
    ('real', 'sarl', 5, 'holonomic'): ('running', 25, '2bdcd52dab1c8255', '475ddb0b7b984835'),
    ('real', 'sarl', 10, 'holonomic'): ('running', 25, '98dae671b708943c', '255711b164530847'),
    ('real', 'sh-sacgnn', 5, 'holonomic'): ('running', 25, '3a4cf5ad1d16f624', '45e0ce39a63d9de1'),
    ('real', 'sh-sacgnn', 5, 'holonomic+footprint'): ('running', 25, 'd5327ca5e76d4100', '0a88b4d9ba900cee'),
    ('real', 'sh-sacgnn', 5, 'mujoco'): ('running', 25, 'f165a73c8b45fbd8', 'fb17e317eb6d7681'),
    ('real', 'sh-sacgnn', 5, 'real'): ('running', 25, 'c92616a3957dd2c1', '9cb8963214eb7be3'),
    ('real', 'sh-sacgnn', 5, 'unicycle'): ('running', 25, '12424fcb6155eb6c', '71a7a9cfdb6fe508'),
    ('real', 'sh-sacgnn', 10, 'holonomic'): ('running', 25, '1906c62b536e14df', 'f1de372007b67f1d'),
    ('real', 'sh-sacgnn', 10, 'holonomic+footprint'): ('running', 25, '5c9e420503cf707b', 'ac0e14297bc7ef8a'),
    ('real', 'sh-sacgnn', 10, 'mujoco'): ('running', 25, '9c4a87d1e3929985', '4ac98bc9becb6373'),
    ('real', 'sh-sacgnn', 10, 'unicycle'): ('running', 25, 'ae27a36018f46060', 'ba1fbbf5efdcaff4'),
}


# Every world plays with its Python ticks and with the compiled ones
# (mjcrowd.jit; MJCROWD_JIT=0 and =1; the holonomic world's motion and the
# overlap count): the same fingerprints.
TICKS = {"python": "0", "compiled": "1"}


@pytest.mark.parametrize("world, ticks", [(world, ticks) for world in WORLDS for ticks in TICKS])
def test_todays_episodes_play_bit_for_bit(world, ticks, monkeypatch):
    from mjcrowd import jit

    monkeypatch.setenv(jit.ENV_VAR, TICKS[ticks])
    if ticks == "compiled" and not jit.enabled():
        pytest.skip("the compiled ticks are off here (mjcrowd.jit.enabled)")
    cases = {key: value for key, value in REFERENCE.items() if key[0] == world}
    assert len(cases) == len(_policies()), "every policy has a recorded fingerprint in every world"
    envs = {n: CrowdNavEnv(n_humans=n, **WORLDS[world]) for n in (5, 10)}
    if world != "holonomic":
        assert all((env.world._kernels is not None) == (ticks == "compiled") for env in envs.values())
    try:
        for (_, name, humans, trained), expected in cases.items():
            got = fingerprint(envs[humans], _policy(name, humans, trained))
            assert got == expected, (world, name, humans, trained)
        if ticks == "compiled":
            assert jit.is_loaded("overlaps") and (world != "holonomic" or jit.is_loaded("holonomic"))
    finally:
        for env in envs.values():
            env.close()


if __name__ == "__main__":
    import torch

    torch.set_num_threads(1)
    for key, value in record().items():
        print(f"    {key!r}: {value!r},")
