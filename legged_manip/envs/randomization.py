"""Domain randomization: per-env physical parameters drawn once at creation, the privileged observation built
from them, and the velocities of random pushes.

Every item is drawn for every env whether it is switched on or not, so switching one item off never changes
the values another item gets from the same generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from legged_manip.envs.config import RandomizationCfg
from legged_manip.envs.observations import Layout
from legged_manip.math_utils import sample_uniform

PUSH_DIM = 2
"""Components set by a push: base v_x and v_y in the world [m/s]."""


@dataclass(kw_only=True)
class RandomizationSample:
    """Randomized parameters of N envs."""

    friction: torch.Tensor
    """Friction coefficient of the robot's contacts (N,)."""
    added_mass: torch.Tensor
    """Mass added to the base (N,) [kg]."""
    com_offset: torch.Tensor
    """Base centre-of-mass offset (N, 3) [m] in the base frame."""
    payload: torch.Tensor
    """Mass added at the end effector (N,) [kg]."""
    motor_strength: torch.Tensor
    """Factor on each driven joint's action offset (N, 18), policy order."""


def sample_randomization(cfg: RandomizationCfg, n: int, num_actuated: int, generator: torch.Generator | None,
                         device: torch.device | str, nominal_friction: float = 1.0) -> RandomizationSample:
    """Draw the randomized parameters of ``n`` envs; a switched-off item takes its nominal value.

    Nominal values: friction ``nominal_friction`` (the terrain's), added mass 0, CoM offset 0, payload 0,
    motor strength 1.

    Args:
        cfg: Randomization settings.
        n: Number of envs.
        num_actuated: Number of driven joints (motor strength is per joint).
        generator: Source of randomness on ``device``.
        device: Device of the returned tensors.
        nominal_friction: Friction coefficient used when friction is not randomized.
    """
    friction = sample_uniform(*cfg.friction_range, (n,), generator, device)
    added_mass = sample_uniform(*cfg.added_mass_range, (n,), generator, device)
    com_offset = sample_uniform(*cfg.com_offset_range, (n, 3), generator, device)
    payload = sample_uniform(*cfg.payload_range, (n,), generator, device)
    motor_strength = sample_uniform(*cfg.motor_strength_range, (n, num_actuated), generator, device)
    return RandomizationSample(
        friction=friction if cfg.randomize_friction else torch.full_like(friction, nominal_friction),
        added_mass=added_mass if cfg.randomize_added_mass else torch.zeros_like(added_mass),
        com_offset=com_offset if cfg.randomize_com_offset else torch.zeros_like(com_offset),
        payload=payload if cfg.randomize_payload else torch.zeros_like(payload),
        motor_strength=motor_strength if cfg.randomize_motor_strength else torch.ones_like(motor_strength),
    )


def privileged_obs(sample: RandomizationSample, layout: Layout) -> torch.Tensor:
    """The privileged extrinsics e_t (N, 24) in ``layout``'s order (the robot's ``obs_layouts(robot).privileged``;
    motor strength as strength - 1)."""
    return layout.assemble(
        {
            "added_mass": sample.added_mass,
            "com_offset": sample.com_offset,
            "payload": sample.payload,
            "friction": sample.friction,
            "motor_strength": sample.motor_strength - 1.0,
        }
    )


def push_velocities(cfg: RandomizationCfg, n: int, vel_cmd_zero_mask: torch.Tensor,
                    generator: torch.Generator | None) -> torch.Tensor:
    """Base horizontal velocities set by a push (n, 2) [m/s]: U(push_vel_range) per axis, x push_standing_scale
    for envs commanded to stand still.

    Args:
        cfg: Randomization settings.
        n: Number of envs.
        num_actuated: Number of driven joints (motor strength is per joint).
        vel_cmd_zero_mask: Envs whose velocity command is zero (n,) bool (``commands.is_zero_command``).
        generator: Source of randomness on the mask's device.
    """
    vel = sample_uniform(*cfg.push_vel_range, (n, PUSH_DIM), generator, vel_cmd_zero_mask.device)
    scale = 1.0 + (cfg.push_standing_scale - 1.0) * vel_cmd_zero_mask.to(vel.dtype)  # (n,)
    return vel * scale.unsqueeze(-1)
