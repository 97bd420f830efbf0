"""Discrete SAC for grasp selection, shaped like Stable-Baselines3's own ``sac`` package."""

from __future__ import annotations

from vlgrasp_agents.sac.policies import DiscreteSACPolicy, MultiInputPolicy, VLGPolicy
from vlgrasp_agents.sac.prior import BoxSimilarityPrior, EpisodeWindow
from vlgrasp_agents.sac.sac import DamagedModelFileError, DiscreteSAC

__all__ = [
    "BoxSimilarityPrior",
    "DamagedModelFileError",
    "DiscreteSAC",
    "DiscreteSACPolicy",
    "EpisodeWindow",
    "MultiInputPolicy",
    "VLGPolicy",
]
