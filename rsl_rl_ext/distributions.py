"""A diagonal Gaussian whose log-probabilities are also available per policy head, with a per-joint std floor."""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from rsl_rl.modules.distribution import GaussianDistribution

from rsl_rl_ext.layout import head_slices


def _as_vector(name: str, value: float | Sequence[float], length: int) -> torch.Tensor:
    """Broadcast a scalar or check a per-dimension list, returning a positive finite float vector of ``length``."""
    if isinstance(value, int | float):
        values = [float(value)] * length
    else:
        values = [float(v) for v in value]
        if len(values) != length:
            raise ValueError(f"{name} has {len(values)} entries; give a scalar or one value per action ({length}).")
    for i, v in enumerate(values):
        if not math.isfinite(v) or v <= 0.0:
            raise ValueError(f"{name}[{i}] = {v}; every std must be a finite number > 0.")
    return torch.tensor(values, dtype=torch.float)


class HeadwiseGaussian(GaussianDistribution):
    """rsl_rl's state-independent Gaussian with per-head log-probabilities and a per-dimension minimum std.

    * :meth:`head_log_probs` returns ``(B, H)``: the log-density summed inside each head (leg, arm), as the
      reference code does; the heads sum to the stock :meth:`log_prob`.
    * :meth:`project_std` is a projection ``std <- max(std, min_std)`` that the algorithm calls after every PPO
      optimiser step (reference code; supplementary Table 1 gives a minimum std of 0.2). A projection keeps the
      parameter on the floor where its gradient still flows, unlike a clamp inside the forward pass.
    """

    def __init__(
        self,
        output_dim: int,
        head_sizes: Sequence[int],
        init_std: float | Sequence[float] = 1.0,
        min_std: float | Sequence[float] = 0.2,
        std_type: str = "scalar",
        learn_std: bool = True,
    ) -> None:
        """Build the distribution.

        Args:
            output_dim: Number of actions.
            head_sizes: Actions per head, in output order; must sum to ``output_dim``.
            init_std: Initial std, a scalar or one value per action.
            min_std: Std floor, a scalar or one value per action.
            std_type: ``"scalar"`` (a raw std parameter, as the reference code) or ``"log"``.
            learn_std: Whether the std is a learnable parameter.
        """
        if sum(int(s) for s in head_sizes) != int(output_dim):
            raise ValueError(f"head_sizes {list(head_sizes)} sum to {sum(head_sizes)}, expected {output_dim} actions.")
        init_vector = _as_vector("init_std", init_std, int(output_dim))
        min_vector = _as_vector("min_std", min_std, int(output_dim))
        below = (init_vector < min_vector).nonzero().flatten().tolist()
        if below:
            raise ValueError(f"init_std is below min_std at action indices {below}; raise init_std or lower min_std.")

        super().__init__(int(output_dim), init_std=1.0, std_type=std_type, learn_std=learn_std)

        # Per-dimension initial std
        with torch.no_grad():
            if self.std_type == "scalar":
                self.std_param.copy_(init_vector)
            else:
                self.log_std_param.copy_(init_vector.log())

        # The floor is configuration, not state: it is not stored in checkpoints
        self.register_buffer("min_std", min_vector, persistent=False)
        self.head_sizes: list[int] = [int(s) for s in head_sizes]
        self.head_slices: tuple[slice, ...] = head_slices(self.head_sizes)

    def head_log_probs(self, outputs: torch.Tensor) -> torch.Tensor:
        """Log-density of ``outputs`` (B, A) under the current distribution, summed per head: ``(B, H)``."""
        if self._distribution is None:
            raise RuntimeError("head_log_probs needs a forward pass with stochastic_output=True first.")
        per_dim = self._distribution.log_prob(outputs)  # (B, A)
        return torch.stack([per_dim[..., s].sum(dim=-1) for s in self.head_slices], dim=-1)

    def head_entropies(self) -> torch.Tensor:
        """Entropy of the current distribution summed per head: ``(B, H)``."""
        if self._distribution is None:
            raise RuntimeError("head_entropies needs a forward pass with stochastic_output=True first.")
        per_dim = self._distribution.entropy()
        return torch.stack([per_dim[..., s].sum(dim=-1) for s in self.head_slices], dim=-1)

    @property
    def current_std(self) -> torch.Tensor:
        """The std vector ``(A,)`` implied by the parameter (no forward pass needed), as :meth:`update` builds it."""
        if self.std_type == "scalar":
            return self.std_param.detach().clamp(self.std_range[0], self.std_range[1])
        return self.log_std_param.detach().clamp(self.log_std_range[0], self.log_std_range[1]).exp()

    def head_std_means(self) -> list[float]:
        """Mean of :attr:`current_std` inside each head, in head order."""
        std = self.current_std
        return [float(std[s].mean()) for s in self.head_slices]

    @torch.no_grad()
    def project_std(self) -> None:
        """Project the std parameter onto ``std >= min_std`` (elementwise)."""
        if self.std_type == "scalar":
            self.std_param.copy_(torch.maximum(self.std_param, self.min_std))
        else:
            self.log_std_param.copy_(torch.maximum(self.log_std_param, self.min_std.log()))
