"""Every reward term against hand-computed values, the stream assignment, the stream sum, and episode logging."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch

from confcheck import ConfigError
from legged_manip.envs import rewards as rw
from legged_manip.envs.config import EnvCfg, RewardsCfg, RewardTermCfg
from legged_manip.funcref import resolve_func
from legged_manip.robot import widow_go1
from legged_manip.tasks.widow_go1 import reward_terms


def fabricated_state() -> rw.RewardState:
    """Two envs with simple numbers; env 1 is mostly at rest and on target."""
    torques = torch.zeros(2, 18)
    joint_vel = torch.zeros(2, 18)
    torques[0, :12] = 2.0  # env 0 legs: tau = 2, q_dot = 0.5 -> power 1 per joint
    joint_vel[0, :12] = 0.5
    torques[0, 12:] = torch.tensor([1.0, 2.0, 3.0, 4.0, 0.0, 0.0])  # arm
    joint_vel[0, 12:] = torch.tensor([1.0, -1.0, 0.5, 0.0, 9.0, 0.0])  # power 1, -2, 1.5, 0, 0, 0
    actions = torch.full((2, 18), 3.0)  # non-hip actions do not count
    actions[0, [0, 3, 6, 9]] = torch.tensor([0.5, 1.0, -1.0, 2.0])  # hips of FR, FL, RR, RL
    actions[1, [0, 3, 6, 9]] = 0.1
    policy_actions = torch.full((2, 18), 0.25)
    policy_actions[0, :12] = 0.5  # env 0 legs moved by 0.5 since the last step; env 1 did not move
    previous = torch.full((2, 18), 0.25)
    previous[0] = torch.tensor([0.0] * 12 + [2.0] * 6)  # arm changes do not count
    return rw.RewardState(
        base_lin_vel_b=torch.tensor([[0.5, 0.1, 0.0], [0.2, 0.0, 0.0]]),
        base_ang_vel_b=torch.tensor([[0.0, 0.0, 0.2], [0.0, 0.0, -0.4]]),
        vel_commands=torch.tensor([[0.8, 0.5], [0.0, 0.0]]),
        torques=torques,
        joint_vel=joint_vel,
        actions=actions,
        policy_actions=policy_actions,
        previous_policy_actions=previous,
        foot_force_z=torch.tensor([[30.0, 40.0, 0.0, 0.0], [35.0, 35.0, 35.0, 35.0]]),
        foot_sensor_z=torch.tensor([[10.0, 20.0, 0.0, -5.0], [0.0, 0.0, 0.0, 0.0]]),
        foot_air_time_landed=torch.tensor([[0.7, 0.0, 0.3, 0.0], [0.9, 0.9, 0.0, 0.0]]),
        foot_contact=torch.tensor([[True, True, True, True], [True, True, True, True]]),
        foot_clearance=torch.tensor([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]),
        ee_sphere=torch.tensor([[0.5, 0.1, 0.2], [0.4, -0.3, 1.0]]),
        ee_goal_sphere=torch.tensor([[0.6, -0.1, 0.5], [0.4, -0.3, 1.0]]),
        joints=rw.joint_slices(widow_go1()),
        arm_self_contact=torch.tensor([True, False]),
        body_ground_contact=torch.tensor([2.0, 0.0]),
        goal_anchor_travel=torch.tensor([0.3, 0.7]),
    )


# Hand-computed values of every term for the two envs of fabricated_state()
# tracking_lin_vel_x_l1: env 0 |0.8| - |0.8 - 0.5| = 0.5; env 1 |0| - |0 - 0.2| = -0.2
# tracking_ang_vel_yaw_exp: env 0 exp(-|0.5 - 0.2| / 1) = exp(-0.3); env 1 exp(-|0 + 0.4|) = exp(-0.4)
# tracking_ang_vel_yaw_l1: env 0 |0.5| - |0.5 - 0.2| = 0.2; env 1 |0| - |0 + 0.4| = -0.4
# survive: 1, 1
# energy_square: env 0 12 joints x (2 x 0.5)^2 = 12; env 1 0
# hip_action_l2: env 0 0.25 + 1 + 1 + 4 = 6.25; env 1 4 x 0.01 = 0.04
# foot_contacts_z (sensor): env 0 100 + 400 + 0 + 25 = 525; env 1 0
# foot_support_z (support force): env 0 900 + 1600 = 2500; env 1 4 x 35^2 = 4900
# standing_drift: env 0 under a command: 0; env 1 zero command, |(0.2, 0)| = 0.2
# leg_action_rate: env 0 12 x 0.5^2 = 3; env 1 0
# feet_air_time (target 0.25 s): env 0 (0.7 - 0.25) + (0.3 - 0.25) = 0.5 for FR and RR, the others did not land;
#   env 1 two landings of 0.9 s, but its command is zero (standing): 0
# stance_under_command: env 0 all four feet down under the command (0.8, 0.5): 1; env 1 all down, zero command: 0
# tracking_ee_sphere: env 0 errors (0.1, 0.2, 0.3) x weights (2, 5/(3 pi), 5/(6 pi))
#   = 0.2 + 1/(3 pi) + 0.25/pi = 0.2 + (7/12)/pi -> exp(-(0.2 + 7/(12 pi))); env 1 exp(0) = 1
# arm_energy_abs_sum: env 0 |1| + |-2| + |1.5| + 0 + |0 x 9| + 0 = 4.5; env 1 0
# tracking_ee_cartesian_exp (sigma 0.05 m): env 0 the chord between (0.5, 0.1, 0.2) and (0.6, -0.1, 0.5) by the
#   law of cosines, d^2 = l1^2 + l2^2 - 2 l1 l2 (cos p1 cos p2 cos(y1 - y2) + sin p1 sin p2) -> exp(-d / 0.05);
#   env 1 on target: 1
# arm_self_contact: env 0 its arm touches the body: 1; env 1 0
# feet_clearance (target 0.08 m): every foot of both envs is down: 0, 0 (a lifted state in its own test below)
# body_ground_contact: env 0 two bodies (say a calf and a knee) on the ground: 2; env 1 0
# standing_travel (cap 0.5 m): env 0 under a command: 0 (its 0.3 m do not count); env 1 zero command, 0.7 m from
#   its anchor, capped: 0.5
EE_ERR_0 = 0.2 + 7.0 / (12.0 * math.pi)
EE_CHORD_0 = math.sqrt(0.25 + 0.36 - 0.6 * (math.cos(0.1) * math.cos(-0.1) * math.cos(-0.3)
                                            + math.sin(0.1) * math.sin(-0.1)))
EXPECTED = {
    "tracking_lin_vel_x_l1": [0.5, -0.2],
    "tracking_ang_vel_yaw_exp": [math.exp(-0.3), math.exp(-0.4)],
    "tracking_ang_vel_yaw_l1": [0.2, -0.4],
    "survive": [1.0, 1.0],
    "energy_square": [12.0, 0.0],
    "hip_action_l2": [6.25, 0.04],
    "foot_contacts_z": [525.0, 0.0],
    "foot_support_z": [2500.0, 4900.0],
    "standing_drift": [0.0, 0.2],
    "leg_action_rate": [3.0, 0.0],
    "feet_air_time": [0.5, 0.0],
    "stance_under_command": [1.0, 0.0],
    "tracking_ee_sphere": [math.exp(-EE_ERR_0), 1.0],
    "arm_energy_abs_sum": [4.5, 0.0],
    "tracking_ee_cartesian_exp": [math.exp(-EE_CHORD_0 / 0.05), 1.0],
    "arm_self_contact": [1.0, 0.0],
    "feet_clearance": [0.0, 0.0],
    "body_ground_contact": [2.0, 0.0],
    "standing_travel": [0.0, 0.5],
}
STREAM_OF = {
    "tracking_lin_vel_x_l1": "loco",
    "tracking_ang_vel_yaw_exp": "loco",
    "tracking_ang_vel_yaw_l1": "loco",
    "survive": "loco",
    "energy_square": "loco",
    "hip_action_l2": "loco",
    "foot_contacts_z": "loco",
    "foot_support_z": "loco",
    "standing_drift": "loco",
    "leg_action_rate": "loco",
    "feet_air_time": "loco",
    "stance_under_command": "loco",
    "tracking_ee_sphere": "manip",
    "arm_energy_abs_sum": "manip",
    "tracking_ee_cartesian_exp": "manip",
    "arm_self_contact": "manip",
    "feet_clearance": "loco",
    "body_ground_contact": "loco",
    "standing_travel": "loco",
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_term_hand_computed(name: str) -> None:
    """Each term, called with its config entry's parameters, equals its hand-computed value on both envs."""
    term = reward_terms()[name]
    func = resolve_func(term.func)
    assert func is getattr(rw, name)  # each default entry names the function of its name
    torch.testing.assert_close(func(fabricated_state(), **term.params), torch.tensor(EXPECTED[name]))


def test_streams_order_and_assignment() -> None:
    """STREAMS is (manip, loco); every term sits in the stream of the reference code, manip terms first."""
    assert rw.STREAMS == ("manip", "loco")
    assert (rw.MANIP, rw.LOCO) == (0, 1)
    assert {name: term.stream for name, term in reward_terms().items()} == STREAM_OF
    assert list(reward_terms())[:2] == ["tracking_ee_sphere", "arm_energy_abs_sum"]
    terms = rw.build_reward_terms(RewardsCfg(terms=reward_terms()))
    # selectable, weight 0 by default
    off = {"foot_support_z", "leg_action_rate", "feet_air_time", "stance_under_command", "tracking_ang_vel_yaw_l1",
           "tracking_ee_cartesian_exp", "standing_drift", "arm_self_contact", "body_ground_contact",
           "feet_clearance", "standing_travel"}
    assert {t.name: t.stream for t in terms} == {k: v for k, v in STREAM_OF.items() if k not in off}
    assert {t.name: t.weight for t in terms} == {
        "tracking_lin_vel_x_l1": 0.5,
        "tracking_ang_vel_yaw_exp": 0.15,
        "survive": 0.2,
        "energy_square": -6e-5,
        "hip_action_l2": -0.01,
        "foot_contacts_z": -1e-4,
        "tracking_ee_sphere": 0.55,
        "arm_energy_abs_sum": -0.004,
    }


def test_zero_weights_are_dropped() -> None:
    """A zero weight removes its term from the list."""
    cfg = RewardsCfg(terms=reward_terms()).replace_term("survive", weight=0.0)
    cfg = cfg.replace_term("arm_energy_abs_sum", weight=0.0)
    terms = rw.build_reward_terms(cfg)
    names = {t.name for t in terms}
    assert "survive" not in names and "arm_energy_abs_sum" not in names
    assert len(terms) == 6


def test_a_term_is_one_function_plus_one_entry() -> None:
    """A new term needs only its function and a config entry; its params reach it as keyword arguments."""

    def scaled_survive(state: rw.RewardState, *, scale: float) -> torch.Tensor:
        """``scale`` per step."""
        return scale * rw.survive(state)

    entry = RewardTermCfg(func=scaled_survive, weight=1.0, stream="manip", params={"scale": 3.0})
    cfg = RewardsCfg(terms={"scaled_survive": entry}, positive_streams=())
    EnvCfg(rewards=cfg)  # validates: params match the function's keyword parameters
    streams, contributions = rw.compute_rewards(fabricated_state(), rw.build_reward_terms(cfg), 100.0)
    torch.testing.assert_close(streams[:, rw.MANIP], torch.tensor([0.03, 0.03]))
    assert list(contributions) == ["scaled_survive"]
    with pytest.raises(ConfigError, match=r"--env\.rewards\.terms\.scaled-survive\.params: \['scael'\]"):
        EnvCfg(rewards=cfg.replace_term("scaled_survive", params={"scael": 3.0}))
    with pytest.raises(ConfigError, match=r"--env\.rewards\.terms\.scaled-survive\.params.*needs.*scale"):
        EnvCfg(rewards=cfg.replace_term("scaled_survive", params={}))
    with pytest.raises(ConfigError, match=r"--env\.rewards\.terms\.scaled-survive\.stream"):
        EnvCfg(rewards=cfg.replace_term("scaled_survive", stream="arm"))
    # A reference names the function by module and name (serialisable); a typo fails at construction
    by_name = cfg.replace_term("scaled_survive", func="legged_manip.envs.rewards:survive", params={})
    assert rw.build_reward_terms(by_name)[0].func is rw.survive
    with pytest.raises(ConfigError, match=r"--env\.rewards\.terms\.scaled-survive\.func: .*survie"):
        EnvCfg(rewards=cfg.replace_term("scaled_survive", func="legged_manip.envs.rewards:survie"))


def test_term_parameters_are_checked_against_their_declared_bounds() -> None:
    """The bounds a term function declares on its keyword parameters hold for the config's params."""
    cfg = RewardsCfg(terms=reward_terms())
    with pytest.raises(ConfigError, match=r"--env\.rewards\.terms\.tracking-ang-vel-yaw-exp\.params\.sigma"):
        EnvCfg(rewards=cfg.replace_term("tracking_ang_vel_yaw_exp", params={"sigma": -1.0}))
    with pytest.raises(ConfigError, match=r"--env\.rewards\.terms\.tracking-ee-sphere\.params\.weights"):
        EnvCfg(rewards=cfg.replace_term("tracking_ee_sphere", params={"weights": (2.0, 0.5)}))
    with pytest.raises(ConfigError, match=r"--env\.rewards\.terms\.tracking-ee-sphere\.params\.weights\[1\]"):
        EnvCfg(rewards=cfg.replace_term("tracking_ee_sphere", params={"weights": (2.0, -0.5, 1.0)}))
    with pytest.raises(ConfigError, match=r"--env\.rewards\.terms\.survive\.weight"):
        EnvCfg(rewards=cfg.replace_term("survive", weight=math.nan))


def test_compute_rewards_two_streams_and_divisor() -> None:
    """Each stream is sum(weight x term) / 100, no dt; contributions add up to their stream."""
    cfg = RewardsCfg(terms=reward_terms())
    terms = rw.build_reward_terms(cfg)
    streams, contributions = rw.compute_rewards(fabricated_state(), terms, cfg.divisor, cfg.positive_streams)
    # loco, env 0: (0.5 x 0.5 + 0.15 exp(-0.3) + 0.2 - 6e-5 x 12 - 0.01 x 6.25 - 1e-4 x 525) / 100
    loco_0 = (0.25 + 0.15 * math.exp(-0.3) + 0.2 - 7.2e-4 - 0.0625 - 0.0525) / 100.0
    # loco, env 1: (0.5 x -0.2 + 0.15 exp(-0.4) + 0.2 - 0 - 0.01 x 0.04 - 0) / 100
    loco_1 = (-0.1 + 0.15 * math.exp(-0.4) + 0.2 - 4e-4) / 100.0
    # manip, env 0: (0.55 exp(-(0.2 + 7/(12 pi))) - 0.004 x 4.5) / 100; env 1: 0.55 / 100
    manip_0 = (0.55 * math.exp(-EE_ERR_0) - 0.018) / 100.0
    manip_1 = 0.55 / 100.0
    torch.testing.assert_close(streams, torch.tensor([[manip_0, loco_0], [manip_1, loco_1]]))
    for s, stream in enumerate(rw.STREAMS):
        total = sum(v for name, v in contributions.items() if STREAM_OF[name] == stream)
        torch.testing.assert_close(total, streams[:, s])
    torch.testing.assert_close(contributions["survive"], torch.tensor([0.2, 0.2]) / 100.0)
    # A different divisor scales both streams
    streams_10, _ = rw.compute_rewards(fabricated_state(), terms, 10.0, cfg.positive_streams)
    torch.testing.assert_close(streams_10, streams * 10.0)


def test_metrics_hand_computed() -> None:
    """Vel error |dv_x| + |dw|; EE error is the Cartesian distance between EE and goal."""
    state = fabricated_state()
    # env 0: |0.8 - 0.5| + |0.5 - 0.2| = 0.6; env 1: |0 - 0.2| + |0 + 0.4| = 0.6
    torch.testing.assert_close(rw.velocity_error(state), torch.tensor([0.6, 0.6]))
    state.ee_sphere = torch.tensor([[1.0, 0.0, 0.0], [0.5, 0.0, 0.0]])  # (1, 0, 0) and (0.5, 0, 0)
    state.ee_goal_sphere = torch.tensor([[1.0, 0.0, math.pi / 2], [0.5, 0.0, 0.0]])  # (0, 1, 0) and the same
    torch.testing.assert_close(rw.ee_position_error(state), torch.tensor([math.sqrt(2.0), 0.0]))


def test_logger_sums_means_and_zeroing() -> None:
    """Episode sums over steps, means over the finished envs, and zeroed sums afterwards."""
    cfg = RewardsCfg(terms=reward_terms())
    terms = rw.build_reward_terms(cfg)
    logger = rw.RewardLogger(terms, num_envs=2, device="cpu")
    state = fabricated_state()
    state.ee_sphere = torch.tensor([[1.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    state.ee_goal_sphere = torch.tensor([[1.0, 0.0, math.pi / 2], [0.5, 0.0, 0.0]])
    streams, contributions = rw.compute_rewards(state, terms, cfg.divisor, cfg.positive_streams)
    for _ in range(3):
        logger.add(state, streams, contributions)

    logger.end_episodes(torch.tensor([True, False]), {"Termination/height": torch.tensor([True, False])})
    torch.testing.assert_close(logger.episode_sums["steps"], torch.tensor([3.0, 3.0]))  # before zeroing
    log = logger.summary()
    assert all(v.dim() == 0 for v in log.values())
    # Only env 0 finished: 3 steps x its per-step values
    torch.testing.assert_close(log["Episode_Reward/loco/survive"], torch.tensor(3 * 0.2 / 100.0))
    ee_term = contributions["tracking_ee_sphere"][0]
    torch.testing.assert_close(log["Episode_Reward/manip/tracking_ee_sphere"], 3 * ee_term)
    torch.testing.assert_close(log["Episode_Reward/loco/total"], 3 * streams[0, rw.LOCO])
    torch.testing.assert_close(log["Metrics/episode_vel_error"], torch.tensor(3 * 0.6))
    torch.testing.assert_close(log["Metrics/episode_ee_error"], torch.tensor(3 * math.sqrt(2.0)))
    torch.testing.assert_close(log["Metrics/ee_error_cm"], torch.tensor(100.0 * math.sqrt(2.0)))
    torch.testing.assert_close(log["Metrics/episode_steps"], torch.tensor(3.0))
    torch.testing.assert_close(log["Termination/height"], torch.tensor(1.0))
    torch.testing.assert_close(log["Metrics/num_episodes"], torch.tensor(1.0))

    # Env 0 restarts from zero; env 1 keeps accumulating: after one more step, both finish
    logger.add(state, streams, contributions)
    logger.end_episodes(torch.tensor([True, True]))
    log = logger.summary()
    # vel error: env 0 1 x 0.6, env 1 4 x 0.6 -> mean 1.5; ee error: env 0 sqrt2, env 1 0 -> mean sqrt2 / 2
    torch.testing.assert_close(log["Metrics/episode_vel_error"], torch.tensor(1.5))
    torch.testing.assert_close(log["Metrics/episode_ee_error"], torch.tensor(math.sqrt(2.0) / 2.0))
    torch.testing.assert_close(log["Metrics/episode_steps"], torch.tensor(2.5))
    assert (logger.term_sums == 0.0).all() and (logger.steps == 0.0).all()

    # A summary covers every episode since the last one: env 0 alone, then env 1, give the mean of both
    logger.add(state, streams, contributions)
    logger.end_episodes(torch.tensor([True, False]))
    logger.add(state, streams, contributions)
    logger.end_episodes(torch.tensor([False, True]))
    log = logger.summary()
    torch.testing.assert_close(log["Metrics/episode_steps"], torch.tensor(1.5))  # (1 + 2) / 2
    torch.testing.assert_close(log["Metrics/num_episodes"], torch.tensor(2.0))

    # Nothing finished: zeros and a count of 0, without error
    logger.end_episodes(torch.tensor([False, False]))
    log = logger.summary()
    assert log["Metrics/num_episodes"].item() == 0.0
    assert log["Metrics/episode_vel_error"].item() == 0.0


def test_positive_streams_clip_after_the_sum() -> None:
    """A stream named in ``positive_streams`` is clipped at 0 after the sum; its terms are reported unclipped."""
    state = fabricated_state()
    state.foot_sensor_z[1] = torch.tensor([100.0, 0.0, 0.0, 0.0])  # env 1: foot_contacts_z = 10000
    # loco, env 1: (0.5 x -0.2 + 0.15 exp(-0.4) + 0.2 - 0.01 x 0.04 - 1e-4 x 10000) / 100 = -0.0089945
    raw_1 = (-0.1 + 0.15 * math.exp(-0.4) + 0.2 - 4e-4 - 1.0) / 100.0
    literal = RewardsCfg(terms=reward_terms(), positive_streams=())
    streams, _ = rw.compute_rewards(state, rw.build_reward_terms(literal), literal.divisor, literal.positive_streams)
    assert float(streams[1, rw.LOCO]) == pytest.approx(raw_1)
    clipped_cfg = RewardsCfg(terms=reward_terms(), positive_streams=("loco",))
    clipped, contributions = rw.compute_rewards(state, rw.build_reward_terms(clipped_cfg), 100.0,
                                                clipped_cfg.positive_streams)
    assert float(clipped[1, rw.LOCO]) == 0.0
    torch.testing.assert_close(clipped[0], streams[0])  # env 0's positive loco and both manip values untouched
    torch.testing.assert_close(clipped[:, rw.MANIP], streams[:, rw.MANIP])
    loco_sum = sum(v for name, v in contributions.items() if STREAM_OF[name] == "loco")
    assert float(loco_sum[1]) == pytest.approx(raw_1)
    with pytest.raises(ConfigError, match=r"--env\.rewards\.positive-streams\[0\]"):
        EnvCfg(rewards=RewardsCfg(terms=reward_terms(), positive_streams=("arm",)))


def test_penalty_ramp() -> None:
    """Negative-weight terms are scaled by min(step / ramp, 1); the others are not."""
    assert rw.penalty_scale(0, 8000) == 0.0
    assert rw.penalty_scale(2000, 8000) == 0.25
    assert rw.penalty_scale(9000, 8000) == 1.0
    assert rw.penalty_scale(0, 0) == 1.0
    cfg = RewardsCfg(terms=reward_terms())
    terms = rw.build_reward_terms(cfg)
    _, full = rw.compute_rewards(fabricated_state(), terms, 100.0, cfg.positive_streams)
    _, half = rw.compute_rewards(fabricated_state(), terms, 100.0, cfg.positive_streams, penalty_factor=0.5)
    # env 0: energy_square -6e-5 x 12 / 100 at full weight, half of it at 0.5
    assert float(full["energy_square"][0]) == pytest.approx(-7.2e-6)
    assert float(half["energy_square"][0]) == pytest.approx(-3.6e-6)
    for name in ("tracking_lin_vel_x_l1", "survive", "tracking_ee_sphere"):
        torch.testing.assert_close(half[name], full[name])
    for name in ("hip_action_l2", "foot_contacts_z", "arm_energy_abs_sum"):
        torch.testing.assert_close(half[name], 0.5 * full[name])


def test_feet_air_time_pays_long_steps_under_a_command() -> None:
    """(air time - target) summed over the feet that landed, by hand: 0.7 s and 0.3 s landings at target 0.4 s give
    0.3 - 0.1 = 0.2 under a command; the same landings under a zero command give 0; no landing gives 0."""
    state = fabricated_state()
    assert rw.feet_air_time(state, target=0.4).tolist() == pytest.approx([0.2, 0.0])
    moving = dataclasses.replace(state, vel_commands=torch.tensor([[0.8, 0.5], [0.0, 0.7]]))
    assert rw.feet_air_time(moving, target=0.4).tolist() == pytest.approx([0.2, 1.0])  # env 1: 2 x (0.9 - 0.4)
    grounded = dataclasses.replace(moving, foot_air_time_landed=torch.zeros(2, 4))
    assert rw.feet_air_time(grounded, target=0.4).tolist() == [0.0, 0.0]


def test_stance_under_command_costs_only_four_feet_down_under_a_command() -> None:
    """One lifted foot, or a zero command, and the term is 0; a pure turn with all four feet down counts."""
    state = fabricated_state()
    state.vel_commands = torch.tensor([[0.0, 0.8], [0.0, -0.7]])  # two pure turns
    state.foot_contact = torch.tensor([[True, True, True, True], [True, False, True, True]])  # env 1 steps (FL up)
    torch.testing.assert_close(rw.stance_under_command(state), torch.tensor([1.0, 0.0]))
    state.vel_commands = torch.zeros(2, 2)  # standing commands: nothing to pay, whatever the feet do
    torch.testing.assert_close(rw.stance_under_command(state), torch.tensor([0.0, 0.0]))


def test_the_drift_cost_under_a_zero_v_x_command_scales() -> None:
    """zero_command_scale multiplies the v_x term only where v_x^cmd is 0: env 0 (command 0.8, v_x 0.5) keeps
    0.8 - 0.3 = 0.5; env 1 (command 0, v_x 0.2) pays 0.25 x -0.2 = -0.05 instead of -0.2."""
    state = fabricated_state()
    torch.testing.assert_close(rw.tracking_lin_vel_x_l1(state, zero_command_scale=0.25), torch.tensor([0.5, -0.05]))
    torch.testing.assert_close(rw.tracking_lin_vel_x_l1(state, zero_command_scale=1.0), torch.tensor([0.5, -0.2]))


def test_arm_self_contact_needs_the_contact_flags() -> None:
    """Without the env's contact flags the term refuses to guess and names the field it needs."""
    state = dataclasses.replace(fabricated_state(), arm_self_contact=None)
    with pytest.raises(ValueError, match=r"RewardState\.arm_self_contact"):
        rw.arm_self_contact(state)


def test_feet_clearance_pays_the_lifted_feet_up_to_the_target() -> None:
    """Env 0 (moving) has FR 0.04 m up (half the 0.08 m target: 0.5), RR 0.12 m up (capped: 1), FL in the air at
    -0.01 m (below the ground's mean under it: 0) and RL down though 0.05 m above it (counts only in the air): 1.5;
    env 1 lifts a foot 0.1 m under a zero command: 0."""
    state = dataclasses.replace(
        fabricated_state(),
        foot_contact=torch.tensor([[False, False, False, True], [False, True, True, True]]),
        foot_clearance=torch.tensor([[0.04, -0.01, 0.12, 0.05], [0.1, 0.0, 0.0, 0.0]]),
    )
    torch.testing.assert_close(rw.feet_clearance(state, target=0.08), torch.tensor([1.5, 0.0]))
    with pytest.raises(ValueError, match=r"RewardState\.foot_clearance"):
        rw.feet_clearance(dataclasses.replace(state, foot_clearance=None), target=0.08)


def test_body_ground_contact_needs_the_contact_counts() -> None:
    """Without the env's contact counts the term refuses to guess and names the missing field."""
    state = dataclasses.replace(fabricated_state(), body_ground_contact=None)
    with pytest.raises(ValueError, match=r"RewardState\.body_ground_contact"):
        rw.body_ground_contact(state)


def test_standing_travel_needs_the_anchor_and_caps_the_distance() -> None:
    """Without goals held in the world the term names the missing field; below the cap the distance passes as is
    (0.2 m -> 0.2), above it the cap (3 m -> 1 m at cap 1)."""
    with pytest.raises(ValueError, match=r"RewardState\.goal_anchor_travel"):
        rw.standing_travel(dataclasses.replace(fabricated_state(), goal_anchor_travel=None))
    state = dataclasses.replace(fabricated_state(), vel_commands=torch.zeros(2, 2),
                                goal_anchor_travel=torch.tensor([0.2, 3.0]))
    torch.testing.assert_close(rw.standing_travel(state, cap=1.0), torch.tensor([0.2, 1.0]))


def test_standing_drift_counts_sideways_motion() -> None:
    """Under a zero command the drift is the planar speed |(0.3, 0.4)| = 0.5, sideways included (the v_x term alone
    sees only 0.3); a yaw-only command is active: 0."""
    state = dataclasses.replace(fabricated_state(), base_lin_vel_b=torch.tensor([[0.3, 0.4, 0.1], [0.3, 0.4, 0.1]]),
                                vel_commands=torch.tensor([[0.0, 0.0], [0.0, 0.8]]))
    torch.testing.assert_close(rw.standing_drift(state), torch.tensor([0.5, 0.0]))
