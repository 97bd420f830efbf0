"""Pre-trained CLIP through open_clip, for users who have the weights (the paper's ViT-B/32).

open_clip (the ``clip`` extra) and its torchvision dependency are imported only when an
:class:`OpenCLIPEncoder` is built, so the default path never needs them. Preprocessing is done here in
torch, on our uint8 crops, instead of through open_clip's PIL transforms:

- ``paper_preprocess=False`` (default): resize the square crop to the model's input size (224), normalise.
- ``paper_preprocess=True``: what the VLG reference does: resize the crop to 32 px, paste it in the centre of
  a black 224 px canvas (zero padding in pixel space), normalise.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from numpy.typing import NDArray

from vlgrasp_agents.encoders.base import check_crops, check_texts, crops_to_float, scaled_cosine_similarity
from vlgrasp_agents.encoders.checkpoint import CheckpointError

#: CLIP's (OpenAI) pixel statistics, used when the model does not carry its own.
CLIP_MEAN = (0.48145466, 0.4578275, 0.40821073)
CLIP_STD = (0.26862954, 0.26130258, 0.27577711)
PAPER_CROP_SIZE = 32
_WEIGHT_SUFFIXES = (".pt", ".pth", ".bin", ".safetensors", ".ckpt")


def _looks_like_path(pretrained: str) -> bool:
    return any(sep in pretrained for sep in ("/", "\\")) or pretrained.endswith(_WEIGHT_SUFFIXES)


def paper_canvas(pixels: torch.Tensor, canvas: int = 224, crop: int = PAPER_CROP_SIZE) -> torch.Tensor:
    """(N, 3, H, W) in [0, 1] -> (N, 3, canvas, canvas): resized to ``crop`` px, centred on black."""
    small = torch.nn.functional.interpolate(pixels, size=(crop, crop), mode="bilinear", antialias=True)
    out = torch.zeros((pixels.shape[0], 3, canvas, canvas), dtype=pixels.dtype)
    top = (canvas - crop) // 2
    out[:, :, top : top + crop, top : top + crop] = small
    return out


class OpenCLIPEncoder:
    """:class:`~vlgrasp_agents.encoders.base.VisionLanguageEncoder` over an open_clip model.

    ``pretrained`` is an open_clip tag (``"openai"``: fetched by open_clip into its cache, or read from the
    cache offline) or the path of a checkpoint file (a state dict saved from the same architecture).
    """

    def __init__(
        self,
        model: str = "ViT-B-32",
        pretrained: str | Path | None = "openai",
        paper_preprocess: bool = False,
        device: str | torch.device = "cpu",
    ) -> None:
        try:
            import open_clip
        except ImportError as error:
            raise ImportError(
                "OpenCLIPEncoder needs open_clip_torch (and torchvision): pip install 'vlgrasp[clip]'"
            ) from error
        tag = None if pretrained is None else str(pretrained)
        from_file = tag is not None and (isinstance(pretrained, Path) or _looks_like_path(tag))
        if from_file:
            path = Path(str(tag))
            if not path.is_file():
                raise FileNotFoundError(f"CLIP checkpoint not found: {path}")
            tag = str(path)
        try:
            self.model = open_clip.create_model(model, pretrained=tag, device=device)
        except Exception as error:  # open_clip and torch.load raise many types for a bad file
            if from_file:
                raise CheckpointError(
                    f"{tag}: not a loadable open_clip checkpoint for {model!r} "
                    f"({type(error).__name__}: {error})"
                ) from error
            raise RuntimeError(
                f"could not load open_clip model {model!r} with pretrained={tag!r}: {error}"
            ) from error
        self.model.eval()
        for parameter in self.model.parameters():
            parameter.requires_grad_(False)
        self.tokenizer = open_clip.get_tokenizer(model)
        self.device = torch.device(device)
        self.paper_preprocess = paper_preprocess
        size = getattr(self.model.visual, "image_size", 224)
        self.image_size = int(size[0] if isinstance(size, (tuple, list)) else size)
        mean = getattr(self.model.visual, "image_mean", None) or CLIP_MEAN
        std = getattr(self.model.visual, "image_std", None) or CLIP_STD
        self._mean = torch.tensor(mean, dtype=torch.float32).view(1, 3, 1, 1)
        self._std = torch.tensor(std, dtype=torch.float32).view(1, 3, 1, 1)
        with torch.no_grad():
            self._dim = int(self.encode_text(["a"]).shape[1])

    @property
    def dim(self) -> int:
        return self._dim

    @property
    def logit_scale(self) -> float:
        return float(self.model.logit_scale.detach().exp().clamp(max=100.0))

    def preprocess(self, crops: NDArray[np.uint8]) -> torch.Tensor:
        """uint8 (N, H, W, 3) -> normalised (N, 3, size, size) model input."""
        pixels = crops_to_float(check_crops(crops))
        if self.paper_preprocess:
            pixels = paper_canvas(pixels, canvas=self.image_size)
        elif pixels.shape[2] != self.image_size or pixels.shape[3] != self.image_size:
            pixels = torch.nn.functional.interpolate(
                pixels, size=(self.image_size, self.image_size), mode="bicubic", align_corners=False
            ).clamp_(0.0, 1.0)
        return (pixels - self._mean) / self._std

    @torch.no_grad()
    def encode_images(self, crops: NDArray[np.uint8], batch_size: int = 64) -> torch.Tensor:
        array = check_crops(crops)
        if array.shape[0] == 0:
            return torch.zeros((0, self.dim), dtype=torch.float32)
        chunks = []
        for i in range(0, array.shape[0], batch_size):
            pixels = self.preprocess(array[i : i + batch_size]).to(self.device)
            chunks.append(self.model.encode_image(pixels).float().cpu())
        return torch.nn.functional.normalize(torch.cat(chunks), dim=-1)

    @torch.no_grad()
    def encode_text(self, texts: Sequence[str]) -> torch.Tensor:
        items = check_texts(texts)
        if not items:
            return torch.zeros((0, self.dim), dtype=torch.float32)
        tokens = self.tokenizer(items).to(self.device)
        return torch.nn.functional.normalize(self.model.encode_text(tokens).float().cpu(), dim=-1)

    def similarity(self, image_features: torch.Tensor, text_features: torch.Tensor) -> torch.Tensor:
        return scaled_cosine_similarity(image_features, text_features, self.logit_scale)
