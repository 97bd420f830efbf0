"""Encoders: the protocol's shapes and conventions, checkpoints, the text model's checksum, the wrappers."""

from __future__ import annotations

import hashlib
import re
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces

from vlgrasp_agents.encoders import (
    CheckpointError,
    EmbeddedEncoder,
    EncodeObservation,
    MiniLMTextTower,
    VecEncodeObservation,
    VisionLanguageEncoder,
    WeightsChecksumError,
    decode_instruction,
    scaled_cosine_similarity,
)
from vlgrasp_agents.encoders.checkpoint import read_checkpoint
from vlgrasp_agents.encoders.data import CropDataset, SceneRenderer, choose_objects
from vlgrasp_agents.encoders.embedded import shared_text_tower
from vlgrasp_agents.encoders.pretrain import (
    Recipe,
    augment,
    drop_template_words,
    multi_positive_loss,
    text_variants,
    train,
)
from vlgrasp_agents.encoders.text_tower import MINILM_WEIGHTS, default_model_dir
from vlgrasp_agents.encoders.texts import (
    PRETRAIN_PHRASINGS,
    build_text_bank,
    novel_only_words,
    phrase,
    template_words,
    text_bank,
)
from vlgrasp_env.language import KEYWORD_TYPES, NOVEL_TEMPLATES, TRAIN_TEMPLATES, satisfies
from vlgrasp_env.objects import ObjectCatalog

from ._encoder_data import SMALL, colour_coded


class HashTextBackbone:
    """A frozen stand-in for MiniLM: a fixed pseudo-random 384-vector per string (fast, deterministic)."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, texts: Sequence[str]) -> torch.Tensor:
        self.calls += 1
        rows = []
        for text in texts:
            seed = int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "little")
            rows.append(torch.from_numpy(np.random.default_rng(seed).standard_normal(384).astype(np.float32)))
        return torch.stack(rows) if rows else torch.zeros((0, 384))


def small_encoder(seed: int = 0) -> EmbeddedEncoder:
    torch.manual_seed(seed)
    return EmbeddedEncoder(SMALL, text_backbone=HashTextBackbone()).eval()


def random_crops(n: int, size: int = 64, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, size=(n, size, size, 3), dtype=np.uint8)


# -- protocol, shapes, dtypes, determinism ---------------------------------------------------------------


def test_embedded_encoder_implements_the_protocol_with_normalised_float32_features() -> None:
    encoder = small_encoder()
    assert isinstance(encoder, VisionLanguageEncoder)
    images = encoder.encode_images(random_crops(5))
    texts = encoder.encode_text(["give me the banana", "I need a red object"])
    assert images.shape == (5, 32) and images.dtype == torch.float32
    assert texts.shape == (2, 32) and texts.dtype == torch.float32
    assert torch.allclose(images.norm(dim=-1), torch.ones(5), atol=1e-5)
    assert torch.allclose(texts.norm(dim=-1), torch.ones(2), atol=1e-5)
    assert not images.requires_grad and not texts.requires_grad
    logits = encoder.similarity(images, texts)
    assert logits.shape == (5, 2)
    assert torch.allclose(logits, encoder.logit_scale * images @ texts.T, atol=1e-5)


def test_empty_inputs_give_empty_feature_matrices() -> None:
    encoder = small_encoder()
    assert encoder.encode_images(np.zeros((0, 64, 64, 3), np.uint8)).shape == (0, 32)
    assert encoder.encode_text([]).shape == (0, 32)


def test_crops_of_another_size_are_resized_to_the_tower_input() -> None:
    encoder = small_encoder()
    assert encoder.encode_images(random_crops(3, size=50)).shape == (3, 32)


def test_eval_mode_is_deterministic_and_independent_of_the_batch() -> None:
    encoder = small_encoder()
    crops = random_crops(6)
    first = encoder.encode_images(crops)
    assert torch.equal(first, encoder.encode_images(crops))
    assert torch.allclose(first[2:3], encoder.encode_images(crops[2:3]), atol=1e-5)
    assert torch.equal(first, small_encoder(seed=0).encode_images(crops))
    assert not torch.allclose(first, small_encoder(seed=1).encode_images(crops))


def test_encode_runs_in_eval_mode_and_restores_the_training_mode() -> None:
    encoder = small_encoder().train()
    crops = random_crops(1)  # a batch of one would fail in BatchNorm's training mode
    encoder.encode_images(crops)
    assert encoder.training and encoder.image_tower.training
    assert torch.equal(encoder.encode_images(crops), encoder.eval().encode_images(crops))


def test_bad_crops_and_texts_are_refused_with_the_reason() -> None:
    encoder = small_encoder()
    with pytest.raises(ValueError, match="uint8"):
        encoder.encode_images(np.zeros((2, 8, 8, 3), np.float32))
    with pytest.raises(ValueError, match=r"\(N, H, W, 3\)"):
        encoder.encode_images(np.zeros((8, 8, 3), np.uint8))
    with pytest.raises(TypeError, match="sequence of strings"):
        encoder.encode_text("give me the banana")
    with pytest.raises(TypeError, match=r"texts\[1\]"):
        encoder.encode_text(["ok", 3])  # type: ignore[list-item]


def test_similarity_helper_is_scaled_cosine_and_checks_shapes() -> None:
    a = torch.tensor([[3.0, 0.0], [0.0, 2.0]])
    b = torch.tensor([[1.0, 0.0]])
    assert torch.allclose(scaled_cosine_similarity(a, b, 10.0), torch.tensor([[10.0], [0.0]]))
    with pytest.raises(ValueError, match="feature sizes differ"):
        scaled_cosine_similarity(a, torch.ones(1, 3), 1.0)


# -- checkpoints -----------------------------------------------------------------------------------------


def test_checkpoint_round_trip_gives_identical_features(tmp_path: Path) -> None:
    encoder = small_encoder(seed=3)
    path = encoder.save(tmp_path / "enc.pt", metadata={"note": "test"})
    loaded = EmbeddedEncoder.load(path, text_backbone=HashTextBackbone())
    crops = random_crops(4)
    assert torch.equal(encoder.encode_images(crops), loaded.encode_images(crops))
    assert torch.equal(
        encoder.encode_text(["grasp a round object"]), loaded.encode_text(["grasp a round object"])
    )
    assert loaded.config == SMALL and loaded.metadata["note"] == "test"
    assert loaded.logit_scale == pytest.approx(encoder.logit_scale)


def test_missing_checkpoint_names_the_path(tmp_path: Path) -> None:
    path = tmp_path / "nowhere" / "enc.pt"
    with pytest.raises(FileNotFoundError, match=re.escape(str(path))):
        EmbeddedEncoder.load(path)


def test_corrupt_checkpoint_names_the_path(tmp_path: Path) -> None:
    path = tmp_path / "broken.pt"
    path.write_bytes(b"this is not a torch file")
    with pytest.raises(CheckpointError, match=re.escape(str(path))):
        EmbeddedEncoder.load(path)
    truncated = tmp_path / "truncated.pt"
    small_encoder().save(truncated)
    truncated.write_bytes(truncated.read_bytes()[:200])
    with pytest.raises(CheckpointError, match=re.escape(str(truncated))):
        EmbeddedEncoder.load(truncated)


def test_checkpoint_with_wrong_fields_names_the_field(tmp_path: Path) -> None:
    path = tmp_path / "other.pt"
    torch.save({"format": "something-else", "version": 1, "config": {}, "state_dict": {}}, path)
    with pytest.raises(CheckpointError, match="'format'"):
        EmbeddedEncoder.load(path)
    torch.save({"format": "vlgrasp-embedded-encoder", "version": 1, "state_dict": {}}, path)
    with pytest.raises(CheckpointError, match="config"):
        EmbeddedEncoder.load(path)
    good = small_encoder().save(tmp_path / "good.pt")
    payload = torch.load(good, weights_only=True)
    payload["config"]["dim"] = 64
    payload["config"]["image"]["out_dim"] = 64
    torch.save(payload, path)
    with pytest.raises(CheckpointError, match="'state_dict'"):
        EmbeddedEncoder.load(path, text_backbone=HashTextBackbone())


# -- the frozen text model -------------------------------------------------------------------------------


def test_text_model_checksum_rejects_a_modified_weights_file(tmp_path: Path) -> None:
    folder = tmp_path / "minilm"
    shutil.copytree(default_model_dir(), folder)
    weights = folder / MINILM_WEIGHTS
    with weights.open("r+b") as handle:
        handle.seek(1_000_000)
        byte = handle.read(1)
        handle.seek(1_000_000)
        handle.write(bytes([byte[0] ^ 0xFF]))
    with pytest.raises(WeightsChecksumError, match=re.escape(str(weights))):
        MiniLMTextTower(folder)
    weights.unlink()
    with pytest.raises(FileNotFoundError, match=re.escape(str(weights))):
        MiniLMTextTower(folder)


@pytest.fixture(scope="module")
def minilm() -> MiniLMTextTower:
    return shared_text_tower()


def test_minilm_text_tower_is_frozen_normalised_and_deterministic(minilm: MiniLMTextTower) -> None:
    texts = ["give me the banana", "Please pass me the banana", "get something to drink"]
    first = minilm(texts)
    assert first.shape == (3, 384) and first.dtype == torch.float32
    assert torch.allclose(first.norm(dim=-1), torch.ones(3), atol=1e-4)
    assert all(not p.requires_grad for p in minilm.parameters())
    assert not minilm.train().training
    minilm._cache.clear()
    assert torch.allclose(first, minilm(texts), atol=1e-6)
    # the sentence model puts a template change closer than a keyword change
    assert float(first[0] @ first[1]) > float(first[0] @ first[2])


def test_embedded_encoder_over_minilm_has_the_configured_dim(minilm: MiniLMTextTower) -> None:
    torch.manual_seed(0)
    encoder = EmbeddedEncoder(text_backbone=minilm).eval()
    assert encoder.encode_text(["I want a yellow object"]).shape == (1, encoder.dim)
    assert encoder.encode_images(random_crops(2)).shape == (2, encoder.dim)
    assert all(p.requires_grad for p in encoder.text_projection.parameters())


def test_checkpoint_holds_only_the_trainable_parts(minilm: MiniLMTextTower, tmp_path: Path) -> None:
    encoder = EmbeddedEncoder(SMALL, text_backbone=minilm)
    encoder.encode_text(["give me the banana"])
    keys = list(encoder.state_dict())
    assert keys and all(
        k.split(".")[0] in {"image_tower", "text_projection", "log_logit_scale"} for k in keys
    )
    path = encoder.save(tmp_path / "small.pt")
    assert path.stat().st_size < 1_000_000
    assert all(not p.requires_grad for p in minilm.parameters())


# -- EncodeObservation -----------------------------------------------------------------------------------

N_MAX, K_MAX, S, L = 6, 10, 64, 128


def padded_space() -> spaces.Dict:
    return spaces.Dict(
        {
            "crops": spaces.Box(0, 255, (N_MAX, S, S, 3), np.uint8),
            "box_positions": spaces.Box(-np.inf, np.inf, (N_MAX, 3), np.float32),
            "box_mask": spaces.MultiBinary(N_MAX),
            "grasps": spaces.Box(-np.inf, np.inf, (K_MAX, 7), np.float32),
            "grasp_mask": spaces.MultiBinary(K_MAX),
            "box_grasp_map": spaces.MultiBinary((N_MAX, K_MAX)),
            "instruction": spaces.Box(0, 255, (L,), np.uint8),
        }
    )


def padded_obs(rng: np.random.Generator, n_boxes: int, text: str) -> dict[str, np.ndarray]:
    crops = np.zeros((N_MAX, S, S, 3), np.uint8)
    crops[:n_boxes] = rng.integers(0, 256, (n_boxes, S, S, 3), dtype=np.uint8)
    mask = np.zeros(N_MAX, np.int8)
    mask[:n_boxes] = 1
    instruction = np.zeros(L, np.uint8)
    raw = text.encode()
    instruction[: len(raw)] = np.frombuffer(raw, np.uint8)
    return {
        "crops": crops,
        "box_positions": rng.random((N_MAX, 3)).astype(np.float32) * mask[:, None],
        "box_mask": mask,
        "grasps": rng.random((K_MAX, 7)).astype(np.float32),
        "grasp_mask": np.ones(K_MAX, np.int8),
        "box_grasp_map": np.zeros((N_MAX, K_MAX), np.int8),
        "instruction": instruction,
    }


class PaddedEnv(gym.Env[dict[str, np.ndarray], np.int64]):
    """Emits observations in the FixedSizeObservation layout; the instruction changes every other reset."""

    texts = ("give me the banana", "grasp a red object")

    def __init__(self) -> None:
        self.observation_space = padded_space()
        self.action_space = spaces.Discrete(K_MAX)
        self.resets = 0
        self.last: dict[str, np.ndarray] = {}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        self.last = padded_obs(self.np_random, 1 + self.resets % N_MAX, self.texts[(self.resets // 2) % 2])
        self.resets += 1
        return self.last, {}

    def step(self, action: np.int64) -> tuple[Any, float, bool, bool, dict]:
        self.last = padded_obs(self.np_random, 3, self.texts[0])
        return self.last, 0.0, True, False, {}


def test_decode_instruction_strips_the_zero_padding() -> None:
    data = np.zeros(16, np.uint8)
    raw = "café mug".encode()
    data[: len(raw)] = np.frombuffer(raw, np.uint8)
    assert decode_instruction(data) == "café mug"
    assert decode_instruction(np.frombuffer(b"grasp a cup\x00\x00\x00", np.uint8)) == "grasp a cup"
    assert decode_instruction("already text") == "already text"


def test_encode_observation_replaces_crops_and_instruction_and_keeps_the_rest() -> None:
    encoder = small_encoder()
    env = EncodeObservation(PaddedEnv(), encoder)
    space = env.observation_space
    assert isinstance(space, spaces.Dict)
    assert set(space.spaces) == {
        "box_features",
        "text_feature",
        "box_positions",
        "box_mask",
        "grasps",
        "grasp_mask",
        "box_grasp_map",
    }
    assert space["box_features"].shape == (N_MAX, 32) and space["text_feature"].shape == (32,)
    obs, _ = env.reset(seed=0)
    raw = env.unwrapped.last  # type: ignore[attr-defined]
    assert space.contains(obs)
    n = int(raw["box_mask"].sum())
    expected = encoder.encode_images(raw["crops"][:n]).numpy()
    np.testing.assert_allclose(obs["box_features"][:n], expected, atol=1e-5)
    assert not obs["box_features"][n:].any(), "padded boxes must stay zero"
    np.testing.assert_allclose(
        obs["text_feature"], encoder.encode_text(["give me the banana"])[0].numpy(), atol=1e-5
    )
    for key in ("box_positions", "box_mask", "grasps", "grasp_mask", "box_grasp_map"):
        np.testing.assert_array_equal(obs[key], raw[key])


def test_text_feature_is_computed_once_per_instruction() -> None:
    encoder = small_encoder()
    backbone = encoder.text_backbone
    assert isinstance(backbone, HashTextBackbone)
    env = EncodeObservation(PaddedEnv(), encoder)
    for seed in range(6):  # two distinct instructions over six resets
        env.reset(seed=seed)
    assert backbone.calls == 2


def test_encode_observation_refuses_the_native_layout() -> None:
    env = PaddedEnv()
    env.observation_space = spaces.Dict({"crops": spaces.Box(0, 255, (4, 4, 3), np.uint8)})
    with pytest.raises(ValueError, match="FixedSizeObservation"):
        EncodeObservation(env, small_encoder())


def test_vec_encode_observation_batches_envs_and_encodes_terminal_observations() -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv

    encoder = small_encoder()
    venv = VecEncodeObservation(DummyVecEnv([PaddedEnv, PaddedEnv]), encoder)
    obs = venv.reset()
    assert isinstance(obs, dict)
    assert obs["box_features"].shape == (2, N_MAX, 32) and obs["text_feature"].shape == (2, 32)
    assert "crops" not in obs and "instruction" not in obs
    venv.step_async(np.zeros(2, np.int64))
    obs, _, dones, infos = venv.step_wait()
    assert dones.all()
    terminal = infos[0]["terminal_observation"]
    assert set(terminal) == set(obs) and terminal["box_features"].shape == (N_MAX, 32)
    assert terminal["box_features"][:3].any() and not terminal["box_features"][3:].any()


# -- pretraining pieces ----------------------------------------------------------------------------------


def test_text_bank_pairs_training_texts_with_exactly_the_objects_that_satisfy_them() -> None:
    catalog = ObjectCatalog.default()
    bank = build_text_bank(catalog, "seen", "train")
    novel_starts = {t.pattern.split("{")[0] for t in NOVEL_TEMPLATES}
    assert len(bank) == len(set(bank.texts)) > 0
    assert not any(text.startswith(start) for text in bank.texts for start in novel_starts if start)
    for prompt in bank.prompts:
        satisfied = {
            s.name for s in catalog.specs("seen") if satisfies(s, prompt.keyword, prompt.keyword_type)
        }
        assert prompt.targets == satisfied and satisfied
        i = bank.texts.index(prompt.text)
        assert prompt.targets <= bank.targets[i]
        assert all(i in bank.positives(name) for name in prompt.targets)
    assert {p.keyword_type for p in bank.prompts} == {"label", "general_label", "color_shape", "function"}
    assert len(TRAIN_TEMPLATES) == 5


def test_multi_positive_loss_rewards_scoring_all_positives_above_negatives() -> None:
    positives = torch.tensor([[1, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 0]], dtype=torch.bool)
    aligned = torch.where(positives, 5.0, -5.0)
    wrong = -aligned
    assert multi_positive_loss(aligned, positives) < multi_positive_loss(wrong, positives)
    logits = torch.zeros(3, 4, requires_grad=True)
    loss = multi_positive_loss(logits, positives)
    loss.backward()
    assert torch.isfinite(loss) and logits.grad is not None and torch.isfinite(logits.grad).all()


def test_word_dropout_keeps_the_keyword_and_only_drops_template_words() -> None:
    rng = np.random.default_rng(0)
    text = "get something to hold other things"
    outputs = {drop_template_words(text, "hold other things", 0.5, rng) for _ in range(50)}
    assert len(outputs) > 1
    for out in outputs:
        assert "hold other things" in out
        assert set(out.split()) <= set(text.split()) and len(out.split()) >= 4
    assert drop_template_words("give me the banana", "banana", 0.0, rng) == "give me the banana"


def test_text_variants_are_aligned_with_the_bank() -> None:
    bank = build_text_bank(ObjectCatalog.default(), "seen", "train")
    variants = text_variants(bank, 3, 0.3, seed=0)
    assert len(variants) == 4 and variants[0] == bank.texts
    assert all(len(v) == len(bank) for v in variants)
    assert variants == text_variants(bank, 3, 0.3, seed=0)


def test_pretraining_phrasings_avoid_the_novel_templates_words() -> None:
    assert novel_only_words()  # the novel templates do bring words of their own
    assert not template_words(PRETRAIN_PHRASINGS) & novel_only_words()
    for kind in KEYWORD_TYPES:
        assert any(kind in t.keyword_types for t in PRETRAIN_PHRASINGS), kind


def test_phrasing_variants_keep_keyword_and_targets_and_leave_captions() -> None:
    catalog = ObjectCatalog.default()
    bank = text_bank(catalog.specs("seen"), "train", {"banana": ("a long yellow fruit",)})
    variants = text_variants(bank, 1, 0.3, seed=0, phrasings=3)
    assert len(variants) == 5
    keyword = {p.text: p.keyword for p in bank.prompts}
    caption = bank.texts.index("a long yellow fruit")
    for variant in variants[2:]:
        assert variant[caption] == "a long yellow fruit"
        for text, rephrased in zip(bank.texts, variant, strict=True):
            if text in keyword:
                assert keyword[text] in rephrased
    assert any(v != bank.texts for v in variants[2:])
    assert phrase(PRETRAIN_PHRASINGS[1], "apple") == "an apple"


def test_augment_keeps_shape_range_and_is_seeded() -> None:
    crops = random_crops(5)
    a = augment(crops, np.random.default_rng(0))
    b = augment(crops, np.random.default_rng(0))
    assert a.shape == (5, 3, 64, 64) and a.dtype == torch.float32
    assert float(a.min()) >= 0.0 and float(a.max()) <= 1.0
    assert torch.equal(a, b)


def test_choose_objects_uses_the_pool_without_repeats_while_it_lasts() -> None:
    pool = [f"o{i}" for i in range(10)]
    picked = choose_objects(np.random.default_rng(0), pool, 8)
    assert len(picked) == len(set(picked)) == 8 and set(picked) <= set(pool)
    many = choose_objects(np.random.default_rng(0), pool[:3], 8)
    assert len(many) == 8 and set(many) == set(pool[:3])


def test_crop_dataset_round_trip_and_errors(tmp_path: Path) -> None:
    dataset = CropDataset(
        crops=random_crops(3),
        names=np.array(["banana", "red_mug", "banana"]),
        scene_ids=np.array([0, 0, 1]),
        layouts=np.array(["scattered", "scattered", "cluttered"]),
        info={"split": "seen", "num_scenes": 2},
    )
    loaded = CropDataset.load(dataset.save(tmp_path / "d.npz"))
    np.testing.assert_array_equal(loaded.crops, dataset.crops)
    assert loaded.names.tolist() == dataset.names.tolist() and loaded.info == dataset.info
    with pytest.raises(FileNotFoundError, match=re.escape("absent.npz")):
        CropDataset.load(tmp_path / "absent.npz")
    (tmp_path / "bad.npz").write_bytes(b"garbage")
    with pytest.raises(ValueError, match=re.escape("bad.npz")):
        CropDataset.load(tmp_path / "bad.npz")


def test_scene_renderer_cuts_named_seen_crops_like_the_env() -> None:
    catalog = ObjectCatalog.default()
    names = choose_objects(np.random.default_rng(0), catalog.names("seen"), 4)
    with SceneRenderer(catalog) as renderer:
        scene = renderer.render(0, names, "scattered")
        again = renderer.render(0, names, "scattered")
    assert scene.crops.dtype == np.uint8 and scene.crops.shape[1:] == (64, 64, 3)
    assert len(scene.names) == len(scene.crops) >= 2
    assert set(scene.names) <= set(names)
    assert scene.crops.reshape(len(scene.crops), -1).std(axis=1).min() > 0  # real pixels, not padding
    np.testing.assert_array_equal(scene.crops, again.crops)  # same seed, same scene


def test_training_lowers_the_loss_on_colour_coded_crops(minilm: MiniLMTextTower) -> None:
    catalog = ObjectCatalog.default()
    bank = build_text_bank(catalog, "seen", "train")
    names = catalog.names("seen")
    dataset, _ = colour_coded(names, np.arange(64) % len(names), seed=0)
    recipe = Recipe(epochs=6, batch_size=32, lr=3e-3, text_variants=1)
    encoder, history = train(dataset, bank, recipe, config=SMALL, progress=False)
    assert len(history) == 6 and not encoder.training
    assert history[-1]["loss"] < history[0]["loss"]


def test_the_classifier_objective_trains_the_image_tower_only(minilm: MiniLMTextTower) -> None:
    catalog = ObjectCatalog.default()
    bank = build_text_bank(catalog, "seen", "train")
    names = catalog.names("seen")
    dataset, _ = colour_coded(names, np.arange(64) % 8, seed=1)
    classes = {catalog[n].name: catalog[n].labels[-1] for n in names}
    recipe = Recipe(epochs=6, batch_size=32, lr=3e-3, objective="classifier")
    torch.manual_seed(recipe.seed)
    untrained = EmbeddedEncoder(SMALL)
    encoder, history = train(dataset, bank, recipe, config=SMALL, progress=False, classes=classes)
    assert history[-1]["loss"] < history[0]["loss"]
    for before, after in zip(
        untrained.text_projection.parameters(), encoder.text_projection.parameters(), strict=True
    ):
        assert torch.equal(before, after)  # the towers are never aligned
    with pytest.raises(ValueError, match="needs classes"):
        train(dataset, bank, recipe, config=SMALL, progress=False)


@pytest.mark.slow  # building the env costs seconds; the padded-layout tests above run by default
def test_encode_observation_composes_with_the_real_fixed_size_wrapper() -> None:
    import vlgrasp_env
    from vlgrasp_env.wrappers import FixedSizeObservation, encode_instruction

    base = FixedSizeObservation(gym.make(vlgrasp_env.ENV_IDS[0], num_objects=3), max_boxes=20, max_grasps=100)
    env = EncodeObservation(base, small_encoder())
    try:
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        assert obs["box_features"].shape == (20, 32) and obs["text_feature"].shape == (32,)
        n = int(obs["box_mask"].sum())
        assert n > 0 and np.abs(obs["box_features"][:n]).sum(axis=1).min() > 0
        assert not obs["box_features"][n:].any()
        assert decode_instruction(encode_instruction("grasp a red object")) == "grasp a red object"
    finally:
        env.close()


# -- the shipped weights -----------------------------------------------------------------------------------


def test_shipped_default_encoder_loads_offline_and_is_small() -> None:
    from vlgrasp_agents.encoders import DEFAULT_WEIGHTS, load_default_encoder

    assert DEFAULT_WEIGHTS.is_file(), f"the default weights are missing: {DEFAULT_WEIGHTS}"
    assert DEFAULT_WEIGHTS.stat().st_size <= 10 * 1024 * 1024
    encoder = load_default_encoder()
    assert not encoder.training and encoder.dim == 512
    assert "pretraining" in encoder.metadata and encoder.metadata["pretraining"]["data"]["split"] == "seen"
    card = DEFAULT_WEIGHTS.with_name("MODEL_CARD.md").read_text()
    assert "python -m vlgrasp_agents.encoders.pretrain" in card


def test_shipped_weights_match_the_sha256_published_in_their_model_cards() -> None:
    from vlgrasp_agents.encoders import embedded
    from vlgrasp_agents.encoders.model_card import shipped
    from vlgrasp_agents.encoders.text_tower import sha256_of

    for weights, pinned in (
        (embedded.DEFAULT_WEIGHTS, embedded.DEFAULT_WEIGHTS_SHA256),
        (embedded.GROUNDING_WEIGHTS, embedded.GROUNDING_WEIGHTS_SHA256),
    ):
        assert sha256_of(weights) == pinned, weights
        entry = shipped(weights)
        assert entry is not None, weights
        assert f"checkpoint SHA-256 `{pinned}`" in entry.card.read_text()


def test_the_encoder_model_cards_are_generated_from_the_weights_and_their_results() -> None:
    from vlgrasp_agents.encoders.model_card import SHIPPED, render

    for entry in SHIPPED:
        assert entry.results.is_file(), entry.results
        assert render(entry.weights, entry.results) == entry.card.read_text(), (
            f"{entry.card} is stale: run python -m vlgrasp_agents.encoders.model_card"
        )


def test_a_model_card_for_other_weights_needs_its_own_path(tmp_path: Path) -> None:
    from vlgrasp_agents.encoders.model_card import main

    weights = small_encoder().save(tmp_path / "mine.pt")
    with pytest.raises(SystemExit, match="2"):
        main(["--weights", str(weights)])  # it would overwrite a shipped card
    card = tmp_path / "card.md"
    assert main(["--weights", str(weights), "--out", str(card)]) == 0
    assert card.read_text().startswith("# Embedded vision-language encoder (mine.pt)")
    assert "refuses a file with another hash" not in card.read_text()  # no loader pins its hash


def test_the_grounding_encoder_is_the_default_image_tower_with_its_text_side_fitted_again() -> None:
    from vlgrasp_agents.encoders import embedded

    default = read_checkpoint(embedded.DEFAULT_WEIGHTS)
    grounding = read_checkpoint(embedded.GROUNDING_WEIGHTS)
    assert embedded.GROUNDING_WEIGHTS.stat().st_size <= 10 * 1024 * 1024
    assert grounding["config"] == default["config"]
    assert grounding["metadata"]["pretraining"]["stage1"]["sha256"] == embedded.DEFAULT_WEIGHTS_SHA256
    tower = [k for k in default["state_dict"] if k.startswith("image_tower.")]
    assert tower and all(torch.equal(default["state_dict"][k], grounding["state_dict"][k]) for k in tower)
    text = [k for k in default["state_dict"] if not k.startswith("image_tower.")]
    assert text and not all(torch.equal(default["state_dict"][k], grounding["state_dict"][k]) for k in text)


def test_clip_grounding_reads_the_grounding_encoder() -> None:
    from vlgrasp_agents.encoders import embedded
    from vlgrasp_agents.registry import make_policy

    policy = make_policy("clip-grounding")
    grounding = read_checkpoint(embedded.GROUNDING_WEIGHTS)["state_dict"]
    loaded = policy.encoder.state_dict()  # type: ignore[attr-defined]
    assert all(torch.equal(loaded[k], grounding[k]) for k in grounding)


def _flip_one_byte(path: Path, offset: int) -> None:
    with path.open("r+b") as handle:
        handle.seek(offset)
        byte = handle.read(1)
        handle.seek(offset)
        handle.write(bytes([byte[0] ^ 0x01]))


def test_flipped_byte_in_a_copy_of_the_default_weights_fails_the_checksum(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from vlgrasp_agents.encoders import embedded

    shipped, pinned = embedded.DEFAULT_WEIGHTS, embedded.DEFAULT_WEIGHTS_SHA256
    copy = tmp_path / "embedded_default.pt"
    shutil.copyfile(shipped, copy)
    assert EmbeddedEncoder.load(copy, text_backbone=HashTextBackbone(), expected_sha256=pinned).dim == 512
    _flip_one_byte(copy, copy.stat().st_size // 2)  # inside the stored tensors: it would load fine
    with pytest.raises(WeightsChecksumError, match=re.escape(str(copy)) + ".*does not match the expected"):
        EmbeddedEncoder.load(copy, text_backbone=HashTextBackbone(), expected_sha256=pinned)
    monkeypatch.setattr(embedded, "DEFAULT_WEIGHTS", copy)  # the default loader pins the hash itself
    with pytest.raises(WeightsChecksumError, match=re.escape(str(copy))):
        embedded.load_default_encoder()
    grounding = tmp_path / "embedded_grounding.pt"
    shutil.copyfile(embedded.GROUNDING_WEIGHTS, grounding)
    _flip_one_byte(grounding, grounding.stat().st_size // 2)
    monkeypatch.setattr(embedded, "GROUNDING_WEIGHTS", grounding)  # so does the grounding loader
    with pytest.raises(WeightsChecksumError, match=re.escape(str(grounding))):
        embedded.load_grounding_encoder()


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_weights_are_refused_with_the_tensor_name(tmp_path: Path, bad: float) -> None:
    encoder = small_encoder()
    with torch.no_grad():
        dict(encoder.named_parameters())["text_projection.weight"][0, 0] = bad
    path = encoder.save(tmp_path / "diverged.pt")
    with pytest.raises(
        CheckpointError, match=re.escape(str(path)) + r".*non-finite.*text_projection\.weight"
    ):
        EmbeddedEncoder.load(path, text_backbone=HashTextBackbone())


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (b"", "the file is empty"),
        (b"hello, these are not weights\n", "it holds text"),
        (np.random.default_rng(0).bytes(4096), "are not a torch.save archive"),
    ],
    ids=["empty", "text", "random"],
)
def test_unreadable_weights_files_say_what_they_are(tmp_path: Path, content: bytes, reason: str) -> None:
    path = tmp_path / "weights.pt"
    path.write_bytes(content)
    with pytest.raises(CheckpointError, match=re.escape(str(path)) + ".*" + reason) as caught:
        EmbeddedEncoder.load(path, text_backbone=HashTextBackbone())
    assert "KeyError" not in str(caught.value) and "weights_only" not in str(caught.value)


def test_truncated_weights_say_the_archive_is_damaged(tmp_path: Path) -> None:
    path = small_encoder().save(tmp_path / "cut.pt")
    path.write_bytes(path.read_bytes()[:-100])
    with pytest.raises(CheckpointError, match=re.escape(str(path)) + ".*cut short"):
        EmbeddedEncoder.load(path, text_backbone=HashTextBackbone())


def test_an_encoded_env_gives_the_wrapped_mask_to_an_action_masker() -> None:
    from sb3_contrib.common.wrappers import ActionMasker

    from vlgrasp_env.wrappers import action_masks

    class MaskedPaddedEnv(PaddedEnv):
        def action_masks(self) -> np.ndarray:
            return np.arange(K_MAX) < 3

    env = EncodeObservation(MaskedPaddedEnv(), small_encoder())
    assert env.action_masks().tolist() == [True] * 3 + [False] * (K_MAX - 3)
    masked = ActionMasker(env, lambda e: e.action_masks())  # the usual sb3-contrib idiom
    assert masked.action_masks().sum() == 3
    assert action_masks(masked).sum() == 3  # the typed helper, through any wrappers
    with pytest.raises(TypeError, match="has no action_masks"):
        action_masks(PaddedEnv())
