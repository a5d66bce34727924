"""Feasibility of the task before any learning: a standing robot survives, and standing is worth more than dying.

If a robot holding its default pose is terminated, or if the per-step loco reward of standing is negative, a
policy learns to end its episodes (what an early version of this project measured). These tests guard both.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch

from legged_manip.diagnose import rollout
from legged_manip.envs import rewards as rw
from legged_manip.envs.config import RewardsCfg
from legged_manip.robot import widow_go1
from legged_manip.tasks.registry import get_task
from legged_manip.tasks.widow_go1 import reward_terms

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

ROBOT = widow_go1()
"""The robot of the default task."""

STAND_STEPS = 250
"""5 s at 50 Hz."""
GRAVITY = 9.81
TOTAL_MASS = 12.013 + 2.134879
"""The robot file's mass [kg] (tests/test_urdf.py)."""
CALF_PITCH = 0.8 - 1.5
"""Pitch of the calf (and of the foot frame) at the default pose [rad]: thigh + calf angle."""


def _standing_cfg(task: str, kind: str | None = None, randomize_base: bool = False):
    """The task's env config, 16 envs on the CPU. The base mass and COM randomization are off unless asked: with
    up to 2.5 kg added 0.15 m off-centre, a robot that holds its default targets leans and sags (measured with them
    on: 1 of 16 envs under the height limit within 5 s); a policy compensates, zero actions cannot."""
    cfg = get_task(task).env_cfg_factory(num_envs=16, device="cpu")
    rnd = dataclasses.replace(cfg.randomization, randomize_added_mass=randomize_base,
                              randomize_com_offset=randomize_base)
    sim = cfg.sim if kind is None else dataclasses.replace(cfg.sim, terrain=dataclasses.replace(cfg.sim.terrain,
                                                                                                kind=kind))
    return dataclasses.replace(cfg, randomization=rnd, sim=sim)


SURVIVAL_ENVS = 64
"""Envs of the zero-action survival test: enough that its early-termination share is a rate, not a draw."""


def test_zero_actions_survive_on_the_default_terrain() -> None:
    """64 envs, 5 s of zero actions on the task's own terrain, with pushes, friction and motor randomization: most
    stand through it. The task ``widow_go1_release`` is the same rollout (zero actions make the action scales moot, and
    its 10 s episodes outlast the 5 s), so one task is run.

    Zero actions cannot answer a push (up to 1.25 m/s on a standing command) or a weak leg (motor strength 0.7) on a
    slope, so a few end early. Measured (2026-12-17, CPU): 8-10 of 64 (height 2, tilt 6-8) at sim seeds 0 and 1 in
    both tasks; at 16 envs and seeds 0-4, 1-5 of 16 (an earlier version of this test asserted none at one seed, 16
    envs, which held for that seed's draws only). The bound, a quarter, still fails a termination rule that ends
    standing robots (a height limit above the stand ended 529 of 1024 within 25 steps).
    """
    cfg = _standing_cfg("widow_go1")
    cfg = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, num_envs=SURVIVAL_ENVS))
    report = rollout(cfg, "zero", STAND_STEPS, std=(1.0,) * ROBOT.num_actuated)
    assert report.finished["height"] + report.finished["tilt"] <= SURVIVAL_ENVS // 4, report.format()
    assert report.finished["nonfinite"] == 0
    # The stand stays clear of the height rule by about the authors' margin
    assert report.base_height_mean - cfg.termination.base_height > 0.05


def test_standing_loco_reward_is_positive_by_hand() -> None:
    """The loco stream of a robot standing still on a zero command, from the terms, by hand, reference weights.

    At rest the feet do not accelerate, so their force sensors (the net force on each foot) read 0 and
    foot_contacts_z = 0: loco = (0.5 x 0 + 0.15 x exp(0) + 0.2 x 1 - 6e-5 x 0 - 0.01 x 0 - 1e-4 x 0) / 100
    = +0.0035 per step.

    Had the term squared the support force instead (``foot_support_z`` at the same weight): the weight m g = 14.148 x
    9.81 = 138.79 N, 34.70 N per foot, in the foot frame (pitched with the calf by -0.7 rad) 34.70 cos 0.7 = 26.54 N
    in z, 4 x 26.54^2 = 2817.2 N^2, and loco = (0.35 - 0.28172) / 100 = +0.000683: 5x less, and negative as soon as
    two feet carry the weight (a trot).
    """
    fz = TOTAL_MASS * GRAVITY / 4.0 * math.cos(CALF_PITCH)
    assert fz == pytest.approx(26.54, abs=0.01)
    state = rw.RewardState(
        base_lin_vel_b=torch.zeros(1, 3), base_ang_vel_b=torch.zeros(1, 3), vel_commands=torch.zeros(1, 2),
        torques=torch.full((1, 18), 3.0), joint_vel=torch.zeros(1, 18), actions=torch.zeros(1, 18),
        policy_actions=torch.zeros(1, 18), previous_policy_actions=torch.zeros(1, 18),
        foot_force_z=torch.full((1, 4), fz), foot_sensor_z=torch.zeros(1, 4), foot_air_time_landed=torch.zeros(1, 4),
        foot_contact=torch.ones(1, 4, dtype=torch.bool),
        ee_sphere=torch.tensor([[0.5, 0.0, 0.0]]), ee_goal_sphere=torch.tensor([[0.5, 0.0, 0.0]]),
        joints=rw.joint_slices(ROBOT),
    )
    cfg = RewardsCfg(terms=reward_terms(), positive_streams=())  # the sum of the terms, unclipped
    streams, _ = rw.compute_rewards(state, rw.build_reward_terms(cfg), cfg.divisor, cfg.positive_streams)
    assert float(streams[0, rw.LOCO]) == pytest.approx(0.0035, abs=1e-7)
    support = cfg.replace_term("foot_contacts_z", weight=0.0).replace_term("foot_support_z", weight=-1e-4)
    streams, _ = rw.compute_rewards(state, rw.build_reward_terms(support), cfg.divisor, cfg.positive_streams)
    assert float(streams[0, rw.LOCO]) == pytest.approx(0.000683, abs=2e-6)


def test_standing_foot_forces_match_the_hand_computation() -> None:
    """The simulator's standing robot (flat, zero command, no randomization) carries the load of the hand computation
    on its feet while its foot sensors read about zero, so its loco stream is positive as computed above.

    The mean per-step support-force sum of squares stays within 25 % of 2817 N^2 (unequal loads raise it); the sensor
    term costs less than 1 % of that.
    """
    cfg = _standing_cfg("widow_go1", kind="flat")
    cfg = dataclasses.replace(
        cfg,
        rewards=dataclasses.replace(cfg.rewards, penalty_ramp_steps=0).replace_term("foot_support_z", weight=-1e-4),
        randomization=dataclasses.replace(cfg.randomization, randomize_friction=False, randomize_motor_strength=False,
                                          randomize_payload=False, push_robots=False),
        commands=dataclasses.replace(cfg.commands, velocity=dataclasses.replace(
            cfg.commands.velocity, lin_vel_x_range=(0.0, 0.0), ang_vel_yaw_range=(0.0, 0.0))),
    )
    report = rollout(cfg, "zero", 100, std=(1.0,) * ROBOT.num_actuated)
    assert sum(report.finished.values()) == 0, report.format()
    weight = abs(cfg.rewards.terms["foot_support_z"].weight)
    support = -report.term_means["foot_support_z"] * cfg.rewards.divisor / weight
    sensor = -report.term_means["foot_contacts_z"] * cfg.rewards.divisor / weight
    assert 2817.2 * 0.9 < support < 2817.2 * 1.25, report.format()
    assert sensor < 0.01 * 2817.2, report.format()
    # Without the support-force term (the task's default), standing pays
    loco = report.raw_stream_means["loco"] - report.term_means["foot_support_z"]
    assert loco > 0.003, report.format()


def test_an_open_loop_trot_walks_and_pays_more_than_standing_at_a_fast_command() -> None:
    """The simulated robot can walk without a policy: the scripted trot (legged_manip.gaits, 2 Hz) moves the base
    forward at 0.3 m/s or more on flat ground with the task's gains and action scales, and nobody falls; at a
    0.9 m/s command it earns more loco reward per step than standing still (at 0.5 m/s the two were within 10 %,
    measured 2026-12-17: the yaw term and the energy penalty eat the tracking gain of a crude gait). The same holds
    on the MuJoCo C backend, whose trot is within 0.1 m/s of Newton's."""
    from legged_manip.gaits import newton_rows

    rows = {backend: newton_rows(((2.0, 0.3, 0.6),), "flat", 0.9, backend) for backend in ("newton", "mujoco")}
    for stand, trot in rows.values():
        assert not stand["fell"] and not trot["fell"]
        assert abs(stand["v_x"]) < 0.05 and trot["v_x"] > 0.3, (stand["v_x"], trot["v_x"])
        assert trot["loco"] > stand["loco"] > 0.0, (stand["loco"], trot["loco"])
    assert abs(rows["mujoco"][1]["v_x"] - rows["newton"][1]["v_x"]) < 0.1, rows


def test_a_trot_lands_its_feet_after_flights_and_standing_never_does() -> None:
    """The env's foot flight clocks (the ``feet_air_time`` term's input) on the MuJoCo C backend: the scripted 2 Hz
    trot lifts each diagonal pair for part of its 0.5 s cycle, so feet touch down after flights of 0.05-0.5 s and the
    term pays under a command; a robot standing with zero actions never lands a foot."""
    from legged_manip.evaluate.drive import CommandDriver, evaluation_env_cfg
    from legged_manip.gaits import TrotCfg, trot_offsets
    from legged_manip.tasks.registry import make_env

    base = get_task("widow_go1").env_cfg_factory(num_envs=2, device="cpu")
    base = dataclasses.replace(base, rewards=base.rewards.replace_term("feet_air_time", weight=1.0))
    cfg = evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, terrain="flat", randomize_dynamics=False,
                             episode_length_s=30.0, fall_tilt=1.0, backend="mujoco")
    cfg = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, num_workers=1))
    env = make_env(cfg)
    driver, scale = CommandDriver(env), torch.tensor(cfg.control.leg_delta_range)
    flights, paid = [], torch.zeros(2)
    with torch.inference_mode():
        for k in range(150):  # 3 s
            driver.set_velocity(torch.tensor([0.6, 0.0]))
            a = torch.zeros(2, env.num_actions)
            a[1, env.robot.leg_slice] = trot_offsets(k * env.dt, env.robot, TrotCfg(frequency_hz=2.0)) / scale
            env.step(a)
            if k >= 50:  # after a second of settling
                flights.append(env._air_time_landed.clone())
                paid += env.step_info["contributions"]["feet_air_time"]
    landed = torch.stack(flights)  # (T, 2, 4)
    assert (landed[:, 0] == 0.0).all()  # standing: no foot ever takes off
    trot = landed[:, 1][landed[:, 1] > 0.0]
    assert trot.numel() >= 8  # every foot lands at least twice in 2 s of a 2 Hz trot
    assert float(trot.min()) >= 0.02 - 1e-6 and float(trot.max()) <= 0.5 + 1e-6
    assert paid[0] == 0.0 and paid[1] != 0.0
