"""The embedded encoder's image side: a small CNN trained from scratch on box crops rendered by our env.

Small on purpose: 15 crops must encode in a few milliseconds on a CPU, and the crops are 64 px top-down views
of a few dozen procedural objects, where colour and coarse shape carry most of the meaning.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import torch
from torch import nn

#: Per-channel statistics used to centre the [0, 1] pixels (fixed, so a checkpoint needs no dataset stats).
PIXEL_MEAN = (0.5, 0.5, 0.5)
PIXEL_STD = (0.25, 0.25, 0.25)


@dataclass(frozen=True)
class ImageTowerConfig:
    """Architecture of :class:`CropCNN`; stored in every checkpoint so it can be rebuilt exactly."""

    #: Crops (64 px in the env) are resized to this before the first layer; 32 px, as the reference
    #: implementation fed CLIP, keeps colour and outline and costs a quarter of 64 px.
    input_size: int = 32
    stem_width: int = 24
    widths: tuple[int, ...] = field(default=(48, 96, 192))
    out_dim: int = 512

    def to_dict(self) -> dict[str, object]:
        data = asdict(self)
        data["widths"] = list(self.widths)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, object]) -> ImageTowerConfig:
        widths = data.get("widths", cls.widths)
        return cls(
            input_size=int(data.get("input_size", 32)),  # type: ignore[call-overload]
            stem_width=int(data.get("stem_width", 24)),  # type: ignore[call-overload]
            widths=tuple(int(w) for w in widths),  # type: ignore[attr-defined]
            out_dim=int(data.get("out_dim", 512)),  # type: ignore[call-overload]
        )


def _conv(in_ch: int, out_ch: int, stride: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(in_ch, out_ch, kernel_size=3, stride=stride, padding=1, bias=False),
        nn.BatchNorm2d(out_ch),
        nn.ReLU(inplace=True),
    )


class CropCNN(nn.Module):
    """(N, 3, S, S) float pixels in [0, 1] -> (N, out_dim) unnormalised features.

    A stride-2 stem, then per stage one stride-2 conv and one stride-1 conv (the last stage has only the
    stride-2 conv), then global average and max pooling side by side: the average keeps colour, the max
    keeps the strongest local part (a handle, a rim).
    """

    mean: torch.Tensor
    std: torch.Tensor

    def __init__(self, config: ImageTowerConfig | None = None) -> None:
        super().__init__()
        self.config = config or ImageTowerConfig()
        layers: list[nn.Module] = [_conv(3, self.config.stem_width, 2)]
        width = self.config.stem_width
        for i, out in enumerate(self.config.widths):
            layers.append(_conv(width, out, 2))
            if i < len(self.config.widths) - 1:
                layers.append(_conv(out, out, 1))
            width = out
        self.features = nn.Sequential(*layers)
        self.head = nn.Sequential(
            nn.Linear(2 * width, width), nn.ReLU(inplace=True), nn.Linear(width, self.config.out_dim)
        )
        self.register_buffer("mean", torch.tensor(PIXEL_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(PIXEL_STD).view(1, 3, 1, 1), persistent=False)

    def forward(self, pixels: torch.Tensor) -> torch.Tensor:
        x = self.features((pixels - self.mean) / self.std)
        pooled = torch.cat([x.mean(dim=(2, 3)), x.amax(dim=(2, 3))], dim=1)
        return self.head(pooled)
