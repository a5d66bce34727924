"""The fractal terrain keeps both octaves of the paper's noise (no sampling on the finest lattice); the authors'
released field (kind reference) is flat ahead of its ledge and raw noise on its strip."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from confcheck import ConfigError
from legged_manip.sim.config import SimCfg, TerrainCfg
from legged_manip.sim.terrain import TerrainSampler, fractal_heights, ledge_column


def test_finest_octave_is_present() -> None:
    # Octave 2 has amplitude 0.15 * 0.25 = 0.0375 m, its [0, 1] remapped value has a std of about 0.15, so its
    # layer should vary by a few millimetres; sampled on its own lattice points it would be exactly 0.
    cfg = TerrainCfg(size=(6.0, 6.0), octaves=2, horizontal_scale=0.025)  # the paper's two octaves
    two = fractal_heights(cfg)
    one = fractal_heights(dataclasses.replace(cfg, octaves=1))  # same gradients for octave 1 (drawn first)
    layer = two - one
    assert float(np.std(layer)) > 2e-3
    assert float(np.abs(layer).max()) < 0.0375


def test_grid_must_resolve_the_finest_octave() -> None:
    with pytest.raises(ConfigError, match=r"^--env\.sim\.terrain\.horizontal-scale: 0\.05 must be <= 0\.025"):
        SimCfg(terrain=TerrainCfg(horizontal_scale=0.05, octaves=2))
    SimCfg(terrain=TerrainCfg(horizontal_scale=0.05, octaves=1))  # 0.1 m cells: two samples per cell
    SimCfg(terrain=TerrainCfg(horizontal_scale=0.025, octaves=2))
    with pytest.raises(ConfigError, match=r"^--env\.sim\.terrain\.kind: 'hilly' is not one of"):
        SimCfg(terrain=TerrainCfg(kind="hilly"))


AUTHORS = TerrainCfg(kind="reference", size=(15.0, 10.0), octaves=2, horizontal_scale=0.025)
"""The authors' field along x (15 m, strip 5 m, two octaves on the 0.025 m grid), cut to 10 m along y."""


def test_reference_field_is_flat_ahead_of_the_ledge_and_raised_on_the_strip() -> None:
    # x of column i is -7.5 + 0.025 i: the ledge at -7.5 + 5 = -2.5 is column 200, as in the authors' heights[200:]
    assert AUTHORS.ledge_x() == -2.5 and ledge_column(AUTHORS) == 200
    h = fractal_heights(AUTHORS)  # kind reference: the same function the simulator calls
    assert h.shape == (401, 601) and h.dtype == np.float32
    np.testing.assert_array_equal(h[:, 200:], 0.0)  # exactly flat from the ledge on
    strip = h[:, :200]
    # Raw noise, not shifted: each octave adds amp_k (n + 1) / 2 with n in [-1, 1], so heights lie in
    # [0, 0.15 + 0.0375] and average 0.15 / 2 + 0.0375 / 2 = 0.09375 (the authors measured 0.02-0.17, mean 0.094)
    assert strip.min() > 0.0 and strip.max() < 0.1875
    assert float(strip.mean()) == pytest.approx(0.09375, abs=0.005)
    assert float(strip.std()) > 0.015  # rough, not a raised plateau
    # The strip is the rough ground's noise without its zero-mean shift (same seed, same gradients)
    shift = strip - fractal_heights(dataclasses.replace(AUTHORS, kind="rough"))[:, :200]
    np.testing.assert_allclose(shift, float(shift.mean()), atol=1e-6)
    assert float(shift.mean()) == pytest.approx(float(strip.mean()), rel=0.01)


def test_ledge_height_at_the_border() -> None:
    # Walking forward across x = -2.5 the ground drops from the last strip column (x = -2.525) to 0 over one cell
    h = fractal_heights(AUTHORS)
    sampler = TerrainSampler(torch.as_tensor(h), (7.5, 5.0))
    ys = torch.linspace(-4.0, 4.0, 9)
    behind = sampler.height_at(torch.stack((torch.full_like(ys, -2.525), ys), -1))
    ahead = sampler.height_at(torch.stack((torch.full_like(ys, -2.49), ys), -1))
    iy = torch.round((ys + 5.0) / 0.025).long()  # the grid rows of these y
    np.testing.assert_allclose(behind.numpy(), h[iy.numpy(), 199], atol=1e-6)
    assert torch.all(ahead == 0.0)
    ledge = h[:, 199]  # the drop along the whole border: up to 0.1875 m, about 0.094 m on average
    assert ledge.min() > 0.0 and ledge.max() < 0.1875 and float(ledge.mean()) == pytest.approx(0.094, abs=0.02)


def test_reference_field_on_the_default_grid() -> None:
    # Our 40 m field: strip x in [-20, -15], ledge at -15 (column 5 / 0.05 = 100), flat for the 35 m ahead; one
    # octave of 0.15 m averages 0.075 m
    cfg = TerrainCfg(kind="reference")
    assert cfg.ledge_x() == -15.0 and ledge_column(cfg) == 100
    h = fractal_heights(dataclasses.replace(cfg, size=(40.0, 8.0)))
    np.testing.assert_array_equal(h[:, 100:], 0.0)
    assert float(h[:, :100].mean()) == pytest.approx(0.075, abs=0.005) and float(h[:, :100].min()) >= 0.0


def test_reference_config_checks_name_the_flags() -> None:
    with pytest.raises(ConfigError, match=r"^--env\.sim\.terrain\.levels: 3; kind 'reference'"):
        SimCfg(terrain=TerrainCfg(kind="reference", levels=3))
    with pytest.raises(ConfigError, match=r"^--env\.sim\.terrain\.strip-length: 15\.0 must be < the field's 15 m"):
        SimCfg(terrain=TerrainCfg(kind="reference", size=(15.0, 20.0), strip_length=15.0))
    with pytest.raises(ConfigError, match=r"^--env\.sim\.terrain\.strip-length"):
        SimCfg(terrain=TerrainCfg(kind="reference", strip_length=0.0))
    SimCfg(terrain=TerrainCfg(kind="rough", size=(15.0, 20.0), strip_length=15.0))  # only the reference field's
