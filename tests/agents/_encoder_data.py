"""Small encoder configs and crops that encoder tests share."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from vlgrasp_agents.encoders import EmbeddedEncoderConfig, ImageTowerConfig
from vlgrasp_agents.encoders.data import CropDataset

#: A tiny encoder: fast enough to train for a few steps in a test.
SMALL = EmbeddedEncoderConfig(
    dim=32, image=ImageTowerConfig(input_size=32, stem_width=8, widths=(16, 32), out_dim=32)
)


def colour_coded(names: Sequence[str], labels: np.ndarray, seed: int) -> tuple[CropDataset, np.ndarray]:
    """32 px crops of one flat colour per object (``names[labels[i]]`` for crop i), and the crops."""
    colours = np.random.default_rng(seed).integers(0, 256, size=(len(names), 3))
    crops = np.repeat(np.repeat(colours[labels][:, None, None, :], 32, 1), 32, 2).astype(np.uint8)
    n = len(labels)
    dataset = CropDataset(
        crops, np.array([names[i] for i in labels]), np.zeros(n, np.int64), np.array(["scattered"] * n), {}
    )
    return dataset, crops
