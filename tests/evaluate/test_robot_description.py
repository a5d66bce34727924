"""The evaluation reads the robot from a description object, never from module constants (no simulator)."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest
import torch

import legged_manip.evaluate as evaluate
from confcheck import ConfigError
from legged_manip.evaluate.interactive import finger_opening
from legged_manip.evaluate.pickup import PickupCfg, check_pickup_for_robot
from legged_manip.evaluate.trials import GripperCfg
from legged_manip.robot import arm_and_body_indices, arm_link_bodies, get_robot

ROBOT = get_robot("widow_go1")
WIDOW_ARM_LINKS = ("shoulder_link", "upper_arm_link", "upper_forearm_link", "lower_forearm_link", "wrist_link",
                   "gripper_link", "left_finger_link", "right_finger_link")
"""The simulated bodies of the WidowX arm (its base link is merged into the trunk)."""


def test_no_evaluation_module_reads_robot_constants() -> None:
    for path in sorted(Path(evaluate.__file__).parent.glob("*.py")):
        text = path.read_text()
        assert not re.search(r"from legged_manip import (\w+, )*robot\b", text), path.name
        assert not re.search(r"\brobot\.[A-Z][A-Z_]+\b", text), path.name


def test_arm_links_come_from_the_description() -> None:
    assert arm_link_bodies(ROBOT) == WIDOW_ARM_LINKS
    # Body names as the simulator lists them (fixed children merged): trunk, the legs, the arm.
    names = ["trunk"] + [f"{leg}_{part}" for leg in ROBOT.legs for part in ("hip", "thigh", "calf")]
    names += list(WIDOW_ARM_LINKS)
    arm, body = arm_and_body_indices(names, ROBOT)
    assert [names[i] for i in arm] == list(WIDOW_ARM_LINKS)
    assert [names[i] for i in body] == names[:1 + 3 * len(ROBOT.legs)]
    with pytest.raises(ValueError, match=r"no bodies \['right_finger_link'\] of robot 'widow_go1''s arm"):
        arm_and_body_indices(names[:-1], ROBOT)
    # Another description with two legs: only those count as leg bodies.
    two_legs = dataclasses.replace(ROBOT, name="two_legs", legs=ROBOT.legs[:2],
                                   nominal_feet_xy=ROBOT.nominal_feet_xy[:2], default_leg_pos=ROBOT.default_leg_pos[:6],
                                   mirror_leg_pairs=(("FR", "FL"),))
    _, body = arm_and_body_indices(names, two_legs)
    assert [names[i] for i in body] == names[:1 + 3 * 2]


def test_finger_commands_are_the_robots() -> None:
    closed = torch.tensor([True, False])
    assert finger_opening(closed, ROBOT).tolist() == pytest.approx([ROBOT.finger_closed, ROBOT.finger_open])
    other = dataclasses.replace(ROBOT, name="other_fingers", finger_open=0.05, finger_closed=0.01)
    assert finger_opening(closed, other).tolist() == pytest.approx([0.01, 0.05])


def test_the_pickup_config_is_checked_against_the_robot() -> None:
    check_pickup_for_robot(PickupCfg(), ROBOT)
    cfg = PickupCfg(gripper=GripperCfg(closed_margin=0.05))  # within the declared bound, beyond the 0.022 m stroke
    with pytest.raises(ConfigError, match=r"^pickup\.gripper\.closed_margin: 0\.05 is outside the allowed range "
                                          r"\[0\.0, 0\.022\] m of robot 'widow_go1'"):
        check_pickup_for_robot(cfg, ROBOT)
    wide = dataclasses.replace(ROBOT, name="wide_stroke", finger_open=0.08)
    check_pickup_for_robot(cfg, wide)
