"""Export of the deployable policy (phi + policy network, deterministic mean) to ONNX and TorchScript, with metadata.

Both files take ``obs`` ``(N, d_s)`` and ``history`` ``(N, T, d_s)`` and return ``actions`` ``(N, A)``; the batch size
is dynamic. The caller's metadata (joint order, default pose, action delta ranges, dt, observation layout, ...) is
stored as JSON: one ``metadata_props`` entry per key in the ONNX file (one file, no external data), and a single
``metadata.json`` entry in the TorchScript file's ``_extra_files``.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import onnx
import torch

from rsl_rl_ext.layout import HEADS, STREAMS
from rsl_rl_ext.models import DeployablePolicy, ROAActorModel

EXPORT_FORMAT_VERSION = 1
"""Bumped whenever the exported inputs, outputs or metadata keys change meaning."""

TORCHSCRIPT_METADATA_FILE = "metadata.json"
"""Name of the ``_extra_files`` entry holding the metadata in a TorchScript export."""

ONNX_OPSET = 18
"""ONNX opset of the export (the one rsl_rl 6.1.0 uses)."""


@dataclass(kw_only=True, frozen=True)
class PolicyMetadata:
    """What a deployment needs besides the network, checked against the policy at export."""

    joint_names: tuple[str, ...]
    """Actuated joints in action order (policy order)."""
    default_joint_pos: tuple[float, ...]
    """Default joint targets [rad], one per action: target = default + action * delta range."""
    action_delta_range: tuple[float, ...]
    """Action scale [rad] per joint (supplementary section 3: 0.45 legs, [2.1, 1.0, 1.0, 2.1, 1.7, 2.1] arm)."""
    dt: float
    """Policy period [s] (supplementary section 3: 0.02, 50 Hz)."""
    observation_layout: tuple[tuple[str, int], ...]
    """Named blocks of ``obs`` in order, as ``(name, width)``; the widths must sum to the width of ``obs``."""
    extra: Mapping[str, Any] = field(default_factory=dict)
    """Further JSON-serialisable entries (command ranges, task id, git commit, ...)."""

    def __post_init__(self) -> None:
        """Check lengths and values."""
        n = len(self.joint_names)
        for name in ("default_joint_pos", "action_delta_range"):
            values = getattr(self, name)
            if len(values) != n:
                raise ValueError(f"PolicyMetadata.{name} has {len(values)} entries, joint_names has {n}.")
            if not all(isinstance(v, int | float) and math.isfinite(v) for v in values):
                raise ValueError(f"PolicyMetadata.{name} must hold finite numbers, got {values!r}.")
        if not (isinstance(self.dt, int | float) and math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"PolicyMetadata.dt must be a positive number of seconds, got {self.dt!r}.")
        for entry in self.observation_layout:
            if len(entry) != 2 or not isinstance(entry[0], str) or not isinstance(entry[1], int) or entry[1] < 1:
                raise ValueError(f"PolicyMetadata.observation_layout entries are (name, width >= 1), got {entry!r}.")

    @property
    def observation_width(self) -> int:
        """Sum of the observation block widths."""
        return sum(width for _, width in self.observation_layout)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict; ``extra`` entries are merged at the top level."""
        out: dict[str, Any] = {
            "joint_names": list(self.joint_names),
            "default_joint_pos": [float(v) for v in self.default_joint_pos],
            "action_delta_range": [float(v) for v in self.action_delta_range],
            "dt": float(self.dt),
            "observation_layout": [[name, int(width)] for name, width in self.observation_layout],
        }
        clash = set(out) & set(self.extra)
        if clash:
            raise ValueError(f"PolicyMetadata.extra repeats the keys {sorted(clash)}.")
        return {**out, **dict(self.extra)}


def _deployable(actor: ROAActorModel) -> DeployablePolicy:
    """The CPU, eval-mode deployable wrapper of ``actor``."""
    if not isinstance(actor, ROAActorModel):
        raise TypeError(f"Export needs a ROAActorModel, got {type(actor).__name__}.")
    wrapper = actor.as_onnx()
    wrapper.to("cpu")
    wrapper.eval()
    return wrapper  # type: ignore[return-value]


def build_metadata(
    wrapper: DeployablePolicy, metadata: PolicyMetadata | Mapping[str, Any] | None,
    head_sizes: Sequence[int] = (),
) -> dict[str, Any]:
    """Merge the caller's metadata with the export's own description of the inputs and outputs.

    Args:
        wrapper: The deployable policy being exported.
        metadata: The caller's metadata, checked against the policy when it is a :class:`PolicyMetadata`.
        head_sizes: Actions per head of the policy (``action_heads``; none listed when empty).

    Returns:
        A JSON-serialisable dict.
    """
    with torch.no_grad():
        num_actions = int(wrapper(*wrapper.get_dummy_inputs()).shape[-1])
    if isinstance(metadata, PolicyMetadata):
        if len(metadata.joint_names) != num_actions:
            raise ValueError(f"The metadata names {len(metadata.joint_names)} joints; the policy has {num_actions}.")
        if metadata.observation_layout and metadata.observation_width != wrapper.obs_dim:
            raise ValueError(
                f"The observation layout sums to {metadata.observation_width}; the policy's obs is {wrapper.obs_dim}."
            )
        caller = metadata.to_dict()
    else:
        caller = dict(metadata or {})
    own = {
        "export_format_version": EXPORT_FORMAT_VERSION,
        "inputs": {"obs": [-1, wrapper.obs_dim], "history": [-1, wrapper.history_length, wrapper.frame_dim]},
        "outputs": {"actions": [-1, num_actions]},
        "history_order": "oldest frame first",
        "action_heads": dict(zip(HEADS, (int(s) for s in head_sizes), strict=True))
        if len(head_sizes) == len(HEADS) and sum(head_sizes) == num_actions else {},
        "reward_streams": list(STREAMS),
    }
    clash = set(own) & set(caller)
    if clash:
        raise ValueError(f"The metadata keys {sorted(clash)} are reserved for the exporter.")
    merged = {**caller, **own}
    try:
        json.dumps(merged)
    except TypeError as err:
        raise ValueError(f"Policy metadata must be JSON-serialisable: {err}") from err
    return merged


def export_onnx(
    actor: ROAActorModel,
    path: str | Path,
    metadata: PolicyMetadata | Mapping[str, Any] | None = None,
    opset_version: int = ONNX_OPSET,
) -> Path:
    """Write the deployable policy to one self-contained ONNX file with the metadata in ``metadata_props``.

    Args:
        actor: The trained actor (must have an adaptation module).
        path: Output file; parent folders are created.
        metadata: The caller's metadata; every value is stored JSON-encoded under its key.
        opset_version: ONNX opset.

    Returns:
        The path written.
    """
    wrapper, meta, path = _prepare(actor, path, metadata)
    names = [*wrapper.input_names, *wrapper.output_names]
    with warnings.catch_warnings():
        # The TorchScript-based exporter is chosen on purpose: it writes a single file (no external weights)
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.onnx.export(
            wrapper,
            wrapper.get_dummy_inputs(),
            str(path),
            dynamo=False,
            export_params=True,
            opset_version=opset_version,
            input_names=wrapper.input_names,
            output_names=wrapper.output_names,
            dynamic_axes={name: {0: "batch"} for name in names},
        )
    model = onnx.load(str(path))
    del model.metadata_props[:]
    for key, value in meta.items():
        entry = model.metadata_props.add()
        entry.key = key
        entry.value = json.dumps(value)
    onnx.checker.check_model(model)
    onnx.save_model(model, str(path), save_as_external_data=False)
    return path


def _prepare(actor: ROAActorModel, path: str | Path,
             metadata: PolicyMetadata | Mapping[str, Any] | None) -> tuple[Any, dict[str, Any], Path]:
    """The deployable wrapper, its full metadata, and the output path with its folder created."""
    wrapper = _deployable(actor)
    meta = build_metadata(wrapper, metadata, getattr(actor.mlp, "head_sizes", ()))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return wrapper, meta, path


def export_torchscript(
    actor: ROAActorModel, path: str | Path, metadata: PolicyMetadata | Mapping[str, Any] | None = None
) -> Path:
    """Write the deployable policy as a scripted TorchScript module with ``metadata.json`` in ``_extra_files``.

    Args:
        actor: The trained actor (must have an adaptation module).
        path: Output file; parent folders are created.
        metadata: The caller's metadata.

    Returns:
        The path written.
    """
    wrapper, meta, path = _prepare(actor, path, metadata)
    with warnings.catch_warnings():
        # torch.jit.script is deprecated upstream but is what rsl_rl's runner and C++ deployments load
        warnings.simplefilter("ignore", DeprecationWarning)
        warnings.simplefilter("ignore", FutureWarning)
        scripted = torch.jit.script(wrapper)
        torch.jit.save(scripted, str(path), _extra_files={TORCHSCRIPT_METADATA_FILE: json.dumps(meta)})
    return path


def read_onnx_metadata(path: str | Path) -> dict[str, Any]:
    """The metadata of an ONNX file written by :func:`export_onnx`, JSON-decoded."""
    model = onnx.load(str(path), load_external_data=False)
    return {entry.key: json.loads(entry.value) for entry in model.metadata_props}


def read_torchscript_metadata(path: str | Path) -> dict[str, Any]:
    """The metadata of a TorchScript file written by :func:`export_torchscript`."""
    extra = {TORCHSCRIPT_METADATA_FILE: ""}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.jit.load(str(path), map_location="cpu", _extra_files=extra)
    if not extra[TORCHSCRIPT_METADATA_FILE]:
        raise ValueError(f"{path} has no '{TORCHSCRIPT_METADATA_FILE}' entry: write it with export_torchscript.")
    return json.loads(extra[TORCHSCRIPT_METADATA_FILE])
