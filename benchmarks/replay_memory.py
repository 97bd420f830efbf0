"""Replay-buffer memory of the padded observation layouts, for choosing an SB3 ``buffer_size``.

    python -m benchmarks.replay_memory --json

SB3's replay buffers keep every observation key twice per transition (observation and next observation)
as numpy arrays of the space's dtype. Computed from the observation spaces of ``FixedSizeObservation``
(20 boxes, 100 grasps) and of ``EncodeObservation`` on top of it (the embedded encoder's 512-d features).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

import vlgrasp_env  # noqa: F401  (registers the envs)
from benchmarks.common import publish
from vlgrasp_env.wrappers import FixedSizeObservation

GIB = 2**30


def observation_bytes(space: gym.spaces.Dict) -> dict[str, int]:
    """Bytes of one observation per key (Box/MultiBinary arrays as SB3 stores them)."""
    out = {}
    for key, sub in space.spaces.items():
        dtype = np.dtype(sub.dtype) if sub.dtype is not None else np.dtype(np.float32)
        out[key] = int(np.prod(sub.shape)) * dtype.itemsize
    return out


def layout(space: gym.spaces.Dict) -> dict[str, Any]:
    per_key = observation_bytes(space)
    transition = 2 * sum(per_key.values())
    return {
        "observation_bytes": per_key,
        "transition_bytes": transition,
        "gib_at_1e6": round(transition * 1_000_000 / GIB, 1),
        "gib_at_1e4": round(transition * 10_000 / GIB, 2),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    from vlgrasp_agents.encoders import EncodeObservation, load_default_encoder

    padded = FixedSizeObservation(gym.make("VLGraspClutter-v0"), max_boxes=20, max_grasps=100)
    encoded = EncodeObservation(padded, load_default_encoder())
    try:
        raw = layout(padded.observation_space)  # type: ignore[arg-type]
        result = {
            "encoded": layout(encoded.observation_space),
            "unencoded": raw,
            # the one array SB3's default buffer asks for first (observations only)
            "unencoded_crops_gib_at_1e6": round(raw["observation_bytes"]["crops"] * 1_000_000 / GIB, 1),
        }
    finally:
        encoded.close()
    publish("replay_memory", result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
