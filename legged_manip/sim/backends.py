"""The simulation backend a config names (``--env.sim.backend``): Newton on a Warp device, or MuJoCo C on CPU threads.

Both give the task the same interface (:class:`~legged_manip.sim.views.StateViews` plus stepping, resets,
randomization and contacts); the env builds its simulation here and never learns which one runs.
"""

from __future__ import annotations

from typing import Any

from legged_manip.robot import RobotDescription
from legged_manip.sim.config import SimCfg


def build_sim(cfg: SimCfg, robot: RobotDescription | None = None) -> Any:
    """The simulation of ``cfg`` (``cfg.backend``): a :class:`~legged_manip.sim.simulator.WidowGo1Sim` or a
    :class:`~legged_manip.sim.mujoco_backend.MujocoWorlds` of ``robot`` (default: the one ``cfg.robot`` names)."""
    if cfg.backend == "mujoco":
        from legged_manip.sim.mujoco_backend import MujocoWorlds

        return MujocoWorlds(cfg, robot)
    from legged_manip.sim.simulator import WidowGo1Sim

    return WidowGo1Sim(cfg, robot)


__all__ = ["build_sim"]
