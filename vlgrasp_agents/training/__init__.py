"""Training the VLG agent: ``train(config) -> run folder`` and its typed config (see ``trainer``).

The config (``TrainConfig``, presets, errors) imports without torch; the trainer's names are imported on
first use, so ``vlgrasp --help`` and config checks stay fast and work without the ``[agents]`` extra.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from vlgrasp_agents.training.config import METHODS, PRESETS, ConfigError, TrainConfig, load_config

if TYPE_CHECKING:
    from vlgrasp_agents.training.actor import WorkerError
    from vlgrasp_agents.training.checkpoint import CheckpointError
    from vlgrasp_agents.training.setup import build_model, make_training_env
    from vlgrasp_agents.training.trainer import Trainer, train

_LAZY = {
    "WorkerError": "vlgrasp_agents.training.actor",
    "CheckpointError": "vlgrasp_agents.training.checkpoint",
    "Trainer": "vlgrasp_agents.training.trainer",
    "build_model": "vlgrasp_agents.training.setup",
    "make_training_env": "vlgrasp_agents.training.setup",
    "train": "vlgrasp_agents.training.trainer",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
