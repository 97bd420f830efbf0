"""Reading and writing encoder checkpoints with errors that name the file.

A checkpoint is a plain ``torch.save`` dict (loaded with ``weights_only=True``, so no code runs on load):
``format``, ``version``, ``config`` (plain JSON-like data), ``state_dict`` (tensors) and ``metadata``.
Reading checks, besides the structure, that every weight is finite (a NaN weight silently spoils every
feature) and, when the caller knows it (the shipped weights), the file's SHA-256 (a flipped byte loads fine
otherwise and only shifts the features).
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import torch

from vlgrasp_agents.common.torch_files import verify_archive
from vlgrasp_agents.encoders.text_tower import WeightsChecksumError, sha256_of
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


def verify_checkpoint_sha256(path: str | Path, expected: str) -> None:
    """Raise :class:`WeightsChecksumError` naming ``path`` unless its SHA-256 is ``expected``."""
    source = Path(path)
    actual = sha256_of(source)
    if actual != expected.lower():
        raise WeightsChecksumError(
            f"{source}: SHA-256 {actual} does not match the expected {expected}; the weights file was "
            "modified or damaged, restore it (for the shipped weights: pip install --force-reinstall vlgrasp)"
        )


def _why_unreadable(source: Path, error: Exception) -> str:
    """Say what the file is instead of torch's internal error (``EOFError``, ``KeyError: 101``, ...)."""
    size = source.stat().st_size
    if size == 0:
        return "the file is empty (0 bytes)"
    if not zipfile.is_zipfile(source):
        with source.open("rb") as handle:
            head = handle.read(512)
        if head.startswith(b"PK\x03\x04"):
            return f"the torch.save archive is cut short ({size} bytes, no zip end record)"
        try:
            head.decode("utf-8")
        except UnicodeDecodeError:
            return f"its {size} bytes are not a torch.save archive (a zip file)"
        return f"it holds text ({size} bytes), not a torch.save archive"
    first_line = (str(error).splitlines() or [""])[0][:200]
    return f"the torch.save archive is damaged or cut short ({type(error).__name__}: {first_line})"


def check_finite_state_dict(source: Path, state_dict: Any) -> None:
    """Raise :class:`CheckpointError` unless ``state_dict`` maps names to tensors without NaN or inf."""
    if not isinstance(state_dict, dict) or not all(isinstance(v, torch.Tensor) for v in state_dict.values()):
        raise CheckpointError(f"{source}: field 'state_dict' must map parameter names to tensors")
    bad = {
        name: int((~torch.isfinite(tensor)).sum())
        for name, tensor in state_dict.items()
        if (tensor.is_floating_point() or tensor.is_complex()) and not bool(torch.isfinite(tensor).all())
    }
    if bad:
        listed = ", ".join(f"{name} ({count})" for name, count in list(bad.items())[:5])
        raise CheckpointError(
            f"{source}: field 'state_dict' holds non-finite weights (NaN or inf) in {len(bad)} tensor(s): "
            f"{listed}; the file is damaged or came from a diverged training run, restore or retrain it"
        )


def read_checkpoint(path: str | Path, expected_sha256: str | None = None) -> dict[str, Any]:
    """Load and check the outer structure and the weights; every failure names ``path``.

    ``expected_sha256``, when given, is checked before anything is unpickled.
    """
    source = Path(path)
    if not source.is_file():
        raise FileNotFoundError(f"encoder checkpoint not found: {source}")
    if expected_sha256 is not None:
        verify_checkpoint_sha256(source, expected_sha256)
    damaged = verify_archive(source) if zipfile.is_zipfile(source) else None  # else: _why_unreadable says
    if damaged is not None:
        raise CheckpointError(
            f"{source}: not a readable encoder checkpoint: {damaged}; restore the file or write it again "
            "with EmbeddedEncoder.save"
        )
    try:
        payload = torch.load(source, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises several types for damaged files
        raise CheckpointError(
            f"{source}: not a readable encoder checkpoint: {_why_unreadable(source, error)}; restore the "
            "file or write it again with EmbeddedEncoder.save"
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
    check_finite_state_dict(source, payload["state_dict"])
    return payload
