"""CLIP Grounding (Table I): no learning, just the encoder's box-instruction similarity.

Pick the box most similar to the instruction, then a random grasp assigned to that box in the box-grasp
map; if that box has no grasp, a random valid grasp. It measures how far grounding alone goes without
reasoning about clutter.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from vlgrasp_agents.baselines.base import valid_indices
from vlgrasp_agents.encoders.base import VisionLanguageEncoder


class CLIPGroundingPolicy:
    """The CLIP Grounding baseline on the native observation."""

    def __init__(self, encoder: VisionLanguageEncoder, seed: int = 0) -> None:
        self.encoder = encoder
        self._seed = seed
        self._rng = np.random.default_rng(seed)
        self._text_cache: dict[str, torch.Tensor] = {}

    def reset(self, seed: int | None = None) -> None:
        self._rng = np.random.default_rng(self._seed if seed is None else seed)

    def box_scores(self, observation: dict[str, Any]) -> NDArray[np.float32]:
        """Similarity logit of every box to the instruction, (N,)."""
        crops = np.asarray(observation["crops"], dtype=np.uint8)
        if crops.shape[0] == 0:
            return np.zeros(0, dtype=np.float32)
        text = str(observation["instruction"])
        if text not in self._text_cache:
            self._text_cache[text] = self.encoder.encode_text([text])
        with torch.no_grad():
            logits = self.encoder.similarity(self.encoder.encode_images(crops), self._text_cache[text])
        return logits[:, 0].cpu().numpy().astype(np.float32)

    def act(self, observation: dict[str, Any], action_mask: NDArray[np.bool_]) -> int:
        valid = valid_indices(action_mask)
        scores = self.box_scores(observation)
        if scores.size:
            box = int(np.argmax(scores))
            row = np.asarray(observation["box_grasp_map"], dtype=bool)[box]
            on_box_mask = np.zeros(action_mask.shape[0], dtype=bool)
            on_box_mask[: row.shape[0]] = row[: action_mask.shape[0]]
            on_box = np.flatnonzero(on_box_mask & np.asarray(action_mask, dtype=bool))
            if on_box.size:
                return int(self._rng.choice(on_box))
        return int(self._rng.choice(valid))
