"""Corpus instances: many varied objects per category, for the catalog's categories and the further ones.

The encoder's image tower plays the part CLIP's web data plays in the paper only if it has seen many
instances of many kinds of thing. Two sources make them, both seeded:

- **Catalog categories.** Every catalog object's model (:mod:`vlgrasp_env.objects.models`) rebuilt with
  other proportions (a scale per axis), other colours (its palette-valued arguments redrawn, except for
  fruit, vegetables and food, whose colour is what they are), decorative parts sometimes left off, and a
  per-part shade change (material). Labels follow the colours ("red marker" drawn blue is a "blue marker").
- **Further categories** (:mod:`~vlgrasp_agents.encoders.corpus.categories`): over a hundred everyday
  kinds of thing the catalog does not hold, each an archetype with sizes and colours drawn from its row.

The unseen split's objects never enter the corpus: an instance *matches* an unseen object when it is made
by the same builder with the same colour arguments and each bounding-box extent within
:data:`MATCH_TOLERANCE` of the object's; :func:`sample_instances` redraws any instance that matches, and a
test checks the shipped corpus with :func:`unseen_matches`. Other instances of an unseen object's category
(another hammer, a bowl of other colours) are in the corpus on purpose, as they are on the web.
"""

from __future__ import annotations

import functools
import hashlib
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vlgrasp_env.objects import ObjectCatalog, ObjectSpec
from vlgrasp_env.objects.shapes import PALETTE, Part

#: Relative tolerance on each bounding-box extent within which a same-builder, same-colour instance counts
#: as a copy of an unseen object.
MATCH_TOLERANCE = 0.2
#: Per-axis scale drawn for catalog-derived instances (the footprint axes independently of the height).
SCALE_RANGE = (0.7, 1.35)
#: Instances per catalog object and per further category in the default corpus.
PER_CATALOG_OBJECT = 6
PER_FURTHER_CATEGORY = 5
#: General labels whose colour is part of what the thing is: never recoloured.
NATURAL = frozenset({"fruit", "vegetable", "food"})
#: Colours a redrawn argument may take (teal and peach have no everyday colour word of their own).
REDRAW_COLOURS = tuple(c for c in PALETTE if c not in ("teal", "peach"))
#: The colour word a person would use for each palette colour.
COLOUR_WORD: dict[str, str] = {
    "red": "red", "dark_red": "red", "orange": "orange", "yellow": "yellow", "lime": "green",
    "green": "green", "dark_green": "green", "teal": "teal", "blue": "blue", "light_blue": "blue",
    "navy": "blue", "purple": "purple", "pink": "pink", "peach": "orange", "brown": "brown",
    "tan": "brown", "white": "white", "light_grey": "grey", "grey": "grey", "dark_grey": "grey",
    "black": "black", "silver": "silver", "gold": "gold", "cream": "white",
}  # fmt: skip
_DEFAULT_SEED = 20_230_601


@dataclass(frozen=True)
class CorpusObject:
    """One corpus instance: how to build it, and the words that describe it."""

    name: str
    category: str
    source: str  # "catalog" (a catalog object's model, varied) or "further"
    builder: str  # "models.<function>" or "archetypes.<function>"
    args: tuple[tuple[str, Any], ...]
    scale: tuple[float, float, float]
    drop_parts: tuple[str, ...]
    shade_seed: int
    labels: tuple[str, ...]
    general_labels: tuple[str, ...]
    colors: tuple[str, ...]
    shapes: tuple[str, ...]
    functions: tuple[str, ...]
    captions: tuple[str, ...]
    mass: float
    friction: float

    @property
    def kwargs(self) -> dict[str, Any]:
        return dict(self.args)

    def colour_args(self) -> dict[str, str]:
        """The arguments that are palette colours (what "the same colours" compares)."""
        return {k: v for k, v in self.args if isinstance(v, str) and v in PALETTE}


def _builder(name: str) -> Any:
    from vlgrasp_agents.encoders.corpus import archetypes
    from vlgrasp_env.objects import models

    module, function = name.split(".", 1)
    return getattr(models if module == "models" else archetypes, function)


def build_parts(obj: CorpusObject) -> list[Part]:
    """The instance's geometry: builder, parts left off, per-axis scale, per-part shade."""
    from vlgrasp_env.objects.shapes import Part as PartType

    parts = [p for p in _builder(obj.builder)(**obj.kwargs) if p.name not in obj.drop_parts]
    matrix = np.diag([*obj.scale, 1.0])
    rng = np.random.default_rng(obj.shade_seed)
    out = []
    for part in parts:
        moved = part.transformed(matrix)
        gain = float(rng.uniform(0.88, 1.08))
        r, g, b, a = moved.rgba
        rgba = (min(1.0, r * gain), min(1.0, g * gain), min(1.0, b * gain), a)
        out.append(PartType(moved.name, moved.mesh, rgba, moved.hulls))
    return out


def extents(obj: CorpusObject) -> tuple[float, float, float]:
    from vlgrasp_env.objects.urdf import centred

    _, ext = centred(build_parts(obj))
    return (round(float(ext[0]), 4), round(float(ext[1]), 4), round(float(ext[2]), 4))


# -- catalog categories --------------------------------------------------------------------------------------


def _article(phrase: str) -> str:
    return ("an " if phrase[:1] in "aeiou" else "a ") + phrase


def _replace_word(text: str, old: str, new: str) -> str:
    return re.sub(rf"\b{re.escape(old)}\b", new, text)


def _catalog_instance(d: Any, index: int, rng: np.random.Generator) -> CorpusObject:
    """One varied instance of catalog row ``d`` (a ``library.ObjectDef``)."""
    from vlgrasp_env.objects import library

    args = dict(d.args)
    colour_keys = [k for k, v in args.items() if isinstance(v, str) and v in PALETTE]
    natural = bool(NATURAL & set(d.general_labels))
    # the arguments whose colour words the row lists are the ones its colour words follow
    worded = [k for k in colour_keys if COLOUR_WORD[args[k]] in d.colors]
    labels, colors = list(d.labels), list(d.colors)
    if not natural and colour_keys:
        new = dict(args)
        for k in colour_keys:
            if rng.random() < 0.75:
                new[k] = REDRAW_COLOURS[int(rng.integers(len(REDRAW_COLOURS)))]
        for k in worded:
            old_word, new_word = COLOUR_WORD[args[k]], COLOUR_WORD[new[k]]
            labels = [_replace_word(lab, old_word, new_word) for lab in labels]
        if worded:
            colors = [COLOUR_WORD[new[k]] for k in worded]
        elif not d.colors or new != args:
            colors = [COLOUR_WORD[new[colour_keys[0]]]]
        args = new
    decor = [p.name for p in library.parts(d.name) if not p.hulls]
    drop = tuple(n for n in decor if rng.random() < 0.25)
    lo, hi = SCALE_RANGE
    s_xy = float(rng.uniform(lo, hi))
    s_x = s_xy * float(rng.uniform(0.9, 1.1))
    scale = (round(s_x, 3), round(s_xy, 3), round(float(rng.uniform(lo, hi)), 3))
    last = d.labels[-1]
    captions = [_article(labels[0])]
    if colors:
        captions.append(_article(f"{colors[0]} {last}"))
    if d.functions:
        captions.append(_article(f"{last} to {d.functions[0]}"))
    return CorpusObject(
        name=f"{d.name}_v{index:02d}",
        category=last,
        source="catalog",
        builder=f"models.{d.model}",
        args=tuple(sorted(args.items())),
        scale=scale,
        drop_parts=drop,
        shade_seed=int(rng.integers(2**31)),
        labels=tuple(dict.fromkeys(labels)),
        general_labels=d.general_labels,
        colors=tuple(dict.fromkeys(colors)),
        shapes=d.shapes,
        functions=d.functions,
        captions=tuple(captions),
        mass=round(d.mass * scale[0] * scale[1] * scale[2], 4),
        friction=d.friction,
    )


# -- further categories --------------------------------------------------------------------------------------


def _further_instance(c: Any, index: int, rng: np.random.Generator) -> CorpusObject:
    """One instance of further category ``c`` (a ``categories.Category``)."""
    args: dict[str, Any] = {k: round(float(rng.uniform(lo, hi)), 4) for k, (lo, hi) in c.sizes.items()}
    args.update(c.fixed)
    drawn: dict[str, str] = {}
    for slot, options in c.colours.items():
        choice = options[int(rng.integers(len(options)))]
        drawn[slot] = drawn[choice[1:]] if choice.startswith("=") else choice
    args.update(drawn)
    first = next(iter(c.colours))
    colour = COLOUR_WORD[drawn[first]]
    builder = f"models.{c.archetype[6:]}" if c.archetype.startswith("model:") else f"archetypes.{c.archetype}"
    captions = [*c.captions, _article(f"{colour} {c.name}")]
    if c.functions:
        captions.append(_article(f"{c.name} to {c.functions[0]}"))
    return CorpusObject(
        name=f"{c.name.replace(' ', '_').replace('-', '_')}_{index:02d}",
        category=c.name,
        source="further",
        builder=builder,
        args=tuple(sorted(args.items())),
        scale=(1.0, 1.0, 1.0),
        drop_parts=(),
        shade_seed=int(rng.integers(2**31)),
        labels=c.labels,
        general_labels=c.general_labels,
        colors=(colour,),
        shapes=c.shapes,
        functions=c.functions,
        captions=tuple(captions),
        mass=0.1,
        friction=0.7,
    )


# -- the unseen split stays out ----------------------------------------------------------------------------


@dataclass(frozen=True)
class UnseenReference:
    """What an unseen catalog object is, in the terms :func:`matches` compares."""

    name: str
    builder: str
    colours: dict[str, str]
    extents: tuple[float, float, float]


@functools.cache
def unseen_references() -> tuple[UnseenReference, ...]:
    from vlgrasp_env.objects import library

    catalog = ObjectCatalog.default()
    by_name = {d.name: d for d in library.DEFS}
    out = []
    for name in catalog.names("unseen"):
        d = by_name[name]
        colours = {k: v for k, v in d.args.items() if isinstance(v, str) and v in PALETTE}
        out.append(UnseenReference(name, f"models.{d.model}", colours, catalog[name].extents))
    return tuple(out)


def matches(obj: CorpusObject, ref: UnseenReference, obj_extents: Sequence[float] | None = None) -> bool:
    """Same builder, same colour arguments, and every extent within :data:`MATCH_TOLERANCE`."""
    if obj.builder != ref.builder or obj.colour_args() != ref.colours:
        return False
    ext = obj_extents if obj_extents is not None else extents(obj)
    return all(abs(a - b) <= MATCH_TOLERANCE * b for a, b in zip(ext, ref.extents, strict=True))


def unseen_matches(objects: Sequence[CorpusObject]) -> list[tuple[str, str]]:
    """(corpus instance, unseen object) for every instance that copies an unseen object."""
    refs = unseen_references()
    return [(o.name, r.name) for o in objects for r in refs if matches(o, r)]


# -- the corpus --------------------------------------------------------------------------------------------


def sample_instances(
    per_catalog_object: int = PER_CATALOG_OBJECT,
    per_further_category: int = PER_FURTHER_CATEGORY,
    seed: int = _DEFAULT_SEED,
) -> list[CorpusObject]:
    """The corpus's instances, seeded; any instance that copies an unseen object is drawn again."""
    from vlgrasp_agents.encoders.corpus.categories import CATEGORIES
    from vlgrasp_env.objects import library

    refs = unseen_references()

    def draw(make: Callable[[Any, int, np.random.Generator], CorpusObject], row: Any, stream: int,
             index: int, count: int) -> list[CorpusObject]:  # fmt: skip
        rng = np.random.default_rng([seed, stream, index])
        drawn = []
        for i in range(count):
            for _ in range(100):
                obj = make(row, i, rng)
                if not any(matches(obj, r) for r in refs if r.builder == obj.builder):
                    break
            else:
                raise RuntimeError(f"could not draw an instance of {row.name!r} unlike the unseen objects")
            drawn.append(obj)
        return drawn

    out: list[CorpusObject] = []
    for index, d in enumerate(library.DEFS):
        out += draw(_catalog_instance, d, 1, index, per_catalog_object)
    for index, c in enumerate(CATEGORIES):
        out += draw(_further_instance, c, 2, index, per_further_category)
    return out


def corpus_hash(objects: Sequence[CorpusObject]) -> str:
    """Short hash of the instances and of the geometry sources (part of the asset and crop cache keys)."""
    from vlgrasp_env.objects.catalog import generator_hash

    h = hashlib.sha256(generator_hash().encode())
    h.update((Path(__file__).parent / "archetypes.py").read_bytes())
    h.update((Path(__file__).parent / "instances.py").read_bytes())
    described = [(o.name, o.builder, o.args, o.scale, o.drop_parts, o.shade_seed) for o in objects]
    h.update(repr(described).encode())
    return h.hexdigest()[:12]


def to_spec(obj: CorpusObject, ext: tuple[float, float, float]) -> ObjectSpec:
    from vlgrasp_env.objects.library import FLAT_ROLLING, SPINNING

    return ObjectSpec(
        name=obj.name,
        split="seen",  # the corpus is training material: nothing in it is held out
        labels=obj.labels,
        general_labels=obj.general_labels,
        colors=obj.colors,
        shapes=obj.shapes,
        functions=obj.functions,
        mass=max(0.01, obj.mass),
        friction=obj.friction,
        extents=ext,
        rolling_friction=FLAT_ROLLING,
        spinning_friction=SPINNING,
    )


def corpus_catalog(objects: Sequence[CorpusObject] | None = None) -> ObjectCatalog:
    """An :class:`ObjectCatalog` of the corpus instances; URDFs are generated on first use, cached."""
    from vlgrasp_env.objects.catalog import cache_root
    from vlgrasp_env.objects.urdf import Dynamics, write_object

    objs = list(objects) if objects is not None else sample_instances()
    by_name = {o.name: o for o in objs}
    if len(by_name) != len(objs):
        raise ValueError("corpus instance names are not unique")
    directory = cache_root() / "corpus" / corpus_hash(objs)
    ext_cache = directory / "extents.json"
    import json

    try:
        known = json.loads(ext_cache.read_text())
    except (OSError, ValueError):
        known = {}
    ext = {n: tuple(known[n]) if n in known else extents(o) for n, o in by_name.items()}
    if set(known) != set(by_name):
        from vlgrasp_env.atomic import write_json_atomic

        try:
            write_json_atomic(ext_cache, {n: list(e) for n, e in ext.items()}, sort_keys=True)
        except OSError:
            pass
    specs = {n: to_spec(o, ext[n]) for n, o in by_name.items()}

    def resolve(name: str) -> Path:
        obj = by_name[name]
        spec = specs[name]
        dyn = Dynamics(spec.mass, spec.friction, spec.rolling_friction, spec.spinning_friction)
        return write_object(directory, name, build_parts(obj), dyn)

    return ObjectCatalog(specs, resolve, source="corpus")
