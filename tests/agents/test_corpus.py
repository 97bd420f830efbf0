"""The encoder's pretraining corpus: varied instances, further categories, and the unseen split kept out."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vlgrasp_agents.encoders.corpus import CATEGORIES, sample_instances, unseen_matches
from vlgrasp_agents.encoders.corpus.instances import (
    MATCH_TOLERANCE,
    CorpusObject,
    build_parts,
    corpus_catalog,
    extents,
    unseen_references,
)
from vlgrasp_agents.encoders.texts import text_bank
from vlgrasp_env.objects import ObjectCatalog
from vlgrasp_env.objects.library import DEFS


@pytest.fixture(scope="module")
def instances() -> list[CorpusObject]:
    return sample_instances()


def test_no_corpus_instance_copies_an_unseen_object(instances: list[CorpusObject]) -> None:
    assert unseen_matches(instances) == []


def test_the_leak_check_covers_the_objects_added_for_thinkgrasp(instances: list[CorpusObject]) -> None:
    from vlgrasp_env.testcases.thinkgrasp_ids import ADDED_OBJECTS

    assert set(ADDED_OBJECTS) <= {ref.name for ref in unseen_references()}
    # their own rows give corpus instances (other sizes and colours) that the check has to tell apart
    made = {o.name.rsplit("_v", 1)[0] for o in instances if o.source == "catalog"}
    assert set(ADDED_OBJECTS) <= made


@pytest.mark.parametrize("name", [ref.name for ref in unseen_references()])
def test_the_copy_check_catches_an_unseen_object_rebuilt_slightly_larger(name: str) -> None:
    ref = next(r for r in unseen_references() if r.name == name)
    d = next(d for d in DEFS if d.name == ref.name)
    copy = CorpusObject(
        name="copy", category="x", source="catalog", builder=f"models.{d.model}",
        args=tuple(sorted(d.args.items())), scale=(1.1, 1.1, 1.1), drop_parts=(), shade_seed=0,
        labels=d.labels, general_labels=d.general_labels, colors=d.colors, shapes=d.shapes,
        functions=d.functions, captions=(), mass=d.mass, friction=d.friction,
    )  # fmt: skip
    assert unseen_matches([copy]) == [("copy", ref.name)]
    bigger = dataclasses.replace(copy, scale=(1 + 1.5 * MATCH_TOLERANCE, 1.0, 1.0))
    assert unseen_matches([bigger]) == []


def test_the_unseen_categories_have_other_instances_in_the_corpus(instances: list[CorpusObject]) -> None:
    unseen_labels = {s.labels[-1] for s in ObjectCatalog.default().specs("unseen")}
    corpus_labels = {label for o in instances for label in o.labels}
    assert unseen_labels <= corpus_labels


def test_there_are_at_least_100_further_categories_none_of_them_in_the_seen_split() -> None:
    catalog = ObjectCatalog.default()
    seen_names = {label for s in catalog.specs("seen") for label in s.labels}
    unseen_names = {label for s in catalog.specs("unseen") for label in s.labels}
    names = [c.name for c in CATEGORIES]
    assert len(set(names)) == len(names) >= 100
    assert not set(names) & seen_names
    # the two that objects made later for ThinkGrasp's files share (docs/encoder_corpus.md)
    assert set(names) & unseen_names == {"mango", "battery"}
    for c in CATEGORIES:
        assert c.general_labels and c.captions, c.name


def test_every_further_category_builds_with_its_colour_word(instances: list[CorpusObject]) -> None:
    firsts = {o.category: o for o in instances if o.source == "further"}
    assert len(firsts) == len(CATEGORIES)
    for obj in firsts.values():
        parts = build_parts(obj)
        assert parts and any(p.hulls for p in parts), obj.name
        assert min(extents(obj)) > 0
        assert obj.colors and any(f"{obj.colors[0]} {obj.category}" in c for c in obj.captions), obj.name


def test_a_recoloured_instance_is_called_by_its_new_colour(instances: list[CorpusObject]) -> None:
    marker = [o for o in instances if o.name.startswith("red_marker_v")]
    recoloured = [o for o in marker if o.kwargs["cap"] != "red"]
    assert recoloured
    from vlgrasp_agents.encoders.corpus.instances import COLOUR_WORD

    for o in recoloured:
        word = COLOUR_WORD[o.kwargs["cap"]]
        assert o.colors == (word,) and o.labels[0] == f"{word} marker"


def test_instances_are_seeded(instances: list[CorpusObject]) -> None:
    assert sample_instances(per_catalog_object=1, per_further_category=1) == sample_instances(
        per_catalog_object=1, per_further_category=1
    )
    assert len(instances) == len(DEFS) * 6 + len(CATEGORIES) * 5


def test_captions_enter_the_text_bank_with_their_objects(instances: list[CorpusObject]) -> None:
    some = instances[:40]
    catalog = corpus_catalog(some)
    bank = text_bank(catalog.specs(), "train", {o.name: o.captions for o in some})
    caption = some[0].captions[0]
    i = bank.texts.index(caption)
    assert some[0].name in bank.targets[i]
    assert i in bank.positives(some[0].name)


def test_corpus_objects_drop_and_render_as_crops(instances: list[CorpusObject]) -> None:
    from vlgrasp_agents.encoders.data import generate

    picked = instances[:: max(1, len(instances) // 12)][:12]
    dataset = generate([7], catalog=corpus_catalog(picked), progress=False)
    assert len(dataset) >= 3
    assert set(dataset.names.tolist()) <= {o.name for o in picked}
    assert dataset.crops.dtype == np.uint8 and dataset.crops.shape[1:] == (64, 64, 3)
