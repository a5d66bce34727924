"""Task configs: validation names the field, configs are frozen, and the two task factories."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import pytest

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
from legged_manip.tasks.widow_go1 import widow_go1_env_cfg, widow_go1_release_env_cfg
from legged_manip.validation import ConfigError

# (config class, bad field values, the dotted name the error must contain)
BAD_VALUES: list[tuple[type, dict[str, Any], str]] = [
    (ControlCfg, {"leg_delta_range": (0.45,) * 11}, "control.leg_delta_range"),
    (ControlCfg, {"arm_delta_range": (2.1, -1.0, 1.0, 2.1, 1.7, 2.1)}, "control.arm_delta_range[1]"),
    (ControlCfg, {"action_delay": -1}, "control.action_delay"),
    (ControlCfg, {"action_delay": 2.0}, "control.action_delay"),
    (ControlCfg, {"action_clip": 0.0}, "control.action_clip"),
    (VelocityCommandCfg, {"lin_vel_x_range": (0.9, 0.0)}, "commands.velocity.lin_vel_x_range"),
    (VelocityCommandCfg, {"resampling_time": -3.0}, "commands.velocity.resampling_time"),
    (VelocityCommandCfg, {"dead_band_lin_vel_x": "0.3"}, "commands.velocity.dead_band_lin_vel_x"),
    (EEGoalCfg, {"l_range": (0.7, 0.2)}, "commands.ee.l_range"),
    (EEGoalCfg, {"l_range": (0.2,)}, "commands.ee.l_range"),
    (EEGoalCfg, {"p_range": (-2.0, 0.5)}, "commands.ee.p_range"),
    (EEGoalCfg, {"traj_time_range": (0.0, 3.0)}, "commands.ee.traj_time_range"),
    (EEGoalCfg, {"hold_time_range": (-0.5, 2.0)}, "commands.ee.hold_time_range"),
    (EEGoalCfg, {"collision_upper": (0.3, -0.15, -0.115)}, "commands.ee.collision_upper[1]"),
    (EEGoalCfg, {"rejection_tries": 0}, "commands.ee.rejection_tries"),
    (EEGoalCfg, {"rejection_points": -1}, "commands.ee.rejection_points"),
    (RewardsCfg, {"survive": math.nan}, "rewards.survive"),
    (RewardsCfg, {"divisor": 0.0}, "rewards.divisor"),
    (RewardsCfg, {"yaw_tracking_sigma": -1.0}, "rewards.yaw_tracking_sigma"),
    (RewardsCfg, {"sphere_error_weights": (2.0, 0.5)}, "rewards.sphere_error_weights"),
    (TerminationCfg, {"episode_length_s": 0.0}, "termination.episode_length_s"),
    (TerminationCfg, {"roll_limit": -0.2}, "termination.roll_limit"),
    (TerminationCfg, {"base_height": True}, "termination.base_height"),
    (RandomizationCfg, {"friction_range": (2.0, 0.25)}, "randomization.friction_range"),
    (RandomizationCfg, {"randomize_friction": 1}, "randomization.randomize_friction"),
    (RandomizationCfg, {"push_interval_s": -3.0}, "randomization.push_interval_s"),
    (RandomizationCfg, {"payload_range": (-0.1, 0.1)}, "randomization.payload_range"),
    (ResetCfg, {"joint_pos_scale_range": (1.2, 0.8)}, "reset.joint_pos_scale_range"),
    (ResetCfg, {"base_height": 0.0}, "reset.base_height"),
    (CommandsCfg, {"ee": VelocityCommandCfg()}, "commands.ee"),
]


@pytest.mark.parametrize(("cls", "changes", "field_name"), BAD_VALUES,
                         ids=[f"{c.__name__}-{n}" for c, _, n in BAD_VALUES])
def test_bad_values_name_the_field(cls: type, changes: dict[str, Any], field_name: str) -> None:
    """A wrong type, an inverted or empty range, or a negative count or time raises naming the dotted field."""
    with pytest.raises(ConfigError, match=field_name.replace("[", r"\[").replace("]", r"\]")):
        cls(**changes)


def test_env_cfg_fields(sim_urdf: str) -> None:
    """EnvCfg checks its own fields and the types of its sections."""
    with pytest.raises(ConfigError, match="history_length"):
        EnvCfg(history_length=-1)
    with pytest.raises(ConfigError, match="control"):
        EnvCfg(control=TerminationCfg())


def test_configs_are_frozen(sim_urdf: str) -> None:
    """Assigning to any config raises; lists are stored as tuples."""
    cfg = EnvCfg()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.history_length = 5  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.commands.ee.l_range = (0.1, 0.2)  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.rewards.survive = 0.0  # type: ignore[misc]
    control = ControlCfg(arm_delta_range=[2.1, 1.0, 1.0, 2.1, 1.7, 2.1])  # type: ignore[arg-type]
    assert isinstance(control.arm_delta_range, tuple)


def test_episode_length_in_steps(sim_urdf: str) -> None:
    """20 s at 50 Hz is 1000 steps, 10 s is 500; 3 s periods are 150 steps."""
    cfg = EnvCfg()
    assert cfg.policy_dt == pytest.approx(0.02)
    assert cfg.max_episode_length == 1000
    assert cfg.replace(termination=TerminationCfg(episode_length_s=10.0)).max_episode_length == 500
    assert cfg.velocity_resampling_steps == 150
    assert cfg.push_interval_steps == 150


def test_defaults_follow_the_documented_values(sim_urdf: str) -> None:
    """Spot checks of the defaults against the spec."""
    cfg = EnvCfg()
    assert cfg.control.action_scale == (0.45,) * 12 + (2.1, 1.0, 1.0, 2.1, 1.7, 2.1)
    assert cfg.control.action_delay == 2
    assert cfg.commands.ee.frame_height == 0.53
    assert cfg.commands.ee.p_range == pytest.approx((-2 * math.pi / 5, math.pi / 5))
    assert cfg.rewards.sphere_error_weights == pytest.approx((2.0, 0.5305, 0.2653), abs=1e-4)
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
