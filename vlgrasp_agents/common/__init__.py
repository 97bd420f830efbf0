"""Helpers shared by the agents: action masks, positional encoding, job executors, synthetic grounding.

Each lives in its own module and is imported from there; this package imports nothing itself, so the
torch-free helpers (``dataclass_cli``, ``processes``) load without torch.
"""

from __future__ import annotations
