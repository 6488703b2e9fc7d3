"""SAC with a shared GNN encoder, a selection Q-network, and the imitation step.

Update order per batch (paper Algorithm 1, SAC as in Haarnoja et al. 2018):
1. critic: TD target r + γ(1 − terminated)(min Q'(s', a') − α log π(a'|s')),
   a' ~ π(s'); the encoder learns through this loss;
2. actor: minimise α log π(a|s) − min Q(s, a) on the encoder's detached features;
3. selection: TD target r + γ(1 − terminated) max_k Q_sel'(s', a'_k) over m
   samples a'_k ~ π(s'), the way the selection module picks actions;
4. Polyak update of the target encoder, critics and selection network.

A fine-tune may anchor the actor (``anchor_actor``): its loss adds
β·KL(π(·|s) ‖ π₀(·|s)) to a frozen copy π₀ of the actor it started from, so
the policy moves where the critics' gradient is worth more than staying close
to a policy that already works (as behaviour-regularised fine-tuning does).

The critics may be conservative (``conservative``, CQL(H), Kumar et al. 2020):
their loss adds w·(log Σ_a exp Q(s, a) − Q(s, a_replay)) over uniform and
policy actions, which lowers Q where the replay has no data, the errors a
fine-tuned actor otherwise climbs.
"""

from __future__ import annotations

import copy
import math

import torch
import torch.nn.functional as F

from mjcrowd.policies.fast_encoder import encode_fast
from mjcrowd.policies.networks import NetworkConfig, SacgnnModel
from training.sac.fast_heads import min_twin_q, q_fast, twin_q_fast

CQL_SAMPLES = 4  # uniform and policy actions per state in the conservative penalty (each)


def _sample_from(actor, mean: torch.Tensor, log_std: torch.Tensor, n: int | None = None):
    """Actor.sample after the actor's distribution(), so that one body forward
    serves several draws (the same maths and the same RNG draws as sample())."""
    if n is not None:
        mean, log_std = mean.unsqueeze(1).expand(-1, n, -1), log_std.unsqueeze(1).expand(-1, n, -1)
    std = log_std.exp()
    noise = torch.randn(mean.shape, dtype=mean.dtype, device=mean.device)
    squashed = torch.tanh(mean + std * noise)
    log_prob = (-0.5 * noise.pow(2) - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
    log_prob = log_prob - (torch.log(1 - squashed.pow(2) + 1e-6) + math.log(actor.action_bound)).sum(-1)
    return squashed * actor.action_bound, log_prob


def gaussian_kl(mean, log_std, mean0, log_std0) -> torch.Tensor:
    """KL(N(mean, std) ‖ N(mean0, std0)) of diagonal Gaussians, summed over the
    last axis (the pre-tanh actions: tanh is one-to-one, so the squashed
    policies' KL is the same)."""
    var, var0 = (2 * log_std).exp(), (2 * log_std0).exp()
    return (log_std0 - log_std + (var + (mean - mean0).pow(2)) / (2 * var0) - 0.5).sum(-1)


def _fused_adam_available() -> bool:
    try:
        torch.optim.Adam([torch.zeros(1, requires_grad=True)], fused=True)
        return True
    except (RuntimeError, TypeError, ValueError):
        return False


_FUSED_ADAM = _fused_adam_available()


class SacAgent:
    # Fused Adam where torch has it: the same maths, one kernel per step.
    fused_adam = _FUSED_ADAM

    def __init__(self, config: NetworkConfig, lr: float, alpha: float, gamma: float, tau: float, device="cpu",
                 conservative: float = 0.0) -> None:
        """The update is written for speed (the fast encoder, shared actor
        bodies, fused Adam); tests/sac_reference.py keeps the plain update it
        was rewritten from, and tests/test_fast_update.py checks they are the
        same maths. ``conservative`` is CQL(H)'s weight w on the critics'
        penalty (0: plain SAC critics)."""
        if conservative < 0:
            raise ValueError(f"the conservative weight must be >= 0, got {conservative}")
        self.device = torch.device(device)
        self.conservative = conservative
        self.model = SacgnnModel(config).to(self.device)
        self.target = copy.deepcopy(self.model).requires_grad_(False)
        self.alpha, self.gamma, self.tau = alpha, gamma, tau
        m = self.model
        adam = dict(lr=lr, fused=True) if self.fused_adam else dict(lr=lr)
        self.critic_optim = torch.optim.Adam([*m.encoder.parameters(), *m.critic.parameters()], **adam)
        self.actor_optim = torch.optim.Adam(m.actor.parameters(), **adam)
        self.selection_optim = torch.optim.Adam(m.selection.parameters(), **adam) if m.selection is not None else None
        # Parameters that the Polyak step averages (the actor has no target).
        self._online = [*m.encoder.parameters(), *m.critic.parameters()]
        self._targets = [*self.target.encoder.parameters(), *self.target.critic.parameters()]
        if m.selection is not None:
            self._online += list(m.selection.parameters())
            self._targets += list(self.target.selection.parameters())
        self.anchor = None  # a frozen copy of the actor the actor's loss stays close to
        self.anchor_weight = 0.0

    def anchor_actor(self, weight: float) -> None:
        """From now on the actor's loss adds ``weight`` × KL(π ‖ π₀) to the actor as it is now."""
        if weight <= 0:
            raise ValueError(f"the anchor's weight must be > 0, got {weight}")
        self.anchor = copy.deepcopy(self.model.actor).requires_grad_(False)
        self.anchor_weight = weight

    def drop_anchor(self) -> None:
        self.anchor, self.anchor_weight = None, 0.0

    def _actor_loss(self, features: torch.Tensor, losses: dict) -> torch.Tensor:
        """α log π(a|s) − min Q(s, a), a ~ π(s), plus the anchor's KL when there
        is one; the critics take no step from it (only the actor's optimiser steps)."""
        m = self.model
        if self.anchor is None:
            # actor.sample, as before the anchor existed: unanchored runs replay bit for bit.
            action, log_prob = m.actor.sample(features)
        else:
            mean, log_std = m.actor.distribution(features)
            action, log_prob = _sample_from(m.actor, mean, log_std)
        # The critics are frozen here (update()): only the actor's optimiser steps on this loss.
        actor_loss = (self.alpha * log_prob - min_twin_q(m.critic, features, action)).mean()
        losses["entropy"] = -log_prob.mean().item()
        if self.anchor is not None:
            with torch.no_grad():
                mean0, log_std0 = self.anchor.distribution(features)
            kl = gaussian_kl(mean, log_std, mean0, log_std0).mean()
            losses["anchor_kl"] = kl.item()
            actor_loss = actor_loss + self.anchor_weight * kl
        losses["actor"] = actor_loss.item()
        return actor_loss

    def tensors(self, batch: dict) -> dict[str, torch.Tensor]:
        return {k: torch.as_tensor(v, device=self.device) for k, v in batch.items()}

    @torch.no_grad()
    def targets(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor | None]:
        """TD targets of the critics and of the selection network. Only a real
        end (``terminated``) stops the bootstrap; a time-limit truncation is
        stored with terminated = 0 and bootstraps from the next state. The fast
        encoder, and one actor body forward on s' shared by the 1-sample and the
        m-sample draws (drawn in the same order)."""
        m, t = self.model, self.target
        not_done = 1.0 - b["terminated"]
        next_state = encode_fast(t.encoder, b["next_agents"], b["next_hidden"], b.get("next_mask"))
        mean, log_std = m.actor.distribution(next_state)
        next_action, next_log_prob = _sample_from(m.actor, mean, log_std)
        q1_next, q2_next = twin_q_fast(t.critic, next_state, next_action)
        soft_value = torch.min(q1_next, q2_next) - self.alpha * next_log_prob
        critic_target = b["reward"] + self.gamma * not_done * soft_value
        selection_target = None
        if m.selection is not None:
            candidates, _ = _sample_from(m.actor, mean, log_std, m.config.n_samples)
            best_next = q_fast(t.selection, next_state, candidates).amax(dim=-1)
            selection_target = b["reward"] + self.gamma * not_done * best_next
        return critic_target, selection_target

    def conservative_penalty(self, state: torch.Tensor, q_replay: tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
        """CQL(H)'s penalty summed over the twin critics: a soft maximum of Q
        over CQL_SAMPLES uniform and CQL_SAMPLES policy actions (each weighted
        by its density, so the sum estimates log ∫ exp Q da) less Q at the
        replayed action. Its gradient pushes Q down off the data and up on it."""
        m = self.model
        bound = m.actor.action_bound
        with torch.no_grad():
            mean, log_std = m.actor.distribution(state)
            policy_actions, policy_log_prob = _sample_from(m.actor, mean, log_std, CQL_SAMPLES)
            uniform = (torch.rand_like(policy_actions) * 2 - 1) * bound
            actions = torch.cat([uniform, policy_actions], dim=1)
            log_density = torch.cat([torch.full_like(policy_log_prob, -2 * math.log(2 * bound)), policy_log_prob], 1)
        penalty = 0.0
        for q, q_data in zip((m.critic.q1, m.critic.q2), q_replay):
            q_off = q_fast(q, state, actions) - log_density  # the state's layer once
            penalty = penalty + (torch.logsumexp(q_off, dim=1) - math.log(2 * CQL_SAMPLES) - q_data).mean()
        return penalty

    def _critic_step(self, state, action, target):
        """One step of the twin critics (and, through ``state``, the encoder)
        on the TD target, plus the conservative penalty when there is one;
        returns Q1 and the loss."""
        q1, q2 = twin_q_fast(self.model.critic, state, action)
        critic_loss = F.mse_loss(q1, target) + F.mse_loss(q2, target)
        if self.conservative:
            critic_loss = critic_loss + self.conservative * self.conservative_penalty(state, (q1, q2))
        self.critic_optim.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_optim.step()
        return q1, critic_loss

    def update_critics(self, batch: dict) -> dict[str, float]:
        """The value networks' steps alone (twin critics, and the selection
        network, which the new world's rewards and radius also move), on
        features of the held encoder: fresh critics learn the values of a
        loaded actor before it follows them (a fine-tune from a checkpoint
        that has no critics). The encoder and the actor take no step; the
        targets follow by Polyak."""
        b = self.tensors(batch)
        m = self.model
        critic_target, selection_target = self.targets(b)
        with torch.no_grad():
            state = encode_fast(m.encoder, b["agents"], b["hidden"], b.get("mask"))
        q1, critic_loss = self._critic_step(state, b["action"], critic_target)
        losses = {"critic": critic_loss.item(), "q": q1.mean().item()}
        if m.selection is not None:
            losses["selection"] = self._selection_step(state, b["action"], selection_target)
        self._polyak()
        return losses

    def update(self, batch: dict) -> dict[str, float]:
        """One SAC update (the module docstring's order), with exact rewrites of
        the plain one: fast encoder (fast_encoder.py), the heads' split first
        layers and the actor loss's min_twin_q (fast_heads.py), shared actor
        body on s', critics frozen during the actor loss (the critic gradients
        it produced were zeroed before use anyway), fused Adam (constructor),
        one-pass Polyak."""
        b = self.tensors(batch)
        m = self.model
        critic_target, selection_target = self.targets(b)

        state = encode_fast(m.encoder, b["agents"], b["hidden"], b.get("mask"))
        q1, critic_loss = self._critic_step(state, b["action"], critic_target)

        features = state.detach()
        losses = {"critic": critic_loss.item(), "q": q1.mean().item()}
        m.critic.requires_grad_(False)
        try:
            actor_loss = self._actor_loss(features, losses)
        finally:
            m.critic.requires_grad_(True)
        # The actor and the selection losses reach disjoint parameters (features
        # are detached, the critics frozen): one backward of their sum gives each
        # its own gradients, and neither step changes what the other loss reads.
        total = actor_loss
        self.actor_optim.zero_grad(set_to_none=True)
        if m.selection is not None:
            selection_loss = F.mse_loss(q_fast(m.selection, features, b["action"]), selection_target)
            losses["selection"] = selection_loss.item()
            total = total + selection_loss
            self.selection_optim.zero_grad(set_to_none=True)
        total.backward()
        self.actor_optim.step()
        if m.selection is not None:
            self.selection_optim.step()
        self._polyak()
        return losses

    def _selection_step(self, features, action, target) -> float:
        """One step of the selection network on its TD target (features detached); returns the loss."""
        selection_loss = F.mse_loss(self.model.selection(features, action), target)
        self.selection_optim.zero_grad(set_to_none=True)
        selection_loss.backward()
        self.selection_optim.step()
        return selection_loss.item()

    @torch.no_grad()
    def _polyak(self) -> None:
        # target + τ(online − target): one pass over the parameters, not two.
        torch._foreach_lerp_(self._targets, self._online, self.tau)

    def imitation_update(self, batch: dict, returns: torch.Tensor, optimizer, fit_actor: bool = True) -> dict[str, float]:
        """Supervised warm start on demonstrations: the actor's Gaussian fits
        the demonstrated (pre-tanh) action by likelihood; the critics and the
        selection network regress the demonstration's discounted return. The
        encoder learns from all of them. ``fit_actor=False``: the returns only
        (fresh critics of a fine-tune, on the loaded policy's own episodes)."""
        b = self.tensors(batch)
        m = self.model
        state, _ = m.encoder(b["agents"], b["hidden"], b.get("mask"))
        q1, q2 = m.critic(state, b["action"])
        value_loss = F.mse_loss(q1, returns) + F.mse_loss(q2, returns)
        loss = value_loss
        losses = {"il_value": value_loss.item()}
        if fit_actor:
            mean, log_std = m.actor.distribution(state)
            bound = m.config.action_bound
            target = torch.atanh((b["action"] / bound).clamp(-0.999, 0.999))
            nll = (0.5 * ((target - mean) / log_std.exp()).pow(2) + log_std).sum(-1).mean()
            loss = loss + nll
            losses["il_nll"] = nll.item()
        if m.selection is not None:
            selection_loss = F.mse_loss(m.selection(state, b["action"]), returns)
            loss = loss + selection_loss
            losses["il_selection"] = selection_loss.item()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        return losses

    def set_lr(self, lr: float, actor_lr: float | None = None) -> None:
        """Every optimiser's rate; ``actor_lr`` (when given) the actor's."""
        for optim in filter(None, (self.critic_optim, self.actor_optim, self.selection_optim)):
            for group in optim.param_groups:
                group["lr"] = actor_lr if optim is self.actor_optim and actor_lr is not None else lr

    def freeze_encoder(self) -> None:
        """The encoder takes no step: the critic loss no longer reaches it, so
        the features the actor was trained on stay as they are (fine-tuning
        with fresh critics, whose early errors would otherwise move them)."""
        self.model.encoder.requires_grad_(False)

    def sync_target(self) -> None:
        self.target.load_state_dict(self.model.state_dict())

    def state_dict(self) -> dict:
        out = {"model": self.model.state_dict(), "target": self.target.state_dict(),
               "critic_optim": self.critic_optim.state_dict(), "actor_optim": self.actor_optim.state_dict()}
        if self.selection_optim is not None:
            out["selection_optim"] = self.selection_optim.state_dict()
        if self.anchor is not None:
            # A resumed fine-tune stays anchored to the actor it started from, not the one it reached.
            out["anchor"] = {"actor": self.anchor.state_dict(), "weight": self.anchor_weight}
        return out

    def load_state_dict(self, state: dict) -> None:
        self.model.load_state_dict(state["model"])
        self.target.load_state_dict(state["target"])
        self.critic_optim.load_state_dict(state["critic_optim"])
        self.actor_optim.load_state_dict(state["actor_optim"])
        if self.selection_optim is not None:
            self.selection_optim.load_state_dict(state["selection_optim"])
        if "anchor" in state:
            self.anchor_actor(state["anchor"]["weight"])
            self.anchor.load_state_dict(state["anchor"]["actor"])
        # A loaded optimiser takes the saved group settings: keep this agent's kind of Adam.
        for optim in filter(None, (self.critic_optim, self.actor_optim, self.selection_optim)):
            for group in optim.param_groups:
                group["fused"] = True if self.fused_adam else None
                if group["fused"]:
                    group["foreach"] = None
