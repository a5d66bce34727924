"""Velocity commands (dead band, masked resampling, the reset rule) and the EE goal trajectories."""

from __future__ import annotations

import dataclasses
import math

import torch

from legged_manip.envs import commands as cmd
from legged_manip.envs.config import EEGoalCfg, VelocityCommandCfg
from legged_manip.math_utils import sphere_to_cart

DT = 0.02


def gen(seed: int = 0) -> torch.Generator:
    """A CPU generator with a fixed seed."""
    return torch.Generator().manual_seed(seed)


# ---------------------------------------------------------------------------------------------------------------------
# Velocity command
# ---------------------------------------------------------------------------------------------------------------------


def test_dead_band_zeroes_whole_command() -> None:
    """Kept only when v_x > 0.3 or |yaw| > 0.6 (strict); otherwise both components are zeroed."""
    cfg = VelocityCommandCfg()
    commands = torch.tensor(
        [
            [0.2, 0.5],  # neither -> zero
            [0.31, 0.0],  # v_x above -> kept
            [0.0, 0.61],  # yaw above -> kept
            [0.1, -0.7],  # |yaw| above -> kept
            [0.3, 0.6],  # both exactly at the band -> zero
        ]
    )
    expected = torch.tensor([[0.0, 0.0], [0.31, 0.0], [0.0, 0.61], [0.1, -0.7], [0.0, 0.0]])
    torch.testing.assert_close(cmd.apply_dead_band(commands, cfg), expected)


def test_sample_velocity_commands_ranges_and_determinism() -> None:
    """Samples lie in the ranges, obey the dead band, and repeat with the same seed."""
    cfg = VelocityCommandCfg()
    a = cmd.sample_velocity_commands(cfg, 2000, gen(1), "cpu")
    b = cmd.sample_velocity_commands(cfg, 2000, gen(1), "cpu")
    torch.testing.assert_close(a, b)
    assert a.shape == (2000, 2)
    assert (a[:, 0] >= 0.0).all() and (a[:, 0] <= 0.9).all()
    assert (a[:, 1].abs() <= 1.0).all()
    active = (a[:, 0] > 0.3) | (a[:, 1].abs() > 0.6)
    assert (a[~active] == 0.0).all()
    # U[0, 0.9] x U[-1, 1]: P(zeroed) = P(v_x <= 0.3) P(|yaw| <= 0.6) = (1/3)(0.6) = 0.2
    assert abs(cmd.is_zero_command(a).float().mean().item() - 0.2) < 0.04


def test_turn_in_place_share() -> None:
    """A 0.3 share turns on the spot (v_x 0, |yaw| in (0.6, 1], both signs); the rest follow the reference draw."""
    cfg = VelocityCommandCfg(turn_in_place_share=0.3)
    a = cmd.sample_velocity_commands(cfg, 4000, gen(2), "cpu")
    torch.testing.assert_close(a, cmd.sample_velocity_commands(cfg, 4000, gen(2), "cpu"))
    turn = (a[:, 0] == 0.0) & (a[:, 1].abs() >= 0.6)
    # P(turn) = 0.3 + 0.7 x P(the uniform draw lands on v_x = 0 with |yaw| >= 0.6) = 0.3 (v_x = 0 has measure zero)
    assert abs(turn.float().mean().item() - 0.3) < 0.03
    assert (a[turn, 1].abs() <= 1.0).all()
    assert abs((a[turn, 1] > 0).float().mean().item() - 0.5) < 0.06
    # The default draws no extra numbers: its stream is the reference's
    base = cmd.sample_velocity_commands(VelocityCommandCfg(), 4000, gen(2), "cpu")
    kept = ~turn
    torch.testing.assert_close(a[kept], base[kept])


def test_slow_turns_of_the_turn_share() -> None:
    """With ``turn_lin_vel_x_range`` (0, 0.3) the turn share's v_x spreads over [0, 0.3] (mean 0.15) with the same
    yaw rates as the turns on the spot; the dead band keeps them (|yaw| >= 0.6)."""
    spot = cmd.sample_velocity_commands(VelocityCommandCfg(turn_in_place_share=1.0), 4000, gen(6), "cpu")
    slow_cfg = VelocityCommandCfg(turn_in_place_share=1.0, turn_lin_vel_x_range=(0.0, 0.3))
    slow = cmd.sample_velocity_commands(slow_cfg, 4000, gen(6), "cpu")
    assert (spot[:, 0] == 0.0).all()
    torch.testing.assert_close(slow[:, 1], spot[:, 1])
    assert ((slow[:, 0] >= 0.0) & (slow[:, 0] <= 0.3)).all()
    assert abs(slow[:, 0].mean().item() - 0.15) < 0.01
    assert (slow[:, 1].abs() >= 0.6).all()


def test_resample_only_masked_envs() -> None:
    """Masked envs get new commands, the others keep theirs exactly."""
    cfg = VelocityCommandCfg(lin_vel_x_range=(0.5, 0.9))  # always active, so new commands differ
    old = torch.full((4, 2), -5.0)
    mask = torch.tensor([True, False, True, False])
    new = cmd.resample_velocity_commands(old, mask, cfg, gen())
    assert (new[~mask] == -5.0).all()
    assert (new[mask, 0] >= 0.5).all()
    assert (old == -5.0).all()  # the input is not modified


def test_reset_rule_timed_out_only() -> None:
    """On reset only timed-out envs resample; terminated ones keep their command; both -> resample."""
    reset = torch.tensor([True, True, True, False])
    timed_out = torch.tensor([True, False, True, False])
    # env 0 timed out, env 1 terminated, env 2 terminated on its time-out step, env 3 not reset
    assert cmd.reset_resample_mask(reset, timed_out).tolist() == [True, False, True, False]


def test_velocity_resample_due() -> None:
    """Every 150 steps of episode time (3 s at 50 Hz), including step 0."""
    lengths = torch.tensor([0, 1, 149, 150, 300, 301])
    assert cmd.velocity_resample_due(lengths, 150).tolist() == [True, False, False, True, True, False]


# ---------------------------------------------------------------------------------------------------------------------
# EE goal
# ---------------------------------------------------------------------------------------------------------------------


def make_goal(n: int = 3, seed: int = 0, **changes: object) -> cmd.EEGoalCommand:
    """An EE goal command of ``n`` envs."""
    cfg = dataclasses.replace(EEGoalCfg(), **changes)
    return cmd.EEGoalCommand(cfg, n, DT, gen(seed), "cpu")


def test_durations_sampled_once_in_steps() -> None:
    """T_traj in [1, 3] s = [50, 150] steps and T_hold in [0.5, 2] s = [25, 100] steps, never resampled."""
    goal = make_goal(n=64)
    traj, hold = goal.traj_steps.clone(), goal.hold_steps.clone()
    assert ((traj >= 50.0) & (traj <= 150.0)).all()
    assert ((hold >= 25.0) & (hold <= 100.0)).all()
    for _ in range(200):
        goal.step()
    goal.reset(torch.ones(64, dtype=torch.bool))
    torch.testing.assert_close(goal.traj_steps, traj)
    torch.testing.assert_close(goal.hold_steps, hold)


def test_interpolation_start_half_end_then_new_goal() -> None:
    """Spherical lerp: t = 0 at the start, 1/2 at half of T_traj, the end at T_traj, a new path after the hold."""
    goal = make_goal(n=1)
    start = torch.tensor([[0.4, 0.0, 0.0]])
    end = torch.tensor([[0.6, 0.2, -0.4]])
    goal.start_sphere.copy_(start)
    goal.end_sphere.copy_(end)
    goal.timer.zero_()
    goal.traj_steps.fill_(10.0)
    goal.hold_steps.fill_(5.0)

    # Call k interpolates at timer k - 1, then increments the timer
    goal.step()  # timer 0: t = 0
    torch.testing.assert_close(goal.current_sphere, start)
    for _ in range(5):
        goal.step()  # last call at timer 5: t = 5/10
    torch.testing.assert_close(goal.current_sphere, torch.tensor([[0.5, 0.1, -0.2]]))
    for _ in range(5):
        goal.step()  # last call at timer 10: t = 1
    torch.testing.assert_close(goal.current_sphere, end)
    torch.testing.assert_close(goal.current_cart(), sphere_to_cart(end))
    for _ in range(4):
        goal.step()  # timers 11..14 -> 15 after the increment: 15 > 10 + 5 is false, still holding
    torch.testing.assert_close(goal.current_sphere, end)
    torch.testing.assert_close(goal.end_sphere, end)
    assert goal.timer.item() == 15

    goal.step()  # timer 15 -> 16 > 15: a new path from the old end
    assert goal.timer.item() == 0
    torch.testing.assert_close(goal.start_sphere, end)
    assert not torch.equal(goal.end_sphere, end)
    goal.step()  # timer 0 of the new path: the current goal is its start, so the goal moves continuously
    torch.testing.assert_close(goal.current_sphere, end)


def test_reset_masked_envs() -> None:
    """reset(mask): start <- previous end, a new end, timer 0, current = start; other envs untouched."""
    goal = make_goal(n=4)
    for _ in range(30):
        goal.step()
    before = {k: getattr(goal, k).clone() for k in ("start_sphere", "end_sphere", "current_sphere", "timer")}
    mask = torch.tensor([True, False, True, False])
    goal.reset(mask)
    torch.testing.assert_close(goal.start_sphere[mask], before["end_sphere"][mask])
    torch.testing.assert_close(goal.current_sphere[mask], before["end_sphere"][mask])
    assert (goal.timer[mask] == 0).all()
    assert not torch.equal(goal.end_sphere[mask], before["end_sphere"][mask])
    for k, v in before.items():
        torch.testing.assert_close(getattr(goal, k)[~mask], v[~mask])


def test_goals_in_ranges_and_deterministic() -> None:
    """Goals stay in the (l, p, y) box; the same seed gives the same trajectory."""
    a, b = make_goal(n=32, seed=3), make_goal(n=32, seed=3)
    cfg = a.cfg
    for _ in range(300):
        a.step()
        b.step()
        torch.testing.assert_close(a.current_sphere, b.current_sphere)
    lo = torch.tensor([cfg.l_range[0], cfg.p_range[0], cfg.y_range[0]])
    hi = torch.tensor([cfg.l_range[1], cfg.p_range[1], cfg.y_range[1]])
    assert ((a.end_sphere >= lo) & (a.end_sphere <= hi)).all()


def test_low_goal_share() -> None:
    """A 0.4 share of the goals comes from the low box (l in [0.5, 0.7], p in [-2 pi/5, -0.95]); the others follow
    the reference draw number for number; with rejection, the kept low goals stay above the underground limit."""
    cfg = EEGoalCfg(low_goal_share=0.4)
    a = cmd.sample_goal_spheres(cfg, 5000, gen(4), "cpu")
    torch.testing.assert_close(a, cmd.sample_goal_spheres(cfg, 5000, gen(4), "cpu"))
    base = cmd.sample_goal_spheres(EEGoalCfg(), 5000, gen(4), "cpu")
    same = (a == base).all(dim=-1)
    # A reference goal falls in the low box with probability (0.2 / 0.5) x (0.307 / 1.885) = 0.065, so the low share
    # overall is 0.4 + 0.6 x 0.065 = 0.44; the goals that differ from the reference draw are the chosen 0.4
    assert abs((~same).float().mean().item() - 0.4) < 0.03
    low = a[~same]
    assert ((low[:, 0] >= 0.5) & (low[:, 0] <= 0.7)).all()
    assert ((low[:, 1] >= -2.0 * math.pi / 5.0) & (low[:, 1] <= -0.95)).all()
    assert ((low[:, 2] >= cfg.y_range[0]) & (low[:, 2] <= cfg.y_range[1])).all()
    # Goal-frame z of a low goal: l sin p in [0.7 sin(-1.257), 0.5 sin(-0.95)] = [-0.666, -0.407]
    z = sphere_to_cart(low)[:, 2]
    assert float(z.min()) >= -0.667 and float(z.max()) <= -0.406
    start = torch.tensor([[0.5, 0.35, 0.0]]).expand(2000, 3)
    kept = cmd.sample_goals_with_rejection(start, cfg, gen(5))
    below = sphere_to_cart(kept)[:, 2] < cfg.underground_limit
    assert below.float().mean().item() < 0.01  # only envs whose 10 tries all collided keep a low path


def test_hold_goal_in_world_known_points() -> None:
    """A goal 0.5 m straight ahead of a frozen frame at the origin (yaw 0), seen from the base moved and turned:
    from (0.1, 0) it is 0.4 m ahead; from (0.5, -0.3) turned by +pi/2 it is 0.3 m ahead (+y of the world is the
    base's forward); from the anchor itself it is unchanged; the frame height cancels (it is common to both frames)."""
    goal = torch.tensor([[0.5, 0.0, 0.0], [0.5, 0.0, 0.0], [0.6, -0.5, 0.4]])
    anchor = torch.zeros(3, 3)
    anchor_yaw = torch.zeros(3)
    base = torch.tensor([[0.1, 0.0, 0.3], [0.5, -0.3, 0.25], [0.0, 0.0, 0.31]])
    yaw = torch.tensor([0.0, math.pi / 2.0, 0.0])
    out = cmd.hold_goal_in_world(goal, anchor, anchor_yaw, base, yaw, frame_height=0.53)
    torch.testing.assert_close(out[0], torch.tensor([0.4, 0.0, 0.0]))
    torch.testing.assert_close(out[1], torch.tensor([0.3, 0.0, 0.0]), atol=1e-6, rtol=0.0)
    torch.testing.assert_close(out[2], goal[2])
    # A goal 0.5 m ahead and 0.3 m down, the base moved 0.1 m back: (0.6, 0, -0.3) -> l = 0.6708, p = -0.4636
    out = cmd.hold_goal_in_world(torch.tensor([[math.hypot(0.5, 0.3), -math.atan2(0.3, 0.5), 0.0]]),
                                 torch.zeros(1, 3), torch.zeros(1), torch.tensor([[-0.1, 0.0, 0.3]]), torch.zeros(1),
                                 frame_height=0.53)
    torch.testing.assert_close(out, torch.tensor([[0.67082, -0.46365, 0.0]]), atol=1e-5, rtol=0.0)


def test_path_collision_known_paths() -> None:
    """A yaw sweep through the body box and a path into the ground collide; a path in front does not."""
    cfg = EEGoalCfg()
    start = torch.tensor(
        [
            # l cos p = 0.35 cos(-0.8) = 0.244, z = 0.35 sin(-0.8) = -0.251 (inside the box's z range):
            # at yaw +-1.4 |y| = 0.244 sin 1.4 = 0.240 > 0.15 (outside), at yaw ~0 x = 0.24 < 0.3 (inside)
            [0.35, -0.8, -1.4],
            # ends at z = 0.7 sin(-1.2) = -0.652 < -0.57: underground
            [0.5, 0.0, 0.0],
            # stays in front of the body: x >= 0.5 cos 0.3 cos 0.3 = 0.456 > 0.3
            [0.5, 0.2, 0.3],
        ]
    )
    end = torch.tensor([[0.35, -0.8, 1.4], [0.7, -1.2, 0.0], [0.6, 0.1, -0.3]])
    # The endpoints of the first path are outside the box: only the middle of the path hits it
    endpoints = sphere_to_cart(torch.stack((start[0], end[0])))
    assert (endpoints[:, 1].abs() > 0.15).all()
    assert cmd.path_collides(start, end, cfg).tolist() == [True, True, False]


def test_rejection_keeps_paths_out_of_the_box() -> None:
    """With rejection every sampled path from a safe start avoids the box and the ground; without it, many hit."""
    cfg = EEGoalCfg()
    start = torch.tensor([[0.5, 0.0, 0.0]]).expand(512, 3)
    without = cmd.sample_goals_with_rejection(start, dataclasses.replace(cfg, rejection_tries=1), gen(7))
    assert cmd.path_collides(start, without, cfg).float().mean() > 0.05  # the box matters for this distribution
    goals = cmd.sample_goals_with_rejection(start, cfg, gen(7))
    assert not cmd.path_collides(start, goals, cfg).any()
    # Every checked point of every accepted path is outside the box and above the ground
    points = cmd.path_points(start, goals, cfg.rejection_points)
    lower, upper = torch.tensor(cfg.collision_lower), torch.tensor(cfg.collision_upper)
    assert not ((points > lower) & (points < upper)).all(dim=-1).any()
    assert (points[..., 2] >= cfg.underground_limit).all()


def test_rejection_keeps_last_sample_when_all_collide() -> None:
    """From a start inside the box every path collides: the result is the last of the ``tries`` candidates."""
    cfg = EEGoalCfg(rejection_tries=4)
    start = torch.tensor([[0.3, -math.pi / 2 + 0.1, 0.0]]).expand(5, 3)  # nearly straight down, 0.3 m: inside
    assert cmd.path_collides(start, start, cfg).all()
    goals = cmd.sample_goals_with_rejection(start, cfg, gen(11))
    g = gen(11)
    candidates = [cmd.sample_goal_spheres(cfg, 5, g, "cpu") for _ in range(cfg.rejection_tries)]
    torch.testing.assert_close(goals, candidates[-1])


def test_cpu_draws_no_goal_on_a_step_where_none_is_due() -> None:
    """On the CPU a step with no env due leaves the random stream where it was; with the GPU's path
    (``draw_only_when_due`` off) the same step draws for every env and keeps none of it. The goals are the same."""
    fast, full = make_goal(seed=3), make_goal(seed=3)
    full.draw_only_when_due = False
    assert fast.draw_only_when_due
    state = fast.generator.get_state()
    fast.step()
    full.step()
    assert torch.equal(fast.generator.get_state(), state)  # nothing drawn
    assert not torch.equal(full.generator.get_state(), state)
    for name in ("start_sphere", "end_sphere", "current_sphere", "timer"):
        assert torch.equal(getattr(fast, name), getattr(full, name)), name
