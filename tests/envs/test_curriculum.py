"""Terrain curriculum: the rows of rising roughness, the promotion rule by hand, the config checks, the spawn rows."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from confcheck import ConfigError
from legged_manip.envs.config import CurriculumCfg, EnvCfg
from legged_manip.envs.curriculum import update_levels
from legged_manip.sim.config import SimCfg, TerrainCfg
from legged_manip.sim.terrain import fractal_heights, level_centre_y, level_scale
from legged_manip.tasks.registry import get_task

FIVE_ROWS = TerrainCfg(kind="rough", size=(10.0, 20.0), levels=5, level_blend=1.0)
"""Rows of 4 m along y: centres -8, -4, 0, 4, 8 m; plateaus 3 m wide, 1 m blends."""


def test_level_scale_by_hand() -> None:
    """Scale k / 4 on row k's plateau, linear across a 1 m blend, 1 everywhere with one level."""
    y = np.array([-9.0, -8.0, -6.5, -6.0, -5.5, 0.0, 1.4, 6.0, 9.9])
    # -9, -8: row 0 plateau [-9.5, -6.5]; -6.0: middle of the blend to row 1 -> 0.125; -5.5: row 1 plateau start
    expected = np.array([0.0, 0.0, 0.0, 0.125, 0.25, 0.5, 0.5, 0.875, 1.0])
    np.testing.assert_allclose(level_scale(FIVE_ROWS, y), expected, atol=1e-12)
    np.testing.assert_allclose(level_scale(dataclasses.replace(FIVE_ROWS, levels=1), y), 1.0)
    assert [level_centre_y(FIVE_ROWS, k) for k in range(5)] == [-8.0, -4.0, 0.0, 4.0, 8.0]


def test_rows_of_the_heightfield_rise_in_roughness() -> None:
    """Row 0 is flat, the last row has the roughness of the one-level ground, the middle row half of it."""
    full = fractal_heights(dataclasses.replace(FIVE_ROWS, levels=1))
    rows = fractal_heights(FIVE_ROWS)
    ys = np.linspace(-10.0, 10.0, rows.shape[0])

    def spread(h: np.ndarray, lo: float, hi: float) -> float:
        band = h[(ys > lo) & (ys < hi)]
        return float(band.std())

    assert spread(rows, -9.5, -6.5) == 0.0
    assert spread(rows, 6.5, 9.5) == pytest.approx(spread(full, 6.5, 9.5), rel=1e-5)
    assert spread(rows, -1.5, 1.5) == pytest.approx(0.5 * spread(full, -1.5, 1.5), rel=1e-5)


def test_update_levels_by_hand() -> None:
    """Six envs, one per case; levels stay in [0, 4]."""
    cfg = CurriculumCfg(enabled=True, promote_ratio=0.5, demote_ratio=0.25, min_commanded_distance=1.0)
    levels = torch.tensor([2, 2, 2, 2, 4, 0])
    ended = torch.tensor([True, True, True, True, True, False])
    fell = torch.tensor([False, True, False, False, False, False])
    walked = torch.tensor([6.0, 6.0, 1.0, 0.1, 9.0, 0.0])
    commanded = torch.tensor([10.0, 10.0, 10.0, 0.5, 10.0, 10.0])
    # 0: 0.6 >= 0.5 -> up; 1: fell -> down; 2: 0.1 < 0.25 -> down; 3: commanded 0.5 m < 1 m -> kept;
    # 4: up, but already on the top row; 5: its episode goes on -> kept
    new = update_levels(levels, ended, fell, walked, commanded, cfg, num_levels=5)
    assert new.tolist() == [3, 1, 1, 2, 4, 0]
    # Between the two ratios nothing changes; a fall on row 0 stays on row 0
    mid = update_levels(torch.tensor([2, 0]), torch.tensor([True, True]), torch.tensor([False, True]),
                        torch.tensor([4.0, 0.0]), torch.tensor([10.0, 10.0]), cfg, num_levels=5)
    assert mid.tolist() == [2, 0]


def test_curriculum_config_checks_name_the_flags() -> None:
    """A curriculum needs rough ground with rows; starting rows must exist; demotion must not exceed promotion."""
    on = CurriculumCfg(enabled=True)
    with pytest.raises(ConfigError, match=r"--env\.curriculum\.enabled: needs rough ground"):
        EnvCfg(sim=SimCfg(terrain=TerrainCfg(kind="rough")), curriculum=on)
    with pytest.raises(ConfigError, match=r"--env\.curriculum\.enabled"):
        EnvCfg(sim=SimCfg(terrain=TerrainCfg(kind="flat", levels=4)), curriculum=on)
    with pytest.raises(ConfigError, match=r"--env\.curriculum\.initial-max-level: 4 must be < "):
        EnvCfg(sim=SimCfg(terrain=TerrainCfg(levels=4)), curriculum=CurriculumCfg(enabled=True, initial_max_level=4))
    with pytest.raises(ConfigError, match=r"--env\.curriculum\.demote-ratio: 0\.6 must be <= promote_ratio"):
        CurriculumCfg(enabled=True, demote_ratio=0.6, promote_ratio=0.5).cross_checks("env.curriculum")
    with pytest.raises(ConfigError, match=r"--env\.sim\.terrain\.level-blend"):
        EnvCfg(sim=SimCfg(terrain=TerrainCfg(levels=20, level_blend=3.0)))


@pytest.mark.slow  # builds the simulator
def test_envs_spawn_on_the_row_of_their_level() -> None:
    """With the curriculum on, each env starts on the plateau of its row; the log reports the mean level."""
    base = get_task("widow_go1").env_cfg_factory(num_envs=4, device="cpu")
    terrain = dataclasses.replace(base.sim.terrain, size=(14.0, 20.0), levels=5, level_blend=1.0)
    cfg = dataclasses.replace(base, sim=dataclasses.replace(base.sim, terrain=terrain),
                              curriculum=CurriculumCfg(enabled=True, initial_max_level=4))
    from legged_manip.envs.widow_go1_env import WidowGo1Env

    env = WidowGo1Env(cfg)
    levels = env.terrain_levels.clone()
    assert levels.min() >= 0 and levels.max() <= 4
    centres = torch.tensor([level_centre_y(terrain, k) for k in range(5)])
    y = env.sim.root_pos[:, 1]
    # plateau half width 1.5 m plus the reset's xy perturbation of up to 0.5 m
    assert torch.all((y - centres[levels]).abs() <= 2.0 + 1e-5), (y, levels)
    env.episode_log_interval = 1
    _, _, _, extras = env.step(torch.zeros(4, env.num_actions))
    assert float(extras["log"]["Curriculum/mean_level"]) == pytest.approx(float(env.terrain_levels.float().mean()))
    # The levels travel in checkpoints: restored when they fit, ignored when the env count differs
    saved = env.state_dict()
    assert bool(saved["curriculum"])
    env.terrain_levels.zero_()
    assert env.load_state_dict({"terrain_levels": torch.tensor([4, 3, 2, 1])})
    assert env.terrain_levels.tolist() == [4, 3, 2, 1]
    assert not env.load_state_dict({"terrain_levels": torch.tensor([1, 1])})
    assert not env.load_state_dict({})
    assert env.terrain_levels.tolist() == [4, 3, 2, 1]
    # A run without a curriculum saves all rows 0: not taken, flagged or (an older checkpoint) not
    assert not env.load_state_dict({"terrain_levels": torch.zeros(4, dtype=torch.long),
                                    "curriculum": torch.tensor(False)})
    assert not env.load_state_dict({"terrain_levels": torch.zeros(4, dtype=torch.long)})
    assert not env.load_state_dict({"terrain_levels": torch.tensor([1, 0, 0, 0]), "curriculum": torch.tensor(False)})
    assert env.terrain_levels.tolist() == [4, 3, 2, 1]
    assert env.load_state_dict({"terrain_levels": torch.zeros(4, dtype=torch.long), "curriculum": torch.tensor(True)})
    assert env.terrain_levels.tolist() == [0, 0, 0, 0]
    env.load_state_dict(saved)
    assert env.terrain_levels.tolist() == saved["terrain_levels"].tolist()
