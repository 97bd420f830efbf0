"""How much noise the pretraining's second stage puts on the sentence embeddings, chosen without the
novel templates.

    python -m benchmarks.text_refit --json [--noise 0 0.02 0.03 0.05 0.08] [--weights PATH]

The second stage (``Recipe.text_refit_steps``) fits a fresh text projection against a trained image
tower's frozen features. Here every third pretraining phrasing of each keyword type is held out; the
projection is fitted with the others for each noise level and scored on the pretraining's validation scenes
(seen objects, seeds from ``VAL_SEED_START``) with the five training templates and with the held-out
phrasings. The held-out phrasings stand in for instructions worded in ways pretraining never met, so the
novel templates of ``benchmarks.encoder_zeroshot`` stay unseen by the choice. The level chosen is the one
with the best held-out top-1 among those that keep the training templates at or above 90%.
"""

from __future__ import annotations

import argparse
import copy
import os
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from benchmarks.common import publish
from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS
from vlgrasp_agents.encoders.grounding import grounding_trials, summarise
from vlgrasp_agents.encoders.pretrain import (
    VAL_SEED_START,
    Recipe,
    frozen_image_features,
    refit_text_projection,
    render_scenes,
    stage1_from,
    training_data,
)
from vlgrasp_agents.encoders.texts import PRETRAIN_PHRASINGS, prompts_for
from vlgrasp_env.language import KEYWORD_TYPES, TRAIN_TEMPLATES, Template
from vlgrasp_env.objects import ObjectCatalog

NAME = "text_refit"
#: The training templates must stay at least this good on the validation scenes.
TRAIN_TEMPLATES_FLOOR = 0.90


def held_out_phrasings() -> tuple[tuple[Template, ...], tuple[Template, ...]]:
    """(kept, held out): every third pretraining phrasing of each keyword type is held out."""
    kept: list[Template] = []
    held: list[Template] = []
    for kind in KEYWORD_TYPES:
        of_kind = [t for t in PRETRAIN_PHRASINGS if kind in t.keyword_types]
        for i, template in enumerate(of_kind):
            (held if i % 3 == 2 else kept).append(template)
    return tuple(dict.fromkeys(kept)), tuple(dict.fromkeys(held))


def score(encoder: Any, scenes: list[Any], prompts: dict[str, list[Any]]) -> dict[str, Any]:
    return {name: summarise(grounding_trials(encoder, scenes, p)) for name, p in prompts.items()}


def choose(levels: list[dict[str, Any]]) -> float | None:
    """The noise level with the best held-out top-1 among those at or above the floor, if any."""
    ok = [r for r in levels if r["train_templates"]["top1"] >= TRAIN_TEMPLATES_FLOOR]
    return max(ok, key=lambda r: r["held_out_phrasings"]["top1"])["noise"] if ok else None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.text_refit", description=__doc__)
    parser.add_argument("--weights", type=Path, default=DEFAULT_WEIGHTS, help="checkpoint of the first stage")
    parser.add_argument("--noise", type=float, nargs="+", default=[0.0, 0.02, 0.03, 0.05, 0.08])
    parser.add_argument("--steps", type=int, default=Recipe().text_refit_steps)
    parser.add_argument("--val-scenes", type=int, default=40)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--name", default=NAME, help="result file name under benchmarks/results/")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.val_scenes < 1:
        parser.error(f"--steps and --val-scenes must be >= 1, got {args.steps} and {args.val_scenes}")
    if any(not 0 <= n < 10 for n in args.noise):
        parser.error(f"--noise levels must be in [0, 10), got {args.noise}")
    if not args.weights.is_file():
        parser.error(f"--weights {args.weights}: no such file")
    start = time.monotonic()
    recipe = replace(Recipe(), text_refit_steps=args.steps, val_scenes=args.val_scenes)
    base = stage1_from(args.weights, recipe)
    material = training_data(recipe)
    features = frozen_image_features(base, material.dataset.crops)
    kept, held = held_out_phrasings()
    specs = ObjectCatalog.default().specs("seen")
    prompts = {
        "train_templates": prompts_for(specs, TRAIN_TEMPLATES),
        "held_out_phrasings": prompts_for(specs, held),
    }
    scenes = render_scenes(list(range(VAL_SEED_START, VAL_SEED_START + args.val_scenes)), "seen", 64, True)
    levels = []
    for noise in args.noise:
        encoder = copy.deepcopy(base)
        fit = refit_text_projection(
            encoder,
            material.dataset,
            material.bank,
            replace(recipe, text_refit_noise=noise),
            features=features,
            phrasing_set=kept,
        )
        levels.append({"noise": noise, "fit": fit, **score(encoder, scenes, prompts)})
        print(
            f"noise {noise}: training templates {levels[-1]['train_templates']['top1']:.3f}, held-out "
            f"phrasings {levels[-1]['held_out_phrasings']['top1']:.3f}",
            flush=True,
        )
    result = {
        "benchmark": NAME,
        "weights": str(args.weights),
        "steps": args.steps,
        "val_scenes": args.val_scenes,
        "held_out_phrasings": [t.pattern for t in held],
        "first_stage_only": score(base, scenes, prompts),
        "levels": levels,
        "train_templates_floor": TRAIN_TEMPLATES_FLOOR,
        "chosen_noise": choose(levels),
        "minutes": (time.monotonic() - start) / 60,
        "load_average_1min": os.getloadavg()[0],
    }
    publish(args.name, result, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
