"""Teleop key handling and the simulated tag model on synthetic input (no terminal, no simulator)."""

from __future__ import annotations

import math

import pytest
import torch

from legged_manip.evaluate.tags import TABLE2_TAG_CAM_OFFSET, TagCfg, TagTracker, TargetPathCfg, target_offset
from legged_manip.evaluate.teleop import TeleopCfg, apply_keys, initial_state, split_keys

# ---------------------------------------------------------------------------------------------------------------
# teleop
# ---------------------------------------------------------------------------------------------------------------


def test_split_keys_decodes_arrows_and_escape() -> None:
    assert split_keys("w\x1b[A\x1bOD\x1bq G") == ["w", "up", "left", "esc", "q", " ", "g"]


def test_keys_move_the_goal_and_the_velocity() -> None:
    cfg = TeleopCfg()  # steps: l 0.02 m, p 0.05 rad, y 0.05 rad, v_x 0.1 m/s, yaw rate 0.2 rad/s; home (0.5, 0.35, 0)
    state = apply_keys(initial_state(cfg), "www" + "s" + "ff" + "aaa" + "d", cfg)
    radius, p, y = state.sphere
    assert radius == pytest.approx(0.5 + 3 * 0.02 - 0.02)
    assert p == pytest.approx(0.35 - 2 * 0.05)
    assert y == pytest.approx(2 * 0.05)
    state = apply_keys(state, "\x1b[A" * 3 + "\x1b[B" + "\x1b[D" * 2, cfg)
    assert state.velocity == pytest.approx((0.2, 0.4))
    state = apply_keys(state, "\x1b[C" * 2, cfg)
    assert state.velocity[1] == 0.0  # back exactly to zero on the step grid
    assert apply_keys(state, " ", cfg).velocity == (0.0, 0.0)
    assert apply_keys(state, "h", cfg).sphere == cfg.home


def test_keys_respect_the_bounds_and_toggle_the_gripper() -> None:
    cfg = TeleopCfg()
    state = apply_keys(initial_state(cfg), "w" * 40 + "r" * 40 + "\x1b[B" * 5, cfg)
    assert state.sphere[0] == cfg.l_range[1] and state.sphere[1] == cfg.p_range[1]
    assert state.velocity[0] == 0.0  # v_x cannot go below the task's 0 m/s
    state = apply_keys(state, "g", cfg)
    assert state.gripper_closed
    state = apply_keys(state, "gx", cfg)  # x is no key: nothing changes
    assert not state.gripper_closed and not state.quit
    assert apply_keys(state, "\x1b", cfg).quit and apply_keys(state, "Q", cfg).quit


# ---------------------------------------------------------------------------------------------------------------
# tags
# ---------------------------------------------------------------------------------------------------------------

DT = 0.02
EYE = torch.eye(3).expand(1, 3, 3)


def _goals(cfg: TagCfg, targets: list[torch.Tensor], cam_rot: torch.Tensor = EYE) -> list[torch.Tensor | None]:
    """Goals after each step for a target path, camera at the origin."""
    tracker = TagTracker(cfg, targets[0].shape[0], DT)
    cam = torch.zeros(targets[0].shape[0], 3)
    return [tracker.update(k, t, cam, cam_rot.expand(t.shape[0], 3, 3)) for k, t in enumerate(targets)]


def test_offset_of_table2_without_noise() -> None:
    # A still target at (0.5, 0.1, 0.2), camera axes = world axes: goal = target - offset.
    target = torch.tensor([[0.5, 0.1, 0.2]])
    goal = _goals(TagCfg(), [target])[0]
    assert goal is not None
    expected = torch.tensor([[0.5 + 0.02, 0.1 + 0.03, 0.2 - 0.12]])
    torch.testing.assert_close(goal, expected)
    # A camera rotated 90 deg about z (camera x = world y): the offset turns with it.
    rz = torch.tensor([[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]])
    goal = _goals(TagCfg(), [target], cam_rot=rz)[0]
    ox, oy, oz = TABLE2_TAG_CAM_OFFSET
    torch.testing.assert_close(goal, target - torch.tensor([[-oy, ox, oz]]))


def test_rate_is_10_hz() -> None:
    # A target moving 1 mm per step for 1 s (50 steps at 50 Hz): the goal takes 10 distinct values, at steps 0, 5, ...
    targets = [torch.tensor([[0.5 + 0.001 * k, 0.0, 0.0]]) for k in range(50)]
    goals = _goals(TagCfg(offset=(0.0, 0.0, 0.0)), targets)
    values = sorted({round(float(g[0, 0]), 6) for g in goals if g is not None})
    assert len(values) == 10
    assert values[:3] == pytest.approx([0.5, 0.505, 0.51])
    assert goals[4] is not None and float(goals[4][0, 0]) == pytest.approx(0.5)  # held between detections


def test_latency_delays_the_goal() -> None:
    # The target jumps from x 0 to x 1 at step 10 (a detection step). With 0.1 s = 5 steps of latency the goal is
    # None for steps 0-4, 0 for steps 5-14 and 1 from step 15 on.
    targets = [torch.tensor([[0.0 if k < 10 else 1.0, 0.0, 0.0]]) for k in range(30)]
    goals = _goals(TagCfg(offset=(0.0, 0.0, 0.0), latency_s=0.1), targets)
    assert all(g is None for g in goals[:5])
    assert [float(g[0, 0]) for g in goals[5:15]] == [0.0] * 10
    assert [float(g[0, 0]) for g in goals[15:]] == [1.0] * 15


def test_noise_statistics_one_and_two_tags() -> None:
    # 4000 worlds, one detection: per-axis std of the goal error is sigma with one tag, sigma / sqrt(2) with two.
    # The standard error of a std estimate from 4000 samples is about 1.1 %; allow 5 %.
    n, sigma = 4000, 0.01
    target = torch.tensor([0.5, 0.0, 0.1]).expand(n, 3)
    for two, expected in ((False, sigma), (True, sigma / math.sqrt(2.0))):
        goal = _goals(TagCfg(offset=(0.0, 0.0, 0.0), noise_std=sigma, two_tags=two, seed=1), [target])[0]
        error = goal - target
        assert error.mean(0).abs().max().item() < 4 * expected / math.sqrt(n)
        torch.testing.assert_close(error.std(0), torch.full((3,), expected), rtol=0.05, atol=0.0)


def test_two_tags_average_to_the_target() -> None:
    cfg = TagCfg(two_tags=True, tag_separation=0.2)
    tracker = TagTracker(cfg, 1, DT)
    tags = tracker.tag_positions(torch.tensor([[0.5, 0.0, 0.1]]))
    torch.testing.assert_close(tags, torch.tensor([[[0.5, -0.1, 0.1], [0.5, 0.1, 0.1]]]))


def test_target_path_is_a_circle() -> None:
    cfg = TargetPathCfg(center=(0.5, 0.0, 0.0), radius=0.1, period_s=8.0)
    assert target_offset(cfg, 0.0) == pytest.approx((0.5, 0.0, 0.1))
    assert target_offset(cfg, 2.0) == pytest.approx((0.5, 0.1, 0.0))


def test_bad_tag_config_names_the_field() -> None:
    from confcheck import ConfigError

    with pytest.raises(ConfigError, match=r"tags\.rate_hz"):
        TagCfg(rate_hz=0.0)
