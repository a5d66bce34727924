"""rsl-rl-lib 6.1.0 extensions for the unified whole-body policy.

Two reward streams (manip, loco) with two value heads, advantage mixing over two policy heads (leg, arm), and
Regularized Online Adaptation (supplementary Algorithm 1), plugged into the stock ``OnPolicyRunner`` through
``class_name`` strings. See :meth:`rsl_rl_ext.config.RunnerCfg.to_rsl_rl_dict` for the runner dict (the tasks' agent
configs are in ``legged_manip.tasks.presets``).
"""

from __future__ import annotations

from rsl_rl_ext.algorithm import MixedAdvantageROAPPO, RewardStreamError
from rsl_rl_ext.config import (
    ActorCfg,
    AlgorithmCfg,
    CriticCfg,
    RunnerCfg,
)
from rsl_rl_ext.distributions import HeadwiseGaussian
from rsl_rl_ext.export import (
    PolicyMetadata,
    export_onnx,
    export_torchscript,
    read_onnx_metadata,
    read_torchscript_metadata,
)
from rsl_rl_ext.layout import HEADS, OBS_SETS, ROA_MODES, STREAMS, head_slices
from rsl_rl_ext.models import DeployablePolicy, ROAActorModel
from rsl_rl_ext.networks import AdaptationModule, PrivilegedEncoder, TwoHeadMLP
from rsl_rl_ext.runner import ROAOnPolicyRunner
from rsl_rl_ext.schedules import LinearSchedule, beta_ramp, paper_roa_lambda, release_roa_lambda
from rsl_rl_ext.storage import MultiStreamRolloutStorage

__all__ = [
    "HEADS",
    "OBS_SETS",
    "ROA_MODES",
    "STREAMS",
    "ActorCfg",
    "AdaptationModule",
    "AlgorithmCfg",
    "CriticCfg",
    "DeployablePolicy",
    "HeadwiseGaussian",
    "LinearSchedule",
    "MixedAdvantageROAPPO",
    "MultiStreamRolloutStorage",
    "PolicyMetadata",
    "PrivilegedEncoder",
    "ROAActorModel",
    "ROAOnPolicyRunner",
    "RewardStreamError",
    "RunnerCfg",
    "TwoHeadMLP",
    "beta_ramp",
    "export_onnx",
    "export_torchscript",
    "head_slices",
    "paper_roa_lambda",
    "read_onnx_metadata",
    "read_torchscript_metadata",
    "release_roa_lambda",
]
