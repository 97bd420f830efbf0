"""Reading and writing encoder checkpoints with errors that name the file.

A checkpoint is a plain ``torch.save`` dict (loaded with ``weights_only=True``, so no code runs on load):
``format``, ``version``, ``config`` (plain JSON-like data), ``state_dict`` (tensors) and ``metadata``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from vlgrasp_env.atomic import atomic_path

CHECKPOINT_FORMAT = "vlgrasp-embedded-encoder"
CHECKPOINT_VERSION = 1
REQUIRED_KEYS = ("format", "version", "config", "state_dict")


class CheckpointError(ValueError):
    """A checkpoint file exists but cannot be used (corrupt, wrong format, wrong version, bad tensors)."""


def write_checkpoint(path: str | Path, payload: dict[str, Any]) -> Path:
    """Save atomically (temp file in the same folder, then ``os.replace``) so a crash leaves no half file."""
    target = Path(path)
    with atomic_path(target) as temp:
        torch.save(payload, temp)
    return target


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """Load and check the outer structure; every failure names ``path``."""
    source = Path(path)
    if not source.is_file():
        raise FileNotFoundError(f"encoder checkpoint not found: {source}")
    try:
        payload = torch.load(source, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises several types for damaged files
        raise CheckpointError(
            f"{source}: not a readable encoder checkpoint ({type(error).__name__}: {error})"
        ) from error
    if not isinstance(payload, dict):
        raise CheckpointError(f"{source}: expected a dict checkpoint, found {type(payload).__name__}")
    missing = [key for key in REQUIRED_KEYS if key not in payload]
    if missing:
        raise CheckpointError(f"{source}: checkpoint lacks the field(s) {', '.join(missing)}")
    if payload["format"] != CHECKPOINT_FORMAT:
        raise CheckpointError(
            f"{source}: field 'format' is {payload['format']!r}, expected {CHECKPOINT_FORMAT!r}"
        )
    if payload["version"] != CHECKPOINT_VERSION:
        raise CheckpointError(
            f"{source}: field 'version' is {payload['version']!r}, "
            f"this library reads version {CHECKPOINT_VERSION}"
        )
    return payload
