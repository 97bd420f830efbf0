"""The instruction written on a rendered frame (the env's ``render()``, demo videos)."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
from numpy.typing import NDArray


def write_caption(frame: NDArray[np.uint8], text: str) -> NDArray[np.uint8]:
    """Write ``text`` on a dark band at the top of ``frame`` (in place) and return it."""
    h, w = frame.shape[:2]
    band = max(18, h // 12)
    frame[:band] = (frame[:band] * 0.35).astype(np.uint8)
    scale = 0.45 * w / 320
    lines = _wrap(text, max(10, int(w / (9 * scale))))
    for i, line in enumerate(lines[:2]):
        y = int(band * (0.7 if len(lines) == 1 else 0.45 + 0.45 * i))
        cv2.putText(frame, line, (6, y), cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), 1, cv2.LINE_AA)
    return frame


def _wrap(text: str, width: int) -> Sequence[str]:
    words, lines, line = text.split(), [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    if line:
        lines.append(line)
    return lines or [""]
