"""The plain SAC update, op for op the code training's fast update was
rewritten from. It lives here, not in ``training``: it exists only so that
tests/test_fast_update.py can show the fast update is the same maths."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from training.sac.agent import SacAgent, _sample_from, gaussian_kl


class ReferenceSacAgent(SacAgent):
    """``SacAgent`` with the reference update: the encoder's own forward,
    separate actor samples on s', the networks' own forwards, the selection
    step after the actor's, plain (unfused) Adam and a two-pass Polyak step.
    Every method the fast update rewrote is kept here as it was, so that the
    reference does not follow later rewrites of ``SacAgent``."""

    fused_adam = False

    @torch.no_grad()
    def targets(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor | None]:
        m, t = self.model, self.target
        not_done = 1.0 - b["terminated"]
        next_state, _ = t.encoder(b["next_agents"], b["next_hidden"], b.get("next_mask"))
        next_action, next_log_prob = m.actor.sample(next_state)
        q1_next, q2_next = t.critic(next_state, next_action)
        soft_value = torch.min(q1_next, q2_next) - self.alpha * next_log_prob
        critic_target = b["reward"] + self.gamma * not_done * soft_value
        selection_target = None
        if m.selection is not None:
            candidates, _ = m.actor.sample(next_state, m.config.n_samples)
            best_next = t.selection(next_state, candidates).max(dim=-1).values
            selection_target = b["reward"] + self.gamma * not_done * best_next
        return critic_target, selection_target

    def update(self, batch: dict) -> dict[str, float]:
        b = self.tensors(batch)
        m = self.model
        critic_target, selection_target = self.targets(b)

        state, _ = m.encoder(b["agents"], b["hidden"], b.get("mask"))
        q1, critic_loss = self._critic_step(state, b["action"], critic_target)

        features = state.detach()
        losses = {"critic": critic_loss.item(), "q": q1.mean().item()}
        actor_loss = self._actor_loss(features, losses)
        self.actor_optim.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.actor_optim.step()
        if m.selection is not None:
            losses["selection"] = self._selection_step(features, b["action"], selection_target)
        self._polyak()
        return losses

    def _critic_step(self, state, action, target):
        q1, q2 = self.model.critic(state, action)
        critic_loss = F.mse_loss(q1, target) + F.mse_loss(q2, target)
        if self.conservative:
            critic_loss = critic_loss + self.conservative * self.conservative_penalty(state, (q1, q2))
        self.critic_optim.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_optim.step()
        return q1, critic_loss

    def _actor_loss(self, features: torch.Tensor, losses: dict) -> torch.Tensor:
        m = self.model
        if self.anchor is None:
            action, log_prob = m.actor.sample(features)
        else:
            mean, log_std = m.actor.distribution(features)
            action, log_prob = _sample_from(m.actor, mean, log_std)
        q1_pi, q2_pi = m.critic(features, action)
        actor_loss = (self.alpha * log_prob - torch.min(q1_pi, q2_pi)).mean()
        losses["entropy"] = -log_prob.mean().item()
        if self.anchor is not None:
            with torch.no_grad():
                mean0, log_std0 = self.anchor.distribution(features)
            kl = gaussian_kl(mean, log_std, mean0, log_std0).mean()
            losses["anchor_kl"] = kl.item()
            actor_loss = actor_loss + self.anchor_weight * kl
        losses["actor"] = actor_loss.item()
        return actor_loss

    @torch.no_grad()
    def _polyak(self) -> None:
        torch._foreach_mul_(self._targets, 1.0 - self.tau)
        torch._foreach_add_(self._targets, self._online, alpha=self.tau)
