"""Helpers shared by the agents: action masks, positional encoding, job executors, synthetic grounding."""

from __future__ import annotations

from vlgrasp_agents.common.masks import masked_categorical, sample_valid_indices
from vlgrasp_agents.common.positional import NeRFPositionalEncoding

__all__ = ["NeRFPositionalEncoding", "masked_categorical", "sample_valid_indices"]
