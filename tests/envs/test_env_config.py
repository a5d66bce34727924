"""Task configs: validation names the field, configs are frozen, and the two task factories."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import pytest

from confcheck import ConfigError
from legged_manip.envs.config import (
    CommandsCfg,
    ControlCfg,
    EEGoalCfg,
    EnvCfg,
    RandomizationCfg,
    ResetCfg,
    RewardsCfg,
    TerminationCfg,
    VelocityCommandCfg,
)
from legged_manip.tasks.widow_go1 import reward_terms, widow_go1_env_cfg, widow_go1_release_env_cfg


def _term(name: str, **changes: Any) -> dict[str, Any]:
    """The default reward terms with the fields of term ``name`` changed."""
    terms = reward_terms()
    return {"terms": {**terms, name: dataclasses.replace(terms[name], **changes)}}


# (config class, bad field values, the flag the error must name)
BAD_VALUES: list[tuple[type, dict[str, Any], str]] = [
    (ControlCfg, {"leg_delta_range": (0.45,) * 11}, "--env.control.leg-delta-range"),
    (ControlCfg, {"arm_delta_range": (2.1, -1.0, 1.0, 2.1, 1.7, 2.1)}, "--env.control.arm-delta-range[1]"),
    (ControlCfg, {"action_delay": -1}, "--env.control.action-delay"),
    (ControlCfg, {"action_delay": 2.0}, "--env.control.action-delay"),
    (ControlCfg, {"action_clip": 0.0}, "--env.control.action-clip"),
    (VelocityCommandCfg, {"lin_vel_x_range": (0.9, 0.0)}, "--env.commands.velocity.lin-vel-x-range"),
    (VelocityCommandCfg, {"resampling_time": -3.0}, "--env.commands.velocity.resampling-time"),
    (VelocityCommandCfg, {"dead_band_lin_vel_x": "0.3"}, "--env.commands.velocity.dead-band-lin-vel-x"),
    (EEGoalCfg, {"l_range": (0.7, 0.2)}, "--env.commands.ee.l-range"),
    (EEGoalCfg, {"l_range": (0.2,)}, "--env.commands.ee.l-range"),
    (EEGoalCfg, {"p_range": (-2.0, 0.5)}, "--env.commands.ee.p-range"),
    (EEGoalCfg, {"traj_time_range": (0.0, 3.0)}, "--env.commands.ee.traj-time-range"),
    (EEGoalCfg, {"hold_time_range": (-0.5, 2.0)}, "--env.commands.ee.hold-time-range"),
    (EEGoalCfg, {"collision_upper": (0.3, -0.15, -0.115)}, "--env.commands.ee.collision-upper[1]"),
    (EEGoalCfg, {"rejection_tries": 0}, "--env.commands.ee.rejection-tries"),
    (EEGoalCfg, {"rejection_points": -1}, "--env.commands.ee.rejection-points"),
    (RewardsCfg, _term("survive", weight=math.nan), "--env.rewards.terms.survive.weight"),
    (RewardsCfg, {"divisor": 0.0}, "--env.rewards.divisor"),
    (RewardsCfg, _term("tracking_ang_vel_yaw_exp", params={"sigma": -1.0}),
     "--env.rewards.terms.tracking-ang-vel-yaw-exp.params.sigma"),
    (RewardsCfg, _term("tracking_ee_sphere", params={"weights": (2.0, 0.5)}),
     "--env.rewards.terms.tracking-ee-sphere.params.weights"),
    (RewardsCfg, {"penalty_ramp_steps": -1}, "--env.rewards.penalty-ramp-steps"),
    (TerminationCfg, {"episode_length_s": 0.0}, "--env.termination.episode-length-s"),
    (TerminationCfg, {"roll_limit": -0.2}, "--env.termination.roll-limit"),
    (TerminationCfg, {"base_height": True}, "--env.termination.base-height"),
    (RandomizationCfg, {"friction_range": (2.0, 0.25)}, "--env.randomization.friction-range"),
    (RandomizationCfg, {"randomize_friction": 1}, "--env.randomization.randomize-friction"),
    (RandomizationCfg, {"push_interval_s": -3.0}, "--env.randomization.push-interval-s"),
    (RandomizationCfg, {"payload_range": (-0.1, 0.1)}, "--env.randomization.payload-range"),
    (ResetCfg, {"joint_pos_scale_range": (1.2, 0.8)}, "--env.reset.joint-pos-scale-range"),
    (ResetCfg, {"base_height": 0.0}, "--env.reset.base-height"),
    (CommandsCfg, {"ee": VelocityCommandCfg()}, "--env.commands.ee"),
]


def _in_env(section: Any) -> EnvCfg:
    """An EnvCfg holding ``section`` in its place (a section is validated by the EnvCfg that holds it)."""
    if isinstance(section, VelocityCommandCfg):
        return EnvCfg(commands=CommandsCfg(velocity=section))
    if isinstance(section, EEGoalCfg):
        return EnvCfg(commands=CommandsCfg(ee=section))
    name = {ControlCfg: "control", CommandsCfg: "commands", RewardsCfg: "rewards", TerminationCfg: "termination",
            RandomizationCfg: "randomization", ResetCfg: "reset"}[type(section)]
    return EnvCfg(**{name: section})


@pytest.mark.parametrize(("cls", "changes", "flag"), BAD_VALUES, ids=[f"{c.__name__}-{n}" for c, _, n in BAD_VALUES])
def test_bad_values_name_the_flag(cls: type, changes: dict[str, Any], flag: str) -> None:
    """A wrong type, an inverted or empty range, or a negative count or time raises naming the flag a user types."""
    with pytest.raises(ConfigError) as err:
        _in_env(cls(**changes))
    assert str(err.value).startswith(flag), str(err.value)


def test_reward_terms_are_set_from_the_command_line(sim_urdf: str) -> None:
    """A term's weight and parameters are flags under its name; its function is not a flag."""
    import tyro

    from legged_manip.train import TrainArgs

    args = tyro.cli(TrainArgs, default=TrainArgs(env=widow_go1_env_cfg()), args=[
        "--env.rewards.terms.survive.weight", "0.5",
        "--env.rewards.terms.tracking-ang-vel-yaw-exp.params.sigma", "0.25",
        "--env.rewards.terms.tracking-ee-sphere.params.weights", "1", "2", "3",
    ])
    terms = args.env.rewards.terms
    assert terms["survive"].weight == 0.5 and terms["tracking_ang_vel_yaw_exp"].params == {"sigma": 0.25}
    assert terms["tracking_ee_sphere"].params["weights"] == (1.0, 2.0, 3.0)
    assert terms["energy_square"] == reward_terms()["energy_square"]
    with pytest.raises(SystemExit):
        tyro.cli(TrainArgs, default=TrainArgs(), args=["--env.rewards.terms.survive.func", "x:y"])


CLI_FLAGS: list[tuple[str, str]] = [
    ("--env.sim.terrain.horizontal-scale", "0.3"),
    ("--env.sim.pd.leg-kp", "-1"),
    ("--env.commands.ee.rejection-points", "1"),
    ("--env.rewards.terms.survive.weight", "nan"),
    ("--env.rewards.terms.tracking-ang-vel-yaw-exp.params.sigma", "0"),
    ("--env.rewards.divisor", "0"),
    ("--env.history-length", "0"),
    ("--agent.algorithm.gamma", "2"),
    ("--agent.algorithm.beta-schedule.end", "2"),
    ("--agent.actor.latent-dim", "0"),
]


@pytest.mark.parametrize(("flag", "value"), CLI_FLAGS, ids=[f for f, _ in CLI_FLAGS])
def test_messages_name_the_flag_the_user_typed(flag: str, value: str, capsys: pytest.CaptureFixture[str]) -> None:
    """A bad value given on the training command line fails naming exactly the flag that was typed."""
    import tyro

    from legged_manip.train import TrainArgs

    with pytest.raises(SystemExit):  # tyro prints the config's ValueError in a box and exits
        tyro.cli(TrainArgs, default=TrainArgs(env=widow_go1_env_cfg()), args=[flag, value])
    text = "".join(capsys.readouterr().err.split()).replace("\u2502", "")
    assert f"{flag}:" in text, text


def test_env_cfg_fields(sim_urdf: str) -> None:
    """EnvCfg checks its own fields and the types of its sections."""
    with pytest.raises(ConfigError, match=r"--env\.history-length"):
        EnvCfg(history_length=-1)
    with pytest.raises(ConfigError, match="control"):
        EnvCfg(control=TerminationCfg())


def test_configs_are_frozen(sim_urdf: str) -> None:
    """Assigning to any config raises; lists are stored as tuples."""
    cfg = widow_go1_env_cfg()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.history_length = 5  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.commands.ee.l_range = (0.1, 0.2)  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.rewards.terms["survive"].weight = 0.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.rewards.divisor = 1.0  # type: ignore[misc]
    control = ControlCfg(arm_delta_range=[2.1, 1.0, 1.0, 2.1, 1.7, 2.1])  # type: ignore[arg-type]
    assert isinstance(control.arm_delta_range, tuple)


def test_episode_length_in_steps(sim_urdf: str) -> None:
    """20 s at 50 Hz is 1000 steps, 10 s is 500; 3 s periods are 150 steps."""
    cfg = widow_go1_env_cfg()
    assert cfg.policy_dt == pytest.approx(0.02)
    assert cfg.max_episode_length == 1000
    assert cfg.replace(termination=TerminationCfg(episode_length_s=10.0)).max_episode_length == 500
    assert cfg.seconds_to_steps(cfg.commands.velocity.resampling_time) == 150
    assert cfg.seconds_to_steps(cfg.randomization.push_interval_s) == 150


def test_defaults_follow_the_documented_values(sim_urdf: str) -> None:
    """Spot checks of the defaults against the spec."""
    cfg = EnvCfg()  # the schema's defaults (the task changes the height limit)
    assert cfg.control.action_scale == ()  # the schema holds no robot numbers: the task sets them
    assert widow_go1_env_cfg().control.action_scale == (0.45,) * 12 + (2.1, 1.0, 1.0, 2.1, 1.7, 2.1)
    assert cfg.control.action_delay == 2
    assert cfg.commands.ee.frame_height == 0.53
    assert cfg.commands.ee.p_range == pytest.approx((-2 * math.pi / 5, math.pi / 5))
    assert reward_terms()["tracking_ee_sphere"].params["weights"] == pytest.approx((2.0, 0.5305, 0.2653), abs=1e-4)
    assert cfg.termination.base_height == 0.28
    assert cfg.reset.base_height > cfg.termination.base_height  # a fresh episode does not start terminated
    assert cfg.history_length == 10


def diff_fields(a: Any, b: Any, prefix: str = "") -> set[str]:
    """Dotted names of the leaf fields where two nested dataclasses differ."""
    out: set[str] = set()
    for f in dataclasses.fields(a):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if dataclasses.is_dataclass(va):
            out |= diff_fields(va, vb, f"{prefix}{f.name}.")
        elif va != vb:
            out.add(f"{prefix}{f.name}")
    return out


def test_factories(sim_urdf: str) -> None:
    """The paper task has the paper's values; the release differs exactly in the documented fields."""
    paper = widow_go1_env_cfg(num_envs=16, device="cpu")
    release = widow_go1_release_env_cfg(num_envs=16, device="cpu")
    assert paper.sim.num_envs == 16 and paper.sim.device == "cpu"
    assert paper.control.leg_delta_range == (0.45,) * 12
    assert paper.control.arm_delta_range == (2.1, 1.0, 1.0, 2.1, 1.7, 2.1)
    # 7 cm (the authors' margin) under this model's settled 0.297 m stand, above the ground under the robot
    assert paper.termination.base_height == 0.23
    assert paper.termination.tilt_reference == "ground"
    assert paper.max_episode_length == 1000

    assert diff_fields(paper, release) == {
        "control.leg_delta_range",
        "control.arm_delta_range",
        "termination.episode_length_s",
    }
    assert release.control.leg_delta_range == (0.4, 0.45, 0.45) * 4
    assert release.control.arm_delta_range == (2.1, 0.6, 0.6, 0.0, 0.0, 0.0)
    assert release.termination.base_height == 0.23
    assert release.max_episode_length == 500
    # Fresh objects each call, equal in value
    assert widow_go1_env_cfg(num_envs=16) == paper
    assert widow_go1_env_cfg(num_envs=16) is not paper


def test_the_pd_gains_come_from_the_robot_unless_set() -> None:
    """``SimCfg.pd`` leaves every value to the robot description: another robot's description gives its own gains
    (not the Go1's), and a value set on the command line wins."""
    import dataclasses

    from legged_manip.robot import get_robot
    from legged_manip.sim.config import PDCfg, SimCfg

    robot = get_robot("widow_go1")
    resolved = SimCfg().resolved_pd
    assert (resolved.leg_kp, resolved.leg_kd, resolved.arm_kp, resolved.arm_kd) == (50.0, 1.0, 5.0, 0.5)
    assert (resolved.finger_opening, resolved.armature_leg) == (robot.finger_open, robot.armature_leg)
    other = dataclasses.replace(robot, name="other", leg_kp=30.0, arm_kd=0.2, armature_arm=0.02)
    pd = PDCfg().resolved(other)
    assert (pd.leg_kp, pd.arm_kd, pd.armature_arm, pd.arm_kp) == (30.0, 0.2, 0.02, 5.0)
    assert PDCfg(leg_kp=40.0).resolved(other).leg_kp == 40.0
    assert PDCfg.for_robot(other) == pd
