"""Discrete soft actor-critic over a masked, variable set of grasps, on SB3's OffPolicyAlgorithm.

Neither SB3 nor sb3-contrib has a discrete SAC. The discrete form takes expectations over the action
distribution exactly instead of sampling (Christodoulou 2019); on top of that:

- masks come from the observation (``grasp_mask``), so the replay buffer stores the next-state mask for
  free; warm-up sampling, predict, the next-state expectation and all entropy terms ignore padded grasps;
- the target entropy is per state, ``target_entropy_ratio * log(n_valid)``, because the number of valid
  grasps changes from state to state;
- the VLG fusion is shared: one backward pass of (critic loss + actor loss + prior KL) reaches the actor
  head only through the actor terms, the critic heads only through the critic loss (Q is detached in the
  actor loss) and the fusion through both; each part then steps its own Adam optimizer;
- ``save`` and ``save_replay_buffer`` write atomically (a crash mid-save keeps the previous file), and
  ``load`` reports a damaged file by name instead of SB3's "wasn't a zip-file" / "No data found".

Size: one algorithm class (losses, update, predict, checked save/load) on SB3's base class.
"""

from __future__ import annotations

import io
import os
import pathlib
import warnings
import zipfile
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import get_parameters_by_name, polyak_update
from torch.nn import functional as F

from vlgrasp_agents.common.masks import masked_categorical, sample_valid_indices
from vlgrasp_agents.common.torch_files import verify_archive
from vlgrasp_agents.sac.policies import DiscreteSACPolicy, GraspActor, GraspCritic
from vlgrasp_agents.sac.prior import (
    PriorSource,
    WeightSchedule,
    evaluate_prior,
    kl_prior_policy,
    schedule_value,
)
from vlgrasp_env.atomic import atomic_path

SelfDiscreteSAC = TypeVar("SelfDiscreteSAC", bound="DiscreteSAC")

#: Members every archive written by SB3's ``save`` holds (class parameters and the policy weights).
REQUIRED_ARCHIVE_MEMBERS = ("data", "policy.pth")


class DamagedModelFileError(ValueError):
    """A saved model file exists but is not a complete SB3 archive (cut short, overwritten, not a zip)."""


def _with_suffix(path: str | os.PathLike[str], suffix: str) -> pathlib.Path:
    """SB3's naming rule: a path without a suffix gets ``.<suffix>``; one with any suffix is kept."""
    target = pathlib.Path(path)
    return pathlib.Path(f"{target}.{suffix}") if target.suffix == "" else target


def _writable_target(path: str | os.PathLike[str], suffix: str) -> pathlib.Path:
    """Where SB3 would write ``path``: the suffix rule, then ``<path>_2`` while the name is a folder."""
    target = _with_suffix(path, suffix)
    while target.is_dir():
        warnings.warn(f"Path '{target}' is a folder. Will save instead to {target}_2", stacklevel=3)
        target = pathlib.Path(f"{target}_2")
    return target


def check_model_archive(path: str | os.PathLike[str]) -> None:
    """Raise :class:`DamagedModelFileError` naming the file unless it is a whole SB3 model archive.

    It reads the archive once and checks every member's CRC, so a file cut short by a crash, overwritten or
    with flipped bytes is reported before SB3 fails on it with a message that does not say so. A missing
    file is left for SB3 (which also tries ``<path>.zip``) to report.
    """
    source = pathlib.Path(path)
    if not source.is_file() and _with_suffix(source, "zip").is_file():
        source = _with_suffix(source, "zip")
    if not source.is_file():
        return
    fix = "it was probably cut short by a crash or overwritten; use an earlier checkpoint or save it again"
    size = source.stat().st_size
    if size == 0:
        raise DamagedModelFileError(
            f"{source}: the saved model file is damaged: it is empty (0 bytes); {fix}"
        )
    if not zipfile.is_zipfile(source):
        with source.open("rb") as handle:
            head = handle.read(512)
        try:
            head.decode("utf-8")
            kind = "it holds text"
        except UnicodeDecodeError:
            kind = "its bytes are not a zip archive"
        raise DamagedModelFileError(
            f"{source}: the saved model file is damaged: {kind} ({size} bytes), but SB3 models are zip "
            f"archives with an end record; {fix}"
        )
    reason = verify_archive(source)
    if reason is not None:
        raise DamagedModelFileError(f"{source}: the saved model file is damaged: {reason}; {fix}")
    with zipfile.ZipFile(source) as archive:
        names = set(archive.namelist())
    missing = [name for name in REQUIRED_ARCHIVE_MEMBERS if name not in names]
    if missing:
        raise DamagedModelFileError(
            f"{source}: the saved model file is damaged or not an SB3 model: it lacks {', '.join(missing)} "
            f"(it holds {sorted(names)}); {fix}"
        )


@dataclass
class SACLosses:
    """One batch's losses; ``entropy`` and ``target_entropy`` are per state (B,)."""

    critic: th.Tensor
    actor: th.Tensor
    prior_kl: th.Tensor | None
    entropy: th.Tensor
    target_entropy: th.Tensor


class DiscreteSAC(OffPolicyAlgorithm):
    """Discrete SAC with per-grasp heads on the VLG fusion.

    Parameters follow SB3's SAC where they mean the same thing; the differences:

    :param ent_coef: ``"auto_<init>"`` learns alpha from ``init`` ("auto" alone starts at 0.2, the paper's
        value); a float fixes it.
    :param target_entropy_ratio: per-state target entropy = ratio * log(number of valid grasps).
    :param prior: optional auxiliary prior, an observation key or a callable on the observation batch
        returning (B, K) (see :mod:`vlgrasp_agents.sac.prior`).
    :param prior_weight: weight of KL(prior || pi), constant or a function of (num_timesteps, episodes).
    :param buffer_size: 20k by default: a full curriculum (2000 episodes of <= 8 grasps) fits, and the Dict
        observations of the real env (N_max x D floats, twice) would not fit a million.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "VLGPolicy": DiscreteSACPolicy,
        "MultiInputPolicy": DiscreteSACPolicy,
    }
    policy: DiscreteSACPolicy
    actor: GraspActor
    critic: GraspCritic
    critic_target: GraspCritic

    def __init__(
        self,
        policy: str | type[DiscreteSACPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 3e-4,
        buffer_size: int = 20_000,
        learning_starts: int = 100,
        batch_size: int = 64,
        tau: float = 0.005,
        gamma: float = 0.99,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        replay_buffer_class: type[ReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        ent_coef: str | float = "auto_0.2",
        target_update_interval: int = 1,
        target_entropy_ratio: float = 0.5,
        prior: PriorSource | None = None,
        prior_weight: WeightSchedule = 1.0,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        super().__init__(
            policy,
            env,
            learning_rate,
            buffer_size,
            learning_starts,
            batch_size,
            tau,
            gamma,
            train_freq,
            gradient_steps,
            action_noise=None,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=replay_buffer_kwargs,
            policy_kwargs=policy_kwargs,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device=device,
            seed=seed,
            sde_support=False,
            supported_action_spaces=(spaces.Discrete,),
            support_multi_env=True,
        )
        if not 0.0 <= target_entropy_ratio <= 1.0:
            raise ValueError(f"target_entropy_ratio must be in [0, 1], got {target_entropy_ratio}")
        self.ent_coef = ent_coef
        self.target_entropy_ratio = target_entropy_ratio
        self.target_update_interval = target_update_interval
        self.prior = prior
        self.prior_weight = prior_weight
        self.log_ent_coef: th.Tensor | None = None
        self.ent_coef_optimizer: th.optim.Adam | None = None
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        super()._setup_model()
        self._create_aliases()
        if isinstance(self.ent_coef, str):
            if not self.ent_coef.startswith("auto"):
                raise ValueError(f"ent_coef must be a float, 'auto' or 'auto_<init>', got {self.ent_coef!r}")
            init = float(self.ent_coef.split("_")[1]) if "_" in self.ent_coef else 0.2
            if init <= 0:
                raise ValueError(f"initial ent_coef must be > 0, got {init}")
            self.log_ent_coef = th.log(th.full((1,), init, device=self.device)).requires_grad_(True)
            self.ent_coef_optimizer = th.optim.Adam([self.log_ent_coef], lr=self.lr_schedule(1))
        else:
            self.ent_coef_tensor = th.tensor(float(self.ent_coef), device=self.device)

    def _create_aliases(self) -> None:
        self.actor = self.policy.actor
        self.critic = self.policy.critic
        self.critic_target = self.policy.critic_target
        # Batch-norm statistics (an encoder trained inside the fusion has them) are buffers, which Polyak
        # averaging of parameters would leave at their initial values in the target: copied instead.
        self.fusion_stats = get_parameters_by_name(self.policy.fusion, ["running_"])
        self.fusion_target_stats = get_parameters_by_name(self.policy.fusion_target, ["running_"])

    # -- acting ---------------------------------------------------------------------------------------

    def _sample_action(
        self, learning_starts: int, action_noise: ActionNoise | None = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        """Uniform over *valid* grasps during warm-up, the stochastic policy afterwards."""
        assert isinstance(self._last_obs, dict), "DiscreteSAC needs Dict observations"
        if self.num_timesteps < learning_starts:
            action = sample_valid_indices(self._last_obs["grasp_mask"], self.np_random)
        else:
            action, _ = self.predict(self._last_obs, deterministic=False)
        action = np.asarray(action).reshape(n_envs)
        return action, action

    @property
    def np_random(self) -> np.random.Generator:
        """Generator for warm-up sampling, seeded from the algorithm seed (created on first use)."""
        if getattr(self, "_np_random", None) is None:
            self._np_random = np.random.default_rng(self.seed)
        return self._np_random

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
        action_masks: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """SB3 predict; the observation's ``grasp_mask`` is always honoured, and ``action_masks`` (the
        sb3-contrib convention, e.g. from ``env.action_masks()``) further restricts it when given."""
        if action_masks is not None:
            if not isinstance(observation, dict) or "grasp_mask" not in observation:
                raise ValueError("action_masks needs a Dict observation with a 'grasp_mask' key")
            observation = dict(observation)
            base = np.asarray(observation["grasp_mask"])
            observation["grasp_mask"] = (
                (base > 0) & (np.asarray(action_masks).reshape(base.shape) > 0)
            ).astype(base.dtype)
        return self.policy.predict(observation, state, episode_start, deterministic)

    # -- learning -------------------------------------------------------------------------------------

    def current_prior_weight(self) -> float:
        """Weight of the prior KL at this point of training (0 without a prior)."""
        if self.prior is None:
            return 0.0
        return schedule_value(self.prior_weight, self.num_timesteps, self._episode_num)

    def _ent_coef_value(self) -> th.Tensor:
        if self.log_ent_coef is not None:
            return th.exp(self.log_ent_coef.detach())
        return self.ent_coef_tensor

    def compute_losses(self, data: Any, ent_coef: th.Tensor, prior_weight: float = 0.0) -> SACLosses:
        """Critic, actor and prior losses of one replay batch (``data``: a DictReplayBufferSamples).

        Everything is restricted to valid grasps: the next-state value is the exact expectation over the
        masked next policy, a next state without grasps has value 0, padded entries never enter a sum.
        """
        obs, next_obs = data.observations, data.next_observations
        assert isinstance(obs, dict) and isinstance(next_obs, dict)
        mask = self.policy.grasp_mask(obs)
        next_mask = self.policy.grasp_mask(next_obs)

        features = self.policy.fuse(obs).features
        probs, log_probs = masked_categorical(self.actor(features), mask)
        entropy = -(probs * log_probs).sum(dim=-1)
        n_valid = mask.sum(dim=-1).clamp_min(1).float()
        target_entropy = self.target_entropy_ratio * th.log(n_valid)

        with th.no_grad():
            next_probs, next_log_probs = self.policy.action_distribution(next_obs)
            next_q = (
                th.stack(self.critic_target(self.policy.fuse(next_obs, target=True).features)).min(0).values
            )
            soft_q = th.where(next_mask, next_q - ent_coef * next_log_probs, th.zeros_like(next_q))
            next_v = (next_probs * soft_q).sum(dim=-1, keepdim=True)
            discounts = data.discounts if data.discounts is not None else self.gamma
            target_q = data.rewards + (1 - data.dones) * discounts * next_v

        q_tables = self.critic(features)
        actions = data.actions.long().reshape(-1, 1)
        critic_loss = 0.5 * sum(F.mse_loss(q.gather(1, actions), target_q) for q in q_tables)
        assert isinstance(critic_loss, th.Tensor)

        # Q is detached here: the actor loss trains the actor head and the fusion, never the critic heads
        min_q = th.stack(q_tables).min(0).values.detach()
        inside = th.where(mask, ent_coef * log_probs - min_q, th.zeros_like(min_q))
        actor_loss = (probs * inside).sum(dim=-1).mean()
        prior_kl = None
        if prior_weight > 0 and self.prior is not None:
            prior_kl = kl_prior_policy(evaluate_prior(self.prior, obs, mask), log_probs)
        return SACLosses(critic_loss, actor_loss, prior_kl, entropy, target_entropy)

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self.policy.set_training_mode(True)
        optimizers = list(self.policy.optimizers)
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        self._update_learning_rate(optimizers)
        prior_weight = self.current_prior_weight()

        logs: dict[str, list[float]] = {
            k: [] for k in ("actor_loss", "critic_loss", "ent_coef", "ent_coef_loss", "entropy", "prior_kl")
        }
        for gradient_step in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            ent_coef = self._ent_coef_value()
            losses = self.compute_losses(data, ent_coef, prior_weight)
            if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
                # alpha rises when the policy is below its per-state entropy target, falls when above
                gap = (losses.entropy - losses.target_entropy).detach()
                ent_coef_loss = (self.log_ent_coef * gap).mean()
                self.ent_coef_optimizer.zero_grad()
                ent_coef_loss.backward()
                self.ent_coef_optimizer.step()
                logs["ent_coef_loss"].append(ent_coef_loss.item())
            loss = losses.critic + losses.actor
            if losses.prior_kl is not None:
                loss = loss + prior_weight * losses.prior_kl
                logs["prior_kl"].append(losses.prior_kl.item())
            actor_loss, critic_loss, entropy = losses.actor, losses.critic, losses.entropy

            for optimizer in self.policy.optimizers:
                optimizer.zero_grad()
            loss.backward()
            for optimizer in self.policy.optimizers:
                optimizer.step()

            logs["actor_loss"].append(actor_loss.item())
            logs["critic_loss"].append(critic_loss.item())
            logs["ent_coef"].append(float(ent_coef.item()))
            logs["entropy"].append(entropy.mean().item())

            if gradient_step % self.target_update_interval == 0:
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(
                    self.policy.fusion.parameters(), self.policy.fusion_target.parameters(), self.tau
                )
                polyak_update(self.fusion_stats, self.fusion_target_stats, 1.0)

        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        for key, values in logs.items():
            if values:
                self.logger.record(f"train/{key}", float(np.mean(values)))
        if self.prior is not None:
            self.logger.record("train/prior_weight", prior_weight)

    def learn(
        self: SelfDiscreteSAC,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "DiscreteSAC",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfDiscreteSAC:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    # -- saving ---------------------------------------------------------------------------------------

    def save(
        self,
        path: str | pathlib.Path | io.BufferedIOBase,
        exclude: Iterable[str] | None = None,
        include: Iterable[str] | None = None,
    ) -> None:
        """SB3's save, made atomic for a path: the archive is written to a temporary file beside it and
        renamed over it when complete, so a crash mid-save keeps the previous file. A path without a suffix
        gets ``.zip`` (as in SB3); an open file object is written directly."""
        if not isinstance(path, str | os.PathLike):
            super().save(path, exclude=exclude, include=include)
            return
        with atomic_path(_writable_target(path, "zip"), suffix=".zip") as temp:
            super().save(temp, exclude=exclude, include=include)

    def save_replay_buffer(self, path: str | pathlib.Path | io.BufferedIOBase) -> None:
        """SB3's pickle of the replay buffer, atomic like :meth:`save` (``.pkl`` added without a suffix)."""
        if not isinstance(path, str | os.PathLike):
            super().save_replay_buffer(path)
            return
        with atomic_path(_writable_target(path, "pkl"), suffix=".pkl") as temp:
            super().save_replay_buffer(temp)

    @classmethod
    def load(
        cls: type[SelfDiscreteSAC],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ) -> SelfDiscreteSAC:
        """SB3's load; a damaged file raises :class:`DamagedModelFileError` naming it (see
        :func:`check_model_archive`) instead of "wasn't a zip-file" or "No data found"."""
        if isinstance(path, str | os.PathLike):
            check_model_archive(path)
        return super().load(
            path,
            env=env,
            device=device,
            custom_objects=custom_objects,
            print_system_info=print_system_info,
            force_reset=force_reset,
            **kwargs,
        )

    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            *("actor", "critic", "critic_target", "_np_random", "fusion_stats", "fusion_target_stats"),
        ]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts = ["policy", "actor.optimizer", "critic.optimizer", "policy.fusion_optimizer"]
        if self.ent_coef_optimizer is not None:
            state_dicts.append("ent_coef_optimizer")
            return state_dicts, ["log_ent_coef"]
        return state_dicts, ["ent_coef_tensor"]
