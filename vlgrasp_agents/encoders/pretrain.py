"""Pretraining recipe of the embedded encoder: ``python -m vlgrasp_agents.encoders.pretrain --out PATH``.

1. Render scenes of *seen* objects only (alternating scattered and cluttered, random poses) with the env's
   box extraction, and cache the crops (``data.generate``); validation scenes use a disjoint seed range.
2. Pair every crop with every training-template instruction its object satisfies (``texts``).
3. Train the crop CNN and the text projection over frozen MiniLM features with a two-way contrastive loss
   that allows several positives: crop -> all texts, and text -> the crops of the batch.
4. Fit the text projection again, from scratch, against the trained image tower's frozen features of
   every crop (``Recipe.text_refit_steps``): a projection that chased moving image features during the
   joint stage matches the final ones better. ``--stage1-from CHECKPOINT`` reuses a checkpoint whose first
   stage had these settings and runs only this step.
5. Measure top-1 grounding on the validation scenes and save the checkpoint with the recipe, the data
   description and the metrics in its metadata.

Everything is seeded; the defaults fit in the 60-minute budget on 2 CPU cores. The default weights, which
policies read, are the first stage alone (``--text-refit-steps 0``, ``MODEL_CARD.md``); the grounding
weights are this recipe's second stage on them (``--stage1-from``, ``MODEL_CARD_grounding.md``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from vlgrasp_agents.encoders.data import CropDataset, SceneCrops, SceneRenderer, generate, scene_plan
from vlgrasp_agents.encoders.embedded import EmbeddedEncoder, EmbeddedEncoderConfig, shared_text_tower
from vlgrasp_agents.encoders.grounding import grounding_trials, summarise
from vlgrasp_agents.encoders.image_tower import ImageTowerConfig
from vlgrasp_agents.encoders.texts import PRETRAIN_PHRASINGS, TextBank, phrase, prompts_for, text_bank
from vlgrasp_env.language import KEYWORD_TYPES, TRAIN_TEMPLATES, Template

#: Seed ranges: training scenes, validation scenes, and (in the benchmark) evaluation scenes never overlap.
TRAIN_SEED_START = 0
VAL_SEED_START = 100_000
BENCHMARK_SEED_START = 200_000
#: Corpus scenes (varied and further objects, :mod:`~vlgrasp_agents.encoders.corpus`) use their own range.
CORPUS_SEED_START = 400_000


@dataclass(frozen=True)
class Recipe:
    """The hyper-parameters; stored in the checkpoint's metadata."""

    train_scenes: int = 600
    #: Scenes of corpus objects (the catalog's categories varied, and further categories) rendered beside
    #: the seen objects' scenes; 0 trains on the seen objects alone.
    corpus_scenes: int = 1200
    val_scenes: int = 40
    epochs: int = 60
    batch_size: int = 128
    lr: float = 2e-3
    weight_decay: float = 1e-4
    seed: int = 0
    crop_size: int = 64
    #: Torch threads while training: on a shared 2-core machine one thread is faster (no waiting on a busy
    #: second core) and the run is reproducible bit for bit.
    threads: int = 1
    #: Stop training early (between epochs) when this many minutes have passed since the start of training.
    max_train_minutes: float = 50.0
    #: Word-dropout variants per training text (template words only; the keyword always stays), and the
    #: std of Gaussian noise added to the frozen sentence embeddings: both keep the projection from
    #: memorising the five training sentences, so that a reworded instruction lands near its keyword.
    text_variants: int = 6
    word_dropout: float = 0.3
    text_noise: float = 0.0
    #: Variants per training text that ask for its keyword in another pretraining phrasing
    #: (``texts.PRETRAIN_PHRASINGS``; never the novel templates' words): the sentence around a keyword
    #: varies as it does on the web, so the keyword carries the match.
    phrasings: int = 8
    #: Side of the image tower's input (the 64 px crops are resized to it).
    input_size: int = 48
    #: "contrastive" (crops and texts aligned: the shipped encoder) or "classifier": the image tower learns
    #: to name each crop's category with a linear head, and the text projection keeps its random
    #: initialisation, so the two towers are never aligned (the paper's single-modal RN50 + BERT ablation).
    objective: str = "contrastive"
    #: Steps of the second stage (contrastive objective only; 0 skips it): the text projection is fitted
    #: again, from a fresh initialisation, against the trained image tower's frozen features of every crop
    #: (in its four 90-degree rotations). In the joint stage the projection chases image features that keep
    #: moving under augmentation; fitted against the final ones it matches them better (validation scenes,
    #: training templates, on the first stage of ``embedded_default.pt``: 88.7% before, 91.8% after).
    #: Checkpoints made before this stage existed had none: :func:`recipe_of` reads them as 0.
    text_refit_steps: int = 3000
    #: Std of the Gaussian noise added to the frozen sentence embeddings during the second stage (then
    #: normalised again): it keeps the projection from relying on small differences between sentences, so
    #: a reworded instruction lands where its keyword does. Chosen with phrasings held out of training,
    #: never the novel templates (``python -m benchmarks.text_refit``).
    text_refit_noise: float = 0.03
    #: Where the second stage starts: ``fresh`` weights (the text projection and logit scale initialised
    #: again) or the ``joint`` stage's own, so that the text features move less from those that policies
    #: trained beside the joint-stage encoder read.
    text_refit_init: str = "fresh"


def default_cache(recipe: Recipe) -> Path:
    """Cache key: catalog generator hash, scene count and crop size (a changed catalog re-renders)."""
    from vlgrasp_env.objects.catalog import cache_root, generator_hash

    return (
        cache_root()
        / "encoder_data"
        / f"seen_{generator_hash()}_{recipe.train_scenes}_{recipe.crop_size}.npz"
    )


def corpus_cache(recipe: Recipe, corpus_key: str) -> Path:
    """Cache of the corpus crops, keyed by the corpus hash (instances and geometry sources)."""
    from vlgrasp_env.objects.catalog import cache_root

    name = f"corpus_{corpus_key}_{recipe.corpus_scenes}_{recipe.crop_size}.npz"
    return cache_root() / "encoder_data" / name


def load_or_render(
    path: Path, seeds: Sequence[int], crop_size: int, progress: bool, catalog: Any = None
) -> CropDataset:
    """The cached crops at ``path`` if they were made the same way, else rendered (and cached)."""
    if path.is_file():
        try:
            dataset = CropDataset.load(path)
        except ValueError:
            dataset = None  # an unreadable cache is rendered again, never trusted
        if (
            dataset is not None
            and dataset.info.get("num_scenes") == len(seeds)
            and dataset.info.get("crop_size") == crop_size
        ):
            return dataset
    dataset = generate(seeds, split="seen", crop_size=crop_size, catalog=catalog, progress=progress)
    dataset.save(path)
    return dataset


def render_scenes(
    seeds: Sequence[int], split: str, crop_size: int, progress: bool = False
) -> list[SceneCrops]:
    """Scenes kept whole (not flattened), for grounding evaluation."""
    from tqdm import tqdm

    from vlgrasp_env.objects import ObjectCatalog

    catalog = ObjectCatalog.default()
    with SceneRenderer(catalog, crop_size=crop_size) as renderer:
        plan = list(scene_plan(seeds, catalog.names(split)))
        return [
            renderer.render(seed, names, layout)
            for seed, names, layout in tqdm(
                plan, desc=f"{split} eval scenes", unit="scene", disable=not progress
            )
        ]


def drop_template_words(text: str, keyword: str, p: float, rng: np.random.Generator) -> str:
    """``text`` with each word outside ``keyword`` dropped with probability ``p`` (one is always kept)."""
    start = text.find(keyword)
    if start < 0:
        return text
    before, after = text[:start].split(), text[start + len(keyword) :].split()
    words = before + after
    keep = rng.random(len(words)) >= p
    if words and not keep.any():
        keep[int(rng.integers(len(words)))] = True
    kept_before = [w for w, k in zip(before, keep[: len(before)], strict=True) if k]
    kept_after = [w for w, k in zip(after, keep[len(before) :], strict=True) if k]
    return " ".join([*kept_before, keyword, *kept_after])


def text_variants(
    bank: TextBank,
    n: int,
    p: float,
    seed: int,
    phrasings: int = 0,
    phrasing_set: Sequence[Template] = PRETRAIN_PHRASINGS,
) -> list[tuple[str, ...]]:
    """The bank's texts (first), ``n`` word-dropout variants of each, then ``phrasings`` variants that ask
    for the same keyword in another pretraining phrasing (of ``phrasing_set``), aligned by index.

    Captions (texts made from no template) stay as they are in every variant.
    """
    rng = np.random.default_rng([seed, 11])
    made_from: dict[str, tuple[str, str]] = {}
    for prompt in bank.prompts:
        made_from.setdefault(prompt.text, (prompt.keyword, prompt.keyword_type))
    out = [bank.texts]
    for _ in range(n):
        out.append(
            tuple(
                drop_template_words(t, made_from[t][0], p, rng) if t in made_from else t for t in bank.texts
            )
        )
    choices = {kind: [t for t in phrasing_set if kind in t.keyword_types] for kind in KEYWORD_TYPES}
    for _ in range(phrasings):
        variant = []
        for text in bank.texts:
            if text in made_from:
                keyword, kind = made_from[text]
                text = phrase(choices[kind][int(rng.integers(len(choices[kind])))], keyword)
            variant.append(text)
        out.append(tuple(variant))
    return out


# -- augmentation and loss ----------------------------------------------------------------------------------


def augment(batch: np.ndarray, rng: np.random.Generator) -> torch.Tensor:
    """Top-down crops: any 90-degree rotation or mirror is a valid view; plus a few pixels of shift and a
    mild brightness change (colour words must survive, so hue is never touched)."""
    n, size = batch.shape[0], batch.shape[1]
    out = np.empty_like(batch)
    padded = np.pad(batch, ((0, 0), (4, 4), (4, 4), (0, 0)))
    shifts = rng.integers(0, 9, size=(n, 2))
    for i in range(n):
        crop = padded[i, shifts[i, 0] : shifts[i, 0] + size, shifts[i, 1] : shifts[i, 1] + size]
        crop = np.rot90(crop, k=int(rng.integers(4)))
        if rng.random() < 0.5:
            crop = crop[:, ::-1]
        out[i] = crop
    pixels = torch.from_numpy(out).permute(0, 3, 1, 2).float().div_(255.0)
    gain = torch.from_numpy(rng.uniform(0.85, 1.15, size=(n, 1, 1, 1)).astype(np.float32))
    return (pixels * gain).clamp_(0.0, 1.0)


def multi_positive_loss(logits: torch.Tensor, positives: torch.Tensor) -> torch.Tensor:
    """Two-way contrastive loss with several positives.

    ``logits`` (B, T) crop-text, ``positives`` (B, T) bool. Crop -> text: the mean log-probability of each
    crop's positive texts under a softmax over all texts. Text -> crop: for each text with a positive and a
    negative crop in the batch, the mean log-probability of its positive crops under a softmax over the
    batch: the benchmark's question (which box?) asked of the batch.
    """
    pos = positives.float()
    log_p_text = logits.log_softmax(dim=1)
    has_text = pos.sum(dim=1) > 0
    i2t = -(log_p_text * pos).sum(dim=1)[has_text] / pos.sum(dim=1)[has_text]
    log_p_crop = logits.log_softmax(dim=0)
    count = pos.sum(dim=0)
    useful = (count > 0) & (count < logits.shape[0])
    t2i = -(log_p_crop * pos).sum(dim=0)[useful] / count[useful]
    return 0.5 * (i2t.mean() + (t2i.mean() if useful.any() else logits.sum() * 0.0))


def warmup_cosine(optimizer: torch.optim.Optimizer, total: int) -> torch.optim.lr_scheduler.LambdaLR:
    """50 steps of linear warm-up, then a cosine decay to zero at step ``total`` (both stages use it)."""
    return torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda s: min(1.0, (s + 1) / 50) * 0.5 * (1 + math.cos(math.pi * min(s, total) / total))
    )


def with_noise(embeddings: torch.Tensor, std: float, rng: np.random.Generator) -> torch.Tensor:
    """``embeddings`` plus Gaussian noise of ``std`` per number, normalised again (unchanged when 0)."""
    if std <= 0:
        return embeddings
    noise = torch.from_numpy(rng.standard_normal(embeddings.shape).astype(np.float32))
    return nn.functional.normalize(embeddings + std * noise, dim=-1)


# -- training ---------------------------------------------------------------------------------------


def train(
    dataset: CropDataset,
    bank: TextBank,
    recipe: Recipe,
    config: EmbeddedEncoderConfig | None = None,
    progress: bool = True,
    classes: dict[str, str] | None = None,
) -> tuple[EmbeddedEncoder, list[dict[str, float]]]:
    """Train an encoder on ``dataset`` against ``bank``; returns it (eval mode) and per-epoch losses.

    ``classes`` (object name -> category) is what the classifier objective predicts.
    """
    if recipe.objective not in OBJECTIVES:
        raise ValueError(f"objective {recipe.objective!r} is not one of {', '.join(OBJECTIVES)}")
    if recipe.objective == "classifier" and not classes:
        raise ValueError("the classifier objective needs classes (object name -> category)")
    threads = torch.get_num_threads()
    try:
        return _train(dataset, bank, recipe, config, progress, classes or {})
    finally:
        torch.set_num_threads(threads)


OBJECTIVES = ("contrastive", "classifier")


def _train(
    dataset: CropDataset,
    bank: TextBank,
    recipe: Recipe,
    config: EmbeddedEncoderConfig | None,
    progress: bool,
    classes: dict[str, str],
) -> tuple[EmbeddedEncoder, list[dict[str, float]]]:
    from tqdm import tqdm

    torch.manual_seed(recipe.seed)
    torch.set_num_threads(recipe.threads)
    rng = np.random.default_rng(recipe.seed)
    encoder = EmbeddedEncoder(
        config or EmbeddedEncoderConfig(image=ImageTowerConfig(input_size=recipe.input_size))
    )
    classifier = recipe.objective == "classifier"
    embeddings = None if classifier else variant_embeddings(bank, recipe)  # (V, T, 384)
    columns = torch.arange(len(bank))
    object_positives, crop_objects = crop_text_positives(dataset, bank)
    head: nn.Module | None = None
    if classifier:
        categories = sorted(set(classes.values()))
        head = nn.Linear(encoder.dim, len(categories))
        crop_classes = torch.as_tensor([categories.index(classes[n]) for n in dataset.names.tolist()])
        for parameter in [*encoder.text_projection.parameters(), encoder.log_logit_scale]:
            parameter.requires_grad_(False)
    parameters = [p for p in encoder.parameters() if p.requires_grad]
    if head is not None:
        parameters += list(head.parameters())
    optimizer = torch.optim.AdamW(parameters, lr=recipe.lr, weight_decay=recipe.weight_decay)
    steps_per_epoch = max(1, len(dataset) // recipe.batch_size)
    total = recipe.epochs * steps_per_epoch
    scheduler = warmup_cosine(optimizer, total)

    def contrastive_step_loss(index: np.ndarray, pixels: torch.Tensor) -> torch.Tensor:
        assert embeddings is not None
        image = nn.functional.normalize(encoder.image_features(pixels), dim=-1)
        if len(embeddings) > 1:
            chosen = embeddings[torch.from_numpy(rng.integers(len(embeddings), size=len(bank))), columns]
        else:
            chosen = embeddings[0]
        chosen = with_noise(chosen, recipe.text_noise, rng)
        text = nn.functional.normalize(encoder.text_features_from_embeddings(chosen), dim=-1)
        scale = encoder.log_logit_scale.exp().clamp(max=100.0)
        return multi_positive_loss(scale * image @ text.T, object_positives[crop_objects[index]])

    history: list[dict[str, float]] = []
    start = time.monotonic()
    bar = tqdm(total=total, desc="pretraining", unit="step", disable=not progress)
    for epoch in range(recipe.epochs):
        encoder.train()
        order = rng.permutation(len(dataset))
        losses = []
        for step in range(steps_per_epoch):
            index = np.sort(order[step * recipe.batch_size : (step + 1) * recipe.batch_size])
            pixels = augment(dataset.crops[index], rng)
            if head is not None:
                logits = head(encoder.image_features(pixels))
                loss = nn.functional.cross_entropy(logits, crop_classes[torch.from_numpy(index)])
            else:
                loss = contrastive_step_loss(index, pixels)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            scheduler.step()
            losses.append(float(loss.detach()))
            bar.update(1)
            bar.set_postfix(epoch=epoch, loss=f"{np.mean(losses[-20:]):.3f}")
        history.append(
            {"epoch": epoch, "loss": float(np.mean(losses)), "minutes": (time.monotonic() - start) / 60}
        )
        if (time.monotonic() - start) / 60 > recipe.max_train_minutes:
            break
    bar.close()
    encoder.eval()
    return encoder, history


def variant_embeddings(
    bank: TextBank, recipe: Recipe, phrasing_set: Sequence[Template] = PRETRAIN_PHRASINGS
) -> torch.Tensor:
    """(V, T, 384) frozen sentence embeddings of every text variant (:func:`text_variants`) of the bank."""
    variants = text_variants(
        bank, recipe.text_variants, recipe.word_dropout, recipe.seed, recipe.phrasings, phrasing_set
    )
    tower = shared_text_tower()
    return torch.stack([tower(list(texts)) for texts in variants])


def crop_text_positives(dataset: CropDataset, bank: TextBank) -> tuple[torch.Tensor, np.ndarray]:
    """(objects, T) bool: which texts each object satisfies, and each crop's row in it."""
    names = sorted(set(dataset.names.tolist()))
    name_index = {n: i for i, n in enumerate(names)}
    object_positives = torch.zeros((len(names), len(bank)), dtype=torch.bool)
    for name, i in name_index.items():
        object_positives[i, bank.positives(name)] = True
    return object_positives, np.array([name_index[n] for n in dataset.names.tolist()])


def frozen_image_features(encoder: EmbeddedEncoder, crops: np.ndarray) -> torch.Tensor:
    """(4, N, dim) normalised image features of every crop in its four 90-degree rotations (no gradients)."""
    return torch.stack(
        [encoder.encode_images(np.ascontiguousarray(np.rot90(crops, k, (1, 2)))) for k in range(4)]
    )


def refit_text_projection(
    encoder: EmbeddedEncoder,
    dataset: CropDataset,
    bank: TextBank,
    recipe: Recipe,
    progress: bool = True,
    features: torch.Tensor | None = None,
    phrasing_set: Sequence[Template] = PRETRAIN_PHRASINGS,
) -> dict[str, float]:
    """The second stage (:attr:`Recipe.text_refit_steps`): the text projection and logit scale (fresh, or
    the joint stage's: :attr:`Recipe.text_refit_init`) fitted to the trained, frozen image tower with the
    same loss and text variants; ``encoder`` is changed in place. Returns the mean loss of the first and
    last 100 steps and the minutes taken.

    ``features``: :func:`frozen_image_features` of the dataset, when already computed (a sweep reuses
    them); ``phrasing_set``: the phrasings the text variants draw from (a sweep holds some out).
    """
    from tqdm import tqdm

    threads = torch.get_num_threads()
    torch.set_num_threads(recipe.threads)
    try:
        start = time.monotonic()
        torch.manual_seed(recipe.seed + 1)
        rng = np.random.default_rng([recipe.seed, 2])
        encoder.eval()
        if features is None:
            features = frozen_image_features(encoder, dataset.crops)
        embeddings = variant_embeddings(bank, recipe, phrasing_set)
        object_positives, crop_objects = crop_text_positives(dataset, bank)
        if recipe.text_refit_init == "fresh":
            for module in encoder.text_projection.modules():
                if isinstance(module, nn.Linear):
                    module.reset_parameters()
            with torch.no_grad():
                encoder.log_logit_scale.fill_(math.log(encoder.config.init_logit_scale))
        parameters = [*encoder.text_projection.parameters(), encoder.log_logit_scale]
        optimizer = torch.optim.AdamW(parameters, lr=recipe.lr, weight_decay=recipe.weight_decay)
        steps = recipe.text_refit_steps
        scheduler = warmup_cosine(optimizer, steps)
        columns = torch.arange(len(bank))
        losses: list[float] = []
        for _ in tqdm(range(steps), desc="text projection refit", unit="step", disable=not progress):
            index = rng.integers(len(dataset), size=recipe.batch_size)
            rotation = rng.integers(4, size=recipe.batch_size)
            image = features[torch.from_numpy(rotation), torch.from_numpy(index)]
            chosen = embeddings[torch.from_numpy(rng.integers(len(embeddings), size=len(bank))), columns]
            chosen = with_noise(chosen, recipe.text_refit_noise, rng)
            text = nn.functional.normalize(encoder.text_features_from_embeddings(chosen), dim=-1)
            scale = encoder.log_logit_scale.exp().clamp(max=100.0)
            loss = multi_positive_loss(scale * image @ text.T, object_positives[crop_objects[index]])
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            scheduler.step()
            losses.append(float(loss.detach()))
        encoder.eval()
        return {
            "steps": steps,
            "first_loss": float(np.mean(losses[:100])) if losses else float("nan"),
            "last_loss": float(np.mean(losses[-100:])) if losses else float("nan"),
            "minutes": (time.monotonic() - start) / 60,
        }
    finally:
        torch.set_num_threads(threads)


#: Recipe fields the first stage does not read (a checkpoint's first stage is reusable across them).
SECOND_STAGE_FIELDS = ("text_refit_steps", "text_refit_noise", "text_refit_init", "val_scenes")
#: :attr:`Recipe.text_refit_init`'s choices.
REFIT_INITS = ("fresh", "joint")
STAGE1_FIELDS = tuple(f for f in Recipe.__dataclass_fields__ if f not in SECOND_STAGE_FIELDS)


def recipe_of(metadata: dict[str, Any]) -> Recipe:
    """The recipe a checkpoint was made with (its ``pretraining`` metadata); fields it does not record
    take their defaults, except the second stage, which a checkpoint that does not record it never ran."""
    stored = dict(metadata.get("pretraining", {}).get("recipe", {}))
    stored.setdefault("text_refit_steps", 0)
    known = {k: v for k, v in stored.items() if k in Recipe.__dataclass_fields__}
    return Recipe(**known)


def stage1_from(path: Path, recipe: Recipe) -> EmbeddedEncoder:
    """A checkpoint's encoder to start the second stage from, when its first stage was this recipe's.

    The first stage is deterministic (one thread, seeded), so its result can be reused instead of trained
    again; a checkpoint made with other first-stage settings is refused, naming the fields that differ.
    """
    encoder = EmbeddedEncoder.load(path)
    stored = asdict(recipe_of(encoder.metadata))
    mine = asdict(recipe)
    differ = sorted(k for k in STAGE1_FIELDS if stored[k] != mine[k])
    if differ:
        raise ValueError(
            f"--stage1-from {path}: its first stage used other settings ({', '.join(differ)}); "
            "give the same flags or train the whole recipe"
        )
    return encoder


@dataclass
class TrainingData:
    """What both stages train on: the crops (seen objects, then the corpus), the text bank, and the
    classifier objective's categories, with the descriptions stored in the checkpoint."""

    dataset: CropDataset
    bank: TextBank
    classes: dict[str, str]
    seen_info: dict[str, Any]
    corpus_info: dict[str, Any]


def training_data(recipe: Recipe, data: Path | None = None, progress: bool = True) -> TrainingData:
    """The recipe's crops from the cache (rendered when missing) and its text bank."""
    from vlgrasp_agents.encoders.corpus import corpus_catalog, sample_instances
    from vlgrasp_agents.encoders.corpus.instances import corpus_hash
    from vlgrasp_env.objects import ObjectCatalog

    seeds = list(range(TRAIN_SEED_START, TRAIN_SEED_START + recipe.train_scenes))
    cache = data or default_cache(recipe)
    dataset = load_or_render(cache, seeds, recipe.crop_size, progress)
    seen_info = {**dataset.info, "num_crops": len(dataset), "cache": str(cache)}
    specs = ObjectCatalog.default().specs("seen")
    captions: dict[str, tuple[str, ...]] = {}
    corpus_info: dict[str, Any] = {"num_scenes": 0}
    if recipe.corpus_scenes > 0:
        objects = sample_instances()
        corpus = corpus_catalog(objects)
        corpus_seeds = list(range(CORPUS_SEED_START, CORPUS_SEED_START + recipe.corpus_scenes))
        corpus_path = corpus_cache(recipe, corpus_hash(objects))
        corpus_data = load_or_render(corpus_path, corpus_seeds, recipe.crop_size, progress, catalog=corpus)
        corpus_info = {
            **corpus_data.info,
            "objects": len(objects),
            "from_catalog_categories": sum(o.source == "catalog" for o in objects),
            "further": sum(o.source == "further" for o in objects),
            "num_crops": len(corpus_data),
            "cache": str(corpus_path),
        }
        dataset = CropDataset.concat([dataset, corpus_data])
        specs = specs + corpus.specs()
        captions = {o.name: o.captions for o in objects}
    bank = text_bank(specs, "train", captions)
    classes = {spec.name: spec.labels[-1] for spec in specs}
    return TrainingData(dataset, bank, classes, seen_info, corpus_info)


def run(
    recipe: Recipe,
    out: Path,
    data: Path | None = None,
    progress: bool = True,
    stage1: Path | None = None,
) -> dict[str, Any]:
    """The whole recipe; returns the summary that is also stored in the checkpoint.

    ``stage1``: a checkpoint whose first stage was this recipe's (:func:`stage1_from`), used instead of
    training the first stage again; the second stage runs on it as usual.
    """
    from vlgrasp_env.objects import ObjectCatalog

    t0 = time.monotonic()
    material = training_data(recipe, data, progress)
    dataset, bank, classes = material.dataset, material.bank, material.classes
    catalog = ObjectCatalog.default()
    t_data = time.monotonic() - t0
    stage1_info: dict[str, Any] = {}
    if stage1 is not None:
        from vlgrasp_agents.encoders.text_tower import sha256_of

        encoder = stage1_from(stage1, recipe)
        previous = encoder.metadata.get("pretraining", {})
        history = list(previous.get("history", []))
        stage1_info = {"from": str(stage1), "sha256": sha256_of(stage1), "minutes": previous.get("minutes")}
        encoder.metadata = {}
    else:
        encoder, history = train(dataset, bank, recipe, progress=progress, classes=classes)
    refit: dict[str, Any] = {"steps": 0}
    if recipe.objective == "contrastive" and recipe.text_refit_steps > 0:
        refit = refit_text_projection(encoder, dataset, bank, recipe, progress)
    t_train = time.monotonic() - t0 - t_data
    val_seeds = list(range(VAL_SEED_START, VAL_SEED_START + recipe.val_scenes))
    val_scenes = render_scenes(val_seeds, "seen", recipe.crop_size, progress)
    prompts = prompts_for(catalog.specs("seen"), TRAIN_TEMPLATES)
    validation = summarise(grounding_trials(encoder, val_scenes, prompts))
    summary: dict[str, Any] = {
        "recipe": asdict(recipe),
        "data": material.seen_info,
        "corpus": material.corpus_info,
        "texts": len(bank),
        "history": history,
        "text_refit": refit,
        **({"stage1": stage1_info} if stage1_info else {}),
        "validation_seen_train_templates": validation,
        "minutes": {"data": t_data / 60, "train": t_train / 60, "total": (time.monotonic() - t0) / 60},
        "command": reproducing_command(recipe, out),
    }
    encoder.save(out, metadata={"pretraining": summary})
    return summary


def reproducing_command(recipe: Recipe, out: Path) -> str:
    """The command line that reruns this recipe (only options that differ from the defaults)."""
    from vlgrasp_agents.common.dataclass_cli import flag_line

    values = {k: v for k, v in asdict(recipe).items() if k != "crop_size"}
    parts = [
        "python -m vlgrasp_agents.encoders.pretrain",
        "--out",
        str(out),
        *flag_line(values, asdict(Recipe())),
    ]
    return " ".join(parts)


def build_parser() -> argparse.ArgumentParser:
    """Flags are made from :class:`Recipe`, so the printed reproducing command always parses."""
    from vlgrasp_agents.common.dataclass_cli import add_dataclass_arguments

    parser = argparse.ArgumentParser(prog="python -m vlgrasp_agents.encoders.pretrain", description=__doc__)
    parser.add_argument("--out", type=Path, required=True, help="checkpoint to write (.pt)")
    parser.add_argument(
        "--data", type=Path, default=None, help="crop cache (.npz); default under the vlgrasp cache"
    )
    add_dataclass_arguments(parser, Recipe, exclude=("crop_size",))
    parser.add_argument(
        "--stage1-from",
        type=Path,
        default=None,
        help="checkpoint whose first stage was made with these settings: only the text refit is run on it",
    )
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    from vlgrasp_agents.common.dataclass_cli import given_arguments

    args = build_parser().parse_args(argv)
    recipe = Recipe(**given_arguments(args, Recipe))
    for name in ("train_scenes", "val_scenes", "epochs", "batch_size", "threads"):
        if getattr(recipe, name) < 1:
            raise SystemExit(f"--{name.replace('_', '-')} must be >= 1, got {getattr(recipe, name)}")
    if recipe.objective not in OBJECTIVES:
        raise SystemExit(f"--objective must be one of {', '.join(OBJECTIVES)}, got {recipe.objective!r}")
    if recipe.text_refit_steps < 0:
        raise SystemExit(f"--text-refit-steps must be >= 0, got {recipe.text_refit_steps}")
    if not 0 <= recipe.text_refit_noise < 10:
        raise SystemExit(f"--text-refit-noise must be in [0, 10), got {recipe.text_refit_noise}")
    if recipe.text_refit_init not in REFIT_INITS:
        raise SystemExit(
            f"--text-refit-init must be one of {', '.join(REFIT_INITS)}, got {recipe.text_refit_init!r}"
        )
    if args.stage1_from is not None and not args.stage1_from.is_file():
        raise SystemExit(f"--stage1-from {args.stage1_from}: no such file")
    try:
        summary = run(recipe, args.out, args.data, progress=True, stage1=args.stage1_from)
    except ValueError as error:
        raise SystemExit(str(error)) from error
    if args.json:
        print(json.dumps(summary))
    else:
        v = summary["validation_seen_train_templates"]
        print(
            f"wrote {args.out}: validation top-1 {v['top1']:.3f} over {v['trials']} trials", file=sys.stderr
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
