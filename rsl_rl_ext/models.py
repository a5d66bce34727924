"""The ROA actor: rsl_rl's ``MLPModel`` whose input is the proprio state concatenated with a 20-dim latent that
comes from the privileged encoder mu (training) or the adaptation module phi (adaptation iterations, deployment)."""

from __future__ import annotations

import copy
from typing import Any

import torch
import torch.nn as nn
from rsl_rl.models import MLPModel
from rsl_rl.modules import HiddenState
from tensordict import TensorDict

from rsl_rl_ext.networks import AdaptationModule, PrivilegedEncoder

LATENT_SOURCES: tuple[str, ...] = ("encoder", "adaptation")
"""Where the actor's latent comes from: ``"encoder"`` = mu(privileged), ``"adaptation"`` = phi(history)."""


class ROAActorModel(MLPModel):
    """Actor of Regularized Online Adaptation (supplementary Algorithm 1).

    ``actor input = [normalise(s_t), z_t]`` with ``z_t = mu(e_t)`` when :attr:`latent_source` is ``"encoder"`` and
    ``z_t = phi(s_{t-10:t-1})`` when it is ``"adaptation"``. The observation sets are named in ``obs_groups``:
    ``obs_set`` (the proprio state, 2-D groups), ``encoder_obs_set`` (e_t, 2-D groups) and ``adaptation_obs_set``
    (exactly one 3-D group ``(N, T, d)``, oldest frame first). All widths come from the observations. Only the proprio
    state goes through the observation normaliser; e_t and the history enter their networks raw, as in the reference
    code.
    """

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] = (128,),
        activation: str = "elu",
        obs_normalization: bool = False,
        network_cfg: dict | None = None,
        distribution_cfg: dict | None = None,
        latent_dim: int = 20,
        encoder_obs_set: str = "encoder",
        adaptation_obs_set: str = "adaptation",
        encoder_cfg: dict[str, Any] | None = None,
        adaptation_cfg: dict[str, Any] | None = None,
        with_adaptation: bool = True,
    ) -> None:
        """Build the actor.

        Args:
            obs: Observations from the environment (only the shapes are used).
            obs_groups: Observation sets to lists of groups (resolved by the algorithm).
            obs_set: The set feeding the policy MLP (``"actor"``).
            output_dim: Number of actions.
            hidden_dims: Hidden widths of the stock MLP, used only when ``network_cfg`` is ``None``.
            activation: Activation of the stock MLP.
            obs_normalization: Normalise the proprio state with running statistics.
            network_cfg: The policy network (``rsl_rl_ext.networks:TwoHeadMLP`` in our configs).
            distribution_cfg: The output distribution (``rsl_rl_ext.distributions:HeadwiseGaussian``).
            latent_dim: Width of z_t (20).
            encoder_obs_set: The set feeding mu.
            adaptation_obs_set: The set feeding phi.
            encoder_cfg: Keyword arguments of :class:`PrivilegedEncoder` besides the widths.
            adaptation_cfg: Keyword arguments of :class:`AdaptationModule` besides the widths.
            with_adaptation: Build phi (``False`` for the ``expert`` mode, which has no history input).
        """
        # Plain attributes used by _get_latent_dim() inside MLPModel.__init__
        self.latent_dim = int(latent_dim)
        if self.latent_dim < 1:
            raise ValueError(f"latent_dim must be >= 1, got {latent_dim}.")
        super().__init__(
            obs,
            obs_groups,
            obs_set,
            output_dim,
            hidden_dims=hidden_dims,
            activation=activation,
            obs_normalization=obs_normalization,
            network_cfg=network_cfg,
            distribution_cfg=distribution_cfg,
        )

        # Privileged encoder mu over the concatenated 2-D groups of the encoder set
        self.encoder_obs_groups = self._required_set(obs_groups, encoder_obs_set)
        encoder_dim = 0
        for group in self.encoder_obs_groups:
            if obs[group].dim() != 2:
                raise ValueError(f"Encoder group '{group}' must be (N, d), got shape {tuple(obs[group].shape)}.")
            encoder_dim += obs[group].shape[-1]
        self.encoder = PrivilegedEncoder(encoder_dim, self.latent_dim, **(encoder_cfg or {}))

        # Adaptation module phi over the single 3-D history group
        self.adaptation_obs_group: str | None = None
        self.adaptation_module: AdaptationModule | None = None
        if with_adaptation:
            groups = self._required_set(obs_groups, adaptation_obs_set)
            if len(groups) != 1 or obs[groups[0]].dim() != 3:
                shapes = {g: tuple(obs[g].shape) for g in groups}
                raise ValueError(
                    f"The '{adaptation_obs_set}' set must be one history group of shape (N, T, d), got {shapes}."
                )
            self.adaptation_obs_group = groups[0]
            _, history_length, frame_dim = obs[self.adaptation_obs_group].shape
            self.adaptation_module = AdaptationModule(
                frame_dim, history_length, self.latent_dim, **(adaptation_cfg or {})
            )

        self._latent_source = "encoder"

    @staticmethod
    def _required_set(obs_groups: dict[str, list[str]], name: str) -> list[str]:
        """Return the groups of the observation set ``name`` or raise naming what is missing."""
        if name not in obs_groups or not obs_groups[name]:
            raise ValueError(
                f"The actor needs the observation set '{name}' in obs_groups (got sets {sorted(obs_groups)})."
            )
        return list(obs_groups[name])

    @property
    def has_adaptation(self) -> bool:
        """Whether the adaptation module phi exists."""
        return self.adaptation_module is not None

    @property
    def latent_source(self) -> str:
        """Where the latent comes from: ``"encoder"`` (mu) or ``"adaptation"`` (phi)."""
        return self._latent_source

    @latent_source.setter
    def latent_source(self, value: str) -> None:
        if value not in LATENT_SOURCES:
            raise ValueError(f"latent_source must be one of {LATENT_SOURCES}, got {value!r}.")
        if value == "adaptation" and self.adaptation_module is None:
            raise ValueError("This actor has no adaptation module (expert mode); only the 'encoder' latent exists.")
        self._latent_source = value

    def encoder_latent(self, obs: TensorDict) -> torch.Tensor:
        """z_mu = mu(e_t): ``(N, latent_dim)``."""
        return self.encoder(torch.cat([obs[g] for g in self.encoder_obs_groups], dim=-1))

    def adaptation_latent(self, obs: TensorDict) -> torch.Tensor:
        """z_phi = phi(history): ``(N, latent_dim)``."""
        if self.adaptation_module is None:
            raise ValueError("This actor has no adaptation module (expert mode).")
        return self.adaptation_module(obs[self.adaptation_obs_group])

    def get_latent(
        self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state: HiddenState = None
    ) -> torch.Tensor:
        """Return ``[normalise(s_t), z_t]`` with z_t from :attr:`latent_source`."""
        state = super().get_latent(obs, masks, hidden_state)
        z = self.adaptation_latent(obs) if self._latent_source == "adaptation" else self.encoder_latent(obs)
        return torch.cat([state, z], dim=-1)

    def _get_latent_dim(self) -> int:
        """Width of the policy network's input: the proprio state plus the latent."""
        return self.obs_dim + self.latent_dim

    def adaptation_parameters(self) -> list[nn.Parameter]:
        """Parameters of phi (empty in expert mode)."""
        return [] if self.adaptation_module is None else list(self.adaptation_module.parameters())

    def policy_parameters(self) -> list[nn.Parameter]:
        """Every parameter except phi's: the policy network, the std and mu."""
        excluded = {id(p) for p in self.adaptation_parameters()}
        return [p for p in self.parameters() if id(p) not in excluded]

    def as_jit(self) -> nn.Module:
        """The deployable path phi + policy (deterministic mean), for TorchScript."""
        return DeployablePolicy(self)

    def as_onnx(self) -> nn.Module:
        """The deployable path phi + policy (deterministic mean), for ONNX."""
        return DeployablePolicy(self)


class DeployablePolicy(nn.Module):
    """What runs on the robot: ``actions = pi([normalise(obs), phi(history)])``, the distribution's mean.

    Inputs ``obs`` ``(N, d_s)`` and ``history`` ``(N, T, d_s)``; output ``actions`` ``(N, A)``. It copies the
    modules, so later training does not change an exported policy. Attributes (unannotated so that TorchScript
    infers their types): ``obs_dim``, ``history_length``, ``frame_dim``, ``input_names``, ``output_names``.
    """

    def __init__(self, model: ROAActorModel) -> None:
        """Copy the deployable modules of ``model``."""
        super().__init__()
        if model.adaptation_module is None:
            raise ValueError(
                "An expert-mode actor needs the privileged extrinsics e_t, which the robot does not observe; only"
                " actors trained with an adaptation module (modes 'roa' and 'rma') can be exported."
            )
        self.obs_normalizer = copy.deepcopy(model.obs_normalizer)
        self.mlp = copy.deepcopy(model.mlp)
        self.adaptation_module = copy.deepcopy(model.adaptation_module)
        if model.distribution is not None:
            self.deterministic_output = model.distribution.as_deterministic_output_module()
        else:
            self.deterministic_output = nn.Identity()
        self.obs_dim = int(model.obs_dim)
        self.history_length = int(model.adaptation_module.history_length)
        self.frame_dim = int(model.adaptation_module.frame_dim)
        self.input_names = ["obs", "history"]
        self.output_names = ["actions"]

    def forward(self, obs: torch.Tensor, history: torch.Tensor) -> torch.Tensor:
        """Deterministic actions ``(N, A)`` from ``obs`` ``(N, d_s)`` and ``history`` ``(N, T, d_s)``."""
        z = self.adaptation_module(history)
        latent = torch.cat([self.obs_normalizer(obs), z], dim=-1)
        return self.deterministic_output(self.mlp(latent))

    @torch.jit.export
    def reset(self) -> None:
        """No recurrent state to reset (kept for rsl_rl's exported-policy interface)."""
        pass

    def get_dummy_inputs(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Zero inputs of batch size 1 for tracing."""
        return torch.zeros(1, self.obs_dim), torch.zeros(1, self.history_length, self.frame_dim)
