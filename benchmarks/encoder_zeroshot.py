"""Zero-shot grounding of the embedded encoder on freshly rendered scenes, and its latency.

    python -m benchmarks.encoder_zeroshot --json [--scenes 40] [--weights PATH]

By default it measures the shipped grounding encoder (``embedded_grounding.pt``: what CLIP Grounding reads);
``--weights vlgrasp_agents/encoders/embedded_default.pt`` measures the default encoder that policies read.

Scenes use seeds from ``BENCHMARK_SEED_START`` (never used in pretraining or its validation), alternating
scattered (8 objects) and cluttered (15 objects) drops, cut into boxes by the env's own perception. For each
scene and each instruction with at least one target and one non-target box among the scene's boxes: is the
box of highest similarity a target? Reported separately:

- seen objects, training templates;
- seen objects, novel templates (never seen in pretraining);
- unseen objects (scenes of unseen objects only), unseen-split keywords, training templates, by keyword type;
- a randomly initialised encoder of the same architecture on the same trials: the chance floor.

Latency: the wrapper's cost per step, ``ObservationEncoder.encode_batch`` on one padded observation with 15
real boxes and an instruction already in the cache (median of ``--repeats`` after a warm-up), with torch's
default thread count (the verdict) and with one thread (a batch of 15 small crops gains little from a
second thread, and on a machine whose cores are busy the second thread mostly waits).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from vlgrasp_agents.encoders.data import SceneCrops
from vlgrasp_agents.encoders.embedded import GROUNDING_WEIGHTS, EmbeddedEncoder
from vlgrasp_agents.encoders.grounding import (
    by_keyword,
    confusions,
    grounding_trials,
    summarise,
    wrong_picks,
)
from vlgrasp_agents.encoders.observation import ObservationEncoder
from vlgrasp_agents.encoders.pretrain import BENCHMARK_SEED_START, render_scenes
from vlgrasp_agents.encoders.texts import prompts_for
from vlgrasp_env.atomic import write_json_atomic
from vlgrasp_env.language import NOVEL_TEMPLATES, TRAIN_TEMPLATES
from vlgrasp_env.objects import ObjectCatalog

RESULTS = Path(__file__).parent / "results"
#: The env's crop size (``VLGraspClutterEnv(crop_size=64)``); the encoder resizes crops itself.
CROP_SIZE = 64
NAME = "encoder_zeroshot"
#: Unseen scenes start this far after the seen ones so the two sets never share a seed.
UNSEEN_SEED_OFFSET = 50_000
TARGETS = {
    "seen_train_top1_min": 0.90,
    "novel_within_points": 5.0,
    "unseen_top1_min": 0.60,
    "unseen_each_type_top1_min": 0.50,
    "latency_ms_max": 15.0,
}


def padded_observation(
    crops: np.ndarray, text: str, n_max: int = 20, k_max: int = 100
) -> dict[str, np.ndarray]:
    """A FixedSizeObservation-layout observation holding ``crops`` as its real boxes."""
    n, size = crops.shape[0], crops.shape[1]
    padded = np.zeros((n_max, size, size, 3), np.uint8)
    padded[:n] = crops
    mask = np.zeros(n_max, np.int8)
    mask[:n] = 1
    raw = text.encode()
    instruction = np.zeros(128, np.uint8)
    instruction[: len(raw)] = np.frombuffer(raw, np.uint8)
    return {
        "crops": padded,
        "box_mask": mask,
        "box_positions": np.zeros((n_max, 3), np.float32),
        "grasps": np.zeros((k_max, 7), np.float32),
        "grasp_mask": np.zeros(k_max, np.int8),
        "box_grasp_map": np.zeros((n_max, k_max), np.int8),
        "instruction": instruction,
    }


def latency_ms(encoder: EmbeddedEncoder, crops: np.ndarray, repeats: int) -> dict[str, float]:
    """Median per-step wrapper cost (15 crops, cached instruction), and the image tower alone."""
    wrapper = ObservationEncoder(encoder)
    obs = padded_observation(crops, "give me the banana")
    wrapper.encode_batch([obs])  # warm-up, fills the text cache
    step, images = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        wrapper.encode_batch([obs])
        step.append(1000 * (time.perf_counter() - t))
        t = time.perf_counter()
        encoder.encode_images(crops)
        images.append(1000 * (time.perf_counter() - t))
    return {
        "load_average_1min": os.getloadavg()[0],
        "median_ms": float(np.median(step)),
        "p90_ms": float(np.percentile(step, 90)),
        "image_tower_median_ms": float(np.median(images)),
        "repeats": repeats,
        "crops": int(crops.shape[0]),
        "torch_threads": torch.get_num_threads(),
    }


def fifteen_crops(scenes: list[SceneCrops]) -> np.ndarray:
    crops = np.concatenate([s.crops for s in scenes])
    if len(crops) < 15:
        crops = np.concatenate([crops] * (15 // max(1, len(crops)) + 1))
    return crops[:15]


def evaluate(
    encoder: EmbeddedEncoder, seen: list[SceneCrops], unseen: list[SceneCrops], catalog: ObjectCatalog
) -> dict[str, Any]:
    seen_specs = catalog.specs("seen")
    out: dict[str, Any] = {
        "seen_train_templates": summarise(
            grounding_trials(encoder, seen, prompts_for(seen_specs, TRAIN_TEMPLATES))
        ),
        "seen_novel_templates": summarise(
            grounding_trials(encoder, seen, prompts_for(seen_specs, NOVEL_TEMPLATES))
        ),
    }
    unseen_specs = catalog.specs("unseen")
    out["unseen_objects_unseen_keywords"] = None
    if unseen_specs and unseen:
        trials = grounding_trials(encoder, unseen, prompts_for(unseen_specs, TRAIN_TEMPLATES))
        out["unseen_objects_unseen_keywords"] = {
            **summarise(trials),
            "by_keyword": by_keyword(trials),
            "confusions": confusions(trials),
            "wrong_picks": wrong_picks(trials),
        }
    return out


def verdict(
    trained: dict[str, Any], latency: dict[str, float], one_thread: dict[str, float]
) -> dict[str, Any]:
    seen = trained["seen_train_templates"]["top1"]
    novel = trained["seen_novel_templates"]["top1"]
    unseen = trained["unseen_objects_unseen_keywords"]
    types = unseen["by_keyword_type"] if unseen else {}
    return {
        "seen_train_top1_ok": bool(seen >= TARGETS["seen_train_top1_min"]),
        "novel_within_5_points_ok": bool(abs(seen - novel) * 100 <= TARGETS["novel_within_points"]),
        "unseen_top1_ok": None if not unseen else bool(unseen["top1"] >= TARGETS["unseen_top1_min"]),
        "unseen_each_type_ok": None
        if not unseen
        else {t: bool(v["top1"] >= TARGETS["unseen_each_type_top1_min"]) for t, v in types.items()},
        "latency_ok": bool(latency["median_ms"] <= TARGETS["latency_ms_max"]),
        "latency_one_thread_ok": bool(one_thread["median_ms"] <= TARGETS["latency_ms_max"]),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.encoder_zeroshot", description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--scenes", type=int, default=40, help="scenes per split (seen, unseen)")
    parser.add_argument("--weights", type=Path, default=GROUNDING_WEIGHTS, help="embedded encoder checkpoint")
    parser.add_argument("--repeats", type=int, default=200, help="latency repetitions")
    parser.add_argument("--out", type=Path, default=RESULTS / f"{NAME}.json")
    given = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(given)
    if args.scenes < 1 or args.repeats < 1:
        parser.error(f"--scenes and --repeats must be >= 1, got {args.scenes} and {args.repeats}")
    catalog = ObjectCatalog.default()
    encoder = EmbeddedEncoder.load(args.weights)
    torch.manual_seed(0)
    random_encoder = EmbeddedEncoder(encoder.config).eval()
    seen_seeds = list(range(BENCHMARK_SEED_START, BENCHMARK_SEED_START + args.scenes))
    unseen_start = BENCHMARK_SEED_START + UNSEEN_SEED_OFFSET
    seen = render_scenes(seen_seeds, "seen", CROP_SIZE, progress=True)
    unseen = (
        render_scenes(
            list(range(unseen_start, unseen_start + args.scenes)),
            "unseen",
            CROP_SIZE,
            progress=True,
        )
        if catalog.names("unseen")
        else []
    )
    trained = evaluate(encoder, seen, unseen, catalog)
    floor = evaluate(random_encoder, seen, unseen, catalog)
    crops = fifteen_crops(seen)
    latency = latency_ms(encoder, crops, args.repeats)
    default_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    latency_one_thread = latency_ms(encoder, crops, args.repeats)
    torch.set_num_threads(default_threads)
    result = {
        "benchmark": NAME,
        "command": " ".join(["python -m benchmarks.encoder_zeroshot", *given]),
        "weights": str(args.weights),
        "pretraining_data": encoder.metadata.get("pretraining", {}).get("data", {}).get("seeds"),
        "scenes": {
            "seen": len(seen),
            "unseen": len(unseen),
            "seen_seeds": [seen_seeds[0], seen_seeds[-1] + 1],
        },
        "catalog": {"seen": len(catalog.names("seen")), "unseen": len(catalog.names("unseen"))},
        "trained": trained,
        "random_init": floor,
        "latency": latency,
        "latency_one_thread": latency_one_thread,
        "targets": TARGETS,
        "verdict": verdict(trained, latency, latency_one_thread),
    }
    write_json_atomic(args.out, result)
    if args.json:
        print(json.dumps(result))
    else:
        print(json.dumps(result, indent=2), file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
