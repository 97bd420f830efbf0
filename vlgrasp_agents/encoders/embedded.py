"""The embedded default encoder: a small crop CNN and frozen MiniLM text features, aligned by training.

It exists because pre-trained CLIP weights cannot be fetched everywhere; it is trained by this project on
its own renders (``python -m vlgrasp_agents.encoders.pretrain``) and its weights ship inside the package.
Outputs follow the convention of :mod:`vlgrasp_agents.encoders.base` (L2-normalised features).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

from vlgrasp_agents.encoders.base import check_crops, check_texts, crops_to_float, scaled_cosine_similarity
from vlgrasp_agents.encoders.checkpoint import (
    CHECKPOINT_FORMAT,
    CHECKPOINT_VERSION,
    CheckpointError,
    read_checkpoint,
    write_checkpoint,
)
from vlgrasp_agents.encoders.image_tower import CropCNN, ImageTowerConfig
from vlgrasp_agents.encoders.text_tower import MINILM_DIM, MINILM_SHA256, MiniLMTextTower

#: The shipped default weights (every policy reads them), next to this module (package data).
DEFAULT_WEIGHTS = Path(__file__).with_name("embedded_default.pt")
#: SHA-256 of the default weights, as published in MODEL_CARD.md; :meth:`EmbeddedEncoder.default` refuses a
#: file that differs (a flipped byte would otherwise load and shift the features). After retraining, rerun
#: ``python -m vlgrasp_agents.encoders.model_card``, which prints the new value to put here.
DEFAULT_WEIGHTS_SHA256 = "44d5045cd68fbdd39c163532c2c8eb15c72d2696e2081fbe259f57ea127d0bb1"
#: The grounding weights: the default encoder's image tower, bit for bit, with its text side fitted again
#: by the recipe's second stage (``docs/encoder_corpus.md``). They ground instructions better on their own,
#: so zero-shot users (CLIP Grounding, ``benchmarks.encoder_zeroshot``) read them; policies trained beside
#: them generalised worse to unseen objects than beside the default weights, so every policy reads those.
#: Made by ``python -m vlgrasp_agents.encoders.pretrain --stage1-from <the default weights> --out <these>``;
#: their SHA-256 is pinned the same way.
GROUNDING_WEIGHTS = Path(__file__).with_name("embedded_grounding.pt")
GROUNDING_WEIGHTS_SHA256 = "8450143722969f29d8f1fded39b2bc83e06f2dffce316266eefa9544df4aa0f7"

#: A frozen text model: texts -> (T, in_dim) float32. MiniLM by default; tests may pass a stand-in.
TextBackbone = Callable[[Sequence[str]], torch.Tensor]

_TEXT_TOWERS: dict[str, MiniLMTextTower] = {}
_TEXT_LOCK = threading.Lock()


def shared_text_tower(expected_sha256: str = MINILM_SHA256) -> MiniLMTextTower:
    """One MiniLM per process: it is large (90 MB), frozen and slow to load, so every encoder shares it."""
    with _TEXT_LOCK:
        if expected_sha256 not in _TEXT_TOWERS:
            _TEXT_TOWERS[expected_sha256] = MiniLMTextTower(expected_sha256=expected_sha256)
        return _TEXT_TOWERS[expected_sha256]


@dataclass(frozen=True)
class EmbeddedEncoderConfig:
    """Everything needed to rebuild the trainable parts; stored in the checkpoint."""

    dim: int = 512
    text_in_dim: int = MINILM_DIM
    #: Hidden width of the text projection; 0 makes it one linear map.
    text_hidden: int = 0
    init_logit_scale: float = 1.0 / 0.07
    image: ImageTowerConfig = field(default_factory=ImageTowerConfig)

    def to_dict(self) -> dict[str, Any]:
        return {
            "dim": self.dim,
            "text_in_dim": self.text_in_dim,
            "text_hidden": self.text_hidden,
            "init_logit_scale": self.init_logit_scale,
            "image": self.image.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EmbeddedEncoderConfig:
        return cls(
            dim=int(data["dim"]),
            text_in_dim=int(data.get("text_in_dim", MINILM_DIM)),
            text_hidden=int(data.get("text_hidden", 0)),
            init_logit_scale=float(data.get("init_logit_scale", 1.0 / 0.07)),
            image=ImageTowerConfig.from_dict(dict(data.get("image", {}))),
        )


class EmbeddedEncoder(nn.Module):
    """:class:`~vlgrasp_agents.encoders.base.VisionLanguageEncoder` with a trainable image tower and text
    projection over a frozen sentence model.

    ``encode_images`` / ``encode_text`` are the inference API: no gradients, eval mode for the call (the
    module's own mode is restored after). Training code uses :meth:`image_features` and
    :meth:`text_features_from_embeddings`, which keep gradients and return unnormalised features.
    """

    def __init__(
        self,
        config: EmbeddedEncoderConfig | None = None,
        text_backbone: TextBackbone | None = None,
        metadata: dict[str, Any] | None = None,
    ) -> None:
        super().__init__()
        self.config = config or EmbeddedEncoderConfig()
        if self.config.image.out_dim != self.config.dim:
            raise ValueError(
                f"image tower out_dim {self.config.image.out_dim} "
                f"must equal the encoder dim {self.config.dim}"
            )
        self.image_tower = CropCNN(self.config.image)
        if self.config.text_hidden > 0:
            self.text_projection: nn.Module = nn.Sequential(
                nn.Linear(self.config.text_in_dim, self.config.text_hidden),
                nn.GELU(),
                nn.Linear(self.config.text_hidden, self.config.dim),
            )
        else:
            self.text_projection = nn.Linear(self.config.text_in_dim, self.config.dim)
        self.log_logit_scale = nn.Parameter(torch.tensor(math.log(self.config.init_logit_scale)))
        # Held in a list so that nn.Module does not register it: the frozen text model is not part of our
        # state_dict or checkpoint (it is pinned by its SHA-256 instead).
        self._text_holder: list[TextBackbone | None] = [text_backbone]
        self.metadata: dict[str, Any] = dict(metadata or {})

    # -- the frozen text model, loaded on first use ---------------------------------------------------
    @property
    def text_backbone(self) -> TextBackbone:
        backbone = self._text_holder[0]
        if backbone is None:
            backbone = self._text_holder[0] = shared_text_tower()
        return backbone

    # -- protocol ---------------------------------------------------------------------------------------
    @property
    def dim(self) -> int:
        return self.config.dim

    @property
    def logit_scale(self) -> float:
        return float(self.log_logit_scale.detach().exp().clamp(max=100.0))

    def encode_images(self, crops: NDArray[np.uint8], batch_size: int = 256) -> torch.Tensor:
        array = check_crops(crops)
        if array.shape[0] == 0:
            return torch.zeros((0, self.dim), dtype=torch.float32)
        with _inference(self):
            chunks = [
                self.image_features(crops_to_float(array[i : i + batch_size], self.config.image.input_size))
                for i in range(0, array.shape[0], batch_size)
            ]
        return nn.functional.normalize(torch.cat(chunks), dim=-1)

    def encode_text(self, texts: Sequence[str]) -> torch.Tensor:
        items = check_texts(texts)
        if not items:
            return torch.zeros((0, self.dim), dtype=torch.float32)
        with _inference(self):
            embeddings = self.text_backbone(items)
            features = self.text_features_from_embeddings(embeddings)
        return nn.functional.normalize(features, dim=-1)

    def similarity(self, image_features: torch.Tensor, text_features: torch.Tensor) -> torch.Tensor:
        return scaled_cosine_similarity(image_features, text_features, self.logit_scale)

    # -- training API -------------------------------------------------------------------------------------
    def image_features(self, pixels: torch.Tensor) -> torch.Tensor:
        """(N, 3, S, S) float pixels in [0, 1] -> (N, dim) unnormalised, with gradients."""
        return self.image_tower(pixels)

    def text_features_from_embeddings(self, embeddings: torch.Tensor) -> torch.Tensor:
        """(T, text_in_dim) frozen sentence embeddings -> (T, dim) unnormalised, with gradients."""
        return self.text_projection(embeddings)

    # -- checkpoints ---------------------------------------------------------------------------------------
    def save(self, path: str | Path, metadata: dict[str, Any] | None = None) -> Path:
        """Write the trainable parts (not the frozen text model, which is pinned by its SHA-256)."""
        meta = {**self.metadata, **(metadata or {})}
        payload = {
            "format": CHECKPOINT_FORMAT,
            "version": CHECKPOINT_VERSION,
            "config": self.config.to_dict(),
            "text_model": {"name": "sentence-transformers/all-MiniLM-L6-v2", "sha256": MINILM_SHA256},
            "state_dict": {key: value.detach().clone() for key, value in self.state_dict().items()},
            "metadata": meta,
        }
        return write_checkpoint(path, payload)

    @classmethod
    def load(
        cls,
        path: str | Path,
        text_backbone: TextBackbone | None = None,
        expected_sha256: str | None = None,
    ) -> EmbeddedEncoder:
        """Rebuild an encoder from :meth:`save`'s file; errors name the path and the bad field.

        Non-finite weights are always refused; ``expected_sha256`` also pins the file's bytes
        (:class:`~vlgrasp_agents.encoders.text_tower.WeightsChecksumError` when they differ).
        """
        payload = read_checkpoint(path, expected_sha256=expected_sha256)
        try:
            config = EmbeddedEncoderConfig.from_dict(dict(payload["config"]))
        except (KeyError, TypeError, ValueError) as error:
            raise CheckpointError(f"{path}: field 'config' is invalid ({error})") from error
        text_model = payload.get("text_model", {})
        if text_backbone is None and text_model.get("sha256", MINILM_SHA256) != MINILM_SHA256:
            raise CheckpointError(
                f"{path}: trained on a text model with SHA-256 {text_model.get('sha256')}, "
                f"but this library pins {MINILM_SHA256}"
            )
        metadata = payload.get("metadata") or {}
        encoder = cls(config, text_backbone=text_backbone, metadata=dict(metadata))
        try:
            encoder.load_state_dict(payload["state_dict"])
        except (RuntimeError, TypeError, AttributeError) as error:
            raise CheckpointError(
                f"{path}: field 'state_dict' does not fit the stored config ({error})"
            ) from error
        encoder.eval()
        return encoder

    @classmethod
    def default(cls) -> EmbeddedEncoder:
        """The weights shipped in the package (see MODEL_CARD.md next to this module), checked against
        :data:`DEFAULT_WEIGHTS_SHA256`."""
        return cls.load(DEFAULT_WEIGHTS, expected_sha256=DEFAULT_WEIGHTS_SHA256)

    @classmethod
    def grounding(cls) -> EmbeddedEncoder:
        """The shipped grounding weights (:data:`GROUNDING_WEIGHTS`), checked against
        :data:`GROUNDING_WEIGHTS_SHA256`: for matching boxes to instructions with no policy on top."""
        return cls.load(GROUNDING_WEIGHTS, expected_sha256=GROUNDING_WEIGHTS_SHA256)


def load_default_encoder() -> EmbeddedEncoder:
    """The shipped embedded encoder, in eval mode. Same as :meth:`EmbeddedEncoder.default`."""
    return EmbeddedEncoder.default()


def load_grounding_encoder() -> EmbeddedEncoder:
    """The shipped grounding encoder, in eval mode. Same as :meth:`EmbeddedEncoder.grounding`."""
    return EmbeddedEncoder.grounding()


class _inference:
    """Context: no_grad and eval mode for one call, restoring the module's mode afterwards."""

    def __init__(self, module: nn.Module) -> None:
        self.module = module
        self.was_training = module.training
        self.no_grad = torch.no_grad()

    def __enter__(self) -> None:
        self.no_grad.__enter__()
        self.module.eval()

    def __exit__(self, *exc: object) -> None:
        self.module.train(self.was_training)
        self.no_grad.__exit__(*exc)
