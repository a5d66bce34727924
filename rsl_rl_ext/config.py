"""Typed configs of the agent (algorithm, actor, critic, runner); the task variants' factories that build them live
with the tasks (``legged_manip/tasks/widow_go1.py``).

Defaults follow the paper's supplementary material (Table 1, sections 2 and 4) and, where it is silent, the reference
code (``WidowGo1RoughCfgPPO``). ``to_rsl_rl_dict()`` produces the fresh nested dict rsl_rl's runner consumes, with
``"pkg.module:Class"`` strings as class names. Configs are frozen: factories build them with keyword arguments or
``dataclasses.replace``.

Fields declare their bounds (``Annotated[int, Range(1, 1000, integer=True)]``, markers of
:mod:`confcheck`); :class:`RunnerCfg` walks its whole tree at construction, so a bad value raises a
``ConfigError`` naming the flag (``--agent.algorithm.gamma``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Annotated, Any

from confcheck import Choice, ConfigError, Fields, Length, Range, check_number, flag, join, validate
from rsl_rl_ext.layout import ADVANTAGE_NORMALIZATIONS, HEADS, ROA_MODES, STREAMS, needed_obs_sets
from rsl_rl_ext.schedules import LinearSchedule, beta_ramp, paper_roa_lambda

AGENT_PATH = "agent"
"""Flag prefix of :class:`RunnerCfg` on a training command line (``--agent.*``): the root of its messages."""
ACTOR_PATH = "agent.actor"
"""Where the actor's settings sit in the typed config (``--agent.actor.*``)."""

ALGORITHM_CLASS = "rsl_rl_ext.algorithm:MixedAdvantageROAPPO"
ACTOR_CLASS = "rsl_rl_ext.models:ROAActorModel"
CRITIC_CLASS = "rsl_rl.models:MLPModel"
NETWORK_CLASS = "rsl_rl_ext.networks:TwoHeadMLP"
DISTRIBUTION_CLASS = "rsl_rl_ext.distributions:HeadwiseGaussian"

ACTIVATIONS: tuple[str, ...] = (
    "elu", "selu", "relu", "crelu", "lrelu", "tanh", "sigmoid", "softplus", "gelu", "swish", "mish", "identity"
)
"""Activation names rsl_rl resolves (``rsl_rl.utils.resolve_nn_activation``)."""

OPTIMIZERS: tuple[str, ...] = ("adam", "adamw", "sgd", "rmsprop")
"""Optimiser names rsl_rl resolves (``rsl_rl.utils.resolve_optimizer``)."""

PAPER_MIN_STD: float = 0.2
"""Minimum policy std of the paper (supplementary Table 1)."""


def default_obs_groups() -> dict[str, tuple[str, ...]]:
    """Observation sets to env groups: s_t for the actor, (s_t, e_t) for the critic, e_t for mu, history for phi."""
    return {"actor": ("policy",), "critic": ("critic",), "encoder": ("privileged",), "adaptation": ("history",)}


_DIM = Range(1, 100_000, integer=True)
"""Bounds of a layer width or count."""
_NON_EMPTY = Length(min=1)
"""At least one entry."""
_EPOCHS = Range(1, 1000, integer=True)
"""Bounds of a number of epochs."""
_LR = Range(0.0, 1.0, low_open=True)
"""Bounds of a learning rate."""
_GRAD_NORM = Range(0.0, 1e6, low_open=True)
"""Bounds of a gradient-norm clip."""


@dataclass(kw_only=True, frozen=True)
class AlgorithmCfg:
    """Keyword arguments of :class:`~rsl_rl_ext.algorithm.MixedAdvantageROAPPO`."""

    class_name: str = ALGORITHM_CLASS
    """The algorithm class, as a ``"module:Class"`` string."""
    mode: Annotated[str, Choice(*ROA_MODES)] = "roa"
    """``roa`` (supplementary Algorithm 1), ``rma`` (the same alternation with lambda = 0, see ``ROA_MODES``) or
    ``expert`` (no phi)."""
    num_learning_epochs: Annotated[int, _EPOCHS] = 5
    """PPO epochs per update (supplementary Table 1: 5)."""
    num_mini_batches: Annotated[int, _DIM] = 4
    """PPO mini-batches per epoch (supplementary Table 1: 4)."""
    clip_param: Annotated[float, Range(0.0, 1.0, low_open=True)] = 0.2
    """PPO ratio clip, also the value clip (supplementary Table 1: 0.2; reference code clips the value too)."""
    gamma: Annotated[float, Range(0.0, 1.0)] = 0.99
    """Discount factor (supplementary Table 1: 0.99)."""
    lam: Annotated[float, Range(0.0, 1.0)] = 0.95
    """GAE lambda (supplementary Table 1: 0.95)."""
    value_loss_coef: Annotated[float, Range(0.0, 1e3)] = 1.0
    """Weight of the value loss (reference code: 1.0)."""
    entropy_coef: Annotated[float, Range(0.0, 1e3)] = 0.0
    """Weight of the entropy loss (reference code: 0.0)."""
    learning_rate: Annotated[float, _LR] = 2e-4
    """Adam learning rate of the policy phase (supplementary Table 1: 2e-4)."""
    max_grad_norm: Annotated[float, _GRAD_NORM] = 1.0
    """Gradient-norm clip of the policy phase (reference code: 1.0)."""
    optimizer: Annotated[str, Choice(*OPTIMIZERS)] = "adam"
    """Optimiser of the policy phase (reference code: Adam)."""
    use_clipped_value_loss: bool = True
    """Clip the value loss around the rollout values (reference code: True)."""
    schedule: Annotated[str, Choice("fixed", "adaptive")] = "fixed"
    """Learning-rate schedule, ``fixed`` or ``adaptive`` on the KL (reference code: fixed)."""
    desired_kl: Annotated[float | None, Range(0.0, 10.0, low_open=True)] = None
    """Target KL of the adaptive schedule (reference code: None, i.e. unused)."""
    normalize_advantage_per_mini_batch: bool = False
    """Normalise advantages per mini-batch instead of over the rollout (reference code: over the rollout)."""
    use_mixed_precision: bool = False
    """bf16 autocast in the policy phase (ours; off for reproduction)."""
    adaptation_interval: Annotated[int, Range(1, 1_000_000, integer=True)] = 20
    """H: every H-th update is an adaptation update (supplementary section 2: 20; reference ``dagger_update_freq``)."""
    adaptation_learning_rate: Annotated[float, _LR] = 2e-4
    """Adam learning rate of phi (reference code: the policy's 2e-4)."""
    adaptation_num_learning_epochs: Annotated[int, _EPOCHS] = 5
    """Epochs of an adaptation update (reference code: the PPO value, 5)."""
    adaptation_num_mini_batches: Annotated[int, _DIM] = 4
    """Mini-batches per epoch of an adaptation update (reference code: the PPO value, 4)."""
    adaptation_max_grad_norm: Annotated[float, _GRAD_NORM] = 1.0
    """Gradient-norm clip of phi (reference code: 1.0)."""
    beta_schedule: Annotated[LinearSchedule, Fields(start=Range(0.0, 1.0), end=Range(0.0, 1.0))] = field(
        default_factory=beta_ramp)
    """Advantage-mixing beta over updates (reference code: 0 to 1 over 3000 updates; the paper gives none)."""
    roa_lambda_schedule: Annotated[LinearSchedule, Fields(start=Range(0.0, 1e3), end=Range(0.0, 1e3))] = field(
        default_factory=paper_roa_lambda)
    """ROA lambda over updates (supplementary section 2: min(max((itr - 5000) / 5000, 0), 1))."""
    mixing: bool = True
    """Advantage mixing on (supplementary section 5); ``False`` is the no-mixing ablation (supplementary Fig. 2)."""
    advantage_normalization: Annotated[str, Choice(*ADVANTAGE_NORMALIZATIONS)] = "joint"
    """``joint`` (reference code: one mean/std over both streams), ``per_stream`` or ``none``."""
    mirror_loss_coef: Annotated[float, Range(0.0, 1e3)] = 0.0
    """Weight of the mirror loss: the mean squared gap between the policy's mean action on the mirrored observations
    and the mirror of its mean action, in the policy phase (ours; 0: off, as the reference). The env provides the
    mirror (``env.mirror``, :class:`legged_manip.envs.symmetry.TaskMirror`)."""

    def cross_checks(self, path: str) -> None:
        """The adaptive learning-rate schedule needs a target KL."""
        if self.schedule == "adaptive" and self.desired_kl is None:
            raise ConfigError(f"{flag(join(path, 'desired_kl'))}: the 'adaptive' schedule needs a desired_kl > 0, "
                              f"got None")

    def to_dict(self) -> dict[str, Any]:
        """The ``algorithm`` node of the runner dict (schedules as plain dicts)."""
        return dataclasses.asdict(self)


@dataclass(kw_only=True, frozen=True)
class ActorCfg:
    """The ROA actor: policy network, output distribution, privileged encoder mu and adaptation module phi."""

    class_name: str = ACTOR_CLASS
    """The actor class, as a ``"module:Class"`` string."""
    latent_dim: Annotated[int, Range(1, 10_000, integer=True)] = 20
    """Width of the extrinsics latent z_t (supplementary section 4: 20)."""
    trunk_dims: Annotated[tuple[int, ...], _NON_EMPTY, _DIM] = (128,)
    """Shared policy layers (supplementary section 4: one layer of 128)."""
    head_dims: Annotated[tuple[int, ...], _DIM] = (128, 128)
    """Hidden layers of each policy head (supplementary section 4: two layers of 128)."""
    head_sizes: Annotated[tuple[int, ...], _DIM] = ()
    """Actions per head in output order (one per head of ``rsl_rl_ext.layout.HEADS``), set by the task's agent factory
    from its robot (widow_go1: 12 leg, 6 arm; supplementary section 4). Empty: not set (a runner refuses it)."""
    activation: Annotated[str, Choice(*ACTIVATIONS)] = "elu"
    """Hidden activation of every network (reference code: ELU)."""
    output_activation: Annotated[str | None, Choice(*ACTIVATIONS)] = "tanh"
    """Activation on each head's output (reference code: tanh)."""
    obs_normalization: bool = False
    """Running normalisation of s_t (reference code: none)."""
    encoder_hidden_dims: Annotated[tuple[int, ...], _DIM] = (64,)
    """Hidden layers of mu (reference code: 24 -> 64 -> 20)."""
    adaptation_frame_embed_dim: Annotated[int, Range(1, 10_000, integer=True)] = 30
    """Per-frame embedding width of phi (reference code: 30)."""
    adaptation_conv_channels: Annotated[tuple[int, ...], _NON_EMPTY, _DIM] = (20, 10)
    """Output channels of phi's temporal convolutions (reference code: 20, 10)."""
    adaptation_kernel_sizes: Annotated[tuple[int, ...], _NON_EMPTY, _DIM] = (4, 2)
    """Kernel sizes of phi's convolutions (reference code: 4, 2)."""
    adaptation_strides: Annotated[tuple[int, ...], _NON_EMPTY, _DIM] = (2, 1)
    """Strides of phi's convolutions (reference code: 2, 1)."""
    init_std: Annotated[tuple[float, ...], Range(0.0, 100.0, low_open=True)] = ()
    """Initial action std per action, set by the task's agent factory (widow_go1, reference code: [0.8, 1, 1] per leg's
    hip, thigh, calf + [1] per arm joint). Empty: not set."""
    min_std: float | tuple[float, ...] = PAPER_MIN_STD
    """Std floor, a scalar or one per action (supplementary Table 1: 0.2; reference code: per joint)."""
    std_type: Annotated[str, Choice("scalar", "log")] = "scalar"
    """Std parameterisation, ``scalar`` (reference code: a raw std) or ``log``."""

    def cross_checks(self, path: str) -> None:
        """One entry per convolution in each of its tuples; one init std per action; the std floor a scalar or one
        value per action, each in (0, init_std]."""
        if not len(self.adaptation_conv_channels) == len(self.adaptation_kernel_sizes) == len(self.adaptation_strides):
            raise ConfigError(
                f"{flag(join(path, 'adaptation_conv_channels'))}/kernel-sizes/strides: need one entry per convolution,"
                f" got {self.adaptation_conv_channels}, {self.adaptation_kernel_sizes}, {self.adaptation_strides}"
            )
        if not self.head_sizes:
            if self.init_std:
                raise ConfigError(f"{flag(join(path, 'init_std'))}: given without --agent.actor.head-sizes")
            return  # not set yet: the task's factory sets both
        if len(self.head_sizes) != len(HEADS):
            raise ConfigError(f"{flag(join(path, 'head_sizes'))}: expected {len(HEADS)} values (one per head of "
                              f"{HEADS}), got {self.head_sizes!r}")
        num_actions = sum(self.head_sizes)
        if len(self.init_std) != num_actions:
            raise ConfigError(f"{flag(join(path, 'init_std'))}: expected {num_actions} values (one per action), got "
                              f"{len(self.init_std)}")
        min_std = (self.min_std,) * num_actions if isinstance(self.min_std, int | float) else tuple(self.min_std)
        if len(min_std) != num_actions:
            raise ConfigError(f"{flag(join(path, 'min_std'))}: expected a scalar or {num_actions} values, got "
                              f"{len(min_std)}")
        for i, (s, floor) in enumerate(zip(self.init_std, min_std, strict=True)):
            check_number(flag(join(join(path, "min_std"), i)), floor, low=0.0, low_inclusive=False, high=s)

    def to_dict(self) -> dict[str, Any]:
        """The ``actor`` node of the runner dict; raises ConfigError while the head sizes are not set."""
        if not self.head_sizes or not self.init_std:
            raise ConfigError(f"{flag(join(ACTOR_PATH, 'head_sizes'))} and {flag(join(ACTOR_PATH, 'init_std'))}: not "
                              f"set; the task's agent factory sets them from its robot (e.g. --agent.actor.head-sizes "
                              f"12 6 --agent.actor.init-std ...)")
        return {
            "class_name": self.class_name,
            "latent_dim": self.latent_dim,
            "activation": self.activation,
            "obs_normalization": self.obs_normalization,
            "encoder_obs_set": "encoder",
            "adaptation_obs_set": "adaptation",
            "network_cfg": {
                "class_name": NETWORK_CLASS,
                "trunk_dims": list(self.trunk_dims),
                "head_dims": list(self.head_dims),
                "head_sizes": list(self.head_sizes),
                "head_names": list(HEADS),
                "activation": self.activation,
                "output_activation": self.output_activation,
            },
            "distribution_cfg": {
                "class_name": DISTRIBUTION_CLASS,
                "head_sizes": list(self.head_sizes),
                "init_std": list(self.init_std),
                "min_std": self.min_std if isinstance(self.min_std, int | float) else list(self.min_std),
                "std_type": self.std_type,
            },
            "encoder_cfg": {"hidden_dims": list(self.encoder_hidden_dims), "activation": self.activation},
            "adaptation_cfg": {
                "frame_embed_dim": self.adaptation_frame_embed_dim,
                "conv_channels": list(self.adaptation_conv_channels),
                "kernel_sizes": list(self.adaptation_kernel_sizes),
                "strides": list(self.adaptation_strides),
                "activation": self.activation,
            },
        }


@dataclass(kw_only=True, frozen=True)
class CriticCfg:
    """The critic: rsl_rl's ``MLPModel`` with a :class:`~rsl_rl_ext.networks.TwoHeadMLP`, one value head per stream."""

    class_name: str = CRITIC_CLASS
    """The critic class, as a ``"module:Class"`` string."""
    trunk_dims: Annotated[tuple[int, ...], _NON_EMPTY, _DIM] = (128,)
    """Shared critic layers (reference code: one layer of 128)."""
    head_dims: Annotated[tuple[int, ...], _DIM] = (128, 128)
    """Hidden layers of each value head (reference code: two layers of 128)."""
    activation: Annotated[str, Choice(*ACTIVATIONS)] = "elu"
    """Hidden activation (reference code: ELU)."""
    obs_normalization: bool = False
    """Running normalisation of the critic input (reference code: none)."""

    def to_dict(self) -> dict[str, Any]:
        """The ``critic`` node of the runner dict."""
        return {
            "class_name": self.class_name,
            "activation": self.activation,
            "obs_normalization": self.obs_normalization,
            "network_cfg": {
                "class_name": NETWORK_CLASS,
                "trunk_dims": list(self.trunk_dims),
                "head_dims": list(self.head_dims),
                "head_sizes": [1] * len(STREAMS),
                "head_names": list(STREAMS),
                "activation": self.activation,
                "output_activation": None,
            },
        }


@dataclass(kw_only=True, frozen=True)
class RunnerCfg:
    """Everything rsl_rl's ``OnPolicyRunner`` reads, plus the keys our training script reads."""

    num_steps_per_env: Annotated[int, _DIM] = 40
    """Rollout length per env and update (supplementary Table 1: 40)."""
    max_iterations: Annotated[int, Range(1, 10_000_000, integer=True)] = 10_000
    """Updates to train (supplementary section 4: 10000); read by the training script, not by rsl_rl."""
    save_interval: Annotated[int, Range(1, 10_000_000, integer=True)] = 500
    """Checkpoint every this many updates (reference code: 500)."""
    save_minutes: Annotated[float, Range(0.0, 1e6)] = 2.0
    """Also checkpoint after an update when this many minutes have passed since the last checkpoint, keeping only
    the newest such one besides the ``save_interval`` ones (ours: a crash costs minutes; 0: off); read by the
    training script."""
    seed: Annotated[int, Range(0, None, integer=True)] = 1
    """Random seed (reference code: 1); read by the training script."""
    experiment_name: str = "widow_go1"
    """Folder under ``logs/`` (ours); read by the training script."""
    run_name: str = ""
    """Printed on the console by rsl_rl."""
    logger: str = "tensorboard"
    """rsl_rl log writer (``tensorboard``; rsl_rl 6.1.0 default)."""
    check_for_nan: bool = True
    """rsl_rl's NaN/Inf guard on the env outputs (rsl_rl default)."""
    torch_compile_mode: Annotated[str | None, Choice("default", "max-autotune-no-cudagraphs")] = None
    """``torch.compile`` mode of the models (rsl_rl default: None)."""
    obs_groups: dict[str, tuple[str, ...]] = field(default_factory=default_obs_groups)
    """Observation sets to the env's observation groups (every set spelled out)."""
    algorithm: AlgorithmCfg = field(default_factory=AlgorithmCfg)
    """The algorithm."""
    actor: ActorCfg = field(default_factory=ActorCfg)
    """The actor."""
    critic: CriticCfg = field(default_factory=CriticCfg)
    """The critic."""

    def __post_init__(self) -> None:
        """Validate the whole tree (flags ``--agent.*``)."""
        validate(self, AGENT_PATH)

    def cross_checks(self, path: str) -> None:
        """Every observation set the algorithm's mode needs is mapped to a non-empty tuple of group names."""
        name = flag(join(path, "obs_groups"))
        needed = needed_obs_sets(self.algorithm.mode)
        missing = [s for s in needed if s not in self.obs_groups]
        if missing:
            raise ConfigError(f"{name}: missing the observation sets {missing}; needed {needed}")
        for key, groups in self.obs_groups.items():
            if not groups or not all(g for g in groups):
                raise ConfigError(f"{name}[{key!r}]: expected a non-empty tuple of group names, got {groups!r}")

    def to_rsl_rl_dict(self) -> dict[str, Any]:
        """A fresh runner dict (rsl_rl's runner mutates the dict it receives, so build one per runner)."""
        return {
            "num_steps_per_env": self.num_steps_per_env,
            "max_iterations": self.max_iterations,
            "save_interval": self.save_interval,
            "seed": self.seed,
            "experiment_name": self.experiment_name,
            "run_name": self.run_name,
            "logger": self.logger,
            "check_for_nan": self.check_for_nan,
            "torch_compile_mode": self.torch_compile_mode,
            "obs_groups": {name: list(groups) for name, groups in self.obs_groups.items()},
            "algorithm": self.algorithm.to_dict(),
            "actor": self.actor.to_dict(),
            "critic": self.critic.to_dict(),
        }

