"""Action-mask helpers.

Padded grasps must get exactly zero probability and must not leak into entropies or expectations, even in
a row where nothing is valid (a terminal observation may have no grasp left). Filling logits with ``-inf``
would make such rows NaN, so we fill with the most negative finite value and zero the results explicitly.
"""

from __future__ import annotations

import numpy as np
import torch as th
from numpy.typing import NDArray


def masked_categorical(logits: th.Tensor, mask: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """Probabilities and log-probabilities over the last axis, restricted to ``mask``.

    Returns ``(probs, log_probs)``; both are exactly 0 where ``mask`` is False, and a row with no valid
    entry is all zeros (never NaN).
    """
    mask = mask.bool()
    filled = logits.masked_fill(~mask, th.finfo(logits.dtype).min)
    log_probs = th.log_softmax(filled, dim=-1)
    log_probs = th.where(mask, log_probs, th.zeros_like(log_probs))
    probs = th.where(mask, log_probs.exp(), th.zeros_like(log_probs))
    return probs, log_probs


def masked_argmax(logits: th.Tensor, mask: th.Tensor) -> th.Tensor:
    """Index of the best valid entry per row (0 for a row without valid entries)."""
    return logits.masked_fill(~mask.bool(), th.finfo(logits.dtype).min).argmax(dim=-1)


def sample_from_probs(probs: th.Tensor) -> th.Tensor:
    """One sample per row of a masked probability table; a row of zeros gives index 0."""
    empty = probs.sum(dim=-1, keepdim=True) <= 0
    safe = th.where(empty, th.ones_like(probs), probs)
    return th.multinomial(safe, 1).squeeze(-1)


def sample_valid_indices(mask: NDArray[np.generic], rng: np.random.Generator) -> NDArray[np.int64]:
    """Uniformly random valid index per row of a (n, K) mask; 0 for a row without valid entries.

    Used for warm-up exploration, which must never pick a padded grasp.
    """
    mask2d = np.atleast_2d(np.asarray(mask) > 0)
    out = np.zeros(mask2d.shape[0], dtype=np.int64)
    for row, valid in enumerate(mask2d):
        idx = np.flatnonzero(valid)
        if idx.size:
            out[row] = int(rng.choice(idx))
    return out
