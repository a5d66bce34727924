"""A thin ``OnPolicyRunner`` whose exports write the deployable ROA policy with metadata.

rsl_rl 6.1.0's runner exports through the default (dynamo) ONNX exporter, which writes the weights to a separate
``.onnx.data`` file and stores no metadata. Training itself is the stock runner's.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from rsl_rl.runners import OnPolicyRunner

from rsl_rl_ext.export import PolicyMetadata, export_onnx, export_torchscript
from rsl_rl_ext.models import ROAActorModel


class ROAOnPolicyRunner(OnPolicyRunner):
    """``OnPolicyRunner`` with metadata-carrying ONNX and TorchScript exports of phi + policy."""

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
