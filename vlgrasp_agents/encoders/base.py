"""The contract every vision-language encoder meets, and helpers shared by all of them.

Feature convention (the single place it is stated): ``encode_images`` and ``encode_text`` return
**L2-normalised** float32 features on the CPU, one row per crop / text, in one aligned space of ``dim``
numbers. The fusion module and the CLIP-guided prior use these normalised features as they are: the
element-wise product f_v * f_l, the key f_v + MLP(PE(centre)), and the scaled cosine similarity
``logit_scale * f_v @ f_l.T`` (the softmax over boxes). Nothing downstream renormalises or rescales them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np
import torch
from numpy.typing import NDArray


@runtime_checkable
class VisionLanguageEncoder(Protocol):
    """Box crops and instructions in, aligned normalised features out (see the module docstring)."""

    @property
    def dim(self) -> int:
        """Length of one feature vector."""
        ...

    @property
    def logit_scale(self) -> float:
        """Multiplier that turns cosine similarities into logits (CLIP's learned temperature, exp'd)."""
        ...

    def encode_images(self, crops: NDArray[np.uint8]) -> torch.Tensor:
        """(N, H, W, 3) uint8 RGB crops -> (N, dim) float32, L2-normalised; N may be zero."""
        ...

    def encode_text(self, texts: Sequence[str]) -> torch.Tensor:
        """T instruction strings -> (T, dim) float32, L2-normalised; T may be zero."""
        ...

    def similarity(self, image_features: torch.Tensor, text_features: torch.Tensor) -> torch.Tensor:
        """(N, dim), (T, dim) -> (N, T) logits: ``logit_scale`` times the cosine similarity."""
        ...


def scaled_cosine_similarity(
    image_features: torch.Tensor, text_features: torch.Tensor, logit_scale: float | torch.Tensor
) -> torch.Tensor:
    """Logits ``logit_scale * cos(f_v, f_l)`` as an (N, T) matrix.

    The inputs are normalised again here so that the helper is correct for any features, not only for
    the normalised ones the encoders return (for those it changes nothing).
    """
    if image_features.ndim != 2 or text_features.ndim != 2:
        raise ValueError(
            f"similarity needs 2-D features, got image {tuple(image_features.shape)} "
            f"and text {tuple(text_features.shape)}"
        )
    if image_features.shape[1] != text_features.shape[1]:
        raise ValueError(
            f"feature sizes differ: image features have {image_features.shape[1]} numbers, "
            f"text features {text_features.shape[1]}"
        )
    image = torch.nn.functional.normalize(image_features, dim=-1)
    text = torch.nn.functional.normalize(text_features, dim=-1)
    return logit_scale * image @ text.T


def check_crops(crops: object) -> NDArray[np.uint8]:
    """``crops`` as a contiguous (N, H, W, 3) uint8 array, or a ValueError saying what is wrong."""
    if isinstance(crops, torch.Tensor):
        crops = crops.detach().cpu().numpy()
    array = np.asarray(crops)
    if array.dtype != np.uint8:
        raise ValueError(f"crops must be uint8 RGB images, got dtype {array.dtype}")
    if array.ndim != 4 or array.shape[-1] != 3:
        raise ValueError(f"crops must have shape (N, H, W, 3), got {array.shape}")
    if array.shape[0] > 0 and (array.shape[1] == 0 or array.shape[2] == 0):
        raise ValueError(f"crops must have a positive height and width, got {array.shape}")
    return np.ascontiguousarray(array)


def check_texts(texts: object) -> list[str]:
    """Return ``texts`` as a list of str; a bare string is a common slip, so it is refused with a hint."""
    if isinstance(texts, str):
        raise TypeError("encode_text takes a sequence of strings; wrap a single instruction in a list")
    items = list(texts)  # type: ignore[call-overload]
    for i, text in enumerate(items):
        if not isinstance(text, str):
            raise TypeError(f"texts[{i}] is {type(text).__name__}, expected str")
    return items


def crops_to_float(crops: NDArray[np.uint8], size: int | None = None) -> torch.Tensor:
    """uint8 (N, H, W, 3) -> float32 (N, 3, size, size) in [0, 1], resized bilinearly when sizes differ.

    Torch-only on purpose: the default path must not need torchvision.
    """
    x = torch.from_numpy(crops).permute(0, 3, 1, 2).to(torch.float32).div_(255.0)
    if size is not None and x.shape[0] > 0 and (x.shape[2] != size or x.shape[3] != size):
        x = torch.nn.functional.interpolate(x, size=(size, size), mode="bilinear", antialias=True)
    return x
