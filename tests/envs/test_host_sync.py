"""A host-sync audit of the env step: no torch operation in it waits for the device.

On CUDA, reading a value on the host (``.item()``, ``bool(t)``, ``float(t)``), ``nonzero``, ``masked_select`` and
indexing or assigning through a boolean mask stop the CPU until the GPU has caught up, which serializes the
rollout. The audit records every ATen call of a few env steps (on the CPU, where the same calls are made) with a
dispatch mode and fails on those that sync on CUDA.
"""

from __future__ import annotations

import dataclasses
import traceback

import pytest
import torch
from torch.utils._python_dispatch import TorchDispatchMode

from legged_manip.envs.config import CurriculumCfg
from legged_manip.tasks.registry import get_task, make_env

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

SYNCING_OPS = ("aten._local_scalar_dense", "aten.nonzero", "aten.masked_select", "aten._unique", "aten.unique")
"""ATen calls that always read device data on the host."""
MASK_INDEXED_OPS = ("aten.index.Tensor", "aten.index_put", "aten._index_put_impl")
"""ATen calls that sync when one of their indices is a boolean mask (it is turned into indices first)."""


class SyncRecorder(TorchDispatchMode):
    """Records the ATen calls that would sync with the host on CUDA, with where they came from."""

    def __init__(self) -> None:
        """An empty record."""
        super().__init__()
        self.hits: list[str] = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        """Run ``func``; note it if it syncs."""
        kwargs = kwargs or {}
        name = str(func)
        syncs = name.startswith(SYNCING_OPS)
        if name.startswith(MASK_INDEXED_OPS):
            indices = args[1] if len(args) > 1 else kwargs.get("indices", ())
            syncs = any(isinstance(i, torch.Tensor) and i.dtype == torch.bool for i in indices or ())
        if syncs:
            where = [f for f in traceback.extract_stack() if "legged_manip" in f.filename]
            self.hits.append(f"{name} at " + (f"{where[-1].filename}:{where[-1].lineno}" if where else "?"))
        return func(*args, **kwargs)


@pytest.mark.parametrize("curriculum", [False, True], ids=["default", "curriculum"])
def test_env_step_makes_no_host_sync(curriculum: bool) -> None:
    """Five steps of 4 envs on rough ground under random actions, with and without the terrain curriculum. The reset
    path runs in every step (masked to the envs that ended), so it is audited whether or not an episode ends."""
    cfg = get_task("widow_go1").env_cfg_factory(num_envs=4, device="cpu")
    if curriculum:
        terrain = dataclasses.replace(cfg.sim.terrain, levels=4)
        cfg = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, terrain=terrain),
                                  curriculum=CurriculumCfg(enabled=True, initial_max_level=3))
    env = make_env(cfg)
    env.episode_log_interval = 2  # the logging branch runs too
    env.ee_goal.draw_only_when_due = False  # the GPU's path (the CPU's shortcut reads the due mask on the host)
    g = torch.Generator().manual_seed(0)
    actions = [torch.randn(4, env.num_actions, generator=g) * 3.0 for _ in range(5)]
    env.step(actions[0])
    with SyncRecorder() as recorder:
        for a in actions:
            env.step(a)
    assert recorder.hits == [], "\n".join(recorder.hits)
