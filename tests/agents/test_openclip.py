"""OpenCLIPEncoder through the path a user takes: weights in a file, loaded by path (random weights here)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import torch

pytestmark = pytest.mark.clip

open_clip = pytest.importorskip("open_clip")

from vlgrasp_agents.encoders import CheckpointError, OpenCLIPEncoder, VisionLanguageEncoder  # noqa: E402
from vlgrasp_agents.encoders.openclip import paper_canvas  # noqa: E402

MODEL = "ViT-B-32"


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    torch.manual_seed(0)
    model = open_clip.create_model(MODEL, pretrained=None)
    path = tmp_path_factory.mktemp("clip") / "random_vit_b32.pt"
    torch.save(model.state_dict(), path)
    return path


@pytest.fixture(scope="module")
def encoder(checkpoint: Path) -> OpenCLIPEncoder:
    return OpenCLIPEncoder(MODEL, pretrained=checkpoint)


def crops(n: int) -> np.ndarray:
    return np.random.default_rng(0).integers(0, 256, (n, 64, 64, 3), dtype=np.uint8)


def test_loaded_from_a_file_it_meets_the_protocol(encoder: OpenCLIPEncoder) -> None:
    assert isinstance(encoder, VisionLanguageEncoder)
    assert encoder.dim == 512
    images = encoder.encode_images(crops(3))
    texts = encoder.encode_text(["give me the banana", "grasp a red object"])
    assert images.shape == (3, 512) and texts.shape == (2, 512)
    assert images.dtype == torch.float32
    assert torch.allclose(images.norm(dim=-1), torch.ones(3), atol=1e-4)
    assert encoder.similarity(images, texts).shape == (3, 2)
    assert 0 < encoder.logit_scale <= 100


def test_the_file_weights_are_the_ones_used(checkpoint: Path, encoder: OpenCLIPEncoder) -> None:
    state = torch.load(checkpoint, weights_only=True)
    loaded = encoder.model.state_dict()
    assert all(torch.equal(state[key], loaded[key]) for key in state)


def test_eval_is_deterministic(encoder: OpenCLIPEncoder) -> None:
    batch = crops(2)
    assert torch.equal(encoder.encode_images(batch), encoder.encode_images(batch))


def test_paper_preprocessing_is_a_32px_crop_centred_on_black(checkpoint: Path) -> None:
    paper = OpenCLIPEncoder(MODEL, pretrained=checkpoint, paper_preprocess=True)
    white = np.full((1, 64, 64, 3), 255, np.uint8)
    pixels = paper_canvas(torch.ones(1, 3, 64, 64))
    assert pixels.shape == (1, 3, 224, 224)
    assert pixels[0, :, 96:128, 96:128].min() == 1.0 and pixels.sum() == 3 * 32 * 32
    model_input = paper.preprocess(white)
    assert model_input.shape == (1, 3, 224, 224)
    # outside the pasted crop the input is normalised black
    expected_black = (0 - paper._mean) / paper._std
    assert torch.allclose(model_input[0, :, 0, 0], expected_black.view(3))
    assert paper.encode_images(white).shape == (1, 512)


def test_missing_checkpoint_names_the_path(tmp_path: Path) -> None:
    path = tmp_path / "absent.pt"
    with pytest.raises(FileNotFoundError, match=re.escape(str(path))):
        OpenCLIPEncoder(MODEL, pretrained=path)


def test_corrupt_checkpoint_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "broken.pt"
    path.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match=re.escape(str(path))):
        OpenCLIPEncoder(MODEL, pretrained=path)
