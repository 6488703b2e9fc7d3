"""SAC with a shared GNN encoder, a selection Q-network, and the imitation step.

Update order per batch (paper Algorithm 1, SAC as in Haarnoja et al. 2018):
1. critic: TD target r + γ(1 − terminated)(min Q'(s', a') − α log π(a'|s')),
   a' ~ π(s'); the encoder learns through this loss;
2. actor: minimise α log π(a|s) − min Q(s, a) on the encoder's detached features;
3. selection: TD target r + γ(1 − terminated) max_k Q_sel'(s', a'_k) over m
   samples a'_k ~ π(s'), the way the selection module picks actions;
4. Polyak update of the target encoder, critics and selection network.
"""

from __future__ import annotations

import copy

import torch
import torch.nn.functional as F

from mjcrowd.policies.networks import NetworkConfig, SacgnnModel


class SacAgent:
    def __init__(self, config: NetworkConfig, lr: float, alpha: float, gamma: float, tau: float, device="cpu") -> None:
        self.device = torch.device(device)
        self.model = SacgnnModel(config).to(self.device)
        self.target = copy.deepcopy(self.model).requires_grad_(False)
        self.alpha, self.gamma, self.tau = alpha, gamma, tau
        m = self.model
        self.critic_optim = torch.optim.Adam([*m.encoder.parameters(), *m.critic.parameters()], lr=lr)
        self.actor_optim = torch.optim.Adam(m.actor.parameters(), lr=lr)
        self.selection_optim = torch.optim.Adam(m.selection.parameters(), lr=lr) if m.selection is not None else None
        # Parameters that the Polyak step averages (the actor has no target).
        self._online = [*m.encoder.parameters(), *m.critic.parameters()]
        self._targets = [*self.target.encoder.parameters(), *self.target.critic.parameters()]
        if m.selection is not None:
            self._online += list(m.selection.parameters())
            self._targets += list(self.target.selection.parameters())

    def tensors(self, batch: dict) -> dict[str, torch.Tensor]:
        return {k: torch.as_tensor(v, device=self.device) for k, v in batch.items()}

    @torch.no_grad()
    def targets(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor | None]:
        """TD targets of the critics and of the selection network. Only a real
        end (``terminated``) stops the bootstrap; a time-limit truncation is
        stored with terminated = 0 and bootstraps from the next state."""
        m, t = self.model, self.target
        not_done = 1.0 - b["terminated"]
        next_state, _ = t.encoder(b["next_agents"], b["next_hidden"])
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

        state, _ = m.encoder(b["agents"], b["hidden"])
        q1, q2 = m.critic(state, b["action"])
        critic_loss = F.mse_loss(q1, critic_target) + F.mse_loss(q2, critic_target)
        self.critic_optim.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_optim.step()

        features = state.detach()
        action, log_prob = m.actor.sample(features)
        # Critic weights take no step from this loss: only the actor's optimiser steps.
        q1_pi, q2_pi = m.critic(features, action)
        actor_loss = (self.alpha * log_prob - torch.min(q1_pi, q2_pi)).mean()
        self.actor_optim.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.actor_optim.step()

        losses = {"critic": critic_loss.item(), "actor": actor_loss.item(), "q": q1.mean().item(),
                  "entropy": -log_prob.mean().item()}
        if m.selection is not None:
            selection_loss = F.mse_loss(m.selection(features, b["action"]), selection_target)
            self.selection_optim.zero_grad(set_to_none=True)
            selection_loss.backward()
            self.selection_optim.step()
            losses["selection"] = selection_loss.item()
        self._polyak()
        return losses

    @torch.no_grad()
    def _polyak(self) -> None:
        torch._foreach_mul_(self._targets, 1.0 - self.tau)
        torch._foreach_add_(self._targets, self._online, alpha=self.tau)

    def imitation_update(self, batch: dict, returns: torch.Tensor, optimizer) -> dict[str, float]:
        """Supervised warm start on demonstrations: the actor's Gaussian fits
        the demonstrated (pre-tanh) action by likelihood; the critics and the
        selection network regress the demonstration's discounted return. The
        encoder learns from all of them."""
        b = self.tensors(batch)
        m = self.model
        state, _ = m.encoder(b["agents"], b["hidden"])
        mean, log_std = m.actor.distribution(state)
        bound = m.config.action_bound
        target = torch.atanh((b["action"] / bound).clamp(-0.999, 0.999))
        nll = (0.5 * ((target - mean) / log_std.exp()).pow(2) + log_std).sum(-1).mean()
        q1, q2 = m.critic(state, b["action"])
        value_loss = F.mse_loss(q1, returns) + F.mse_loss(q2, returns)
        loss = nll + value_loss
        losses = {"il_nll": nll.item(), "il_value": value_loss.item()}
        if m.selection is not None:
            selection_loss = F.mse_loss(m.selection(state, b["action"]), returns)
            loss = loss + selection_loss
            losses["il_selection"] = selection_loss.item()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        return losses

    def set_lr(self, lr: float) -> None:
        for optim in filter(None, (self.critic_optim, self.actor_optim, self.selection_optim)):
            for group in optim.param_groups:
                group["lr"] = lr

    def sync_target(self) -> None:
        self.target.load_state_dict(self.model.state_dict())

    def state_dict(self) -> dict:
        out = {"model": self.model.state_dict(), "target": self.target.state_dict(),
               "critic_optim": self.critic_optim.state_dict(), "actor_optim": self.actor_optim.state_dict()}
        if self.selection_optim is not None:
            out["selection_optim"] = self.selection_optim.state_dict()
        return out

    def load_state_dict(self, state: dict) -> None:
        self.model.load_state_dict(state["model"])
        self.target.load_state_dict(state["target"])
        self.critic_optim.load_state_dict(state["critic_optim"])
        self.actor_optim.load_state_dict(state["actor_optim"])
        if self.selection_optim is not None:
            self.selection_optim.load_state_dict(state["selection_optim"])
