"""Terrain curriculum: each env walks on the row of the rough ground of its level and changes row by its walking.

The ground has ``sim.terrain.levels`` rows along y, flat (level 0) to the paper's amplitude (the last;
:func:`legged_manip.sim.terrain.level_scale`). An env is spawned on the row of its level. When its episode ends:

- it fell (height or tilt rule): one row down;
- it was commanded less than ``min_commanded_distance`` forward: unchanged (standing teaches nothing here);
- it walked at least ``promote_ratio`` of the commanded forward distance and lasted to the time limit: one row up;
- it walked less than ``demote_ratio`` of it: one row down.

"Commanded" is the sum of |v_x^cmd| dt over the episode, "walked" the sum of the base's forward velocity v_x dt, so
turning on the spot neither helps nor hurts. Levels stay in [0, levels - 1]; nothing syncs with the host.
"""

from __future__ import annotations

import torch

from legged_manip.envs.config import CurriculumCfg


def update_levels(levels: torch.Tensor, ended: torch.Tensor, fell: torch.Tensor, walked: torch.Tensor,
                  commanded: torch.Tensor, cfg: CurriculumCfg, num_levels: int) -> torch.Tensor:
    """The levels after the episodes of ``ended`` envs; the others keep theirs.

    Args:
        levels: (N,) long, current levels.
        ended: (N,) bool, envs whose episode ended this step.
        fell: (N,) bool, envs terminated by the height or tilt rule (a subset of ``ended``).
        walked: (N,) forward distance walked this episode [m].
        commanded: (N,) forward distance commanded this episode [m].
        cfg: Promotion and demotion rules.
        num_levels: Rows of the ground.

    Returns:
        (N,) long, the new levels.
    """
    judged = commanded >= cfg.min_commanded_distance
    ratio = walked / commanded.clamp(min=1e-6)
    up = ended & ~fell & judged & (ratio >= cfg.promote_ratio)
    down = ended & (fell | (judged & (ratio < cfg.demote_ratio)))
    step = up.long() - down.long()
    return (levels + step).clamp(0, num_levels - 1)


def initial_levels(num_envs: int, cfg: CurriculumCfg, generator: torch.Generator,
                   device: torch.device | str) -> torch.Tensor:
    """(N,) long levels drawn uniformly in [0, ``cfg.initial_max_level``]."""
    return torch.randint(0, cfg.initial_max_level + 1, (num_envs,), generator=generator, device=device)


__all__ = ["initial_levels", "update_levels"]
