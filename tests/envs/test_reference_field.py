"""The authors' released field as a task ground (``--env.sim.terrain.kind reference``): the config checks, the
command line, the evaluation grounds and where the robots spawn."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from confcheck import ConfigError
from legged_manip.envs.config import CurriculumCfg, EnvCfg, ResetCfg
from legged_manip.evaluate.drive import evaluation_env_cfg
from legged_manip.sim.config import SimCfg, TerrainCfg
from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

REFERENCE = TerrainCfg(kind="reference", size=(15.0, 16.0))
"""The authors' 15 m along x (strip x in [-7.5, -2.5], ledge at -2.5), 16 m along y; one octave on 0.05 m."""


def _on(cfg: EnvCfg, terrain: TerrainCfg) -> EnvCfg:
    return dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, terrain=terrain))


def test_spawn_band_must_lie_on_the_strip() -> None:
    # Farthest base: 1.25 + 0.5 = 1.75 m behind the ledge; the 5 m strip less the 1 m edge margin leaves 4 m
    EnvCfg(sim=SimCfg(terrain=REFERENCE))
    with pytest.raises(ConfigError, match=r"^--env\.reset\.ledge-distance-range: \(0\.5, 4\.0\) plus the xy "
                                          r"perturbation puts bases up to 4\.5 m behind the ledge, more than the 4 m"):
        EnvCfg(sim=SimCfg(terrain=REFERENCE), reset=ResetCfg(ledge_distance_range=(0.5, 4.0)))
    with pytest.raises(ConfigError, match=r"^--env\.reset\.ledge-distance-range"):
        EnvCfg(sim=SimCfg(terrain=dataclasses.replace(REFERENCE, strip_length=2.5)))
    EnvCfg(sim=SimCfg(terrain=TerrainCfg(kind="rough")), reset=ResetCfg(ledge_distance_range=(0.5, 40.0)))
    with pytest.raises(ConfigError, match=r"^--env\.curriculum\.enabled: needs rough ground"):
        EnvCfg(sim=SimCfg(terrain=REFERENCE), curriculum=CurriculumCfg(enabled=True))


def test_kind_reference_from_the_command_line() -> None:
    import tyro

    from legged_manip.train import TrainArgs

    args = tyro.cli(TrainArgs, default=TrainArgs(env=widow_go1_env_cfg()),
                    args=["--env.sim.terrain.kind", "reference", "--env.sim.terrain.strip-length", "6"])
    terrain = args.env.sim.terrain
    assert terrain.kind == "reference" and terrain.ledge_x() == -14.0  # -40 / 2 + 6


def test_evaluations_run_on_the_reference_field() -> None:
    # play passes the run's kind to evaluation_env_cfg, so a run trained on the reference field plays on it
    cfg = evaluation_env_cfg(_on(widow_go1_env_cfg(), REFERENCE), num_envs=2, device="cpu", seed=0,
                             terrain="reference")
    assert cfg.sim.terrain == REFERENCE
    rough = evaluation_env_cfg(widow_go1_env_cfg(), num_envs=2, device="cpu", seed=0, terrain="reference")
    assert rough.sim.terrain.kind == "reference" and rough.sim.terrain.levels == 1


@pytest.mark.slow  # builds the simulator
def test_robots_spawn_on_the_strip_just_before_the_ledge() -> None:
    """Origins at x ~ U[-3.75, -3.0] plus U[-0.5, 0.5]: bases 0-1.75 m before the ledge, on the raised strip, with
    flat ground 1.75 m ahead of every one of them; y spread over the field (|y| <= 8 - 6 + 0.5)."""
    from legged_manip.envs.widow_go1_env import WidowGo1Env

    cfg = _on(widow_go1_env_cfg(num_envs=16), REFERENCE)
    env = WidowGo1Env(cfg)
    xy, z = env.sim.root_pos[:, :2].cpu(), env.sim.root_pos[:, 2].cpu()
    assert torch.all((xy[:, 0] >= -4.25) & (xy[:, 0] <= -2.5)), xy
    assert torch.all(xy[:, 1].abs() <= 2.5) and float(xy[:, 1].std()) > 0.5, xy
    terrain = env.sim.terrain
    # base_height above the highest ground under the base and the four nominal feet
    feet = env._nominal_feet_xy.cpu()
    ground = terrain.height_at((xy.unsqueeze(1) + feet).to(env.device)).cpu()
    torch.testing.assert_close(z, ground.amax(-1) + cfg.reset.base_height)
    assert torch.all(ground.amax(-1) > 0.0)  # on the strip, above the flat ground
    ahead = xy + torch.tensor([1.75 + 0.05, 0.0])
    assert torch.all(terrain.height_at(ahead.to(env.device)) == 0.0)
    obs, _, dones, _ = env.step(torch.zeros(16, env.num_actions))
    assert not torch.any(dones) and torch.isfinite(obs["policy"]).all()
