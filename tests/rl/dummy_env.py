"""A tiny vectorised env with the observation groups and reward streams of the real task, for CPU tests."""

from __future__ import annotations

import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from rsl_rl_ext.layout import HEADS, STREAMS, head_slices

HEAD_SIZES: tuple[int, int] = (12, 6)
"""Actions of the leg and arm heads in these tests (the paper robot's split)."""
NUM_ACTIONS: int = sum(HEAD_SIZES)
"""Width of the test action vector."""
HEAD_SLICES: dict[str, slice] = dict(zip(HEADS, head_slices(HEAD_SIZES), strict=True))
"""Where each head's actions sit in the test action vector."""
INIT_STD: tuple[float, ...] = (0.8, 1.0, 1.0) * 4 + (1.0,) * 6
"""Initial std of the test actor (the reference code's)."""


class DummyEnv(VecEnv):
    """Random linear dynamics whose best actions depend on hidden extrinsics.

    Observation groups (all fresh tensors every step): ``policy`` (N, d_s), ``privileged`` (N, d_e),
    ``history`` (N, T, d_s) with the T previous ``policy`` frames oldest first, and ``critic`` (N, d_s + d_e).
    ``extras["reward_streams"]`` is (N, 2) in :data:`STREAMS` order: the manip stream rewards the arm actions
    for matching an extrinsics-dependent target, the loco stream the leg actions.
    """

    def __init__(
        self,
        num_envs: int = 8,
        proprio_dim: int = 75,
        privileged_dim: int = 24,
        history_length: int = 10,
        max_episode_length: int = 12,
        termination_prob: float = 0.05,
        seed: int = 0,
        emit_streams: bool = True,
    ) -> None:
        """Build the env and reset every sub-env (rsl_rl never calls reset)."""
        self.num_envs = num_envs
        self.num_actions = NUM_ACTIONS
        self.max_episode_length = max_episode_length
        self.device = "cpu"
        self.cfg = {"name": "dummy"}
        self.proprio_dim = proprio_dim
        self.privileged_dim = privileged_dim
        self.history_length = history_length
        self.termination_prob = termination_prob
        self.emit_streams = emit_streams
        self.generator = torch.Generator().manual_seed(seed)
        self.target_map = torch.randn(privileged_dim, NUM_ACTIONS, generator=self.generator) / privileged_dim**0.5
        self.episode_length_buf = torch.zeros(num_envs, dtype=torch.long)
        self.state = torch.zeros(num_envs, proprio_dim)
        self.history = torch.zeros(num_envs, history_length, proprio_dim)
        self.extrinsics = torch.zeros(num_envs, privileged_dim)
        self._reset(torch.ones(num_envs, dtype=torch.bool))

    def _reset(self, mask: torch.Tensor) -> None:
        """Re-sample the state and extrinsics of the masked envs and clear their history."""
        n = int(mask.sum())
        if n == 0:
            return
        self.state[mask] = 0.1 * torch.randn(n, self.proprio_dim, generator=self.generator)
        self.extrinsics[mask] = torch.randn(n, self.privileged_dim, generator=self.generator)
        self.history[mask] = 0.0
        self.episode_length_buf[mask] = 0

    def get_observations(self) -> TensorDict:
        """Current observations (no reset)."""
        return TensorDict(
            {
                "policy": self.state.clone(),
                "privileged": self.extrinsics.clone(),
                "history": self.history.clone(),
                "critic": torch.cat([self.state, self.extrinsics], dim=-1),
            },
            batch_size=[self.num_envs],
        )

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        """Advance every env one step and auto-reset finished ones."""
        actions = actions.clamp(-1.0, 1.0)
        target = torch.tanh(self.extrinsics @ self.target_map)  # (N, A)
        error = (actions - target).pow(2)
        streams = {
            "manip": -error[:, HEAD_SLICES["arm"]].mean(dim=-1),
            "loco": -error[:, HEAD_SLICES["leg"]].mean(dim=-1),
        }
        reward_streams = torch.stack([streams[name] for name in STREAMS], dim=-1)  # (N, K)

        # History of previous frames (oldest first), then the new state
        self.history = torch.cat([self.history[:, 1:], self.state.unsqueeze(1)], dim=1)
        width = min(self.proprio_dim, self.num_actions)
        self.state = 0.9 * self.state + 0.05 * torch.randn(self.num_envs, self.proprio_dim, generator=self.generator)
        self.state[:, :width] += 0.1 * actions[:, :width]

        # Terminations and time-outs
        self.episode_length_buf += 1
        terminated = torch.rand(self.num_envs, generator=self.generator) < self.termination_prob
        time_outs = (self.episode_length_buf >= self.max_episode_length) & ~terminated
        dones = terminated | time_outs
        self._reset(dones)

        extras: dict = {
            "time_outs": time_outs,
            "log": {f"Episode_Reward/{name}": streams[name].mean() for name in STREAMS},
        }
        if self.emit_streams:
            extras["reward_streams"] = reward_streams
        return self.get_observations(), reward_streams.sum(dim=-1), dones, extras
