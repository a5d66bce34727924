"""Domain-randomization sampling, the privileged observation, and push velocities."""

from __future__ import annotations

import torch

from legged_manip.envs.config import RandomizationCfg
from legged_manip.envs.observations import obs_layouts
from legged_manip.envs.randomization import privileged_obs, push_velocities, sample_randomization
from legged_manip.robot import widow_go1

ROBOT = widow_go1()
"""The robot of the default task."""
PRIVILEGED_LAYOUT = obs_layouts(ROBOT).privileged



def gen(seed: int = 0) -> torch.Generator:
    """A CPU generator with a fixed seed."""
    return torch.Generator().manual_seed(seed)


def test_sample_ranges_and_shapes() -> None:
    """Every item lies in its range, with the documented shapes."""
    s = sample_randomization(RandomizationCfg(), 500, ROBOT.num_actuated, gen(), "cpu")
    assert s.friction.shape == (500,) and s.com_offset.shape == (500, 3) and s.motor_strength.shape == (500, 18)
    assert ((s.friction >= 0.25) & (s.friction <= 2.0)).all()
    assert ((s.added_mass >= -0.5) & (s.added_mass <= 2.5)).all()
    assert (s.com_offset.abs() <= 0.15).all()
    assert ((s.payload >= 0.0) & (s.payload <= 0.1)).all()
    assert ((s.motor_strength >= 0.7) & (s.motor_strength <= 1.3)).all()
    assert s.friction.std() > 0.1  # actually random


def test_switches_give_nominal_values_and_keep_other_items() -> None:
    """An item switched off takes its nominal value; the other items are unchanged for the same seed."""
    on = sample_randomization(RandomizationCfg(), 50, ROBOT.num_actuated, gen(3), "cpu")
    off = sample_randomization(RandomizationCfg(randomize_friction=False, randomize_motor_strength=False,
                                                randomize_payload=False), 50, ROBOT.num_actuated, gen(3), "cpu",
                               nominal_friction=0.8)
    assert (off.friction == 0.8).all()
    assert (off.motor_strength == 1.0).all()
    assert (off.payload == 0.0).all()
    torch.testing.assert_close(off.added_mass, on.added_mass)
    torch.testing.assert_close(off.com_offset, on.com_offset)
    all_off = sample_randomization(RandomizationCfg(randomize_added_mass=False, randomize_com_offset=False), 5,
                                   ROBOT.num_actuated, gen(), "cpu")
    assert (all_off.added_mass == 0.0).all() and (all_off.com_offset == 0.0).all()


def test_privileged_obs_layout() -> None:
    """e_t puts each item in its named slice, motor strength as strength - 1."""
    s = sample_randomization(RandomizationCfg(), 4, ROBOT.num_actuated, gen(), "cpu")
    e = privileged_obs(s, PRIVILEGED_LAYOUT)
    assert e.shape == (4, 24)
    parts = PRIVILEGED_LAYOUT.split(e)
    torch.testing.assert_close(parts["added_mass"][:, 0], s.added_mass)
    torch.testing.assert_close(parts["com_offset"], s.com_offset)
    torch.testing.assert_close(parts["payload"][:, 0], s.payload)
    torch.testing.assert_close(parts["friction"][:, 0], s.friction)
    torch.testing.assert_close(parts["motor_strength"], s.motor_strength - 1.0)


def test_push_velocities_scaled_for_standing_envs() -> None:
    """U[-0.5, 0.5] per axis, x 2.5 where the velocity command is zero."""
    cfg = RandomizationCfg()
    zero = torch.tensor([True, False] * 200)
    v = push_velocities(cfg, 400, zero, gen(5))
    base = push_velocities(cfg, 400, torch.zeros(400, dtype=torch.bool), gen(5))
    torch.testing.assert_close(v[zero], 2.5 * base[zero])
    torch.testing.assert_close(v[~zero], base[~zero])
    assert (base.abs() <= 0.5).all()
