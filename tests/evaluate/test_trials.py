"""The scripted gripper, success, TTC and self-collision bookkeeping on scripted trajectories (no simulator)."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch

from confcheck import ConfigError
from legged_manip.evaluate.trials import (
    END_FELL,
    END_RUNNING,
    END_SUCCESS,
    END_TIME_LIMIT,
    GripperCfg,
    TrialTracker,
    check_gripper_for_robot,
)
from legged_manip.robot import get_robot

DT = 0.02  # 50 Hz
ROBOT = get_robot("widow_go1")
OPEN, CLOSED = ROBOT.finger_open, ROBOT.finger_closed


def _fingers(command: torch.Tensor, finger: torch.Tensor, close_steps: int) -> torch.Tensor:
    """A scripted finger: moves a fixed fraction of the stroke per step towards the command."""
    stroke = (OPEN - CLOSED) / close_steps
    target = torch.where(command, torch.full_like(finger, CLOSED), torch.full_like(finger, OPEN))
    return finger + (target - finger).clamp(-stroke, stroke)


def _run(errors: list[list[float]], cfg: GripperCfg, close_steps: int = 5,
         collided: list[list[bool]] | None = None, fell: list[list[bool]] | None = None) -> TrialTracker:
    """Feed per-step EE errors (steps x trials) through the tracker with scripted fingers."""
    n = len(errors[0])
    tracker = TrialTracker(cfg, ROBOT, n, DT)
    finger = torch.full((n,), OPEN)
    command = torch.zeros(n, dtype=torch.bool)
    for k, row in enumerate(errors):
        finger = _fingers(command, finger, close_steps)
        hit = torch.tensor(collided[k]) if collided else torch.zeros(n, dtype=torch.bool)
        down = torch.tensor(fell[k]) if fell else torch.zeros(n, dtype=torch.bool)
        command = tracker.update(torch.tensor(row), finger, hit, down)
    return tracker


def test_dwell_then_close_gives_success_and_ttc() -> None:
    # Trial 0 is 10 cm off for 20 steps, then 1 cm off. Dwell 0.1 s = 5 steps on the goal: steps 21-25, the close
    # command follows update 25; the scripted fingers need 5 steps (steps 26-30) and are measured closed after
    # step 30, so TTC = 30 x 0.02 = 0.60 s. Trial 1 stays 10 cm off: never closes, runs into the 1 s limit (50 steps).
    cfg = GripperCfg(tolerance=0.05, dwell_s=0.1, time_limit_s=1.0, closed_margin=0.0005)
    errors = [[0.10, 0.10]] * 20 + [[0.01, 0.10]] * 40
    tracker = _run(errors, cfg)
    assert tracker.end.tolist() == [END_SUCCESS, END_TIME_LIMIT]
    assert tracker.ttc_s[0].item() == pytest.approx(0.60)
    assert math.isnan(tracker.ttc_s[1].item())
    assert tracker.close_commands.tolist() == [1, 0]
    assert tracker.min_error.tolist() == pytest.approx([0.01, 0.10])


def test_leaving_the_goal_reopens_and_restarts_the_dwell() -> None:
    # On the goal for 4 steps (dwell 5), off for 1, then on again: the count restarts, so the close command comes
    # after step 4 + 1 + 5 = 10 and the fingers close after step 15: TTC 0.30 s.
    cfg = GripperCfg(tolerance=0.05, dwell_s=0.1, time_limit_s=1.0, closed_margin=0.0005)
    errors = [[0.01]] * 4 + [[0.2]] + [[0.01]] * 20
    tracker = _run(errors, cfg)
    assert tracker.end.tolist() == [END_SUCCESS]
    assert tracker.ttc_s[0].item() == pytest.approx(0.30)


def test_longest_hold_on_the_goal() -> None:
    # Trial 0: on the goal 3 steps, off 1, on 2, off to the 1 s limit (dwell 5 never reached): longest hold 3 x 0.02 =
    # 0.06 s. Trial 1 never within 5 cm: 0. Trial 2 holds through the dwell and succeeds: the hold counts the 5 steps
    # of the dwell and the steps on the goal until the fingers close (5 + 4, the fingers closed after step 10).
    cfg = GripperCfg(tolerance=0.05, dwell_s=0.1, time_limit_s=1.0, closed_margin=0.0005)
    on, off = 0.01, 0.08
    errors = [[on, off, on]] * 3 + [[off, off, on]] + [[on, off, on]] * 2 + [[off, off, on]] * 50
    tracker = _run(errors, cfg)
    assert tracker.end.tolist() == [END_TIME_LIMIT, END_TIME_LIMIT, END_SUCCESS]
    assert [r["longest_on_goal_s"] for r in tracker.records()] == pytest.approx([0.06, 0.0, 0.18])


def test_fingers_closing_off_the_goal_do_not_count() -> None:
    # The close command comes after step 5; the EE drifts off at step 7, which opens the gripper again before the
    # fingers are closed (they need 5 steps): no success within the 0.5 s limit.
    cfg = GripperCfg(tolerance=0.05, dwell_s=0.1, time_limit_s=0.5, closed_margin=0.0005)
    errors = [[0.01]] * 6 + [[0.2]] * 30
    tracker = _run(errors, cfg)
    assert tracker.end.tolist() == [END_TIME_LIMIT]
    assert tracker.close_commands.tolist() == [1]


def test_time_limit_cuts_a_late_success() -> None:
    # The same trajectory as the first test succeeds at 0.60 s; with a 0.5 s limit it is a failure at step 25.
    cfg = GripperCfg(tolerance=0.05, dwell_s=0.1, time_limit_s=0.5, closed_margin=0.0005)
    tracker = _run([[0.10]] * 20 + [[0.01]] * 40, cfg)
    assert tracker.end.tolist() == [END_TIME_LIMIT]
    assert tracker.steps == 60 and tracker.done


def test_self_collision_is_sticky_and_timed() -> None:
    # Trial 0 touches at steps 3 and 4 only; trial 1 never. First contact at 3 x 0.02 = 0.06 s.
    cfg = GripperCfg(time_limit_s=0.2)
    hits = [[k in (3, 4), False] for k in range(1, 11)]
    tracker = _run([[0.3, 0.3]] * 10, cfg, collided=hits)
    assert tracker.self_collision.tolist() == [True, False]
    assert tracker.first_collision_s[0].item() == pytest.approx(0.06)


def test_a_fall_ends_the_trial_and_later_contacts_are_ignored() -> None:
    # Trial 0 falls at step 2; its contacts at step 3 (the world was reset) do not count. Trial 1 keeps running.
    cfg = GripperCfg(time_limit_s=1.0)
    fell = [[k == 2, False] for k in range(1, 6)]
    hits = [[k == 3, False] for k in range(1, 6)]
    tracker = _run([[0.3, 0.3]] * 5, cfg, collided=hits, fell=fell)
    assert tracker.end.tolist() == [END_FELL, END_RUNNING]
    assert tracker.self_collision.tolist() == [False, False]
    records = tracker.records()
    assert records[0]["end"] == "fell" and records[0]["success"] is False and records[0]["ttc_s"] is None


def test_base_travel_and_turn_since_the_trial_began() -> None:
    """Trial 0 steps (0.3, 0.4) away and turns from yaw 3.0 to -3.0 (+0.283 rad across pi), then falls: its reset
    pose does not count. Trial 1 never moves. Without update_base the record holds None."""
    tracker = TrialTracker(GripperCfg(), ROBOT, 2, DT)
    assert tracker.records()[0]["base_travel_m"] is None
    yaw0 = torch.tensor([3.0, 0.5])
    tracker.update_base(torch.zeros(2, 2), yaw0, tracker.running)
    tracker.update_base(torch.tensor([[0.3, 0.4], [0.0, 0.0]]), torch.tensor([-3.0, 0.5]), torch.tensor([True, True]))
    tracker.update_base(torch.tensor([[5.0, 5.0], [0.0, 0.0]]), yaw0, torch.tensor([False, True]))  # 0 fell
    records = tracker.records()
    assert records[0]["base_travel_m"] == pytest.approx(0.5)
    assert records[0]["base_yaw_change_rad"] == pytest.approx(2.0 * math.pi - 6.0, abs=1e-4)
    assert records[1]["base_travel_m"] == 0.0 and records[1]["base_yaw_change_rad"] == 0.0


def test_contact_pairs_are_named_per_trial_while_it_runs() -> None:
    """Pairs are noted only for the trials running through the step: trial 0 strikes pair b, then a after its end
    (ignored); trial 1 strikes a. Without pair names the records hold None."""
    assert TrialTracker(GripperCfg(), ROBOT, 1, DT).records()[0]["collision_pairs"] is None
    tracker = TrialTracker(GripperCfg(), ROBOT, 2, DT, contact_pair_names=("a", "b"))
    tracker.update_contact_pairs(torch.tensor([[False, True], [True, False]]), torch.tensor([True, True]))
    tracker.update_contact_pairs(torch.tensor([[True, False], [False, False]]), torch.tensor([False, True]))
    assert [r["collision_pairs"] for r in tracker.records()] == [["b"], ["a"]]


def test_the_arm_and_the_pitch_at_the_closest_approach() -> None:
    """Errors 0.3, 0.1, 0.2 for trial 0: the second step's arm actions and pitch are kept; trial 1 stops running after
    the first step, so its later, closer step does not count; a tracker never told stores None."""
    tracker = TrialTracker(GripperCfg(), ROBOT, 2, DT)
    assert tracker.records()[0]["closest_arm_action"] is None and tracker.records()[0]["closest_base_pitch_rad"] is None
    arms = ROBOT.num_arm_joints
    for k, (errors, running) in enumerate((([0.3, 0.4], [True, True]), ([0.1, 0.2], [True, False]),
                                           ([0.2, 0.1], [True, False]))):
        tracker.update_closest(torch.tensor(errors), torch.full((2, arms), float(k)), torch.full((2,), 0.1 * k),
                               torch.tensor(running))
    first, second = tracker.records()
    assert first["closest_arm_action"] == {name: 1.0 for name in ROBOT.arm_joints}
    assert first["closest_base_pitch_rad"] == pytest.approx(0.1)
    assert second["closest_arm_action"] == {name: 0.0 for name in ROBOT.arm_joints}
    assert second["closest_base_pitch_rad"] == 0.0


def test_bad_gripper_config_names_the_field() -> None:
    with pytest.raises(ConfigError, match=r"gripper\.tolerance"):
        GripperCfg(tolerance=-0.01)


def test_closed_margin_is_bounded_by_the_robots_finger_stroke() -> None:
    # The stroke of the WidowX fingers is 0.037 - 0.015 = 0.022 m: a margin up to it passes, one beyond it is refused
    # by the tracker (where the robot is known), naming the field, the range and the robot.
    stroke = ROBOT.finger_open - ROBOT.finger_closed
    TrialTracker(GripperCfg(closed_margin=stroke), ROBOT, 1, DT)
    TrialTracker(GripperCfg(closed_margin=0.0), ROBOT, 1, DT)
    with pytest.raises(ConfigError, match=r"^gripper\.closed_margin: 0\.03 is outside the allowed range "
                                          r"\[0\.0, 0\.022\] m of robot 'widow_go1'"):
        TrialTracker(GripperCfg(closed_margin=0.03), ROBOT, 1, DT)
    with pytest.raises(ConfigError, match=r"^pickup\.gripper\.closed_margin: 0\.03 is outside"):
        check_gripper_for_robot(GripperCfg(closed_margin=0.03), ROBOT, "pickup.gripper")


def test_the_closed_position_is_the_robots() -> None:
    # A fictitious robot whose fingers close at 25 mm: a finger measured at 26 mm counts as closed for it with a 2 mm
    # margin, but not for the WidowX (closed at 15 mm).
    wide = dataclasses.replace(ROBOT, name="wide_fingers", finger_closed=0.025)
    cfg = GripperCfg(tolerance=0.05, dwell_s=0.0, time_limit_s=1.0, closed_margin=0.002)
    results = []
    for robot in (ROBOT, wide):
        tracker = TrialTracker(cfg, robot, 1, DT)
        command = tracker.update(torch.tensor([0.01]), torch.tensor([OPEN]), torch.tensor([False]),
                                 torch.tensor([False]))
        assert command.tolist() == [True]  # no dwell: the close command follows the first step on the goal
        tracker.update(torch.tensor([0.01]), torch.tensor([0.026]), torch.tensor([False]), torch.tensor([False]))
        results.append(tracker.end.tolist())
    assert results == [[END_RUNNING], [END_SUCCESS]]
