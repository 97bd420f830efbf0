"""Every instruction text a split's objects can be asked by, and which objects satisfy each one.

The contrastive pretraining needs, for each crop, *all* the texts its object satisfies (several positives),
and the benchmark needs, for each text, the objects that count as a correct answer. Both come from the
env's own language rules (``vlgrasp_env.language``), so encoder and env agree on what a target is.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from vlgrasp_env.language import (
    KEYWORD_TYPES,
    NOVEL_TEMPLATES,
    TEMPLATE_SETS,
    TRAIN_TEMPLATES,
    Template,
    attributes,
    keyword_table,
)
from vlgrasp_env.objects import ObjectCatalog, ObjectSpec

_NOUN = ("label", "general_label")
#: Further ways to ask for a keyword, used only to vary the pretraining texts (never by the env, the RL
#: training or the benchmark). They play the part of the many phrasings a web-trained text side has met,
#: so that the projection learns that the keyword, not the sentence around it, names the object. They share
#: no word with the novel templates that the training templates lack (:func:`novel_only_words`, tested),
#: so the novel-template benchmark still measures phrasings made of words pretraining never paired.
PRETRAIN_PHRASINGS: tuple[Template, ...] = (
    Template("the {keyword}", _NOUN),
    Template("a {keyword}", _NOUN),
    Template("{keyword}", _NOUN),
    Template("get me the {keyword}", _NOUN),
    Template("grab the {keyword}", _NOUN),
    Template("fetch the {keyword}", _NOUN),
    Template("take the {keyword}", _NOUN),
    Template("I would like the {keyword}", _NOUN),
    Template("where is the {keyword}", _NOUN),
    Template("give the {keyword} to me", _NOUN),
    Template("I want the {keyword}", _NOUN),
    Template("lift the {keyword}", _NOUN),
    Template("show me a {keyword}", _NOUN),
    Template("a {keyword} object", ("color_shape",)),
    Template("the {keyword} one", ("color_shape",)),
    Template("something {keyword}", ("color_shape",)),
    Template("get me a {keyword} object", ("color_shape",)),
    Template("grab the {keyword} object", ("color_shape",)),
    Template("give me the {keyword} one", ("color_shape",)),
    Template("I would like a {keyword} object", ("color_shape",)),
    Template("take the {keyword} object", ("color_shape",)),
    Template("the object that is {keyword}", ("color_shape",)),
    Template("fetch something {keyword}", ("color_shape",)),
    Template("something to {keyword}", ("function",)),
    Template("get me something to {keyword}", ("function",)),
    Template("I need something to {keyword}", ("function",)),
    Template("give me something to {keyword}", ("function",)),
    Template("fetch something to {keyword}", ("function",)),
    Template("I want to {keyword}", ("function",)),
    Template("an object to {keyword}", ("function",)),
    Template("grab something to {keyword}", ("function",)),
    Template("what do I {keyword} with", ("function",)),
    Template("help me {keyword}", ("function",)),
    Template("I would like something to {keyword}", ("function",)),
)


def template_words(templates: Sequence[Template]) -> set[str]:
    """The lower-case words of the templates' patterns, the keyword slot left out."""
    return {w.lower() for t in templates for w in t.pattern.replace("{keyword}", " ").split()}


def phrase(template: Template, keyword: str) -> str:
    """``template`` filled with ``keyword``; "a" becomes "an" before a vowel at the start of a text too."""
    return Template(" " + template.pattern, template.keyword_types).format(keyword).strip()


def novel_only_words() -> set[str]:
    """Words of the novel templates that no training template has: pretraining phrasings must avoid them."""
    return template_words(NOVEL_TEMPLATES) - template_words(TRAIN_TEMPLATES)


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
