"""HeadwiseGaussian: per-head log-probs and the std floor."""

from __future__ import annotations

import math

import pytest
import torch

from rsl_rl_ext.distributions import HeadwiseGaussian

from .dummy_env import HEAD_SIZES, HEAD_SLICES, INIT_STD, NUM_ACTIONS

HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


def test_head_log_probs_by_hand() -> None:
    """3 actions in heads (2, 1), mean 0, std (1, 1, 2), action (0, 1, 2).

    head 0: log N(0; 0, 1) + log N(1; 0, 1) = -c + (-c - 0.5) with c = 0.5 log(2 pi)
    head 1: log N(2; 0, 2) = -log 2 - c - 0.5 * (2 / 2)^2
    """
    dist = HeadwiseGaussian(3, head_sizes=(2, 1), init_std=(1.0, 1.0, 2.0), min_std=0.1)
    dist.update(torch.zeros(1, 3))
    actions = torch.tensor([[0.0, 1.0, 2.0]])
    expected = torch.tensor([[-2 * HALF_LOG_2PI - 0.5, -math.log(2.0) - HALF_LOG_2PI - 0.5]])
    torch.testing.assert_close(dist.head_log_probs(actions), expected)
    torch.testing.assert_close(dist.log_prob(actions), expected.sum(dim=-1))


def test_head_log_probs_sum_to_full_log_prob_for_the_robot_layout() -> None:
    """With the 12 + 6 layout and the reference init std, per-head log-probs and entropies sum to the stock ones."""
    torch.manual_seed(0)
    dist = HeadwiseGaussian(NUM_ACTIONS, head_sizes=HEAD_SIZES, init_std=INIT_STD)
    torch.testing.assert_close(dist.current_std, torch.tensor(INIT_STD))
    mean = torch.randn(64, NUM_ACTIONS)
    dist.update(mean)
    actions = dist.sample()
    per_head = dist.head_log_probs(actions)
    assert per_head.shape == (64, 2)
    torch.testing.assert_close(per_head.sum(dim=-1), dist.log_prob(actions))
    torch.testing.assert_close(dist.head_entropies().sum(dim=-1), dist.entropy)
    # the leg head is exactly the sum over the 12 leg dimensions
    normal = torch.distributions.Normal(mean, torch.tensor(INIT_STD))
    torch.testing.assert_close(per_head[:, 0], normal.log_prob(actions)[:, HEAD_SLICES["leg"]].sum(dim=-1))


def test_std_floor_scalar() -> None:
    """min 0.2 everywhere: (0.1, 0.3, -0.5) -> (0.2, 0.3, 0.2)."""
    dist = HeadwiseGaussian(3, head_sizes=(2, 1), init_std=(0.5, 0.3, 1.0), min_std=0.2)
    with torch.no_grad():
        dist.std_param.copy_(torch.tensor([0.1, 0.3, -0.5]))
    dist.project_std()
    torch.testing.assert_close(dist.std_param.detach(), torch.tensor([0.2, 0.3, 0.2]))


def test_std_floor_per_joint_and_log_parameterisation() -> None:
    """min (0.15, 0.25, 0.05): (0.1, 0.1, 0.1) -> (0.15, 0.25, 0.1); the log type projects in log space."""
    dist = HeadwiseGaussian(3, head_sizes=(2, 1), init_std=(1.0, 1.0, 1.0), min_std=(0.15, 0.25, 0.05))
    with torch.no_grad():
        dist.std_param.fill_(0.1)
    dist.project_std()
    torch.testing.assert_close(dist.std_param.detach(), torch.tensor([0.15, 0.25, 0.1]))
    assert dist.head_std_means() == pytest.approx([0.2, 0.1])

    log_dist = HeadwiseGaussian(3, head_sizes=(2, 1), init_std=1.0, min_std=(0.15, 0.25, 0.05), std_type="log")
    with torch.no_grad():
        log_dist.log_std_param.fill_(math.log(0.1))
    log_dist.project_std()
    torch.testing.assert_close(log_dist.current_std, torch.tensor([0.15, 0.25, 0.1]))


def test_floor_is_not_checkpoint_state_and_bad_values_raise() -> None:
    """min_std is a non-persistent buffer; mismatched lengths and init below the floor raise."""
    dist = HeadwiseGaussian(3, head_sizes=(2, 1), init_std=1.0, min_std=0.2)
    assert "min_std" not in dist.state_dict()
    with pytest.raises(ValueError, match="min_std has 2 entries"):
        HeadwiseGaussian(3, head_sizes=(2, 1), init_std=1.0, min_std=(0.1, 0.1))
    with pytest.raises(ValueError, match="below min_std at action indices \\[1\\]"):
        HeadwiseGaussian(3, head_sizes=(2, 1), init_std=(1.0, 0.1, 1.0), min_std=0.2)
    with pytest.raises(ValueError, match="sum to 4"):
        HeadwiseGaussian(3, head_sizes=(2, 2), init_std=1.0)
    torch.testing.assert_close(HeadwiseGaussian(3, head_sizes=(2, 1)).current_std, torch.ones(3))  # std 1 unless given
