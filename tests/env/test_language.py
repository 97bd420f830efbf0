"""Templates, the keyword taxonomy and the instruction sampler."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from vlgrasp_env.language import (
    KEYWORD_TYPES,
    NOVEL_TEMPLATES,
    TRAIN_TEMPLATES,
    Instruction,
    InstructionSampler,
    keyword_table,
    satisfies,
)
from vlgrasp_env.objects import ObjectCatalog, UnknownObjectError


@pytest.fixture(scope="module")
def catalog() -> ObjectCatalog:
    return ObjectCatalog.default()


def test_keyword_types_and_templates() -> None:
    assert KEYWORD_TYPES == ("label", "general_label", "color_shape", "function")
    assert [t.pattern for t in TRAIN_TEMPLATES] == [
        "give me the {keyword}",
        "I need a {keyword}",
        "grasp a {keyword} object",
        "I want a {keyword} object",
        "get something to {keyword}",
    ]
    novel = [t.pattern for t in NOVEL_TEMPLATES]
    assert len(novel) >= 5 and novel[:2] == [
        "Please pass me the {keyword}",
        "Can you please pick up a {keyword} for me",
    ]
    assert not set(novel) & {t.pattern for t in TRAIN_TEMPLATES}
    for templates in (TRAIN_TEMPLATES, NOVEL_TEMPLATES):
        assert all(any(k in t.keyword_types for t in templates) for k in KEYWORD_TYPES)


def test_article_follows_the_keyword() -> None:
    assert TRAIN_TEMPLATES[1].format("apple") == "I need an apple"
    assert TRAIN_TEMPLATES[1].format("banana") == "I need a banana"
    assert TRAIN_TEMPLATES[0].format("orange") == "give me the orange"


@pytest.mark.parametrize("split", ["seen", "unseen"])
def test_every_keyword_resolves_to_an_object_of_its_split(catalog: ObjectCatalog, split: str) -> None:
    sampler = InstructionSampler(catalog, split)
    for keyword_type, words in sampler.keywords.items():
        assert words, f"{split} has no {keyword_type} keyword"
        for word in words:
            matches = sampler.matching(word, keyword_type)
            assert matches and all(catalog[m].split == split for m in matches), (keyword_type, word)


def test_taxonomy_sizes_and_unseen_keywords(catalog: ObjectCatalog) -> None:
    seen = keyword_table(catalog.specs("seen"))
    unseen = keyword_table(catalog.specs("unseen"))
    assert sum(len(v) for v in seen.values()) >= 36
    paper = {
        "label": ("banana", "red mug", "apple", "knife", "racquetball", "toy airplane", "tape"),
        "general_label": ("fruit", "container", "toy", "cup"),
        "color_shape": ("yellow", "red", "round"),
        "function": ("eat", "drink", "play", "hold other things"),
    }
    for kind, words in paper.items():
        for paper_keyword in words:
            assert paper_keyword in seen[kind], paper_keyword
    assert "clean" in unseen["function"] and "clean" not in seen["function"]
    assert all(unseen[t] for t in KEYWORD_TYPES)
    assert all(set(unseen[t]) - set(seen[t]) for t in ("label", "function"))


def test_satisfies_is_an_exact_attribute_match(catalog: ObjectCatalog) -> None:
    assert satisfies(catalog["red_mug"], "mug", "label")
    assert satisfies(catalog["red_mug"], "red", "color_shape")
    assert not satisfies(catalog["red_mug"], "red", "label")
    assert satisfies(catalog["banana"], "eat", "function") and not satisfies(
        catalog["banana"], "play", "function"
    )
    with pytest.raises(ValueError, match="keyword type"):
        satisfies(catalog["banana"], "banana", "name")


@pytest.mark.parametrize(("split", "templates"), [("seen", "train"), ("unseen", "novel"), ("seen", "novel")])
def test_sampled_targets_satisfy_the_keyword(catalog: ObjectCatalog, split: str, templates: str) -> None:
    sampler = InstructionSampler(catalog, split, templates)
    rng = np.random.default_rng(0)
    patterns = {t.pattern for t in sampler.templates}
    for _ in range(300):
        inst = sampler.sample(rng)
        assert isinstance(inst, Instruction) and inst.template in patterns and inst.keyword in inst.text
        assert inst.targets and len(set(inst.targets)) == len(inst.targets)
        for target in inst.targets:
            assert catalog[target].split == split and satisfies(
                catalog[target], inst.keyword, inst.keyword_type
            )
        n_match = len(sampler.matching(inst.keyword, inst.keyword_type))
        wanted = 2 if inst.keyword_type in ("general_label", "function") else 1
        assert len(inst.targets) == min(wanted, n_match)


def test_keyword_types_follow_the_paper_probabilities(catalog: ObjectCatalog) -> None:
    sampler = InstructionSampler(catalog, "seen")
    rng = np.random.default_rng(1)
    counts = Counter(sampler.sample(rng).keyword_type for _ in range(4000))
    for keyword_type, p in zip(KEYWORD_TYPES, (0.4, 0.2, 0.2, 0.2), strict=True):
        assert abs(counts[keyword_type] / 4000 - p) < 0.03, counts


def test_sampling_is_reproducible(catalog: ObjectCatalog) -> None:
    sampler = InstructionSampler(catalog, "seen")
    a = [sampler.sample(np.random.default_rng(7)) for _ in range(3)]
    b = [sampler.sample(np.random.default_rng(7)) for _ in range(3)]
    assert a == b


@pytest.mark.parametrize("split", ["seen", "unseen"])
def test_scene_targets_are_all_and_only_the_scene_objects_satisfying_the_keyword(
    catalog: ObjectCatalog, split: str
) -> None:
    sampler = InstructionSampler(catalog, split)
    names = catalog.names(split)
    rng = np.random.default_rng(2)
    for _ in range(300):
        scene = [names[int(i)] for i in rng.choice(len(names), size=int(rng.integers(1, 15)), replace=False)]
        inst = sampler.sample_for_scene(rng, scene)
        expected = [n for n in scene if satisfies(catalog[n], inst.keyword, inst.keyword_type)]
        assert list(inst.targets) == expected and expected


def test_scene_sampling_errors_are_clear(catalog: ObjectCatalog) -> None:
    sampler = InstructionSampler(catalog, "seen")
    rng = np.random.default_rng(0)
    with pytest.raises(UnknownObjectError, match="zebra"):
        sampler.sample_for_scene(rng, ["banana", "zebra"])
    with pytest.raises(ValueError, match="at least one"):
        sampler.sample_for_scene(rng, [])
    with pytest.raises(ValueError, match="templates"):
        InstructionSampler(catalog, "seen", templates="test")
