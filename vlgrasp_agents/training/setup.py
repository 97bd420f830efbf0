"""What a training run is built from: its episode and validation seeds, its encoder, its envs and its model.

The learner (:mod:`vlgrasp_agents.training.trainer`) and the processes that act and validate beside it
(:mod:`vlgrasp_agents.training.actor`) build the same things from the same config, so both read them here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym

from vlgrasp_agents.encoders.base import VisionLanguageEncoder
from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS_SHA256, EmbeddedEncoderConfig
from vlgrasp_agents.encoders.observation import EncodeObservation, ObservationTransform
from vlgrasp_agents.sac.prior import BoxSimilarityPrior, EpisodeWindow
from vlgrasp_agents.sac.sac import DiscreteSAC
from vlgrasp_agents.training.config import GRID_METHOD, METHODS, TrainConfig, env_options
from vlgrasp_env.wrappers import FixedSizeObservation

#: Validation scenes are seeded from here; training episodes use seed * EPISODE_STRIDE + episode.
VALIDATION_SEED_BASE = 2_000_000_000
EPISODE_STRIDE = 1_000_000


def episode_seed(config: TrainConfig, episode: int) -> int:
    return config.seed * EPISODE_STRIDE + episode


def validation_seeds(config: TrainConfig) -> list[int]:
    return [VALIDATION_SEED_BASE + i for i in range(config.validation_scenes)]


def load_training_encoder(config: TrainConfig) -> VisionLanguageEncoder | ObservationTransform:
    """The frozen encoder a run trains with: ``config.encoder`` when set, else the shipped one; with
    ``train_encoder``, the weightless transform that stores crops for the encoder inside the policy."""
    if config.method == GRID_METHOD:
        from vlgrasp_agents.encoders.in_policy import PixelObservationEncoder

        return PixelObservationEncoder(image_size=config.action_cells, grasp_poses=False)
    if config.train_encoder:
        from vlgrasp_agents.encoders.in_policy import PixelObservationEncoder

        return PixelObservationEncoder(image_size=EmbeddedEncoderConfig().image.input_size)
    if config.encoder:
        from vlgrasp_agents.encoders.embedded import EmbeddedEncoder

        return EmbeddedEncoder.load(config.encoder)
    from vlgrasp_agents.encoders import load_default_encoder

    return load_default_encoder()


def training_encoder_sha256(config: TrainConfig) -> str:
    """SHA-256 of the weights ``load_training_encoder`` reads (recorded in every policy file)."""
    if config.train_encoder or config.method == GRID_METHOD:
        from vlgrasp_agents.encoders.in_policy import IN_POLICY_ENCODER

        return IN_POLICY_ENCODER
    if config.encoder:
        from vlgrasp_agents.encoders.text_tower import sha256_of

        return sha256_of(Path(config.encoder))
    return DEFAULT_WEIGHTS_SHA256


def make_native_env(config: TrainConfig, **kwargs: Any) -> gym.Env[Any, Any]:
    """The native env of a run (split, templates, robot and crop source of the config; the grid method's
    action grid as the proposer)."""
    import vlgrasp_env  # noqa: F401  (registers the envs)

    return gym.make(
        "VLGraspClutter-v0",
        split=config.split,
        templates=config.templates,
        robot=config.robot,
        **{**env_options(config.to_dict()), **kwargs},
    )


def make_training_env(
    config: TrainConfig, encoder: VisionLanguageEncoder | ObservationTransform
) -> EncodeObservation:
    """Padded (``max_boxes`` x ``train_grasps``) and encoded: what the replay buffer stores."""
    padded = FixedSizeObservation(make_native_env(config), config.max_boxes, config.train_grasps)
    return EncodeObservation(padded, encoder)


def build_model(config: TrainConfig, env: gym.Env[Any, Any], tensorboard: bool = False) -> DiscreteSAC:
    method = METHODS[config.method]
    prior_kwargs: dict[str, Any] = {}
    if method["prior"]:
        prior_kwargs = {
            "prior": BoxSimilarityPrior(config.prior_scale),
            "prior_weight": EpisodeWindow(config.prior_weight, config.prior_episodes),
        }
    fusion_class: dict[str, Any] = {}
    fusion_kwargs: dict[str, Any] = {
        "width": config.width,
        "heads": config.heads,
        "layers": config.layers,
        "grasp_hidden": config.grasp_hidden,
        "position_hidden": config.position_hidden,
        "mode": method["mode"],
        "owner_attention": config.owner_attention,
    }
    if config.train_encoder:
        from vlgrasp_agents.encoders.in_policy import InPolicyEncoderFusion

        fusion_class = {"fusion_class": InPolicyEncoderFusion}
    if config.method == GRID_METHOD:
        from vlgrasp_agents.cliport import CLIPortFusion

        fusion_class = {"fusion_class": CLIPortFusion}
        fusion_kwargs = {
            "cells": config.action_cells,
            "rotations": config.action_rotations,
            "width": config.width,
        }
    return DiscreteSAC(
        "VLGPolicy",
        env,
        learning_rate=config.learning_rate,
        buffer_size=config.buffer_size,
        learning_starts=config.learning_starts,
        batch_size=config.batch_size,
        tau=config.tau,
        gamma=config.gamma,
        train_freq=config.train_freq,
        gradient_steps=config.gradient_steps,
        ent_coef=f"auto_{config.ent_coef_init}",
        target_entropy_ratio=config.target_entropy_ratio,
        policy_kwargs={
            "net_arch": list(config.net_arch),
            "fusion_kwargs": fusion_kwargs,
            **fusion_class,
        },
        seed=config.seed,
        device="cpu",
        **prior_kwargs,
    )
