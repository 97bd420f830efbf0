"""vlgrasp_agents: vision-language encoders, the VLG cross-attention policy and discrete SAC."""

from __future__ import annotations

from vlgrasp_env import __version__

__all__ = ["__version__"]
