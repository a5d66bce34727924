"""rsl-rl-lib 6.1.0 extensions for the unified whole-body policy.

Two reward streams (manip, loco) with two value heads, advantage mixing over two policy heads (leg, arm), and
Regularized Online Adaptation (supplementary Algorithm 1), plugged into the stock ``OnPolicyRunner`` through
``class_name`` strings. See :meth:`rsl_rl_ext.config.RunnerCfg.to_rsl_rl_dict` for the runner dict (the widow_go1
tasks' agent configs are in ``legged_manip.tasks.widow_go1``).

The names below load their module on first use, so ``import confcheck`` or ``rsl_rl_ext.layout``
(what a config needs) does not import torch and rsl-rl.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS: dict[str, str] = {
    "MixedAdvantageROAPPO": "algorithm", "RewardStreamError": "algorithm",
    "ActorCfg": "config", "AlgorithmCfg": "config", "CriticCfg": "config", "RunnerCfg": "config",
    "HeadwiseGaussian": "distributions",
    "PolicyMetadata": "export", "export_onnx": "export", "export_torchscript": "export",
    "read_onnx_metadata": "export", "read_torchscript_metadata": "export",
    "HEADS": "layout", "OBS_SETS": "layout", "ROA_MODES": "layout", "STREAMS": "layout", "head_slices": "layout",
    "DeployablePolicy": "models", "ROAActorModel": "models",
    "AdaptationModule": "networks", "PrivilegedEncoder": "networks", "TwoHeadMLP": "networks",
    "ROAOnPolicyRunner": "runner",
    "LinearSchedule": "schedules", "beta_ramp": "schedules", "paper_roa_lambda": "schedules",
    "release_roa_lambda": "schedules",
    "MultiStreamRolloutStorage": "storage",
}
"""Public name -> the submodule that defines it."""

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    """Load ``name`` from its submodule on first access (PEP 562)."""
    if name not in _EXPORTS:
        raise AttributeError(f"module 'rsl_rl_ext' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"rsl_rl_ext.{_EXPORTS[name]}"), name)
    globals()[name] = value
    return value
