"""Training the VLG agent: ``train(config) -> run folder`` and its typed config (see ``trainer``)."""

from __future__ import annotations

from vlgrasp_agents.training.actor import WorkerError
from vlgrasp_agents.training.checkpoint import CheckpointError
from vlgrasp_agents.training.config import METHODS, PRESETS, ConfigError, TrainConfig, load_config
from vlgrasp_agents.training.trainer import Trainer, build_model, make_training_env, train

__all__ = [
    "METHODS",
    "PRESETS",
    "CheckpointError",
    "ConfigError",
    "TrainConfig",
    "Trainer",
    "WorkerError",
    "build_model",
    "load_config",
    "make_training_env",
    "train",
]
