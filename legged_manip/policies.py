"""Trained policies as callables on the env's observations: a run's checkpoint (deployment mode: phi's latent, the
mean action) or an exported TorchScript / ONNX file through the deploy runtime. Used by play, the evaluations and
export."""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from confcheck import ConfigError
from legged_manip.deploy.runtime import load_backend
from legged_manip.obs_layout import ACTOR_EXTRA_GROUPS
from legged_manip.run_args import TrainArgs
from legged_manip.runs import checkpoint_path


def actor_state(obs: Any) -> torch.Tensor:
    """What an exported policy takes as ``obs``: s_t, followed by the ``ee_error`` and ``height_scan`` groups that
    the env gives (``EnvCfg.policy_ee_error``, ``EnvCfg.policy_height_scan``), as the actor read them in training."""
    names = set(obs.keys())
    extra = [obs[name] for name in ACTOR_EXTRA_GROUPS if name in names]
    return torch.cat((obs["policy"], *extra), dim=-1) if extra else obs["policy"]


class ExportedPolicy:
    """An exported deployable policy (TorchScript or ONNX) called on the env's batched observations.

    The file is loaded by the deploy runtime's backend (:func:`legged_manip.deploy.runtime.load_backend`); this
    wrapper moves the actor's state (:func:`actor_state`) and the ``history`` group to numpy on the CPU and the
    actions back to the env device.
    """

    def __init__(self, path: Path, obs_dim: int, history_shape: tuple[int, int], device: torch.device) -> None:
        """Load ``path`` and check its input widths against the env's ``(obs_dim, (T, d))``."""
        self.path = path
        self.device = device
        self._backend = load_backend(path, num_threads=torch.get_num_threads())
        self.kind = self._backend.kind
        self.meta = self._backend.metadata
        inputs = self.meta.get("inputs")
        if inputs:
            want = {"obs": [-1, obs_dim], "history": [-1, *history_shape]}
            for name, shape in want.items():
                if list(inputs.get(name, shape)) != shape:
                    raise ConfigError(f"--policy: {path} takes {name} of shape {inputs[name]}, the env gives {shape}")

    def __call__(self, obs: Any) -> torch.Tensor:
        """Actions ``(N, A)`` on the env device from the ``policy`` and ``history`` groups."""
        state = actor_state(obs).detach().float().cpu().numpy()
        history = obs["history"].detach().float().cpu().numpy()
        return torch.as_tensor(self._backend(state, history)).to(self.device)


LATENTS: tuple[str, ...] = ("phi", "mu")
"""Where a checkpoint's actor takes its latent z_t from when it is evaluated: ``phi`` (the adaptation module on the
proprio history, what a robot deploys) or ``mu`` (the privileged encoder on the simulator's extrinsics e_t, which only
a simulation can give: the expert's latent, the upper bound that ROA closes the gap to)."""


def load_policy(env: Any, *, run_dir: str | Path = "", checkpoint: int | None = None, device: str = "cpu",
                policy_file: str = "", train_args: TrainArgs | None = None, verbose: bool = False,
                latent: str | None = None) -> tuple[Callable[[Any], torch.Tensor], str]:
    """The deployment-mode policy (the mean action) for ``env`` and a one-line description of where it comes from.

    Args:
        env: The env the policy acts in (its observation widths are checked against an exported file).
        run_dir: The run whose checkpoint is loaded (when ``policy_file`` is empty).
        checkpoint: Iteration of the checkpoint; the newest when ``None``.
        device: Where the checkpoint's networks run.
        policy_file: An exported ``.onnx`` / ``.pt`` file to run instead of a checkpoint.
        train_args: The run's args (:func:`legged_manip.runs.load_run_args`), needed for a checkpoint.
        verbose: Show rsl-rl's printout of the networks.
        latent: One of :data:`LATENTS`: ``phi`` (deployment) or ``mu`` (the privileged encoder; checkpoints only).
            ``None``: phi, or mu for an expert-mode run (which has no phi; ``phi`` is refused for one).
    """
    if latent is not None and latent not in LATENTS:
        raise ConfigError(f"--latent: {latent!r} is not one of {list(LATENTS)}")
    if policy_file:
        if latent == "mu":
            raise ConfigError(f"--latent: an exported policy holds phi only (its inputs are the proprio state and "
                              f"history); --latent {latent} needs a run's checkpoint")
        obs = env.get_observations()
        policy = ExportedPolicy(Path(policy_file), int(actor_state(obs).shape[-1]),
                                (int(obs["history"].shape[1]), int(obs["history"].shape[2])), env.device)
        return policy, f"{policy.kind} policy {policy_file}"
    if train_args is None:
        raise ValueError("load_policy: a checkpoint needs the run's train_args")
    ckpt = checkpoint_path(Path(run_dir), checkpoint)
    runner = make_runner(env, train_args.agent.to_rsl_rl_dict(), device, verbose=verbose)
    runner.load(str(ckpt), map_location=device)
    actor = runner.get_inference_policy(device=device)
    has_phi = bool(getattr(actor, "has_adaptation", False))
    if latent is None:
        latent = "phi" if has_phi else "mu"
    if latent == "phi" and not has_phi:
        raise ConfigError(f"--latent: the run {run_dir} was trained in expert mode and has no adaptation module phi; "
                          f"evaluate it with --latent mu")
    if latent == "mu":
        actor.latent_source = "encoder"
    source = getattr(actor, "latent_source", "none")
    return actor, f"checkpoint {ckpt} (latent from {'phi' if source == 'adaptation' else 'mu'}, deterministic)"


def make_runner(env: Any, agent_cfg: dict[str, Any], device: str, verbose: bool = False) -> Any:
    """An rsl-rl runner without a log directory (for loading a checkpoint) for ``env``; its constructor's printout
    of the observation sets and the networks is dropped unless ``verbose``."""
    from rsl_rl_ext.runner import ROAOnPolicyRunner

    with contextlib.nullcontext() if verbose else contextlib.redirect_stdout(io.StringIO()):
        return ROAOnPolicyRunner(env, agent_cfg, log_dir=None, device=device)
