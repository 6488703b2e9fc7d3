"""The plain SAC update, op for op the code training's fast update was
rewritten from. It lives here, not in ``training``: it exists only so that
tests/test_fast_update.py can show the fast update is the same maths."""

from __future__ import annotations

import torch

from training.sac.agent import SacAgent


class ReferenceSacAgent(SacAgent):
    """``SacAgent`` with the reference update: the encoder's own forward,
    separate actor samples on s', the selection step after the actor's, and
    plain (unfused) Adam."""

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
