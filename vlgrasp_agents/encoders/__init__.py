"""Vision-language encoders: box crops and instructions into one aligned, normalised feature space.

- :class:`VisionLanguageEncoder`: the protocol the fusion, the CLIP-guided prior and the baselines use.
- :class:`EmbeddedEncoder` / :func:`load_default_encoder`: the default, trained by this project, offline;
  every policy reads it. :func:`load_grounding_encoder`: the same image tower with its text side fitted
  again, for zero-shot grounding (CLIP Grounding).
- :class:`OpenCLIPEncoder`: pre-trained CLIP through open_clip (``pip install 'vlgrasp[clip]'``), lazy.
- :class:`EncodeObservation` / :class:`VecEncodeObservation`: padded observations -> features.
"""

from __future__ import annotations

from vlgrasp_agents.encoders.base import VisionLanguageEncoder, scaled_cosine_similarity
from vlgrasp_agents.encoders.checkpoint import CheckpointError
from vlgrasp_agents.encoders.embedded import (
    DEFAULT_WEIGHTS,
    DEFAULT_WEIGHTS_SHA256,
    GROUNDING_WEIGHTS,
    GROUNDING_WEIGHTS_SHA256,
    EmbeddedEncoder,
    EmbeddedEncoderConfig,
    load_default_encoder,
    load_grounding_encoder,
)
from vlgrasp_agents.encoders.image_tower import CropCNN, ImageTowerConfig
from vlgrasp_agents.encoders.observation import EncodeObservation, ObservationEncoder, decode_instruction
from vlgrasp_agents.encoders.openclip import OpenCLIPEncoder
from vlgrasp_agents.encoders.text_tower import MINILM_SHA256, MiniLMTextTower, WeightsChecksumError
from vlgrasp_agents.encoders.vec import VecEncodeObservation

__all__ = [
    "DEFAULT_WEIGHTS",
    "DEFAULT_WEIGHTS_SHA256",
    "GROUNDING_WEIGHTS",
    "GROUNDING_WEIGHTS_SHA256",
    "MINILM_SHA256",
    "CheckpointError",
    "CropCNN",
    "EmbeddedEncoder",
    "EmbeddedEncoderConfig",
    "EncodeObservation",
    "ImageTowerConfig",
    "MiniLMTextTower",
    "ObservationEncoder",
    "OpenCLIPEncoder",
    "VecEncodeObservation",
    "VisionLanguageEncoder",
    "WeightsChecksumError",
    "decode_instruction",
    "load_default_encoder",
    "load_grounding_encoder",
    "scaled_cosine_similarity",
]
