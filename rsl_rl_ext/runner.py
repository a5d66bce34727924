"""A thin ``OnPolicyRunner`` whose exports write the deployable ROA policy with metadata.

rsl_rl 6.1.0's runner exports through the default (dynamo) ONNX exporter, which writes the weights to a separate
``.onnx.data`` file and stores no metadata. Training itself is the stock runner's.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import torch
from rsl_rl.runners import OnPolicyRunner

from rsl_rl_ext.export import PolicyMetadata, export_onnx, export_torchscript
from rsl_rl_ext.models import ROAActorModel


class ROAOnPolicyRunner(OnPolicyRunner):
    """``OnPolicyRunner`` with metadata-carrying ONNX and TorchScript exports of phi + policy.

    Distributed training (``torchrun``) uses rsl-rl's own NCCL set-up on CUDA devices; on the CPU it uses the gloo
    backend instead, so the multi-process code path runs (and is tested) without GPUs.
    """

    def _configure_multi_gpu(self) -> None:
        """rsl-rl's multi-GPU set-up, plus a gloo path for CPU processes."""
        world_size = int(os.getenv("WORLD_SIZE", "1"))
        if world_size <= 1 or str(self.device) != "cpu":
            super()._configure_multi_gpu()
            return
        self.gpu_world_size = world_size
        self.is_distributed = True
        self.gpu_local_rank = int(os.getenv("LOCAL_RANK", "0"))
        self.gpu_global_rank = int(os.getenv("RANK", "0"))
        if self.gpu_global_rank >= world_size:
            raise ValueError(f"RANK {self.gpu_global_rank} is not below WORLD_SIZE {world_size}.")
        self.cfg["multi_gpu"] = {"global_rank": self.gpu_global_rank, "local_rank": self.gpu_local_rank,
                                 "world_size": world_size}
        if not torch.distributed.is_initialized():
            torch.distributed.init_process_group(backend="gloo", rank=self.gpu_global_rank, world_size=world_size)

    def save(self, path: str, infos: dict | None = None) -> None:
        """rsl-rl's checkpoint, plus the env's own state under ``infos["env_state"]`` when the env has a
        ``state_dict()`` (e.g. a terrain curriculum's levels), so a resumed run continues where it stopped."""
        state = getattr(self.env, "state_dict", None)
        if callable(state):
            infos = {**(infos or {}), "env_state": state()}
        super().save(path, infos)

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True,
             map_location: str | None = None) -> dict:
        """rsl-rl's load; hands ``infos["env_state"]`` back to the env's ``load_state_dict()`` when both exist."""
        infos = super().load(path, load_cfg=load_cfg, strict=strict, map_location=map_location)
        restore = getattr(self.env, "load_state_dict", None)
        if callable(restore) and isinstance(infos, dict) and "env_state" in infos:
            restore(infos["env_state"])
        return infos

    def _policy(self) -> ROAActorModel:
        """The trained actor, which must be a :class:`ROAActorModel`."""
        policy = self.alg.get_policy()
        if not isinstance(policy, ROAActorModel):
            raise TypeError(f"ROAOnPolicyRunner exports ROAActorModel policies, got {type(policy).__name__}.")
        return policy

    def export_policy_to_onnx(
        self,
        path: str,
        filename: str = "policy.onnx",
        verbose: bool = False,
        metadata: PolicyMetadata | Mapping[str, Any] | None = None,
    ) -> None:
        """Export phi + policy to ``path/filename`` as one ONNX file (``verbose`` is accepted and ignored)."""
        export_onnx(self._policy(), os.path.join(path, filename), metadata)

    def export_policy_to_jit(
        self, path: str, filename: str = "policy.pt", metadata: PolicyMetadata | Mapping[str, Any] | None = None
    ) -> None:
        """Export phi + policy to ``path/filename`` as TorchScript."""
        export_torchscript(self._policy(), os.path.join(path, filename), metadata)
