"""The loss maths against hand-computed numbers (arithmetic in the comments)."""

from __future__ import annotations

import math

import pytest
import torch

from rsl_rl_ext.layout import HEAD_INDEX, STREAM_INDEX
from rsl_rl_ext.losses import (
    adaptation_loss,
    bootstrap_time_outs,
    clipped_surrogate,
    clipped_value_loss,
    mirror_loss,
    mix_advantages,
    mixing_matrix,
    multi_stream_gae,
    normalize_advantages,
    roa_regulariser,
)

M, L = STREAM_INDEX["manip"], STREAM_INDEX["loco"]
LEG, ARM = HEAD_INDEX["leg"], HEAD_INDEX["arm"]


def _streams(manip: list[float], loco: list[float]) -> torch.Tensor:
    """(T, K) from per-stream lists, in STREAMS order."""
    out = torch.zeros(len(manip), 2)
    out[:, M] = torch.tensor(manip)
    out[:, L] = torch.tensor(loco)
    return out


def test_two_stream_gae_with_terminal_and_time_out() -> None:
    """gamma = lambda = 0.5 (gamma lambda = 0.25); env 0 runs through, env 1 ends at t = 0 and times out at t = 2."""
    gamma, lam = 0.5, 0.5
    T, N = 3, 2
    rewards = torch.zeros(T, N, 2)
    values = torch.zeros(T, N, 2)
    dones = torch.zeros(T, N)
    last_values = torch.zeros(N, 2)

    # Env 0: no done
    rewards[:, 0] = _streams([1.0, 0.0, 1.0], [0.0, 2.0, 1.0])
    values[:, 0] = _streams([0.5, 1.0, 0.0], [1.0, 0.0, 2.0])
    last_values[0, M], last_values[0, L] = 2.0, 4.0

    # Env 1: terminal at t = 0, time-out at t = 2 (done and time_out); its last value must be ignored
    raw_rewards_1 = _streams([1.0, 1.0, 1.0], [2.0, 2.0, 2.0])
    values[:, 1] = _streams([1.0, 0.5, 2.0], [0.0, 1.0, 4.0])
    dones[:, 1] = torch.tensor([1.0, 0.0, 1.0])
    time_outs = torch.tensor([False, False, True])
    last_values[1, M], last_values[1, L] = 8.0, 8.0

    # Time-out bootstrap per stream with the values at action time: r + gamma V(s_t)
    # t = 2: manip 1 + 0.5 * 2.0 = 2.0, loco 2 + 0.5 * 4.0 = 4.0; t = 0, 1 unchanged
    for t in range(T):
        rewards[t, 1] = bootstrap_time_outs(raw_rewards_1[t : t + 1], values[t, 1:2], time_outs[t : t + 1], gamma)[0]
    assert rewards[:, 1, M].tolist() == [1.0, 1.0, 2.0]
    assert rewards[:, 1, L].tolist() == [2.0, 2.0, 4.0]

    advantages, returns = multi_stream_gae(rewards, values, dones, last_values, gamma, lam)

    # Env 0, manip:
    #   t=2: delta = 1 + 0.5*2.0 - 0.0 = 2.0                  A = 2.0
    #   t=1: delta = 0 + 0.5*0.0 - 1.0 = -1.0                 A = -1.0 + 0.25*2.0 = -0.5
    #   t=0: delta = 1 + 0.5*1.0 - 0.5 = 1.0                  A = 1.0 + 0.25*(-0.5) = 0.875
    # Env 0, loco:
    #   t=2: delta = 1 + 0.5*4.0 - 2.0 = 1.0                  A = 1.0
    #   t=1: delta = 2 + 0.5*2.0 - 0.0 = 3.0                  A = 3.0 + 0.25*1.0 = 3.25
    #   t=0: delta = 0 + 0.5*0.0 - 1.0 = -1.0                 A = -1.0 + 0.25*3.25 = -0.1875
    # Env 1, manip (not-terminal = 0, 1, 0):
    #   t=2: delta = 2.0 - 2.0 = 0.0                          A = 0.0
    #   t=1: delta = 1 + 0.5*2.0 - 0.5 = 1.5                  A = 1.5 + 0.25*0.0 = 1.5
    #   t=0: delta = 1 - 1.0 = 0.0 (no bootstrap, no carry)   A = 0.0
    # Env 1, loco:
    #   t=2: delta = 4.0 - 4.0 = 0.0                          A = 0.0
    #   t=1: delta = 2 + 0.5*4.0 - 1.0 = 3.0                  A = 3.0
    #   t=0: delta = 2 - 0.0 = 2.0                            A = 2.0
    expected = torch.zeros(T, N, 2)
    expected[:, 0] = _streams([0.875, -0.5, 2.0], [-0.1875, 3.25, 1.0])
    expected[:, 1] = _streams([0.0, 1.5, 0.0], [2.0, 3.0, 0.0])
    torch.testing.assert_close(advantages, expected)
    torch.testing.assert_close(returns, expected + values)

    # Dones given as (T, N, 1), as the storage keeps them, give the same result
    advantages_3d, _ = multi_stream_gae(rewards, values, dones.unsqueeze(-1).byte(), last_values, gamma, lam)
    torch.testing.assert_close(advantages_3d, expected)


def test_normalize_advantages_joint_and_per_stream() -> None:
    """Joint: one mean/std over [1, 3, 5, 7]; per stream: [1, 5] and [3, 7]."""
    adv = torch.tensor([[1.0, 3.0], [5.0, 7.0]])
    # mean 4, unbiased std sqrt((9 + 1 + 1 + 9) / 3) = sqrt(20 / 3)
    joint = normalize_advantages(adv, "joint", eps=0.0)
    torch.testing.assert_close(joint, torch.tensor([[-3.0, -1.0], [1.0, 3.0]]) / math.sqrt(20.0 / 3.0))
    # each stream: mean 3 (resp. 5), std sqrt(8): -2/sqrt(8), +2/sqrt(8)
    per_stream = normalize_advantages(adv, "per_stream", eps=0.0)
    s = 2.0 / math.sqrt(8.0)
    torch.testing.assert_close(per_stream, torch.tensor([[-s, -s], [s, s]]))
    torch.testing.assert_close(normalize_advantages(adv, "none"), adv)
    with pytest.raises(ValueError, match="joint"):
        normalize_advantages(adv, "bogus")


def _adv(manip: float, loco: float) -> torch.Tensor:
    out = torch.zeros(1, 2)
    out[0, M], out[0, L] = manip, loco
    return out


def _heads(leg: float, arm: float) -> torch.Tensor:
    out = torch.zeros(1, 2)
    out[0, LEG], out[0, ARM] = leg, arm
    return out


def test_mix_advantages_at_beta_zero_one_half_and_off() -> None:
    """A_manip = 2, A_loco = 10; arm = A_manip + beta A_loco, leg = beta A_manip + A_loco."""
    adv = _adv(manip=2.0, loco=10.0)
    # beta = 0: leg = 0*2 + 10 = 10, arm = 2 + 0*10 = 2
    torch.testing.assert_close(mix_advantages(adv, 0.0), _heads(leg=10.0, arm=2.0))
    # beta = 1: leg = 2 + 10 = 12, arm = 2 + 10 = 12 (the plain sum)
    torch.testing.assert_close(mix_advantages(adv, 1.0), _heads(leg=12.0, arm=12.0))
    # beta = 0.5: leg = 1 + 10 = 11, arm = 2 + 5 = 7
    torch.testing.assert_close(mix_advantages(adv, 0.5), _heads(leg=11.0, arm=7.0))
    # mixing off: both heads get 2 + 10 = 12 whatever beta is
    torch.testing.assert_close(mix_advantages(adv, 0.3, mixing=False), _heads(leg=12.0, arm=12.0))
    # The matrix behind it: rows heads, columns streams
    w = mixing_matrix(0.25)
    assert w[ARM, M] == 1.0 and w[ARM, L] == 0.25 and w[LEG, M] == 0.25 and w[LEG, L] == 1.0


def test_clipped_surrogate_per_head() -> None:
    """clip 0.2; elementwise max(-A r, -A clip(r, 0.8, 1.2)), then the mean over 2 samples x 2 heads."""
    ratio = torch.tensor([[1.5, 0.5], [1.0, 1.1]])
    adv = torch.tensor([[1.0, 1.0], [-2.0, 3.0]])
    # (0,0): max(-1.5, -1.2) = -1.2;  (0,1): max(-0.5, -0.8) = -0.5
    # (1,0): max(2.0, 2.0) = 2.0;     (1,1): max(-3.3, -3.3) = -3.3
    # mean = (-1.2 - 0.5 + 2.0 - 3.3) / 4 = -0.75
    torch.testing.assert_close(clipped_surrogate(ratio, adv, 0.2), torch.tensor(-0.75))


def test_clipped_value_loss_per_stream() -> None:
    """clip 0.2; stream 0 moves from 0 to 1 (clipped to 0.2), stream 1 from 0.1 to 0."""
    values = torch.tensor([[1.0, 0.0]])
    old = torch.tensor([[0.0, 0.1]])
    returns = torch.tensor([[2.0, 0.0]])
    # stream 0: (1 - 2)^2 = 1, clipped (0.2 - 2)^2 = 3.24 -> 3.24; stream 1: 0 and (0.0 - 0)^2 = 0 -> 0
    # mean = (3.24 + 0) / 2 = 1.62
    torch.testing.assert_close(clipped_value_loss(values, old, returns, 0.2), torch.tensor(1.62))
    # unclipped: (1 + 0) / 2 = 0.5
    torch.testing.assert_close(clipped_value_loss(values, old, returns, 0.2, use_clipping=False), torch.tensor(0.5))


def test_roa_regulariser_and_adaptation_loss_are_l2_norms_with_stop_gradients() -> None:
    """Rows (3, 0) vs (0, 4): distance 5; identical rows: 0. Mean = 2.5 (a norm, not 12.5 = mean of squares)."""
    z_mu = torch.tensor([[3.0, 0.0], [1.0, 1.0]], requires_grad=True)
    z_phi = torch.tensor([[0.0, 4.0], [1.0, 1.0]], requires_grad=True)

    reg = roa_regulariser(z_mu, z_phi)
    torch.testing.assert_close(reg, torch.tensor(2.5))
    reg.backward()
    assert z_phi.grad is None
    # d/dz_mu of 0.5 * ||z_mu - z_phi||: 0.5 * (3, -4) / 5 for row 0; the zero-distance row gets a finite 0
    torch.testing.assert_close(z_mu.grad, torch.tensor([[0.3, -0.4], [0.0, 0.0]]))

    z_mu.grad = None
    loss = adaptation_loss(z_mu, z_phi)
    torch.testing.assert_close(loss, torch.tensor(2.5))
    loss.backward()
    assert z_mu.grad is None
    torch.testing.assert_close(z_phi.grad, torch.tensor([[-0.3, 0.4], [0.0, 0.0]]))


def test_mirror_loss_is_the_mean_squared_gap_and_moves_only_the_mirrored_branch() -> None:
    # gaps (0.5, -1.0) and (0.0, 2.0): squares 0.25, 1, 0, 4, mean 5.25 / 4 = 1.3125
    of_mirrored = torch.tensor([[1.0, 0.0], [2.0, 3.0]], requires_grad=True)
    mirrored = torch.tensor([[0.5, 1.0], [2.0, 1.0]], requires_grad=True)
    loss = mirror_loss(of_mirrored, mirrored)
    assert float(loss.detach()) == pytest.approx(1.3125)
    loss.backward()
    # d/dx mean((x - t)^2) = 2 (x - t) / 4
    torch.testing.assert_close(of_mirrored.grad, torch.tensor([[0.25, -0.5], [0.0, 1.0]]))
    assert mirrored.grad is None
