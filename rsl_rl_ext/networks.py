"""Plain ``nn.Module`` building blocks: the two-head policy/value network, the privileged encoder and the adaptation
module.

Architectures follow the reference code (``ActorCritic``, ``StateHistoryEncoder``) and the supplementary (section 4):
ELU everywhere, PyTorch default initialisation. Every input size is a constructor argument, taken from the
observations by the models that own these networks.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn as nn
from rsl_rl.utils import resolve_nn_activation

from rsl_rl_ext.layout import HEADS


def _mlp_layers(input_dim: int, hidden_dims: Sequence[int], activation: str) -> tuple[list[nn.Module], int]:
    """Return ``[Linear, act, Linear, act, ...]`` over ``hidden_dims`` and the width of the last layer."""
    layers: list[nn.Module] = []
    width = int(input_dim)
    for dim in hidden_dims:
        layers += [nn.Linear(width, int(dim)), resolve_nn_activation(activation)]
        width = int(dim)
    return layers, width


class TwoHeadMLP(nn.Module):
    """A shared trunk followed by independent heads whose outputs are concatenated in head order.

    The actor uses it with a ``[128]`` trunk and leg/arm heads of ``2 x 128`` hidden units and tanh outputs
    (12 + 6 = 18 outputs, supplementary section 4); the critic with the same trunk and heads but one linear value
    output per reward stream (reference code). It plugs into rsl_rl's ``MLPModel`` through
    ``network_cfg``, which calls ``TwoHeadMLP(latent_dim, output_dim, **cfg)``.
    """

    def __init__(
        self,
        input_dim: int,
        output_dim: int,
        *,
        head_sizes: Sequence[int],
        trunk_dims: Sequence[int] = (128,),
        head_dims: Sequence[int] = (128, 128),
        head_names: Sequence[str] = HEADS,
        activation: str = "elu",
        output_activation: str | None = "tanh",
    ) -> None:
        """Build the network.

        Args:
            input_dim: Width of the input.
            output_dim: Width of the output; must equal ``sum(head_sizes)``.
            head_sizes: Outputs of each head, in output order.
            trunk_dims: Hidden widths of the shared trunk (at least one layer).
            head_dims: Hidden widths of each head.
            head_names: Name of each head (module names in the state dict), in output order.
            activation: Hidden activation (an rsl_rl activation name).
            output_activation: Activation on each head's output, or ``None`` for a linear output.
        """
        super().__init__()
        if len(trunk_dims) == 0:
            raise ValueError("TwoHeadMLP needs at least one shared trunk layer (trunk_dims is empty).")
        if len(head_sizes) != len(head_names):
            raise ValueError(f"head_sizes {list(head_sizes)} and head_names {list(head_names)} differ in length.")
        if sum(int(s) for s in head_sizes) != int(output_dim):
            raise ValueError(
                f"The head sizes {list(head_sizes)} sum to {sum(head_sizes)}, but the model needs {output_dim} outputs."
            )
        self.head_names: list[str] = [str(n) for n in head_names]
        self.head_sizes: list[int] = [int(s) for s in head_sizes]

        # Shared trunk
        trunk_layers, trunk_width = _mlp_layers(input_dim, trunk_dims, activation)
        self.trunk = nn.Sequential(*trunk_layers)

        # One head per output block
        heads: dict[str, nn.Module] = {}
        for name, size in zip(self.head_names, self.head_sizes, strict=True):
            layers, width = _mlp_layers(trunk_width, head_dims, activation)
            layers.append(nn.Linear(width, size))
            if output_activation is not None:
                layers.append(resolve_nn_activation(output_activation))
            heads[name] = nn.Sequential(*layers)
        self.heads = nn.ModuleDict(heads)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Map ``(B, input_dim)`` to ``(B, output_dim)``: the heads' outputs concatenated in head order."""
        features = self.trunk(x)
        outputs: list[torch.Tensor] = []
        for head in self.heads.values():
            outputs.append(head(features))
        return torch.cat(outputs, dim=-1)


class PrivilegedEncoder(nn.Module):
    """The privileged-information encoder mu: env extrinsics e_t to the latent z_t.

    Reference code: Linear(24 -> 64), ELU, Linear(64 -> 20), ELU, so the latent is bounded below by -1.
    """

    def __init__(
        self, input_dim: int, latent_dim: int = 20, hidden_dims: Sequence[int] = (64,), activation: str = "elu"
    ) -> None:
        """Build the encoder.

        Args:
            input_dim: Width of e_t (taken from the observations).
            latent_dim: Width of z_t (supplementary section 4: 20).
            hidden_dims: Hidden widths (reference code: [64]).
            activation: Activation after every layer, the output included.
        """
        super().__init__()
        layers, width = _mlp_layers(input_dim, hidden_dims, activation)
        layers += [nn.Linear(width, int(latent_dim)), resolve_nn_activation(activation)]
        self.net = nn.Sequential(*layers)
        self.input_dim = int(input_dim)
        self.latent_dim = int(latent_dim)

    def forward(self, extrinsics: torch.Tensor) -> torch.Tensor:
        """Map ``(B, input_dim)`` to ``(B, latent_dim)``."""
        return self.net(extrinsics)


class AdaptationModule(nn.Module):
    """The adaptation module phi: the state history to an estimate of the latent z_t.

    Reference code (``StateHistoryEncoder``, T = 10): a per-frame Linear(d -> 30) + ELU, then over time
    Conv1d(30 -> 20, kernel 4, stride 2) + ELU and Conv1d(20 -> 10, kernel 2, stride 1) + ELU, flatten, and
    Linear(-> 20) + ELU. The flatten width (10 channels x 3 steps for T = 10) is computed from the history length.
    """

    def __init__(
        self,
        frame_dim: int,
        history_length: int,
        latent_dim: int = 20,
        frame_embed_dim: int = 30,
        conv_channels: Sequence[int] = (20, 10),
        kernel_sizes: Sequence[int] = (4, 2),
        strides: Sequence[int] = (2, 1),
        activation: str = "elu",
    ) -> None:
        """Build the module.

        Args:
            frame_dim: Width of one history frame (taken from the observations).
            history_length: Number of frames T (taken from the observations).
            latent_dim: Width of the output latent (20).
            frame_embed_dim: Width of the per-frame embedding (reference code: 30).
            conv_channels: Output channels of each temporal convolution (reference code: 20, 10).
            kernel_sizes: Kernel size of each convolution (reference code: 4, 2).
            strides: Stride of each convolution (reference code: 2, 1).
            activation: Activation after every layer, the output included.
        """
        super().__init__()
        if not len(conv_channels) == len(kernel_sizes) == len(strides):
            raise ValueError(
                f"conv_channels {list(conv_channels)}, kernel_sizes {list(kernel_sizes)} and strides {list(strides)}"
                " must have one entry per convolution."
            )
        self.frame_dim = int(frame_dim)
        self.history_length = int(history_length)
        self.latent_dim = int(latent_dim)

        # Per-frame embedding, applied to (B, T, frame_dim)
        self.frame_encoder = nn.Sequential(
            nn.Linear(self.frame_dim, int(frame_embed_dim)), resolve_nn_activation(activation)
        )

        # Temporal convolutions over (B, channels, T)
        layers: list[nn.Module] = []
        channels = int(frame_embed_dim)
        length = self.history_length
        for out_channels, kernel, stride in zip(conv_channels, kernel_sizes, strides, strict=True):
            length = (length - int(kernel)) // int(stride) + 1
            if length < 1:
                raise ValueError(
                    f"A history of {self.history_length} frames is too short for convolutions with kernel sizes"
                    f" {list(kernel_sizes)} and strides {list(strides)}; use a longer history or smaller kernels."
                )
            layers += [
                nn.Conv1d(channels, int(out_channels), int(kernel), int(stride)),
                resolve_nn_activation(activation),
            ]
            channels = int(out_channels)
        layers.append(nn.Flatten())
        self.conv = nn.Sequential(*layers)
        self.flatten_dim = channels * length

        # Output projection
        self.output = nn.Sequential(nn.Linear(self.flatten_dim, self.latent_dim), resolve_nn_activation(activation))

    def forward(self, history: torch.Tensor) -> torch.Tensor:
        """Map ``(B, T, frame_dim)`` (oldest frame first) to ``(B, latent_dim)``."""
        frames = self.frame_encoder(history)  # (B, T, E)
        features = self.conv(frames.transpose(1, 2))  # (B, C * L)
        return self.output(features)
