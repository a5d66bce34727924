"""Pure tensor functions for two-stream PPO with advantage mixing and Regularized Online Adaptation.

Shapes: T steps, N envs, B samples of a mini-batch, K reward streams (:data:`STREAMS` order), H policy heads
(:data:`HEADS` order). Nothing here holds state; every function is unit-tested against hand-computed numbers.
"""

from __future__ import annotations

import torch

from rsl_rl_ext.layout import ADVANTAGE_NORMALIZATIONS, HEAD_PRIMARY_STREAM, HEADS, STREAMS


def bootstrap_time_outs(
    rewards: torch.Tensor, values: torch.Tensor, time_outs: torch.Tensor, gamma: float
) -> torch.Tensor:
    """Add ``gamma * V_k(s_t)`` to every stream's reward where the episode ended by a time limit.

    Args:
        rewards: ``(N, K)`` rewards of the step.
        values: ``(N, K)`` values recorded when the action was taken (reference code).
        time_outs: ``(N,)`` bool or 0/1 flags.
        gamma: Discount factor.

    Returns:
        ``(N, K)`` rewards, a new tensor.
    """
    return rewards + gamma * values * time_outs.reshape(-1, 1).to(values.dtype)


def multi_stream_gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    dones: torch.Tensor,
    last_values: torch.Tensor,
    gamma: float,
    lam: float,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Generalised advantage estimation run independently on every stream, with the shared done flags.

    ``delta_t = r_t + gamma (1 - d_t) V(s_{t+1}) - V(s_t)`` and ``A_t = delta_t + gamma lam (1 - d_t) A_{t+1}``,
    where ``d_t`` is the done flag of the step taken at t and ``V(s_T)`` is ``last_values``.

    Args:
        rewards: ``(T, N, K)`` rewards (time-outs already bootstrapped).
        values: ``(T, N, K)`` values at the visited states.
        dones: ``(T, N)`` or ``(T, N, 1)`` done flags.
        last_values: ``(N, K)`` values of the states after the last step.
        gamma: Discount factor.
        lam: GAE lambda.

    Returns:
        ``(advantages, returns)``, both ``(T, N, K)``, with ``returns = advantages + values``.
    """
    if dones.dim() == rewards.dim() - 1:
        dones = dones.unsqueeze(-1)
    advantages = torch.zeros_like(rewards)
    running = torch.zeros_like(last_values)
    for step in reversed(range(rewards.shape[0])):
        next_values = last_values if step == rewards.shape[0] - 1 else values[step + 1]
        not_terminal = 1.0 - dones[step].to(rewards.dtype)  # (N, 1)
        delta = rewards[step] + not_terminal * gamma * next_values - values[step]
        running = delta + not_terminal * gamma * lam * running
        advantages[step] = running
    return advantages, advantages + values


def normalize_advantages(advantages: torch.Tensor, mode: str = "joint", eps: float = 1e-8) -> torch.Tensor:
    """Standardise advantages ``(..., K)`` jointly over every entry, per stream, or not at all.

    Args:
        advantages: Advantages with the streams on the last axis.
        mode: One of :data:`rsl_rl_ext.layout.ADVANTAGE_NORMALIZATIONS`.
        eps: Added to the std.

    Returns:
        A new tensor of the same shape.
    """
    if mode == "none" or advantages.numel() <= 1:
        return advantages.clone()
    if mode == "joint":
        return (advantages - advantages.mean()) / (advantages.std() + eps)
    if mode == "per_stream":
        flat = advantages.reshape(-1, advantages.shape[-1])
        return (advantages - flat.mean(dim=0)) / (flat.std(dim=0) + eps)
    raise ValueError(f"Unknown advantage normalisation {mode!r}; expected one of {ADVANTAGE_NORMALIZATIONS}.")


def mixing_matrix(beta: float, mixing: bool = True, device: torch.device | str | None = None) -> torch.Tensor:
    """The ``(H, K)`` weights with ``A_head = sum_k W[head, k] A_k``.

    With mixing, a head's own stream (:data:`HEAD_PRIMARY_STREAM`) has weight 1 and the other stream weight beta
    (supplementary section 5). Without mixing every weight is 1: each head gets the plain summed advantage.
    """
    weights = torch.ones(len(HEADS), len(STREAMS), device=device)
    if mixing:
        for h, head in enumerate(HEADS):
            for k, stream in enumerate(STREAMS):
                if stream != HEAD_PRIMARY_STREAM[head]:
                    weights[h, k] = beta
    return weights


def mix_advantages(advantages: torch.Tensor, beta: float, mixing: bool = True) -> torch.Tensor:
    """Per-head advantages ``(B, H)`` from per-stream advantages ``(B, K)``.

    Arm head: ``A_manip + beta A_loco``; leg head: ``beta A_manip + A_loco``. With ``mixing=False`` both heads get
    ``A_manip + A_loco`` (the unmixed objective, the first line of the supplementary's derivation).
    """
    return advantages @ mixing_matrix(beta, mixing, advantages.device).to(advantages.dtype).T


def clipped_surrogate(ratio: torch.Tensor, advantages: torch.Tensor, clip_param: float) -> torch.Tensor:
    """PPO's clipped surrogate loss, per head, averaged over samples and heads.

    Args:
        ratio: ``(B, H)`` probability ratios ``exp(log pi_h - log pi_h_old)``.
        advantages: ``(B, H)`` per-head advantages.
        clip_param: The ratio clip epsilon.

    Returns:
        ``mean(max(-A r, -A clip(r, 1 - eps, 1 + eps)))``, a scalar.
    """
    surrogate = -advantages * ratio
    surrogate_clipped = -advantages * torch.clamp(ratio, 1.0 - clip_param, 1.0 + clip_param)
    return torch.max(surrogate, surrogate_clipped).mean()


def clipped_value_loss(
    values: torch.Tensor,
    old_values: torch.Tensor,
    returns: torch.Tensor,
    clip_param: float,
    use_clipping: bool = True,
) -> torch.Tensor:
    """Squared value error per stream, clipped around the rollout values, averaged over samples and streams.

    Args:
        values: ``(B, K)`` current value predictions.
        old_values: ``(B, K)`` values recorded in the rollout.
        returns: ``(B, K)`` return targets.
        clip_param: Maximum change of a value prediction before the clipped error takes over.
        use_clipping: ``False`` gives the plain mean squared error.

    Returns:
        A scalar.
    """
    errors = (values - returns).pow(2)
    if not use_clipping:
        return errors.mean()
    clipped = old_values + (values - old_values).clamp(-clip_param, clip_param)
    return torch.max(errors, (clipped - returns).pow(2)).mean()


def roa_regulariser(z_mu: torch.Tensor, z_phi: torch.Tensor) -> torch.Tensor:
    """``mean_b || z_mu - sg[z_phi] ||_2``: pulls mu toward phi (supplementary Algorithm 1, line 21).

    An L2 norm, not its square; the gradient reaches only ``z_mu``.
    """
    return torch.linalg.vector_norm(z_mu - z_phi.detach(), ord=2, dim=-1).mean()


def adaptation_loss(z_mu: torch.Tensor, z_phi: torch.Tensor) -> torch.Tensor:
    """``mean_b || sg[z_mu] - z_phi ||_2``: fits phi to mu (supplementary Algorithm 1, line 19).

    An L2 norm, not its square; the gradient reaches only ``z_phi``.
    """
    return torch.linalg.vector_norm(z_mu.detach() - z_phi, ord=2, dim=-1).mean()


def mirror_loss(mean_of_mirrored: torch.Tensor, mirrored_mean: torch.Tensor) -> torch.Tensor:
    """Mean squared gap between the policy's mean action on mirrored observations and the mirror of its mean action
    on the originals (Mittal et al., ICRA 2024); the second is the target and carries no gradient.

    Args:
        mean_of_mirrored: ``(B, A)`` mean actions for the mirrored observations.
        mirrored_mean: ``(B, A)`` the mirrored mean actions for the original observations.

    Returns:
        A scalar: the mean over samples and actions of the squared difference.
    """
    return (mean_of_mirrored - mirrored_mean.detach()).square().mean()
