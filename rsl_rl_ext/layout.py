"""Named orders of the reward streams, the policy heads and the action vector.

Every stream, head and action index used in ``rsl_rl_ext`` derives from the constants here; there are no magic
indices. The action layout follows the robot's policy order (``legged_manip.robot``): 12 leg joints, then 6 arm joints.
"""

from __future__ import annotations

from collections.abc import Sequence

from legged_manip import robot

STREAMS: tuple[str, ...] = ("manip", "loco")
"""Reward streams in the order of ``extras["reward_streams"][:, k]``, of the critic's value heads and of every
``(..., K)`` tensor (rewards, values, returns, advantages)."""

HEADS: tuple[str, ...] = ("leg", "arm")
"""Policy heads in the order of the actor's outputs and of every ``(..., H)`` log-probability tensor."""

HEAD_SIZES: dict[str, int] = {"leg": robot.NUM_LEG_JOINTS, "arm": robot.NUM_ARM_JOINTS}
"""Number of actions per head (12 leg joints, 6 arm joints; supplementary section 4)."""

HEAD_SLICES: dict[str, slice] = {"leg": robot.LEG_SLICE, "arm": robot.ARM_SLICE}
"""Where each head's actions sit inside the 18-wide action vector (policy order)."""

NUM_ACTIONS: int = robot.NUM_ACTUATED
"""Width of the action vector: 18."""

STREAM_INDEX: dict[str, int] = {name: i for i, name in enumerate(STREAMS)}
"""Position of each stream along the trailing ``K`` axis."""

HEAD_INDEX: dict[str, int] = {name: i for i, name in enumerate(HEADS)}
"""Position of each head along the trailing ``H`` axis."""

HEAD_PRIMARY_STREAM: dict[str, str] = {"leg": "loco", "arm": "manip"}
"""The stream each head is mainly credited with under advantage mixing (supplementary section 5): the arm head
weights ``A_manip + beta A_loco``, the leg head ``beta A_manip + A_loco``."""

REFERENCE_INIT_STD: tuple[float, ...] = (0.8, 1.0, 1.0) * len(robot.LEGS) + (1.0,) * robot.NUM_ARM_JOINTS
"""Initial action std in policy order: [0.8, 1, 1] per leg, 1 per arm joint (reference code ``init_std``)."""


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


def _check_layout() -> None:
    """Fail at import if the named constants disagree with each other."""
    if set(HEAD_PRIMARY_STREAM) != set(HEADS) or not set(HEAD_PRIMARY_STREAM.values()) <= set(STREAMS):
        raise RuntimeError(f"HEAD_PRIMARY_STREAM {HEAD_PRIMARY_STREAM} must map every head of {HEADS} to a stream.")
    expected = dict(zip(HEADS, head_slices([HEAD_SIZES[h] for h in HEADS]), strict=True))
    if expected != HEAD_SLICES:
        raise RuntimeError(f"HEAD_SLICES {HEAD_SLICES} must tile the action vector in HEADS order: {expected}.")
    if len(REFERENCE_INIT_STD) != NUM_ACTIONS:
        raise RuntimeError(f"REFERENCE_INIT_STD has {len(REFERENCE_INIT_STD)} entries, expected {NUM_ACTIONS}.")


_check_layout()
