"""The pretraining's second stage: a fresh text projection fitted to the trained, frozen image tower."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from vlgrasp_agents.encoders import EmbeddedEncoder
from vlgrasp_agents.encoders.data import SceneCrops
from vlgrasp_agents.encoders.embedded import shared_text_tower
from vlgrasp_agents.encoders.grounding import grounding_trials, summarise
from vlgrasp_agents.encoders.pretrain import (
    Recipe,
    frozen_image_features,
    main,
    recipe_of,
    refit_text_projection,
    reproducing_command,
    stage1_from,
)
from vlgrasp_agents.encoders.texts import build_text_bank, prompts_for
from vlgrasp_env.language import TRAIN_TEMPLATES
from vlgrasp_env.objects import ObjectCatalog

from ._encoder_data import SMALL, colour_coded

FAST = Recipe(batch_size=32, lr=3e-3, text_variants=1, phrasings=0, text_refit_steps=400)


def test_rotated_features_are_normalised_and_one_per_rotation() -> None:
    torch.manual_seed(0)
    encoder = EmbeddedEncoder(SMALL).eval()
    crops = np.random.default_rng(0).integers(0, 256, size=(5, 32, 32, 3), dtype=np.uint8)
    features = frozen_image_features(encoder, crops)
    assert features.shape == (4, 5, 32)
    assert torch.allclose(features.norm(dim=-1), torch.ones(4, 5), atol=1e-5)
    assert torch.allclose(features[0], encoder.encode_images(crops), atol=1e-5)
    turned = np.ascontiguousarray(np.rot90(crops, 1, (1, 2)))
    assert torch.allclose(features[1], encoder.encode_images(turned), atol=1e-5)


def test_the_refit_grounds_the_crops_and_leaves_the_image_tower_alone() -> None:
    shared_text_tower()  # the real frozen MiniLM, as pretraining uses it
    names = ObjectCatalog.default().names("seen")[:8]
    dataset, crops = colour_coded(names, np.arange(64) % 8, seed=0)
    bank = build_text_bank(ObjectCatalog.default(), "seen", "train")
    torch.manual_seed(0)
    encoder = EmbeddedEncoder(SMALL)
    image_before = {k: v.clone() for k, v in encoder.image_tower.state_dict().items()}
    text_before = encoder.text_projection.weight.detach().clone()
    catalog = ObjectCatalog.default()
    prompts = [p for p in prompts_for(catalog.specs("seen"), TRAIN_TEMPLATES) if p.keyword_type == "label"]
    scenes = [
        SceneCrops(
            i,
            "scattered",
            crops[i * 8 : i * 8 + 8],
            tuple(dataset.names[i * 8 : i * 8 + 8]),
            np.zeros((8, 3), np.float32),
        )
        for i in range(8)
    ]

    def label_top1() -> float:
        return float(summarise(grounding_trials(encoder, scenes, prompts))["top1"])

    before = label_top1()
    report = refit_text_projection(encoder, dataset, bank, FAST, progress=False)
    assert report["steps"] == 400 and report["last_loss"] < report["first_loss"]
    assert not torch.equal(encoder.text_projection.weight, text_before)
    for key, value in encoder.image_tower.state_dict().items():
        assert torch.equal(value, image_before[key]), key
    # a random image tower maps flat colours close together; the refit still far outdoes the random text side
    assert label_top1() > before + 0.3


def test_a_first_stage_made_with_other_settings_is_refused(tmp_path: Path) -> None:
    torch.manual_seed(0)
    path = tmp_path / "stage1.pt"
    EmbeddedEncoder(SMALL).save(path, metadata={"pretraining": {"recipe": {**vars(Recipe()), "epochs": 3}}})
    with pytest.raises(ValueError, match="epochs"):
        stage1_from(path, Recipe())
    assert stage1_from(path, Recipe(epochs=3, text_refit_steps=10, val_scenes=5)).config.dim == 32
    with pytest.raises(SystemExit, match="no such file"):
        main(["--out", str(tmp_path / "x.pt"), "--stage1-from", str(tmp_path / "missing.pt")])
    with pytest.raises(SystemExit, match="text-refit-steps"):
        main(["--out", str(tmp_path / "x.pt"), "--text-refit-steps", "-1"])


def test_a_checkpoint_from_before_the_second_stage_reads_as_made_without_it() -> None:
    old = recipe_of({"pretraining": {"recipe": {"epochs": 3, "a_field_since_removed": 1}}})
    assert old.epochs == 3 and old.text_refit_steps == 0
    assert recipe_of({"pretraining": {"recipe": {"text_refit_steps": 7}}}).text_refit_steps == 7
    assert "--text-refit-steps 0" in reproducing_command(old, Path("x.pt"))


@pytest.mark.parametrize(("init", "moves"), [("fresh", True), ("joint", False)])
def test_the_refit_starts_from_fresh_weights_or_from_the_joint_stage(init: str, moves: bool) -> None:
    from dataclasses import replace

    names = ObjectCatalog.default().names("seen")[:4]
    dataset, _ = colour_coded(names, np.arange(16) % 4, seed=0)
    bank = build_text_bank(ObjectCatalog.default(), "seen", "train")
    torch.manual_seed(0)
    encoder = EmbeddedEncoder(SMALL)
    joint = encoder.text_projection.weight.detach().clone()
    still = replace(FAST, lr=0.0, text_refit_steps=2, text_refit_init=init)  # no step moves a weight
    refit_text_projection(encoder, dataset, bank, still, progress=False)
    assert torch.equal(encoder.text_projection.weight, joint) is not moves


def test_an_unknown_refit_start_is_refused(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="--text-refit-init must be one of fresh, joint, got 'warm'"):
        main(["--out", str(tmp_path / "x.pt"), "--text-refit-init", "warm"])
