"""The declared bounds of the evaluation configs: every one is declared, and a bad value names what a user types."""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import Any

import pytest

from confcheck import MARKERS, ConfigError
from legged_manip.evaluate.baseline import IKBaselineCfg
from legged_manip.evaluate.checks import deferred_checks, field_names, field_paths
from legged_manip.evaluate.kinematics import IKCfg
from legged_manip.evaluate.pickup import PICKUP_FLAGS, PickupCfg
from legged_manip.evaluate.tags import TagCfg, TargetPathCfg
from legged_manip.evaluate.teleop import TeleopCfg
from legged_manip.evaluate.trials import GripperCfg

CONFIGS = (GripperCfg, IKCfg, IKBaselineCfg, PickupCfg, TagCfg, TargetPathCfg, TeleopCfg)

BOUNDS = {"GripperCfg": 4, "IKCfg": 5, "IKBaselineCfg": 2, "PickupCfg": 6, "TagCfg": 5, "TargetPathCfg": 3,
          "TeleopCfg": 11}
"""Fields with declared bounds per config (each one a check of the former ``__post_init__``)."""


def _bounded_fields(cls: type) -> list[str]:
    hints = typing.get_type_hints(cls, include_extras=True)
    return [f.name for f in dataclasses.fields(cls)
            if any(isinstance(m, MARKERS) for m in getattr(hints[f.name], "__metadata__", ()))]


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_every_bound_is_declared_and_the_defaults_pass(cls: type) -> None:
    assert len(_bounded_fields(cls)) == BOUNDS[cls.__name__]
    cls()


@pytest.mark.parametrize(("build", "message"), [
    (lambda: GripperCfg(tolerance=0.0), r"^gripper\.tolerance: 0\.0 is outside the allowed range \(0\.0, 1\.0\]$"),
    (lambda: GripperCfg(dwell_s=-0.1), r"^gripper\.dwell_s: -0\.1 is outside the allowed range \[0\.0, 3600\.0\]$"),
    (lambda: GripperCfg(time_limit_s=0.0), r"^gripper\.time_limit_s: 0\.0 is outside the allowed range \(0\.0, "),
    (lambda: GripperCfg(closed_margin=1.0), r"^gripper\.closed_margin: 1\.0 is outside the allowed range \[0\.0, "),
    (lambda: IKCfg(damping=0.0), r"^ik\.damping: 0\.0 is outside the allowed range \(0\.0, 10\.0\]$"),
    (lambda: IKCfg(max_step=4.0), r"^ik\.max_step: 4\.0 is outside the allowed range \(0\.0, 3\.14"),
    (lambda: IKCfg(tolerance=1.5), r"^ik\.tolerance: 1\.5 is outside the allowed range \(0\.0, 1\.0\]$"),
    (lambda: IKCfg(max_iters=0), r"^ik\.max_iters: 0 is outside the allowed range \[1, 100000\]$"),
    (lambda: IKCfg(iters_per_step=2.0), r"^ik\.iters_per_step: expected an int, got float 2\.0$"),
    (lambda: IKBaselineCfg(integral_gain=-1.0), r"^baseline\.integral_gain: -1\.0 is outside the allowed range \[0\.0"),
    (lambda: IKBaselineCfg(integral_limit=11.0), r"^baseline\.integral_limit: 11\.0 is outside the allowed range "),
    (lambda: PickupCfg(trials=0), r"^--trials: 0 is outside the allowed range \[1, 100000\]$"),
    (lambda: PickupCfg(seed=-1), r"^--seed: -1 is outside the allowed range \[0, "),
    (lambda: PickupCfg(settle_s=-1.0), r"^pickup\.settle_s: -1\.0 is outside the allowed range \[0\.0, 3600\.0\]$"),
    (lambda: PickupCfg(ramp_s=4000.0), r"^pickup\.ramp_s: 4000\.0 is outside the allowed range \[0\.0, 3600\.0\]$"),
    (lambda: PickupCfg(home_sphere=(0.5, 0.0, 4.0)), r"^pickup\.home_sphere\[2\]: 4\.0 is outside the allowed range"),
    (lambda: PickupCfg(home_sphere=(0.5, 0.0)), r"^pickup\.home_sphere: expected 3 values, got 2"),
    (lambda: PickupCfg(fall_tilt=0.0), r"^pickup\.fall_tilt: 0\.0 is outside the allowed range \(0\.0, 3\.14"),
    (lambda: TagCfg(rate_hz=0.0), r"^tags\.rate_hz: 0\.0 is outside the allowed range \(0\.0, 1000\.0\]$"),
    (lambda: TagCfg(offset=(0.0, 0.0, 11.0)), r"^tags\.offset\[2\]: 11\.0 is outside the allowed range \[-10\.0, "),
    (lambda: TagCfg(tag_separation=-0.1), r"^tags\.tag_separation: -0\.1 is outside the allowed range \[0\.0, "),
    (lambda: TagCfg(noise_std=-0.1), r"^tags\.noise_std: -0\.1 is outside the allowed range \[0\.0, 10\.0\]$"),
    (lambda: TagCfg(latency_s=61.0), r"^tags\.latency_s: 61\.0 is outside the allowed range \[0\.0, 60\.0\]$"),
    (lambda: TargetPathCfg(center=(6.0, 0.0, 0.0)), r"^target\.center\[0\]: 6\.0 is outside the allowed range"),
    (lambda: TargetPathCfg(radius=-1.0), r"^target\.radius: -1\.0 is outside the allowed range \[0\.0, 5\.0\]$"),
    (lambda: TargetPathCfg(period_s=0.0), r"^target\.period_s: 0\.0 is outside the allowed range \(0\.0, "),
    (lambda: TeleopCfg(l_step=0.0), r"^teleop\.l_step: 0\.0 is outside the allowed range \(0\.0, 10\.0\]$"),
    (lambda: TeleopCfg(yaw_rate_step=11.0), r"^teleop\.yaw_rate_step: 11\.0 is outside the allowed range"),
    (lambda: TeleopCfg(vx_range=(1.0, 0.0)), r"^teleop\.vx_range: inverted range \(1\.0, 0\.0\); min must be <= max$"),
    (lambda: TeleopCfg(p_range=(-11.0, 0.0)), r"^teleop\.p_range\[0\]: -11\.0 is outside the allowed range \[-10\.0, "),
    (lambda: TeleopCfg(home=(0.0, 0.0, math.inf)), r"^teleop\.home\[2\]: expected a finite number, got inf$"),
])
def test_a_bad_value_names_the_field_and_the_range(build: Any, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        build()


def test_the_boundaries_that_are_allowed_still_pass() -> None:
    GripperCfg(tolerance=1.0, dwell_s=0.0, time_limit_s=3600.0, closed_margin=0.0)
    IKCfg(damping=10.0, max_step=math.pi, tolerance=1.0, max_iters=1, iters_per_step=100000)
    IKBaselineCfg(integral_gain=0.0, integral_limit=10.0)
    PickupCfg(trials=1, seed=2**63 - 1, settle_s=0.0, ramp_s=3600.0, home_sphere=(math.pi, -math.pi, 0.0),
              fall_tilt=math.pi)
    TagCfg(rate_hz=1000.0, offset=(-10.0, 10.0, 0.0), tag_separation=0.0, noise_std=10.0, latency_s=60.0)
    TargetPathCfg(center=(-5.0, 5.0, 0.0), radius=0.0, period_s=3600.0)
    TeleopCfg(l_step=10.0, vx_range=(0.5, 0.5), y_range=(-10.0, 10.0), home=(-10.0, 10.0, 0.0))


def test_parts_built_for_a_pickup_config_are_named_by_its_flags_or_paths() -> None:
    with deferred_checks():
        gripper = GripperCfg(tolerance=-1.0)  # checked by the PickupCfg below
        with pytest.raises(ConfigError, match=r"^--tolerance: -1\.0 is outside"):
            PickupCfg(gripper=gripper)
        with pytest.raises(ConfigError, match=r"^pickup\.gripper\.closed_margin: 1\.0 is outside"):
            PickupCfg(gripper=GripperCfg(closed_margin=1.0))
        with pytest.raises(ConfigError, match=r"^--ik-tolerance: 0\.0 is outside"):
            PickupCfg(baseline=IKBaselineCfg(ik=IKCfg(tolerance=0.0)))
        with pytest.raises(ConfigError, match=r"^pickup\.baseline\.ik\.damping: 0\.0 is outside"):
            PickupCfg(baseline=IKBaselineCfg(ik=IKCfg(damping=0.0)))
    with pytest.raises(ConfigError, match=r"^gripper\.tolerance"):  # outside the block, a part checks itself
        GripperCfg(tolerance=-1.0)


def test_pickup_flags_name_real_fields() -> None:
    assert set(PICKUP_FLAGS) <= set(field_paths(PickupCfg()))
    name = field_names("pickup", PICKUP_FLAGS)
    assert name("pickup.gripper.tolerance") == "--tolerance" and name("pickup.trials") == "--trials"
    assert name("pickup.home_sphere[1]") == "pickup.home_sphere[1]"  # no flag of its own: the dotted path
    assert name("pickup.baseline.ik.tolerance") == "--ik-tolerance"
    assert name("gripper.tolerance") == "gripper.tolerance"  # not below the root: the path as it is
