"""Rollout storage with K reward streams and H policy heads."""

from __future__ import annotations

from collections.abc import Generator

import torch
from rsl_rl.storage import RolloutStorage
from tensordict import TensorDict

from rsl_rl_ext.layout import HEADS, STREAMS


class MultiStreamRolloutStorage(RolloutStorage):
    """rsl_rl's RL rollout storage with a trailing stream axis and a trailing head axis.

    Buffers (T = steps per env, N = envs, K = streams, H = heads):

    * ``rewards``, ``values``, ``returns``, ``advantages``: ``(T, N, K)``, streams in :data:`STREAMS` order;
    * ``actions_log_prob``: ``(T, N, H)``, heads in :data:`HEADS` order;
    * everything else as upstream (``dones`` stays ``(T, N, 1)``).

    The flat mini-batch generator is inherited unchanged: it is agnostic to trailing dimensions, so a ``Batch``
    carries ``values``/``returns``/``advantages`` of shape ``(B, K)`` and ``old_actions_log_prob`` of shape ``(B, H)``.
    Recurrent models are not supported.
    """

    def __init__(
        self,
        num_envs: int,
        num_transitions_per_env: int,
        obs: TensorDict,
        actions_shape: tuple[int, ...] | list[int],
        device: str = "cpu",
        num_streams: int = len(STREAMS),
        num_heads: int = len(HEADS),
    ) -> None:
        """Allocate the buffers.

        Args:
            num_envs: Number of environments N.
            num_transitions_per_env: Rollout length T.
            obs: Observations (shapes and dtypes of every group are taken from it).
            actions_shape: Shape of one action, ``[A]``.
            device: Device of the buffers.
            num_streams: Number of reward streams K.
            num_heads: Number of policy heads H.
        """
        super().__init__("rl", num_envs, num_transitions_per_env, obs, actions_shape, device)
        self.num_streams = int(num_streams)
        self.num_heads = int(num_heads)
        stream_shape = (num_transitions_per_env, num_envs, self.num_streams)
        self.rewards = torch.zeros(stream_shape, device=self.device)
        self.values = torch.zeros(stream_shape, device=self.device)
        self.returns = torch.zeros(stream_shape, device=self.device)
        self.advantages = torch.zeros(stream_shape, device=self.device)
        self.actions_log_prob = torch.zeros(num_transitions_per_env, num_envs, self.num_heads, device=self.device)

    def _check_shape(self, name: str, tensor: torch.Tensor | None, width: int, axis: str) -> None:
        """Raise unless ``tensor`` is ``(N, width)``."""
        expected = (self.num_envs, width)
        if tensor is None or tuple(tensor.shape) != expected:
            got = None if tensor is None else tuple(tensor.shape)
            raise ValueError(f"Transition field '{name}' must have shape {expected} (N, {axis}), got {got}.")

    def add_transition(self, transition: RolloutStorage.Transition) -> None:
        """Add one transition; ``rewards``/``values`` are ``(N, K)`` and ``actions_log_prob`` is ``(N, H)``."""
        if self.step >= self.num_transitions_per_env:
            raise OverflowError("Rollout buffer overflow: call clear() before adding new transitions.")
        if transition.hidden_states != (None, None):
            raise ValueError("MultiStreamRolloutStorage does not support recurrent models (hidden states were given).")
        self._check_shape("rewards", transition.rewards, self.num_streams, "K streams")
        self._check_shape("values", transition.values, self.num_streams, "K streams")
        self._check_shape("actions_log_prob", transition.actions_log_prob, self.num_heads, "H heads")

        # Core
        self.observations[self.step].copy_(transition.observations)
        self.actions[self.step].copy_(transition.actions)  # type: ignore[arg-type]
        self.rewards[self.step].copy_(transition.rewards)  # type: ignore[arg-type]
        self.dones[self.step].copy_(transition.dones.view(-1, 1))  # type: ignore[union-attr]

        # Reinforcement learning
        self.values[self.step].copy_(transition.values)  # type: ignore[arg-type]
        self.actions_log_prob[self.step].copy_(transition.actions_log_prob)  # type: ignore[arg-type]
        if self.distribution_params is None:
            self.distribution_params = tuple(
                torch.zeros(self.num_transitions_per_env, *p.shape, device=self.device)
                for p in transition.distribution_params  # type: ignore[union-attr]
            )
        for buffer, p in zip(self.distribution_params, transition.distribution_params, strict=True):  # type: ignore[arg-type]
            buffer[self.step].copy_(p)

        self.step += 1

    def recurrent_mini_batch_generator(
        self, num_mini_batches: int, num_epochs: int = 8
    ) -> Generator[RolloutStorage.Batch, None, None]:
        """Not supported: the two-head ROA actor is feed-forward."""
        raise NotImplementedError("MultiStreamRolloutStorage supports feed-forward models only.")
