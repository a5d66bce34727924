"""The whole-body task on the simulation core (CPU, a few envs): smoke, layout, history, zero-action standing."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from legged_manip.envs.observations import obs_layouts
from legged_manip.envs.rewards import STREAMS
from legged_manip.envs.widow_go1_env import WidowGo1Env
from legged_manip.robot import widow_go1
from legged_manip.sim.config import TerrainCfg
from legged_manip.tasks.widow_go1 import widow_go1_env_cfg, widow_go1_release_env_cfg

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

ROBOT = widow_go1()
"""The robot of the default task."""
LAYOUTS = obs_layouts(ROBOT)
POLICY_LAYOUT, PRIVILEGED_LAYOUT = LAYOUTS.policy, LAYOUTS.privileged



def _flat(cfg):
    return dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, terrain=TerrainCfg(kind="flat")))


@pytest.mark.parametrize("factory", [widow_go1_env_cfg, widow_go1_release_env_cfg], ids=["paper", "release"])
def test_smoke_random_actions(factory) -> None:
    env = WidowGo1Env(factory(num_envs=4))
    env.episode_log_interval = 10
    g = torch.Generator().manual_seed(0)
    obs = env.get_observations()
    assert set(env.observation_space.spaces) == set(obs.keys())
    for name, space in env.observation_space.spaces.items():
        assert obs[name].shape[1:] == space.shape
    assert env.action_space.shape == (ROBOT.num_actuated,)
    previous_history = obs["history"]
    logged = []
    for _ in range(50):
        obs, reward, dones, extras = env.step(torch.randn(4, ROBOT.num_actuated, generator=g))
        assert obs["policy"].shape == (4, POLICY_LAYOUT.dim) == (4, 75)
        assert obs["privileged"].shape == (4, PRIVILEGED_LAYOUT.dim) == (4, 24)
        assert obs["history"].shape == (4, 10, 75)
        assert obs["critic"].shape == (4, 99)
        assert reward.shape == (4,) and dones.shape == (4,)
        assert extras["reward_streams"].shape == (4, len(STREAMS))
        assert torch.allclose(reward, extras["reward_streams"].sum(-1))
        assert extras["time_outs"].dtype == torch.bool
        for value in obs.values():
            assert torch.isfinite(value).all()
        # The history is a new tensor each step; envs that kept running shift it by one frame.
        assert obs["history"].data_ptr() != previous_history.data_ptr()
        running = (env.episode_length_buf > 2) & ~dones
        assert torch.equal(obs["history"][running, :-1], previous_history[running, 1:])
        previous_history = obs["history"]
        if extras["log"]:
            logged.append(extras["log"])
            assert extras["log"]["Metrics/num_episodes"] >= 0
    assert logged, "no episode finished in 50 steps of random actions"
    assert all(torch.isfinite(v).all() for log in logged for v in log.values())


def test_zero_actions_at_default_pose_do_not_terminate_within_two_seconds() -> None:
    cfg = _flat(widow_go1_env_cfg(num_envs=4))
    cfg = dataclasses.replace(cfg, reset=dataclasses.replace(cfg.reset, joint_pos_scale_range=(1.0, 1.0)))
    env = WidowGo1Env(cfg)
    for _ in range(100):  # 2 s
        _, _, dones, _ = env.step(torch.zeros(4, ROBOT.num_actuated))
        assert not dones.any()
    assert torch.all(env.episode_length_buf == 100)


def test_observation_slots_hold_what_they_claim() -> None:
    env = WidowGo1Env(_flat(widow_go1_env_cfg(num_envs=2)))
    obs = env.get_observations()["policy"]
    # Joint positions: q - q_default in policy order, so a fresh reset at the default pose reads ~0 offsets.
    q_block = obs[:, POLICY_LAYOUT.slice("joint_pos")]
    expected = env.sim.joint_pos - env.default_joint_pos
    assert torch.allclose(q_block, expected, atol=1e-6)
    # Set one joint in the simulator; the next observation shows it in its own slot only.
    elbow = ROBOT.all_joints.index("widow_elbow")
    env.sim.joint_pos[0, elbow] += 0.3
    fresh = env._observations()["policy"]
    delta = fresh[:, POLICY_LAYOUT.slice("joint_pos")] - q_block
    assert delta[0, elbow] == pytest.approx(0.3, abs=1e-5)
    delta[0, elbow] = 0.0
    assert torch.allclose(delta, torch.zeros_like(delta), atol=1e-6)
    # Commands and goals sit in their blocks.
    assert torch.equal(fresh[:, POLICY_LAYOUT.slice("vel_commands")], env.vel_commands)
    assert torch.equal(fresh[:, POLICY_LAYOUT.slice("ee_goal_sphere")], env.ee_goal.current_sphere)
    assert torch.equal(fresh[:, POLICY_LAYOUT.slice("ee_goal_orn_delta")], torch.zeros(2, 3))
    # The privileged block reports the sampled randomization.
    priv = env.get_observations()["privileged"]
    assert torch.allclose(priv[:, PRIVILEGED_LAYOUT.slice("friction")].squeeze(-1), env.randomization.friction)
    assert torch.allclose(priv[:, PRIVILEGED_LAYOUT.slice("motor_strength")], env.randomization.motor_strength - 1)


def test_motor_strength_per_reset_redraws_only_the_reset_envs() -> None:
    cfg = _flat(widow_go1_env_cfg(num_envs=3))
    cfg = dataclasses.replace(cfg, randomization=dataclasses.replace(cfg.randomization, motor_strength_per_reset=True,
                                                                     motor_strength_range=(0.8, 0.9)))
    env = WidowGo1Env(cfg)
    before = env.randomization.motor_strength.clone()
    assert ((before >= 0.8) & (before <= 0.9)).all()
    env._reset(torch.tensor([False, True, False]), resample_commands=torch.zeros(3, dtype=torch.bool))
    after = env.randomization.motor_strength
    assert torch.equal(after[[0, 2]], before[[0, 2]])
    assert not torch.equal(after[1], before[1]) and ((after[1] >= 0.8) & (after[1] <= 0.9)).all()
    priv = env._observations()["privileged"]
    assert torch.allclose(priv[:, PRIVILEGED_LAYOUT.slice("motor_strength")], after - 1)
    # Off (the default, the reference's once-per-env draw): a reset keeps every env's strengths.
    fixed = WidowGo1Env(_flat(widow_go1_env_cfg(num_envs=3)))
    kept = fixed.randomization.motor_strength.clone()
    fixed._reset(torch.ones(3, dtype=torch.bool), resample_commands=torch.zeros(3, dtype=torch.bool))
    assert torch.equal(fixed.randomization.motor_strength, kept)


def _blow_up(env: WidowGo1Env, world: int) -> None:
    """Make one world's physics non-finite: a NaN joint velocity on Newton (its state is the sim's own buffers); on
    MuJoCo C, velocities no integrator takes, so that MuJoCo resets the world and the backend reports it."""
    if env.cfg.sim.backend == "newton":
        env.sim.joint_vel[world, 3] = float("nan")
        return
    n = env.num_envs
    mask = torch.arange(n) == world
    pose = torch.cat((env.sim.root_pos, env.sim.root_quat), dim=-1).clone()
    env.sim.reset_worlds(mask, pose, torch.zeros(n, 6), env.sim.joint_pos.clone(),
                         torch.full((n, ROBOT.num_joints), 1e12))


@pytest.mark.parametrize("backend", ["newton", "mujoco"])
def test_nonfinite_state_is_reset_counted_and_never_returned(backend: str, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo's default warning handler would write a log file here
    cfg = _flat(widow_go1_env_cfg(num_envs=3))
    env = WidowGo1Env(dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, backend=backend)))
    env.episode_log_interval = 1
    env.step(torch.zeros(3, ROBOT.num_actuated))
    _blow_up(env, 1)
    obs, reward, dones, extras = env.step(torch.zeros(3, ROBOT.num_actuated))
    assert bool(dones[1]) and not bool(extras["time_outs"][1])
    assert int(env.nonfinite_resets) == 1
    assert torch.isfinite(reward).all() and all(torch.isfinite(v).all() for v in obs.values())
    assert torch.isfinite(env.sim.joint_vel).all()
    assert float(extras["log"]["Metrics/nonfinite_resets"]) == 1.0
    assert float(extras["log"]["Metrics/num_episodes"]) == 1.0


def test_episode_length_buffer_setter_is_the_env_counter() -> None:
    env = WidowGo1Env(_flat(widow_go1_env_cfg(num_envs=2)))
    env.episode_length_buf = torch.tensor([5, env.max_episode_length - 1])
    _, _, dones, extras = env.step(torch.zeros(2, ROBOT.num_actuated))
    assert bool(extras["time_outs"][1]) and bool(dones[1])
    assert int(env.episode_length_buf[0]) == 6 and int(env.episode_length_buf[1]) == 0


def test_env_leaves_its_config_untouched() -> None:
    cfg = _flat(widow_go1_env_cfg(num_envs=2))
    snapshot = dataclasses.asdict(cfg)
    env = WidowGo1Env(cfg)
    for _ in range(3):
        env.step(torch.zeros(2, ROBOT.num_actuated))
    assert env.cfg is cfg
    assert dataclasses.asdict(cfg) == snapshot
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.sim.num_envs = 3  # type: ignore[misc]


def test_critic_base_velocity_appends_the_base_velocity_to_the_critic_only() -> None:
    """``critic_base_velocity``: the critic's input is s_t, e_t, then the base velocity in the base frame; the
    policy's input and the space of every other group stay as they are (MuJoCo C worlds, 3 envs)."""
    from legged_manip import math_utils as mu

    base = _flat(widow_go1_env_cfg(num_envs=3))
    base = dataclasses.replace(base, sim=dataclasses.replace(base.sim, backend="mujoco", num_workers=1))
    plain = WidowGo1Env(base)
    env = WidowGo1Env(dataclasses.replace(base, critic_base_velocity=True))
    for name in ("policy", "privileged", "history"):
        assert env.observation_space[name].shape == plain.observation_space[name].shape
    assert env.observation_space["critic"].shape[0] == plain.observation_space["critic"].shape[0] + 3
    env.sim.set_root_velocity_xy(torch.tensor([[0.4, -0.2]]).expand(3, 2))
    obs, *_ = env.step(torch.zeros(3, env.num_actions))
    velocity = mu.quat_rotate_inverse(env.sim.root_quat, env.sim.root_lin_vel_w)
    torch.testing.assert_close(obs["critic"][:, -3:], velocity)
    assert float(velocity[:, 0].abs().min()) > 0.1  # the push shows, not a zero vector
    torch.testing.assert_close(obs["critic"][:, :-3], torch.cat((obs["policy"], obs["privileged"]), dim=-1))


def test_policy_ee_error_is_the_goal_less_the_ee_in_the_goal_frame() -> None:
    """``policy_ee_error``: a fourth group, the current goal less the EE in the goal frame, whose length is the
    Cartesian EE error the rewards use times the group's scale; s_t, the history and the critic are those of the
    env without it (MuJoCo C worlds, 2 envs, the same seed)."""
    from legged_manip import math_utils as mu
    from legged_manip.envs.rewards import ee_position_error

    base = _flat(widow_go1_env_cfg(num_envs=2))
    base = dataclasses.replace(base, sim=dataclasses.replace(base.sim, backend="mujoco", num_workers=1))
    plain = WidowGo1Env(base)
    env = WidowGo1Env(dataclasses.replace(base, policy_ee_error=True))
    assert "ee_error" not in plain.observation_space.spaces
    assert env.observation_space["ee_error"].shape == (3,)
    for _ in range(3):
        obs, *_ = env.step(torch.zeros(2, env.num_actions))
        plain_obs, *_ = plain.step(torch.zeros(2, plain.num_actions))
    for group in ("policy", "history", "critic", "privileged"):
        torch.testing.assert_close(obs[group], plain_obs[group])
    yaw = env._state()["yaw"]
    state = env._reward_state(env._state())
    distance = ee_position_error(state)
    scale = env.cfg.policy_ee_error_scale  # 10: one unit per 10 cm
    torch.testing.assert_close(torch.linalg.vector_norm(obs["ee_error"], dim=-1), scale * distance)
    assert float(distance.min()) > 0.01  # a real offset, not a zero vector
    goal_world = env.ee_goal_world()
    torch.testing.assert_close(goal_world - env.sim.ee_pos(),
                               mu.rotate_z(obs["ee_error"] / scale, yaw))  # the goal frame turns with the yaw only
    plain.close()
    env.close()


def test_critic_height_scan_reads_the_rough_ground_under_the_base() -> None:
    """``critic_height_scan`` with the base velocity: the critic's input is s_t, e_t, the velocity, then 35 heights;
    on rough ground they are the base's height above the ground under each scan point less 0.33 m, and they differ
    from point to point; the policy's input is unchanged (MuJoCo C worlds, 2 envs)."""
    from legged_manip.envs.observations import height_scan, height_scan_points

    base = widow_go1_env_cfg(num_envs=2)
    base = dataclasses.replace(base, sim=dataclasses.replace(base.sim, backend="mujoco", num_workers=1,
                                                             terrain=TerrainCfg(kind="rough")),
                               critic_base_velocity=True)
    plain = WidowGo1Env(base)
    env = WidowGo1Env(dataclasses.replace(base, critic_height_scan=True))
    assert env.observation_space["policy"].shape == plain.observation_space["policy"].shape
    assert env.observation_space["critic"].shape[0] == plain.observation_space["critic"].shape[0] + 35
    assert env.critic_blocks[-2:] == (("base_lin_vel", 3), ("height_scan", 35))
    obs, *_ = env.step(torch.zeros(2, env.num_actions))
    yaw = env._state()["yaw"]
    expected = height_scan(env.sim.root_pos, yaw, env.sim.terrain_height, height_scan_points(), offset=0.33)
    torch.testing.assert_close(obs["critic"][:, -35:], expected)
    assert float((expected.amax(-1) - expected.amin(-1)).min()) > 0.005  # rough ground: not one flat value
    torch.testing.assert_close(obs["critic"][:, :-38], torch.cat((obs["policy"], obs["privileged"]), dim=-1))
    plain.close()
    env.close()


def test_policy_height_scan_is_the_critics_scan_scaled() -> None:
    """``policy_height_scan`` on rough ground: a ``height_scan`` group of 35 values, the critic's scan block times
    the group's scale (20), the two side groups in the actor's order (``ee_error`` first); s_t, the history and the
    critic are those of the env without it (MuJoCo C worlds, 2 envs, the same seed)."""
    base = widow_go1_env_cfg(num_envs=2)
    base = dataclasses.replace(base, sim=dataclasses.replace(base.sim, backend="mujoco", num_workers=1,
                                                             terrain=TerrainCfg(kind="rough")),
                               critic_height_scan=True)
    plain = WidowGo1Env(base)
    env = WidowGo1Env(dataclasses.replace(base, policy_height_scan=True, policy_ee_error=True))
    assert "height_scan" not in plain.observation_space.spaces
    assert env.observation_space["height_scan"].shape == (35,)
    assert env.actor_extra_blocks == (("ee_error", 3), ("height_scan", 35))
    for _ in range(3):
        obs, *_ = env.step(torch.zeros(2, env.num_actions))
        plain_obs, *_ = plain.step(torch.zeros(2, plain.num_actions))
    for group in ("policy", "history", "critic", "privileged"):
        torch.testing.assert_close(obs[group], plain_obs[group])
    assert env.cfg.policy_height_scan_scale == 20.0
    torch.testing.assert_close(obs["height_scan"], 20.0 * obs["critic"][:, -35:])
    assert float((obs["height_scan"].amax(-1) - obs["height_scan"].amin(-1)).min()) > 0.1  # the bumps show
    plain.close()
    env.close()


def test_world_fixed_goal_stays_put_while_the_base_drifts() -> None:
    """``commands.ee.world_fixed_share`` 1 with a zero velocity command: the base is pushed 0.4 m/s sideways, and
    the goal's world point stays where the frozen frame (the spawn pose) puts the goal path, while the goal the
    policy sees moves in the goal frame, and the reward state's ``goal_anchor_travel`` is the base's distance from
    the spawn; with the share 0 the goal follows the base and no travel is measured (MuJoCo C worlds, 2 envs)."""
    from legged_manip import math_utils as mu
    from legged_manip.envs import commands as cmd

    base = _flat(widow_go1_env_cfg(num_envs=2))
    base = dataclasses.replace(base, sim=dataclasses.replace(base.sim, backend="mujoco", num_workers=1),
                               reset=dataclasses.replace(base.reset, joint_pos_scale_range=(1.0, 1.0)),
                               termination=dataclasses.replace(base.termination, roll_limit=1.0, pitch_limit=1.0))
    zero = dataclasses.replace(base.commands.velocity, lin_vel_x_range=(0.0, 0.0), ang_vel_yaw_range=(0.0, 0.0))

    def goal_world_drift(share: float) -> tuple[float, float]:
        ee = dataclasses.replace(base.commands.ee, world_fixed_share=share)
        env = WidowGo1Env(dataclasses.replace(base, commands=dataclasses.replace(base.commands, velocity=zero, ee=ee)))
        spawn = env.sim.root_pos.clone()
        h = env.cfg.commands.ee.frame_height
        assert bool(env.goal_world_fixed.all()) == (share == 1.0)
        worst, travel = 0.0, 0.0
        for step in range(25):
            if step % 5 == 0:
                env.sim.set_root_velocity_xy(torch.tensor([[0.0, 0.4]]).expand(2, 2))
            _, _, dones, _ = env.step(torch.zeros(2, env.num_actions))
            assert not dones.any(), env.step_info["causes"]
            # The goal path (timer, start, end: the goal-frame draw) put in the world by the spawn frame (yaw 0).
            t = torch.clamp((env.ee_goal.timer.float() - 1.0) / env.ee_goal.traj_steps, 0.0, 1.0).unsqueeze(-1)
            path = torch.lerp(env.ee_goal.start_sphere, env.ee_goal.end_sphere, t)
            expected = mu.goal_frame_to_world(mu.sphere_to_cart(path), spawn, torch.zeros(2), h)
            worst = max(worst, float((env.ee_goal_world() - expected).norm(dim=-1).max()))
            travel = float((env.sim.root_pos[:, :2] - spawn[:, :2]).norm(dim=-1).min())
        assert bool(cmd.is_zero_command(env.vel_commands).all())
        anchor_travel = env._reward_state(env._state()).goal_anchor_travel
        if share == 0.0:
            assert anchor_travel is None
        else:
            torch.testing.assert_close(anchor_travel, (env.sim.root_pos[:, :2] - spawn[:, :2]).norm(dim=-1))
        env.close()
        return worst, travel

    worst, travel = goal_world_drift(1.0)
    assert travel > 0.05  # the pushes moved the base
    assert worst < 1e-4
    worst_following, travel = goal_world_drift(0.0)
    assert worst_following > 0.8 * travel  # without the share the goal went along with the base


def test_standing_travel_without_goals_held_in_the_world_is_refused() -> None:
    """The travel term with ``commands.ee.world_fixed_share`` 0 has no anchor to measure from: the env refuses it
    before the simulation starts, naming the share's flag and the term."""
    from confcheck import ConfigError

    cfg = widow_go1_env_cfg(num_envs=2)
    cfg = dataclasses.replace(cfg, rewards=cfg.rewards.replace_term("standing_travel", weight=-1.0))
    with pytest.raises(ConfigError, match=r"--env\.commands\.ee\.world-fixed-share: 0 .*'standing_travel'"):
        WidowGo1Env(cfg)


REACH_UNDER = (0.0, 1.0, 1.2, 0.0, 1.7, 0.0)
"""Arm targets that bend the arm down in front of the trunk, the wrist folded in: the arm strikes the body."""
FOLDED_LEG = (0.0, 0.0, -2.7)
"""Hip, thigh and calf targets [rad] of a kneeling leg: the thigh straight down, the calf folded up behind it, so
the robot rests on its knees."""


def _contact_term_envs(term: str, base_height: float | None = None):
    """(config with ``term`` off, env with ``term`` at weight -1, penalties at full weight): 2 MuJoCo C worlds on flat
    ground, default start pose, tilt rule relaxed to 1 rad (and the height rule to ``base_height`` if given)."""
    base = _flat(widow_go1_env_cfg(num_envs=2))
    termination = dataclasses.replace(base.termination, roll_limit=1.0, pitch_limit=1.0)
    if base_height is not None:
        termination = dataclasses.replace(termination, base_height=base_height)
    base = dataclasses.replace(base, sim=dataclasses.replace(base.sim, backend="mujoco", num_workers=1),
                               reset=dataclasses.replace(base.reset, joint_pos_scale_range=(1.0, 1.0)),
                               termination=termination)
    terms = dict(base.rewards.terms)
    terms[term] = dataclasses.replace(terms[term], weight=-1.0)
    rewards = dataclasses.replace(base.rewards, terms=terms, penalty_ramp_steps=0)
    return base, WidowGo1Env(dataclasses.replace(base, rewards=rewards))


def _paid_over(env, actions: torch.Tensor, steps: int, key: str) -> torch.Tensor:
    """Step ``env`` ``steps`` times with ``actions`` (no world may end) and return the episode sums of ``key``."""
    for _ in range(steps):
        _, _, dones, _ = env.step(actions)
        assert not dones.any(), env.step_info["causes"]
    return env.reward_logger.episode_values()[key]


def _assert_not_queried(base, method: str, actions: torch.Tensor) -> None:
    """With the term off (``base``), a step never calls ``sim.<method>``."""
    off = WidowGo1Env(base)

    def no_query(*args, **kwargs):
        raise AssertionError(f"sim.{method} called with the term off")

    setattr(off.sim, method, no_query)
    off.step(actions)
    off.close()


def test_arm_self_contact_term_pays_for_the_arm_on_the_body() -> None:
    """``arm_self_contact`` at weight -1: the world whose arm is bent down onto the body collects -1 / divisor a
    step of contact in the manip stream, the one standing with the default arm nothing; at weight 0 the env never
    queries the contacts (MuJoCo C worlds, 2 envs)."""
    base, env = _contact_term_envs("arm_self_contact")
    arm = env.robot.arm_slice
    actions = torch.zeros(2, env.num_actions)
    actions[1, arm] = (torch.tensor(REACH_UNDER) - env.default_q[arm]) / env.action_scale[arm]
    steps = 40  # the arm gets there within about 10 steps (0.2 s)
    paid = _paid_over(env, actions, steps, "Episode_Reward/manip/arm_self_contact")
    per_step = -1.0 / env.cfg.rewards.divisor
    assert float(paid[0]) == 0.0
    assert per_step * steps <= float(paid[1]) <= 0.5 * per_step * steps
    env.close()
    _assert_not_queried(base, "bodies_touching", actions)


def test_body_ground_contact_term_pays_for_the_knees_on_the_ground() -> None:
    """``body_ground_contact`` at weight -1: the world whose legs fold under it comes to rest on its knees and pays a
    step of contact in the loco stream, the standing one nothing; at weight 0 the env never queries the ground
    contacts (MuJoCo C worlds, 2 envs)."""
    base, env = _contact_term_envs("body_ground_contact", base_height=0.0)
    legs = env.robot.leg_slice
    actions = torch.zeros(2, env.num_actions)
    folded = torch.tensor(FOLDED_LEG * env.robot.num_legs)
    actions[1, legs] = (folded - env.default_q[legs]) / env.action_scale[legs]
    steps = 50
    paid = _paid_over(env, actions, steps, "Episode_Reward/loco/body_ground_contact")
    per_step = -1.0 / env.cfg.rewards.divisor
    assert float(paid[0]) == 0.0
    # measured: the knees are down from the 8th step on, two to six thighs and calves at once
    assert float(paid[1]) <= 2.0 * per_step * (steps - 10)
    env.close()
    _assert_not_queried(base, "ground_touches", actions)


@pytest.mark.parametrize("kind", ["flat", "rough"])
def test_foot_clearance_of_a_standing_robot_is_about_zero(kind: str) -> None:
    """Standing on its feet for 1 s (MuJoCo C worlds, 2 envs, zero actions), each foot sphere's lowest point lies on
    the ground under its centre: on flat ground within the soft contact's sink (measured 1.5-8.6 mm under load, the
    randomized added mass included) and at most 5 mm above; on rough ground the sphere may also rest on a bump's
    flank beside the point under its centre, up to 2 cm above it."""
    base = widow_go1_env_cfg(num_envs=2)
    base = dataclasses.replace(base, sim=dataclasses.replace(base.sim, backend="mujoco", num_workers=1,
                                                             terrain=TerrainCfg(kind=kind)))
    env = WidowGo1Env(base)
    for _ in range(50):
        env.step(torch.zeros(2, env.num_actions))
    clearance = env._reward_state(env._state()).foot_clearance
    if kind == "flat":
        assert float(clearance.min()) > -0.012 and float(clearance.max()) < 0.005, clearance
    else:
        assert float(clearance.min()) > -0.012 and float(clearance.max()) < 0.02, clearance
    env.close()
