"""Every instruction text a split's objects can be asked by, and which objects satisfy each one.

The contrastive pretraining needs, for each crop, *all* the texts its object satisfies (several positives),
and the benchmark needs, for each text, the objects that count as a correct answer. Both come from the
env's own language rules (``vlgrasp_env.language``), so encoder and env agree on what a target is.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from vlgrasp_env.language import KEYWORD_TYPES, TEMPLATE_SETS, Template, attributes, keyword_table
from vlgrasp_env.objects import ObjectCatalog, ObjectSpec


@dataclass(frozen=True)
class Prompt:
    """One instruction text with the keyword it was made from and the objects that satisfy it."""

    text: str
    keyword: str
    keyword_type: str
    targets: frozenset[str]


@dataclass(frozen=True)
class TextBank:
    """Distinct instruction texts; ``targets[i]`` are the object names that satisfy ``texts[i]``.

    A text made by two keyword types ("give me the cup" as a label and as a general label) is one entry
    whose targets are the union: an object satisfying either reading is a correct answer.
    """

    texts: tuple[str, ...]
    targets: tuple[frozenset[str], ...]
    prompts: tuple[Prompt, ...]

    def positives(self, name: str) -> list[int]:
        """Indices of the texts object ``name`` satisfies."""
        return [i for i, names in enumerate(self.targets) if name in names]

    def __len__(self) -> int:
        return len(self.texts)


def prompts_for(
    specs: Sequence[ObjectSpec], templates: Sequence[Template], keyword_types: Sequence[str] = KEYWORD_TYPES
) -> list[Prompt]:
    """Every (keyword, template) pair of the given objects' vocabulary, with its targets among ``specs``."""
    table = keyword_table(specs)
    out: list[Prompt] = []
    for keyword_type in keyword_types:
        for keyword in table[keyword_type]:
            targets = frozenset(s.name for s in specs if keyword in attributes(s, keyword_type))
            for template in templates:
                if keyword_type in template.keyword_types:
                    out.append(Prompt(template.format(keyword), keyword, keyword_type, targets))
    return out


def build_text_bank(catalog: ObjectCatalog, split: str = "seen", templates: str = "train") -> TextBank:
    """The text bank of one split with one template set ("train" for pretraining)."""
    specs = catalog.specs(split)
    if not specs:
        raise ValueError(f"the {catalog.source} catalog has no objects in split {split!r}")
    return text_bank(specs, templates)


def text_bank(
    specs: Sequence[ObjectSpec], templates: str = "train", captions: Mapping[str, Sequence[str]] | None = None
) -> TextBank:
    """The text bank of ``specs`` (one template set), plus free captions per object name.

    A caption is a text whose targets are every object that has it; captions that repeat a template text
    merge with it, as two readings of one template text do.
    """
    if templates not in TEMPLATE_SETS:
        raise ValueError(f"templates {templates!r} is not one of {sorted(TEMPLATE_SETS)}")
    prompts = prompts_for(specs, TEMPLATE_SETS[templates])
    merged: dict[str, set[str]] = {}
    for prompt in prompts:
        merged.setdefault(prompt.text, set()).update(prompt.targets)
    for name, texts in (captions or {}).items():
        for text in texts:
            merged.setdefault(text, set()).add(name)
    texts = tuple(merged)
    return TextBank(texts, tuple(frozenset(merged[t]) for t in texts), tuple(prompts))
