"""Baselines of the paper's Table I and simple reference policies on the native observation."""

from vlgrasp_agents.baselines.base import NativePolicy, RandomPolicy, valid_indices
from vlgrasp_agents.baselines.clip_grounding import CLIPGroundingPolicy

__all__ = ["CLIPGroundingPolicy", "NativePolicy", "RandomPolicy", "valid_indices"]
