"""Instruction templates, the four keyword types, and a sampler that picks keywords and their targets.

An object *satisfies* a keyword of a type when the keyword is one of its attributes of that type (a label
phrase, a general label, a colour or shape word, a function). The keyword vocabulary of a split is exactly
the set of attributes its objects have, so every keyword resolves to at least one object of its split, and
"the targets" of a keyword in a scene are *all* the scene's objects that satisfy it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from vlgrasp_env.objects import ObjectCatalog, ObjectSpec

KEYWORD_TYPES: tuple[str, ...] = ("label", "general_label", "color_shape", "function")
#: Probability of each keyword type when sampling an instruction (same order as ``KEYWORD_TYPES``).
KEYWORD_TYPE_PROBS: tuple[float, ...] = (0.4, 0.2, 0.2, 0.2)
#: How many targets an instruction asks the scene to hold, per keyword type (at most; fewer if the split
#: has fewer matching objects).
TARGETS_PER_TYPE: Mapping[str, int] = {"label": 1, "general_label": 2, "color_shape": 1, "function": 2}
_VOWELS = "aeiou"


@dataclass(frozen=True)
class Template:
    """A sentence pattern with a ``{keyword}`` slot and the keyword types it reads naturally with."""

    pattern: str
    keyword_types: tuple[str, ...]

    def format(self, keyword: str) -> str:
        """Fill in the keyword, turning "a" into "an" before a vowel ("I need an apple")."""
        pattern = self.pattern
        if keyword[:1].lower() in _VOWELS:
            pattern = pattern.replace(" a {keyword}", " an {keyword}")
        return pattern.format(keyword=keyword)


_NOUN = ("label", "general_label")
#: The five training templates of the reference implementation.
TRAIN_TEMPLATES: tuple[Template, ...] = (
    Template("give me the {keyword}", _NOUN),
    Template("I need a {keyword}", _NOUN),
    Template("grasp a {keyword} object", ("color_shape",)),
    Template("I want a {keyword} object", ("color_shape",)),
    Template("get something to {keyword}", ("function",)),
)
#: Templates never seen in training, for the language-generalisation test (the paper's two come first).
NOVEL_TEMPLATES: tuple[Template, ...] = (
    Template("Please pass me the {keyword}", _NOUN),
    Template("Can you please pick up a {keyword} for me", _NOUN),
    Template("could you hand me the {keyword}", _NOUN),
    Template("pick up the {keyword} thing", ("color_shape",)),
    Template("find me a {keyword} item on the table", ("color_shape",)),
    Template("bring me something I can use to {keyword}", ("function",)),
    Template("I am looking for something to {keyword}", ("function",)),
)
TEMPLATE_SETS: Mapping[str, tuple[Template, ...]] = {"train": TRAIN_TEMPLATES, "novel": NOVEL_TEMPLATES}


@dataclass(frozen=True)
class Instruction:
    """A sampled instruction: its text, the keyword and type it was made from, and the target objects."""

    text: str
    keyword: str
    keyword_type: str
    template: str
    targets: tuple[str, ...]


def _check_type(keyword_type: str) -> None:
    if keyword_type not in KEYWORD_TYPES:
        raise ValueError(f"keyword type {keyword_type!r} is not one of {KEYWORD_TYPES}")


def attributes(spec: ObjectSpec, keyword_type: str) -> tuple[str, ...]:
    """The object's words of one keyword type."""
    _check_type(keyword_type)
    if keyword_type == "label":
        return spec.labels
    if keyword_type == "general_label":
        return spec.general_labels
    if keyword_type == "color_shape":
        return spec.colors + spec.shapes
    return spec.functions


def satisfies(spec: ObjectSpec, keyword: str, keyword_type: str) -> bool:
    """Whether the object is one a person would hand over for this keyword (exact attribute match)."""
    return keyword in attributes(spec, keyword_type)


def keyword_table(specs: Iterable[ObjectSpec]) -> dict[str, tuple[str, ...]]:
    """Every keyword per type that at least one of ``specs`` satisfies (sorted, stable)."""
    table: dict[str, set[str]] = {t: set() for t in KEYWORD_TYPES}
    for spec in specs:
        for t in KEYWORD_TYPES:
            table[t].update(attributes(spec, t))
    return {t: tuple(sorted(words)) for t, words in table.items()}


class InstructionSampler:
    """Samples instructions for one split of a catalog, with training or novel templates.

    ``sample`` chooses a keyword first and names the targets the scene must then contain (two for
    general-label and function keywords when the split has two); ``sample_for_scene`` chooses a keyword
    that the given scene can satisfy and returns every satisfying object of the scene as a target.
    """

    def __init__(
        self,
        catalog: ObjectCatalog,
        split: str = "seen",
        templates: str | Sequence[Template] = "train",
        type_probs: Sequence[float] = KEYWORD_TYPE_PROBS,
    ) -> None:
        self.catalog = catalog
        self.split = split
        self.specs = catalog.specs(split)
        if not self.specs:
            raise ValueError(f"the {catalog.source} catalog has no objects in split {split!r}")
        if isinstance(templates, str):
            if templates not in TEMPLATE_SETS:
                raise ValueError(f"templates {templates!r} is not one of {sorted(TEMPLATE_SETS)}")
            templates = TEMPLATE_SETS[templates]
        self.templates = tuple(templates)
        if len(type_probs) != len(KEYWORD_TYPES) or min(type_probs) < 0 or sum(type_probs) <= 0:
            raise ValueError(f"type_probs {tuple(type_probs)} must be {len(KEYWORD_TYPES)} weights >= 0")
        self.type_probs = np.asarray(type_probs, dtype=np.float64)
        self.keywords = keyword_table(self.specs)
        for t in KEYWORD_TYPES:
            if self.keywords[t] and not self._templates_for(t):
                raise ValueError(f"no template reads with keyword type {t!r}")

    def _templates_for(self, keyword_type: str) -> tuple[Template, ...]:
        return tuple(t for t in self.templates if keyword_type in t.keyword_types)

    def matching(self, keyword: str, keyword_type: str) -> list[str]:
        """All objects of the split that satisfy the keyword (sorted names)."""
        return [s.name for s in self.specs if satisfies(s, keyword, keyword_type)]

    def _choose_type(self, rng: np.random.Generator, available: Sequence[str]) -> str:
        probs = np.array(
            [p if t in available else 0.0 for t, p in zip(KEYWORD_TYPES, self.type_probs, strict=True)]
        )
        if probs.sum() <= 0:
            raise ValueError(f"no keyword type with positive probability among {list(available)}")
        return KEYWORD_TYPES[int(rng.choice(len(KEYWORD_TYPES), p=probs / probs.sum()))]

    def _make(
        self, rng: np.random.Generator, keyword: str, keyword_type: str, targets: Sequence[str]
    ) -> Instruction:
        options = self._templates_for(keyword_type)
        template = options[int(rng.integers(len(options)))]
        return Instruction(template.format(keyword), keyword, keyword_type, template.pattern, tuple(targets))

    def sample(self, rng: np.random.Generator) -> Instruction:
        """A keyword of the split and the objects to drop as targets."""
        keyword_type = self._choose_type(rng, [t for t in KEYWORD_TYPES if self.keywords[t]])
        words = self.keywords[keyword_type]
        keyword = words[int(rng.integers(len(words)))]
        candidates = self.matching(keyword, keyword_type)
        k = min(TARGETS_PER_TYPE[keyword_type], len(candidates))
        picked = rng.choice(len(candidates), size=k, replace=False)
        return self._make(rng, keyword, keyword_type, [candidates[int(i)] for i in sorted(picked)])

    def sample_for_scene(self, rng: np.random.Generator, scene_names: Sequence[str]) -> Instruction:
        """A keyword some object of the scene satisfies; the targets are all scene objects satisfying it."""
        scene = [self.catalog[n] for n in dict.fromkeys(scene_names)]
        if not scene:
            raise ValueError("sample_for_scene needs at least one object name in the scene")
        options = {
            t: [w for w in self.keywords[t] if any(satisfies(s, w, t) for s in scene)] for t in KEYWORD_TYPES
        }
        available = [t for t in KEYWORD_TYPES if options[t]]
        if not available:
            raise ValueError(
                f"no {self.split} keyword is satisfied by the scene {list(scene_names)}; "
                f"use a sampler of the split these objects belong to"
            )
        keyword_type = self._choose_type(rng, available)
        words = options[keyword_type]
        keyword = words[int(rng.integers(len(words)))]
        targets = [s.name for s in scene if satisfies(s, keyword, keyword_type)]
        return self._make(rng, keyword, keyword_type, targets)


__all__ = [
    "KEYWORD_TYPES",
    "KEYWORD_TYPE_PROBS",
    "NOVEL_TEMPLATES",
    "TEMPLATE_SETS",
    "TRAIN_TEMPLATES",
    "Instruction",
    "InstructionSampler",
    "Template",
    "attributes",
    "keyword_table",
    "satisfies",
]
