"""Reward functions, each returning its named terms (the reward is their sum).

Both read the step's event with CrowdNav's precedence: collision, then
success, then discomfort. ``gap`` is the smallest robot–human surface
distance during the step.
"""

from __future__ import annotations

from mjcrowd.config import DISCOMFORT_DIST, CrowdNavReward, EnvConfig, PaperReward


def paper_terms(collided: bool, succeeded: bool, gap: float, progress: float,
                weights: PaperReward = PaperReward()) -> dict[str, float]:
    """SH-SACGNN, eq. (2). The paper writes d_min for both the centre distance
    (collision: d_min < R) and the surface gap (discomfort term d_min − 0.2);
    here the discomfort term is the surface gap minus 0.2, in −0.2..0."""
    terms = {"success": 0.0, "collision": 0.0, "discomfort": 0.0, "progress": 0.0}
    if collided:
        terms["collision"] = weights.collision
    elif succeeded:
        terms["success"] = weights.success
    elif gap < DISCOMFORT_DIST:
        terms["discomfort"] = gap - DISCOMFORT_DIST
    else:
        terms["progress"] = weights.progress_scale * progress
    return terms


def crowdnav_terms(collided: bool, succeeded: bool, gap: float, dt: float,
                   weights: CrowdNavReward = CrowdNavReward()) -> dict[str, float]:
    """CrowdNav's ``CrowdSim.step`` reward, scaled discomfort per second."""
    terms = {"success": 0.0, "collision": 0.0, "discomfort": 0.0}
    if collided:
        terms["collision"] = weights.collision
    elif succeeded:
        terms["success"] = weights.success
    elif gap < weights.discomfort_dist:
        terms["discomfort"] = (gap - weights.discomfort_dist) * weights.discomfort_penalty_factor * dt
    return terms


def reward_terms(config: EnvConfig, collided: bool, succeeded: bool, gap: float, progress: float) -> dict[str, float]:
    """The terms of ``config.reward`` with the config's weights."""
    if config.reward == "paper":
        return paper_terms(collided, succeeded, gap, progress, config.paper_reward)
    return crowdnav_terms(collided, succeeded, gap, config.dt, config.crowdnav_reward)
