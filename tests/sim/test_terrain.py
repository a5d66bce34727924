"""The fractal terrain keeps both octaves of the paper's noise (no sampling on the finest lattice)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from confcheck import ConfigError
from legged_manip.sim.config import SimCfg, TerrainCfg
from legged_manip.sim.terrain import fractal_heights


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
