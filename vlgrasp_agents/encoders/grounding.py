"""Zero-shot grounding: for an instruction, is the box most similar to it one of the targets?

Shared by the pretraining's validation and ``benchmarks/encoder_zeroshot.py``, so both measure the same
thing: per scene, every prompt that has a target among the scene's boxes and at least one box that is not a
target (a scene where every box is a target says nothing) counts once.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from vlgrasp_agents.encoders.base import VisionLanguageEncoder
from vlgrasp_agents.encoders.data import SceneCrops
from vlgrasp_agents.encoders.texts import Prompt


@dataclass(frozen=True)
class GroundingTrial:
    """One (scene, prompt) pair: was the top-1 box a target, and how many boxes / targets there were."""

    scene: int
    text: str
    keyword_type: str
    hit: bool
    num_boxes: int
    num_targets: int
    keyword: str = ""
    #: The object whose box was ranked first (a target when ``hit``).
    picked: str = ""


def grounding_trials(
    encoder: VisionLanguageEncoder, scenes: Sequence[SceneCrops], prompts: Sequence[Prompt]
) -> list[GroundingTrial]:
    """Evaluate every applicable prompt on every scene (text features computed once per text)."""
    texts = list(dict.fromkeys(p.text for p in prompts))
    index = {t: i for i, t in enumerate(texts)}
    with torch.no_grad():
        text_features = encoder.encode_text(texts)
    trials: list[GroundingTrial] = []
    for scene in scenes:
        names = scene.names
        if len(names) < 2:
            continue
        with torch.no_grad():
            logits = encoder.similarity(encoder.encode_images(scene.crops), text_features).numpy()
        for prompt in prompts:
            is_target = np.array([n in prompt.targets for n in names])
            if not is_target.any() or is_target.all():
                continue
            top = int(np.argmax(logits[:, index[prompt.text]]))
            trials.append(
                GroundingTrial(
                    scene.seed,
                    prompt.text,
                    prompt.keyword_type,
                    bool(is_target[top]),
                    len(names),
                    int(is_target.sum()),
                    prompt.keyword,
                    names[top],
                )
            )
    return trials


def summarise(trials: Sequence[GroundingTrial]) -> dict[str, object]:
    """Top-1 rate overall and per keyword type, with counts and the uniform-guess chance level."""

    def block(items: Sequence[GroundingTrial]) -> dict[str, float | int]:
        if not items:
            return {"top1": float("nan"), "trials": 0, "chance": float("nan")}
        return {
            "top1": float(np.mean([t.hit for t in items])),
            "trials": len(items),
            "chance": float(np.mean([t.num_targets / t.num_boxes for t in items])),
        }

    by_type = sorted({t.keyword_type for t in trials})
    return {
        **block(trials),
        "by_keyword_type": {k: block([t for t in trials if t.keyword_type == k]) for k in by_type},
    }


def by_keyword(trials: Sequence[GroundingTrial]) -> dict[str, dict[str, object]]:
    """Top-1 rate per keyword (with its type and trial count), sorted by keyword."""
    out: dict[str, dict[str, object]] = {}
    for keyword in sorted({t.keyword for t in trials}):
        items = [t for t in trials if t.keyword == keyword]
        out[keyword] = {
            "keyword_type": items[0].keyword_type,
            "top1": float(np.mean([t.hit for t in items])),
            "trials": len(items),
        }
    return out


def confusions(trials: Sequence[GroundingTrial], top: int = 15) -> list[dict[str, object]]:
    """The most frequent wrong picks: (keyword, object ranked first instead of a target, count)."""
    counts: dict[tuple[str, str], int] = {}
    for t in trials:
        if not t.hit:
            counts[(t.keyword, t.picked)] = counts.get((t.keyword, t.picked), 0) + 1
    ranked = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))[:top]
    return [{"keyword": k, "picked": p, "count": n} for (k, p), n in ranked]


def wrong_picks(trials: Sequence[GroundingTrial], top: int = 10) -> list[dict[str, object]]:
    """The objects most often ranked first when they were not a target, with how often."""
    counts: dict[str, int] = {}
    for t in trials:
        if not t.hit:
            counts[t.picked] = counts.get(t.picked, 0) + 1
    misses = max(1, sum(counts.values()))
    ranked = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))[:top]
    return [{"object": o, "count": n, "share_of_misses": n / misses} for o, n in ranked]
