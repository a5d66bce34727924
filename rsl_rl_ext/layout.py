"""The contract between the task and the learner: reward streams, policy heads, action layout, observation groups.

Every stream, head and action index used in ``rsl_rl_ext`` derives from the constants here; there are no magic
indices. The task side (``legged_manip``) imports the same names, and ``tests/test_contract.py`` checks that the env
and the robot description agree with them; ``rsl_rl_ext`` itself imports nothing from ``legged_manip``. How many
actions each head has, and their initial std, are the robot's: the task's agent factory sets them
(``ActorCfg.head_sizes``, ``ActorCfg.init_std``; for the paper's legged manipulator 12 leg joints, then 6 arm joints,
supplementary section 4).
"""

from __future__ import annotations

from collections.abc import Sequence

STREAMS: tuple[str, ...] = ("manip", "loco")
"""Reward streams in the order of ``extras["reward_streams"][:, k]``, of the critic's value heads and of every
``(..., K)`` tensor (rewards, values, returns, advantages)."""

HEADS: tuple[str, ...] = ("leg", "arm")
"""Policy heads in the order of the actor's outputs and of every ``(..., H)`` log-probability tensor."""

OBS_GROUPS: tuple[str, ...] = ("policy", "privileged", "history", "critic")
"""Observation groups the env returns (its TensorDict keys): proprioception s_t, privileged extrinsics e_t, the
history of s_t for the adaptation module, and the critic's input."""

STREAM_INDEX: dict[str, int] = {name: i for i, name in enumerate(STREAMS)}
"""Position of each stream along the trailing ``K`` axis."""

HEAD_INDEX: dict[str, int] = {name: i for i, name in enumerate(HEADS)}
"""Position of each head along the trailing ``H`` axis."""

HEAD_PRIMARY_STREAM: dict[str, str] = {"leg": "loco", "arm": "manip"}
"""The stream each head is mainly credited with under advantage mixing (supplementary section 5): the arm head
weights ``A_manip + beta A_loco``, the leg head ``beta A_manip + A_loco``."""

def head_slices(head_sizes: Sequence[int]) -> tuple[slice, ...]:
    """Return the contiguous slices of consecutive heads of the given sizes.

    Args:
        head_sizes: Number of outputs of each head, in output order.

    Returns:
        One slice per head; ``head_slices((12, 6)) == (slice(0, 12), slice(12, 18))``.
    """
    slices = []
    start = 0
    for size in head_sizes:
        slices.append(slice(start, start + int(size)))
        start += int(size)
    return tuple(slices)


ROA_MODES: tuple[str, ...] = ("roa", "rma", "expert")
"""Training modes.

* ``roa``: Algorithm 1 as above, lambda from ``roa_lambda_schedule``.
* ``rma``: the same alternation with lambda fixed at 0. Every H-th update rolls out with phi's latent and updates
  only phi on ``|| sg[z_mu] - z_phi ||_2``; the other updates roll out with mu's latent and train the policy, mu and
  the critic by PPO alone, so mu is never pulled toward phi. This is RMA's objective run online, in one phase, with
  phi fitted on the states its own latent visits; it is not RMA's two-phase protocol (train the expert to the end,
  then fit phi with the policy frozen).
* ``expert``: no phi at all; every update is a PPO update with mu's latent (the privileged teacher).
"""

ADVANTAGE_NORMALIZATIONS: tuple[str, ...] = ("joint", "per_stream", "none")
"""``joint``: one mean/std over every entry of every stream (reference code); ``per_stream``: one per stream;
``none``: raw advantages."""

OBS_SETS: tuple[str, ...] = ("actor", "critic", "encoder", "adaptation")
"""Observation sets the runner config's ``obs_groups`` must name (``adaptation`` is not needed in expert mode)."""


def needed_obs_sets(mode: str) -> list[str]:
    """The observation sets (:data:`OBS_SETS`) a runner of ``mode`` must map to groups: all but ``adaptation`` in
    expert mode."""
    return [s for s in OBS_SETS if not (s == "adaptation" and mode == "expert")]


def _check_layout() -> None:
    """Fail at import if the named constants disagree with each other."""
    if set(HEAD_PRIMARY_STREAM) != set(HEADS) or not set(HEAD_PRIMARY_STREAM.values()) <= set(STREAMS):
        raise RuntimeError(f"HEAD_PRIMARY_STREAM {HEAD_PRIMARY_STREAM} must map every head of {HEADS} to a stream.")


_check_layout()
