"""PPO with two reward streams, advantage mixing over two policy heads, and Regularized Online Adaptation.

Supplementary Algorithm 1: on updates with ``num_updates % H == 0`` the rollout uses phi's latent and only phi is
updated, on ``|| sg[z_mu] - z_phi ||_2``; on every other update the rollout uses mu's latent and the policy, mu and
the critic are updated on ``-J + lambda || z_mu - sg[z_phi] ||_2``, where J is the advantage-mixing objective
(supplementary section 5). The counter starts at 0, so the first update is an adaptation update, as in the
reference code (``it % dagger_update_freq == 0``, from ``it = 0``).
"""

from __future__ import annotations

from itertools import chain
from typing import Any

import torch
import torch.nn as nn
from rsl_rl.algorithms import PPO
from rsl_rl.env import VecEnv
from rsl_rl.models import MLPModel
from rsl_rl.utils import reduce_gradients_in_buckets, resolve_class, resolve_obs_groups, resolve_optimizer
from tensordict import TensorDict

from confcheck import validate_fields
from rsl_rl_ext.config import AlgorithmCfg
from rsl_rl_ext.distributions import HeadwiseGaussian
from rsl_rl_ext.layout import HEADS, STREAMS, needed_obs_sets
from rsl_rl_ext.losses import (
    adaptation_loss,
    bootstrap_time_outs,
    clipped_surrogate,
    clipped_value_loss,
    mirror_loss,
    mix_advantages,
    multi_stream_gae,
    normalize_advantages,
    roa_regulariser,
)
from rsl_rl_ext.models import ROAActorModel
from rsl_rl_ext.schedules import LinearSchedule, beta_ramp, paper_roa_lambda
from rsl_rl_ext.storage import MultiStreamRolloutStorage

ALGORITHM_PATH = "agent.algorithm"
"""Where the algorithm's settings sit in the typed config (``--agent.algorithm.*``); its bounds are declared there
(:class:`rsl_rl_ext.config.AlgorithmCfg`) and checked here too for runners built from a plain dict."""


class RewardStreamError(ValueError):
    """The environment's ``extras["reward_streams"]`` is missing, mis-shaped or not finite."""


class MixedAdvantageROAPPO(PPO):
    """rsl_rl 6.1.0 PPO subclass: two-stream GAE, per-head mixed advantages and ratios, and ROA.

    The policy-phase optimiser holds the policy network, the std, mu and the critic; phi has its own Adam and is
    updated only on adaptation iterations. Every counter the schedules depend on (``num_updates``) is checkpointed.
    """

    actor: ROAActorModel
    """The actor (possibly a ``torch.compile`` wrapper; mode flags are set on ``_raw_actor``)."""

    storage: MultiStreamRolloutStorage
    """Rollout storage with K streams and H heads."""

    def __init__(
        self,
        actor: ROAActorModel,
        critic: MLPModel,
        storage: MultiStreamRolloutStorage,
        num_learning_epochs: int = 5,
        num_mini_batches: int = 4,
        clip_param: float = 0.2,
        gamma: float = 0.99,
        lam: float = 0.95,
        value_loss_coef: float = 1.0,
        entropy_coef: float = 0.0,
        learning_rate: float = 2e-4,
        max_grad_norm: float = 1.0,
        optimizer: str = "adam",
        use_clipped_value_loss: bool = True,
        schedule: str = "fixed",
        desired_kl: float | None = None,
        normalize_advantage_per_mini_batch: bool = False,
        use_mixed_precision: bool = False,
        device: str = "cpu",
        rnd_cfg: dict | None = None,
        symmetry_cfg: dict | None = None,
        multi_gpu_cfg: dict | None = None,
        grad_reduce_bucket_mb: float = 25,
        mode: str = "roa",
        adaptation_interval: int = 20,
        adaptation_learning_rate: float = 2e-4,
        adaptation_num_learning_epochs: int = 5,
        adaptation_num_mini_batches: int = 4,
        adaptation_max_grad_norm: float = 1.0,
        beta_schedule: LinearSchedule | dict[str, Any] | None = None,
        roa_lambda_schedule: LinearSchedule | dict[str, Any] | None = None,
        mixing: bool = True,
        advantage_normalization: str = "joint",
        mirror_loss_coef: float = 0.0,
        mirror: Any = None,
    ) -> None:
        """Build the algorithm.

        The arguments up to ``grad_reduce_bucket_mb`` are rsl_rl's PPO arguments (defaults changed to the paper's
        values: entropy 0, lr 2e-4 fixed). The rest:

        Args:
            actor: A :class:`ROAActorModel` with a :class:`HeadwiseGaussian` distribution.
            critic: A model with one value output per stream (:data:`STREAMS` order).
            storage: A :class:`MultiStreamRolloutStorage`.
            mode: One of :data:`ROA_MODES`.
            adaptation_interval: H: every H-th update is an adaptation update.
            adaptation_learning_rate: Fixed learning rate of phi's Adam.
            adaptation_num_learning_epochs: Epochs of an adaptation update.
            adaptation_num_mini_batches: Mini-batches per epoch of an adaptation update.
            adaptation_max_grad_norm: Gradient-norm clip of phi.
            beta_schedule: Advantage-mixing beta over ``num_updates`` (default: 0 to 1 over 3000 updates).
            roa_lambda_schedule: ROA lambda over ``num_updates`` (default: the paper's; ignored unless
                ``mode == "roa"``).
            mixing: ``False`` trains both heads on the plain summed advantage.
            advantage_normalization: One of :data:`rsl_rl_ext.layout.ADVANTAGE_NORMALIZATIONS`.
            mirror_loss_coef: Weight of :func:`~rsl_rl_ext.losses.mirror_loss` in the policy phase (0: off).
            mirror: The task's mirror, with ``observations(TensorDict) -> TensorDict`` and
                ``actions(Tensor) -> Tensor``; needed when ``mirror_loss_coef > 0``.
        """
        # Validate what PPO does not check
        if rnd_cfg is not None or symmetry_cfg is not None:
            raise ValueError(
                "MixedAdvantageROAPPO does not support the RND or symmetry extensions: remove 'rnd_cfg' and"
                " 'symmetry_cfg' from the algorithm config."
            )

        validate_fields(AlgorithmCfg, {"mode": mode, "adaptation_interval": adaptation_interval,
                                       "advantage_normalization": advantage_normalization,
                                       "mirror_loss_coef": mirror_loss_coef}, ALGORITHM_PATH)
        if mirror_loss_coef > 0.0 and not (callable(getattr(mirror, "observations", None))
                                           and callable(getattr(mirror, "actions", None))):
            raise ValueError(
                f"mirror_loss_coef={mirror_loss_coef} needs the task's mirror (an object with observations() and"
                f" actions()), got {type(mirror).__name__}."
            )
        if not isinstance(actor, ROAActorModel):
            raise TypeError(f"The actor must be a rsl_rl_ext.models.ROAActorModel, got {type(actor).__name__}.")
        if not isinstance(actor.distribution, HeadwiseGaussian):
            raise TypeError(
                "The actor's distribution must be rsl_rl_ext.distributions.HeadwiseGaussian (per-head log-probs),"
                f" got {type(actor.distribution).__name__}."
            )
        if len(actor.distribution.head_sizes) != len(HEADS):
            num_heads = len(actor.distribution.head_sizes)
            raise ValueError(f"The actor's distribution has {num_heads} heads; the heads {HEADS} are needed.")
        if not isinstance(storage, MultiStreamRolloutStorage):
            raise TypeError(f"The storage must be a MultiStreamRolloutStorage, got {type(storage).__name__}.")
        if (mode == "expert") == actor.has_adaptation:
            raise ValueError(
                f"mode {mode!r} needs an actor {'without' if mode == 'expert' else 'with'} an adaptation module"
                f" (ROAActorModel(with_adaptation={mode != 'expert'})); construct_algorithm sets this for you."
            )

        super().__init__(
            actor,
            critic,
            storage,
            num_learning_epochs=num_learning_epochs,
            num_mini_batches=num_mini_batches,
            clip_param=clip_param,
            gamma=gamma,
            lam=lam,
            value_loss_coef=value_loss_coef,
            entropy_coef=entropy_coef,
            learning_rate=learning_rate,
            max_grad_norm=max_grad_norm,
            optimizer=optimizer,
            use_clipped_value_loss=use_clipped_value_loss,
            schedule=schedule,
            desired_kl=desired_kl,  # type: ignore[arg-type]
            normalize_advantage_per_mini_batch=normalize_advantage_per_mini_batch,
            use_mixed_precision=use_mixed_precision,
            device=device,
            multi_gpu_cfg=multi_gpu_cfg,
            grad_reduce_bucket_mb=grad_reduce_bucket_mb,
        )

        # ROA settings
        self.mode = mode
        self.adaptation_interval = adaptation_interval
        self.adaptation_learning_rate = adaptation_learning_rate
        self.adaptation_num_learning_epochs = adaptation_num_learning_epochs
        self.adaptation_num_mini_batches = adaptation_num_mini_batches
        self.adaptation_max_grad_norm = adaptation_max_grad_norm
        self.beta_schedule = LinearSchedule.coerce(beta_ramp() if beta_schedule is None else beta_schedule, "beta")
        self.roa_lambda_schedule = LinearSchedule.coerce(
            paper_roa_lambda() if roa_lambda_schedule is None else roa_lambda_schedule, "roa_lambda"
        )
        self.mixing = mixing
        self.advantage_normalization = advantage_normalization
        self.mirror_loss_coef = float(mirror_loss_coef)
        self.mirror = mirror if self.mirror_loss_coef > 0.0 else None
        self.num_updates = 0
        """Completed calls of :meth:`update` (policy and adaptation alike): the step of every schedule."""

        # Rebuild the main optimiser without phi; phi gets its own Adam
        self.optimizer = resolve_optimizer(optimizer)(self._policy_parameters(), lr=learning_rate)  # type: ignore
        self.adaptation_optimizer: torch.optim.Optimizer | None = None
        if self._raw_actor.has_adaptation:
            self.adaptation_optimizer = torch.optim.Adam(
                self._raw_actor.adaptation_parameters(), lr=adaptation_learning_rate
            )

    # ------------------------------------------------------------------
    # Phase and schedules
    # ------------------------------------------------------------------

    @property
    def is_adaptation_iteration(self) -> bool:
        """Whether the current rollout and update belong to an adaptation phase (``num_updates % H == 0``)."""
        return self._raw_actor.has_adaptation and self.num_updates % self.adaptation_interval == 0

    @property
    def current_beta(self) -> float:
        """Advantage-mixing beta at the current update."""
        return self.beta_schedule(self.num_updates)

    @property
    def current_roa_lambda(self) -> float:
        """ROA lambda at the current update (0 unless ``mode == "roa"``)."""
        return self.roa_lambda_schedule(self.num_updates) if self.mode == "roa" else 0.0

    def _rollout_latent_source(self) -> str:
        """phi's latent on adaptation iterations, mu's otherwise."""
        return "adaptation" if self.is_adaptation_iteration else "encoder"

    def _policy_parameters(self) -> list[nn.Parameter]:
        """Parameters of the policy phase: the actor without phi, and the critic."""
        return list(dict.fromkeys(chain(self._raw_actor.policy_parameters(), self._raw_critic.parameters())))

    # ------------------------------------------------------------------
    # Rollout
    # ------------------------------------------------------------------

    def act(self, obs: TensorDict) -> torch.Tensor:
        """Sample actions with the phase's latent and record per-head log-probabilities ``(N, H)``."""
        self._raw_actor.latent_source = self._rollout_latent_source()
        actions = super().act(obs)
        self.transition.actions_log_prob = self._raw_actor.distribution.head_log_probs(actions).detach()
        return actions

    def _reward_streams(self, extras: dict[str, Any]) -> torch.Tensor:
        """Return ``extras["reward_streams"]`` as a float ``(N, K)`` tensor on the algorithm's device, or raise."""
        if "reward_streams" not in extras:
            raise RewardStreamError(
                f"The environment must return extras['reward_streams'] of shape (num_envs, {len(STREAMS)}) with the"
                f" streams in the order {STREAMS}; the extras hold only {sorted(extras)}."
            )
        streams = extras["reward_streams"]
        expected = (self.storage.num_envs, len(STREAMS))
        if not isinstance(streams, torch.Tensor) or tuple(streams.shape) != expected:
            got = tuple(streams.shape) if isinstance(streams, torch.Tensor) else type(streams).__name__
            raise RewardStreamError(f"extras['reward_streams'] must have shape {expected} {STREAMS}, got {got}.")
        streams = streams.to(device=self.device, dtype=torch.float)
        finite = torch.isfinite(streams).all(dim=0)
        if not bool(finite.all()):
            bad = [name for name, ok in zip(STREAMS, finite.tolist(), strict=True) if not ok]
            raise RewardStreamError(
                f"extras['reward_streams'] holds NaN or Inf in the stream(s) {bad}: check the reward terms of the env."
            )
        return streams

    def process_env_step(
        self, obs: TensorDict, rewards: torch.Tensor, dones: torch.Tensor, extras: dict[str, Any]
    ) -> dict[str, torch.Tensor]:
        """Record one step from the per-stream rewards, bootstrapping time-outs on every stream.

        The scalar ``rewards`` (manip + loco) is only logged; training uses ``extras["reward_streams"]``.
        """
        streams = self._reward_streams(extras)  # (N, K)
        self.transition.rewards = streams
        self.transition.dones = dones
        if "time_outs" in extras:
            self.transition.rewards = bootstrap_time_outs(
                streams, self.transition.values, extras["time_outs"].to(self.device), self.gamma  # type: ignore
            )
        self.storage.add_transition(self.transition)
        self.transition.clear()
        self.actor.reset(dones)
        self.critic.reset(dones)

        step_dict = {"Training/mean_reward": rewards}
        for k, name in enumerate(STREAMS):
            step_dict[f"Training/mean_reward_{name}"] = streams[:, k]
        return step_dict

    def compute_returns(self, obs: TensorDict) -> None:
        """Per-stream GAE into the storage, then advantage normalisation (unless done per mini-batch)."""
        st = self.storage
        last_values = self.critic(obs).detach()  # (N, K)
        advantages, returns = multi_stream_gae(st.rewards, st.values, st.dones, last_values, self.gamma, self.lam)
        st.returns.copy_(returns)
        if not self.normalize_advantage_per_mini_batch:
            advantages = normalize_advantages(advantages, self.advantage_normalization)
        st.advantages.copy_(advantages)

    # ------------------------------------------------------------------
    # Update
    # ------------------------------------------------------------------

    def update(self) -> tuple[dict[str, float], dict[str, float]]:
        """Run the phase's update, advance ``num_updates`` and return ``(loss_dict, stats_dict)``."""
        # This replaces rsl_rl 6.1.0 PPO.update (rsl_rl/algorithms/ppo.py, L201-381); _update_policy mirrors its
        # mini-batch loop (autocast, KL-adaptive lr, clipped surrogate and value loss, multi-GPU reduction, step,
        # normaliser update, storage.clear, the (loss_dict, stats_dict) return). Deliberate differences: per-head
        # ratios on mixed per-stream advantages, the ROA regulariser, one gradient clip over all policy-phase
        # parameters and one std projection per update (both as the reference code), no RND or symmetry.
        # Re-diff against upstream when upgrading rsl-rl-lib.
        beta = self.current_beta
        roa_lambda = self.current_roa_lambda
        adaptation_phase = self.is_adaptation_iteration
        loss_dict = self._update_adaptation() if adaptation_phase else self._update_policy(beta, roa_lambda)
        stats_dict = self._stats(beta, roa_lambda, adaptation_phase)
        self.storage.clear()
        self.num_updates += 1
        return loss_dict, stats_dict

    def _update_policy(self, beta: float, roa_lambda: float) -> dict[str, float]:
        """PPO on the policy, mu and the critic over the rollout collected with mu's latent."""
        actor = self._raw_actor
        actor.latent_source = "encoder"
        distribution: HeadwiseGaussian = actor.distribution  # type: ignore[assignment]
        params = self._policy_parameters()
        sums = {"surrogate": 0.0, "value": 0.0, "entropy": 0.0}
        if actor.has_adaptation:
            sums["roa_regulariser"] = 0.0
        if self.mirror is not None:
            sums["mirror"] = 0.0
        num_steps = 0

        for batch in self.storage.mini_batch_generator(self.num_mini_batches, self.num_learning_epochs):
            # Optionally normalise the advantages per mini-batch
            advantages = batch.advantages  # (B, K)
            if self.normalize_advantage_per_mini_batch:
                with torch.no_grad():
                    advantages = normalize_advantages(advantages, self.advantage_normalization)  # type: ignore

            with torch.amp.autocast(  # type: ignore[attr-defined]
                device_type=torch.device(self.device).type, enabled=self.use_mixed_precision, dtype=torch.bfloat16
            ):
                # Re-evaluate the rollout actions under the current policy, per head
                self.actor(batch.observations, stochastic_output=True)
                head_log_prob = distribution.head_log_probs(batch.actions)  # (B, H)
                values = self.critic(batch.observations)  # (B, K)
                distribution_params = self.actor.output_distribution_params
                entropy = self.actor.output_entropy

                # Adapt the learning rate on the KL divergence (only with schedule="adaptive")
                self._adapt_learning_rate(batch.old_distribution_params, distribution_params)  # type: ignore

                # Per-head clipped surrogate on the mixed advantages
                ratio = torch.exp(head_log_prob - batch.old_actions_log_prob)  # (B, H)
                head_advantages = mix_advantages(advantages, beta, self.mixing)  # type: ignore[arg-type]
                surrogate_loss = clipped_surrogate(ratio, head_advantages, self.clip_param)

                # Clipped value loss over both streams, and the entropy term
                value_loss = clipped_value_loss(
                    values, batch.values, batch.returns, self.clip_param, self.use_clipped_value_loss  # type: ignore
                )
                entropy_loss = -entropy.mean()
                loss = surrogate_loss + self.value_loss_coef * value_loss + self.entropy_coef * entropy_loss

                # ROA regulariser: pull mu toward the (frozen) adaptation latent
                if actor.has_adaptation:
                    z_mu = actor.encoder_latent(batch.observations)  # type: ignore[arg-type]
                    with torch.no_grad():
                        z_phi = actor.adaptation_latent(batch.observations)  # type: ignore[arg-type]
                    regulariser = roa_regulariser(z_mu, z_phi)
                    if roa_lambda > 0.0:
                        loss = loss + roa_lambda * regulariser
                    sums["roa_regulariser"] += regulariser.item()

                # Mirror loss: the action for the mirrored state should be the mirrored action (mu's latent of the
                # mirrored e_t); a deterministic call, which leaves the distribution's state as it is
                if self.mirror is not None:
                    mean = self.actor.output_mean
                    mean_of_mirrored = self.actor(self.mirror.observations(batch.observations))
                    symmetry = mirror_loss(mean_of_mirrored, self.mirror.actions(mean))
                    loss = loss + self.mirror_loss_coef * symmetry
                    sums["mirror"] += symmetry.item()

            # Gradient step; one norm clip over everything this optimiser updates (as the reference code)
            self.optimizer.zero_grad()
            loss.backward()
            if self.is_multi_gpu:
                self.reduce_parameters()
            nn.utils.clip_grad_norm_(params, self.max_grad_norm)
            self.optimizer.step()

            sums["surrogate"] += surrogate_loss.item()
            sums["value"] += value_loss.item()
            sums["entropy"] += entropy_loss.item()
            num_steps += 1

        # Std floor after the PPO update (reference code: enforce_min_std once per update)
        distribution.project_std()

        # Update the observation normalisers (part of the policy phase only)
        obs = self.storage.observations.flatten(0, 1)
        self.actor.update_normalization(obs)  # type: ignore[arg-type]
        self.critic.update_normalization(obs)  # type: ignore[arg-type]

        return {key: value / max(num_steps, 1) for key, value in sums.items()}

    def _update_adaptation(self) -> dict[str, float]:
        """Fit phi to mu's (frozen) latent on the rollout collected with phi's latent; nothing else changes."""
        actor = self._raw_actor
        optimizer = self.adaptation_optimizer
        if optimizer is None:
            raise RuntimeError("An adaptation update needs an adaptation module and its optimiser (not expert mode).")
        params = actor.adaptation_parameters()
        total = 0.0
        num_steps = 0
        generator = self.storage.mini_batch_generator(
            self.adaptation_num_mini_batches, self.adaptation_num_learning_epochs
        )
        for batch in generator:
            with torch.no_grad():
                z_mu = actor.encoder_latent(batch.observations)  # type: ignore[arg-type]
            z_phi = actor.adaptation_latent(batch.observations)  # type: ignore[arg-type]
            loss = adaptation_loss(z_mu, z_phi)

            optimizer.zero_grad()
            loss.backward()
            if self.is_multi_gpu:
                reduce_gradients_in_buckets(params, self.gpu_world_size, self.grad_reduce_bucket_mb)
            nn.utils.clip_grad_norm_(params, self.adaptation_max_grad_norm)
            optimizer.step()

            total += loss.item()
            num_steps += 1

        # Leave no stale gradients on phi for the next policy phase
        optimizer.zero_grad(set_to_none=True)
        return {"adaptation": total / max(num_steps, 1)}

    def _adapt_learning_rate(
        self, old_params: tuple[torch.Tensor, ...], new_params: tuple[torch.Tensor, ...]
    ) -> None:
        """rsl_rl 6.1.0's KL-adaptive learning rate (``PPO.update``), applied to the policy-phase optimiser."""
        if self.desired_kl is None or self.schedule != "adaptive":
            return
        with torch.inference_mode():
            kl_mean = torch.mean(self.actor.get_kl_divergence(old_params, new_params))
            if self.is_multi_gpu:
                torch.distributed.all_reduce(kl_mean, op=torch.distributed.ReduceOp.SUM)
                kl_mean /= self.gpu_world_size
            if self.gpu_global_rank == 0:
                if kl_mean > self.desired_kl * 2.0:
                    self.learning_rate = max(1e-5, self.learning_rate / 1.5)
                elif self.desired_kl / 2.0 > kl_mean > 0.0:
                    self.learning_rate = min(1e-2, self.learning_rate * 1.5)
            if self.is_multi_gpu:
                lr_tensor = torch.tensor(self.learning_rate, device=self.device)
                torch.distributed.broadcast(lr_tensor, src=0)
                self.learning_rate = lr_tensor.item()
            for param_group in self.optimizer.param_groups:
                param_group["lr"] = self.learning_rate

    def _stats(self, beta: float, roa_lambda: float, adaptation_phase: bool) -> dict[str, float]:
        """Diagnostics logged verbatim by rsl_rl's logger, the same keys on every update."""
        distribution: HeadwiseGaussian = self._raw_actor.distribution  # type: ignore[assignment]
        std = distribution.current_std
        stats = {
            "Optimizer/learning_rate": float(self.learning_rate),
            "Optimizer/adaptation_learning_rate": float(self.adaptation_learning_rate),
            "Model/mean_policy_std": float(std.mean()),
            "ROA/beta": float(beta),
            "ROA/lambda": float(roa_lambda),
            "ROA/is_adaptation_iteration": float(adaptation_phase),
            "ROA/num_updates": float(self.num_updates),
        }
        for head, value in zip(HEADS, distribution.head_std_means(), strict=True):
            stats[f"Model/mean_std_{head}"] = value
        return stats

    # ------------------------------------------------------------------
    # Modes, multi-GPU, checkpoints
    # ------------------------------------------------------------------

    def train_mode(self) -> None:
        """Train mode; the latent follows the phase again."""
        super().train_mode()
        self._raw_actor.latent_source = self._rollout_latent_source()

    def eval_mode(self) -> None:
        """Eval mode with the deployable latent: phi's (mu's in expert mode, which has no phi)."""
        super().eval_mode()
        self._raw_actor.latent_source = "adaptation" if self._raw_actor.has_adaptation else "encoder"

    def reduce_parameters(self) -> None:
        """Average the policy-phase gradients across GPUs (phi is reduced in its own update)."""
        reduce_gradients_in_buckets(self._policy_parameters(), self.gpu_world_size, self.grad_reduce_bucket_mb)

    def save(self) -> dict:
        """PPO's checkpoint dict plus phi's optimiser, ``num_updates`` and the mode."""
        saved = super().save()
        saved["adaptation_optimizer_state_dict"] = (
            None if self.adaptation_optimizer is None else self.adaptation_optimizer.state_dict()
        )
        saved["num_updates"] = self.num_updates
        saved["roa_mode"] = self.mode
        return saved

    def get_default_load_cfg(self) -> dict:
        """PPO's selection plus phi's optimiser and the update counter."""
        return {**super().get_default_load_cfg(), "adaptation_optimizer": True, "num_updates": True}

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        """Load a checkpoint written by :meth:`save`; with ``strict`` a missing ROA entry raises."""
        if load_cfg is None:
            load_cfg = self.get_default_load_cfg()
        load_iteration = super().load(loaded_dict, load_cfg, strict)
        if load_cfg.get("adaptation_optimizer") and self.adaptation_optimizer is not None:
            state = loaded_dict.get("adaptation_optimizer_state_dict")
            if state is not None:
                self.adaptation_optimizer.load_state_dict(state)
                self.adaptation_learning_rate = self.adaptation_optimizer.param_groups[0]["lr"]
            elif strict:
                raise KeyError("The checkpoint has no 'adaptation_optimizer_state_dict'; load with strict=False.")
        if load_cfg.get("num_updates"):
            if "num_updates" in loaded_dict:
                self.num_updates = int(loaded_dict["num_updates"])
            elif strict:
                raise KeyError("The checkpoint has no 'num_updates'; load with strict=False to restart the schedules.")
        self._raw_actor.latent_source = self._rollout_latent_source()
        return load_iteration

    @staticmethod
    def construct_algorithm(obs: TensorDict, env: VecEnv, cfg: dict, device: str) -> MixedAdvantageROAPPO:
        """Build the actor, the K-output critic, the multi-stream storage and the algorithm from the runner dict."""
        # Resolve classes and configs
        alg_class, alg_cfg = resolve_class(cfg["algorithm"])
        actor_class, actor_cfg = resolve_class(cfg["actor"])
        critic_class, critic_cfg = resolve_class(cfg["critic"])
        for key in ("rnd_cfg", "symmetry_cfg"):
            if alg_cfg.get(key) is not None:
                raise ValueError(
                    f"MixedAdvantageROAPPO does not support '{key}'; remove it from the algorithm config"
                    + (" (its mirror loss is 'mirror_loss_coef')." if key == "symmetry_cfg" else ".")
                )
            alg_cfg.pop(key, None)
        if alg_cfg.get("mirror_loss_coef", 0.0) > 0.0:
            try:
                alg_cfg["mirror"] = env.mirror  # type: ignore[attr-defined]
            except (AttributeError, ValueError) as err:
                raise ValueError(f"mirror_loss_coef > 0 needs the env's mirror (env.mirror): {err}") from err

        mode = alg_cfg.get("mode", "roa")
        validate_fields(AlgorithmCfg, {"mode": mode}, ALGORITHM_PATH)

        # Every observation set must be spelled out (no fallback to the 'policy' group)
        needed = needed_obs_sets(mode)
        missing = [s for s in needed if s not in cfg["obs_groups"]]
        if missing:
            raise ValueError(
                f"obs_groups must name the observation sets {needed}; missing {missing}. Example:"
                " {'actor': ['policy'], 'critic': ['critic'], 'encoder': ['privileged'], 'adaptation': ['history']}."
            )
        cfg["obs_groups"] = resolve_obs_groups(obs, cfg["obs_groups"], needed)

        # Models: phi only outside expert mode; one value output per stream
        with_adaptation = mode != "expert"
        if actor_cfg.get("with_adaptation", with_adaptation) != with_adaptation:
            raise ValueError(
                f"actor.with_adaptation={actor_cfg['with_adaptation']} contradicts algorithm.mode={mode!r}; drop it,"
                " construct_algorithm sets it from the mode."
            )
        actor_cfg["with_adaptation"] = with_adaptation
        actor = actor_class(obs, cfg["obs_groups"], "actor", env.num_actions, **actor_cfg).to(device)
        critic = critic_class(obs, cfg["obs_groups"], "critic", len(STREAMS), **critic_cfg).to(device)
        print(f"Actor Model: {actor}")
        print(f"Critic Model: {critic}")

        # Storage with K streams and H heads
        storage = MultiStreamRolloutStorage(
            env.num_envs, cfg["num_steps_per_env"], obs, [env.num_actions], device, len(STREAMS), len(HEADS)
        )

        alg: MixedAdvantageROAPPO = alg_class(
            actor, critic, storage, device=device, **alg_cfg, multi_gpu_cfg=cfg.get("multi_gpu")
        )
        alg.compile(cfg.get("torch_compile_mode"))
        return alg
