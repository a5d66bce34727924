"""The robot in plain MuJoCo (C) for sim-to-sim: the model against the description, standing, the command table.

Everything here runs on MuJoCo's CPU library without the Newton simulator; the model builds in milliseconds and
a second of simulated time takes about 0.1 s.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

from legged_manip.envs.config import TerminationCfg
from legged_manip.robot import get_robot
from legged_manip.sim2sim import run as sim2sim
from legged_manip.sim2sim.mujoco_commands import commands_table, run_command, summarize_command
from legged_manip.sim2sim.mujoco_robot import EE_SITE, MujocoRobot, MujocoSimCfg

RUN_DIR = Path(__file__).resolve().parents[2] / "resources" / "policies" / "widow_go1"
NEWTON_STAND_HEIGHT = 0.2972
"""Base height [m] of the Newton model standing on flat ground with action zero, 6 s after the same start (base
0.33 m up at the default pose, at rest; ``python -m legged_manip.sim2sim.compare_mujoco``)."""


@pytest.fixture(scope="module")
def robot():
    """The MuJoCo model of the default robot with the task's settings."""
    return MujocoRobot(get_robot("widow_go1"))


def test_model_joints_bodies_and_mass_match_the_robot_description(robot) -> None:
    """Joints in policy order, one free root, the URDF's total mass, feet and EE where the description puts them."""
    m, r = robot.model, robot.robot
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    assert names == ["root", *r.all_joints]
    assert m.nq == 7 + r.num_joints and m.nv == 6 + r.num_joints and m.nu == len(r.finger_joints)
    np.testing.assert_array_equal(robot.qpos_index, 7 + np.arange(r.num_joints))
    urdf_mass = sum(float(e.get("value")) for e in ET.parse(r.urdf_path).getroot().iter("mass"))
    assert robot.total_mass == pytest.approx(urdf_mass, abs=1e-9)
    assert robot.total_mass == pytest.approx(14.148, abs=1e-3)  # Newton's model: 14.147882 kg
    # Fixed links fused into their parents, as Newton's collapse_fixed_joints: the trunk carries the arm's base link
    trunk = m.body_mass[robot.base_id]
    assert trunk == pytest.approx(5.204 + 0.001 + r.arm_base_mass, abs=1e-9)
    for leg, calf in enumerate(r.calf_bodies):
        site = robot.foot_sites[leg]
        assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.site_bodyid[site]) == calf
        np.testing.assert_allclose(m.site_pos[site], r.foot_offset_in_calf, atol=1e-12)
    ee_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, EE_SITE)
    np.testing.assert_allclose(robot.data.site_xpos[ee_site], robot.ee_pos(), atol=1e-9)
    np.testing.assert_allclose(m.dof_armature[robot.dof_index], [0.01] * r.num_actuated + [0.0, 0.0])
    effort = [m.jnt_actfrcrange[m.dof_jntid[d]][1] for d in robot.dof_index]
    assert effort == [r.effort_limits[j] for j in r.all_joints]


def test_zero_action_standing_stays_up_and_settles_at_the_newton_height(robot) -> None:
    """5 s of action zero: four feet carry the weight, the base stays level and settles within 3 mm of Newton's."""
    robot.reset()
    heights = []
    for _ in range(250):
        robot.step(np.zeros(robot.robot.num_actuated))
        heights.append(robot.base_pos[2])
    roll, pitch, _ = robot.roll_pitch_yaw()
    assert min(heights) > TerminationCfg().base_height
    assert abs(heights[-1] - NEWTON_STAND_HEIGHT) < 0.003
    assert abs(roll) < 0.01 and abs(pitch) < 0.05
    np.testing.assert_array_equal(robot.foot_contacts(), np.ones(4, np.float32))
    weight = robot.total_mass * -robot.model.opt.gravity[2]
    assert robot.foot_forces()[:, 2].sum() == pytest.approx(weight, rel=0.02)
    assert np.linalg.norm(robot.base_lin_vel_b) < 0.01
    np.testing.assert_allclose(robot.joint_pos[robot.robot.finger_slice], [0.037, -0.037], atol=1e-3)


def test_readings_and_action_delay(robot) -> None:
    """The observation has the runtime's widths; an action reaches the joint targets after ``action_delay`` steps."""
    robot.reset()
    obs = robot.read_robot(np.array([0.45, 0.0]), np.array([0.5, 0.35, 0.0]))
    assert obs.to_array().shape == (54,)
    np.testing.assert_allclose(obs.joint_pos, robot.default_joint_pos, atol=1e-6)
    action = np.full(robot.robot.num_actuated, 0.1)
    expected = robot.default_q + robot.action_scale * action
    robot.step(action)
    np.testing.assert_array_equal(robot.q_target, robot.default_q)
    robot.step(np.zeros_like(action))
    np.testing.assert_array_equal(robot.q_target, robot.default_q)
    robot.step(np.zeros_like(action))
    np.testing.assert_allclose(robot.q_target, expected)


def test_config_errors_name_the_field_and_range() -> None:
    """A bad setting is refused by name."""
    with pytest.raises(ValueError, match=r"MujocoSimCfg.physics_dt: 0.0 is outside \(0.0, 0.05\]"):
        MujocoSimCfg(physics_dt=0.0)
    with pytest.raises(ValueError, match=r"MujocoSimCfg.action_scale: 3 values; robot 'widow_go1' has 18"):
        MujocoRobot(get_robot("widow_go1"), MujocoSimCfg(action_scale=(0.1, 0.2, 0.3)))


def test_summary_arithmetic_on_a_hand_made_case() -> None:
    """Means of the measured steps, the standing robot's error, the leg-action change and a fall."""
    r = summarize_command(0.45, 0.5, v_x=[0.1, 0.3], yaw=[0.0, -0.2], leg_action_change=[0.02, 0.04],
                          ee_error=[0.1, 0.2])
    assert r.v_x == pytest.approx(0.2) and r.yaw == pytest.approx(-0.1)
    assert r.error == pytest.approx(((0.35 + 0.5) + (0.15 + 0.7)) / 2)
    assert r.standing_error == pytest.approx(0.95)
    assert r.leg_action_change == pytest.approx(0.03) and r.ee_error_cm == pytest.approx(15.0)
    assert (r.fell, r.fell_at_s, r.measured_steps) == (0, None, 2)
    fallen = summarize_command(0.0, -0.8, [], [], [], [], fell_at_s=1.2)
    assert fallen.fell == 1 and math.isnan(fallen.v_x) and fallen.standing_error == pytest.approx(0.8)
    table = commands_table([r, fallen])
    assert "| 0.45 | +0.50 | +0.200 | -0.100 | 0.850 | 0.950 | 3.00e-02 | 15.0 | 0/1 |" in table
    assert "1/1 (at 1.20 s)" in table


def test_leg_action_change_of_a_scripted_controller(robot) -> None:
    """A controller alternating +-0.01 on every leg joint changes each leg action by 0.02 per step; the arm's
    actions do not count."""
    r = robot.robot
    calls = []

    def controller(obs, episode_start):
        """Legs +-0.01 by step, the arm at a constant 0.3."""
        calls.append(episode_start)
        action = np.zeros(r.num_actuated)
        action[r.leg_slice] = 0.01 * (-1) ** len(calls)
        action[r.arm_slice] = 0.3
        return robot.default_q + robot.action_scale * action

    result = run_command(robot, controller, (0.0, 0.0), settle_steps=3, measure_steps=5,
                         home_sphere=(0.5, 0.35, 0.0), frame_height=0.53, termination=TerminationCfg())
    assert calls == [True] + [False] * 7
    assert result.measured_steps == 5 and result.fell == 0
    assert result.leg_action_change == pytest.approx(0.02, abs=1e-9)


def test_cli_refuses_a_bad_sim_and_the_other_simulators_options(capsys) -> None:
    """``--sim`` names its choices; each simulator refuses the other's options by name."""
    with pytest.raises(SystemExit) as exit_info:
        sim2sim.main([str(RUN_DIR), "--sim", "bullet"])
    assert exit_info.value.code == 2
    assert "--sim: 'bullet' is not one of ['newton', 'mujoco']" in capsys.readouterr().err
    with pytest.raises(SystemExit, match=r"error: --inject: not an option of --sim mujoco"):
        sim2sim.main([str(RUN_DIR), "--sim", "mujoco", "--inject", "3:drop"])
    with pytest.raises(SystemExit, match=r"error: --deadline-ms: not an option of --sim mujoco"):
        sim2sim.main([str(RUN_DIR), "--sim", "mujoco", "--deadline-ms", "50"])
    with pytest.raises(SystemExit, match=r"error: --command: not an option of --sim newton"):
        sim2sim.main([str(RUN_DIR), "--command", "0.45", "0"])
    with pytest.raises(SystemExit, match=r"error: --seconds"):
        sim2sim.main([str(RUN_DIR), "--sim", "mujoco", "--seconds", "-1"])


def test_cli_mujoco_run_writes_the_table_and_json(tmp_path) -> None:
    """The shipped policy for one short command: it stays up, and the JSON names ``leg_action_change``."""
    result = sim2sim.main([str(RUN_DIR), "--sim", "mujoco", "--command", "0.45", "0", "--seconds", "0.5",
                           "--quiet", "--out", str(tmp_path)])
    (r,) = result["results"]
    assert r.fell == 0 and r.measured_steps == 25 and r.standing_error == pytest.approx(0.45)
    data = json.loads((tmp_path / "commands.json").read_text())
    assert data["sim"] == "mujoco" and data["results"][0]["leg_action_change"] == pytest.approx(r.leg_action_change)
    assert "| leg-action change |" in (tmp_path / "commands.md").read_text()


def test_the_scripted_trot_walks_in_mujoco_c_as_in_newton(robot) -> None:
    """The open-loop trot of legged_manip.gaits (tests/envs/test_feasibility.py: over 0.3 m/s in Newton) walks
    forward here too without falling: the two simulators agree that this robot can walk with these gains."""
    from legged_manip.gaits import mujoco_rows

    (row,) = mujoco_rows(((2.0, 0.3, 0.6),), arm_kp=robot.cfg.arm_kp, arm_kd=robot.cfg.arm_kd)
    assert not row["fell"] and row["v_x"] > 0.3, row
