"""What the rest of the project knows about an object: its names, language attributes and physics."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass

SPLITS = ("seen", "unseen")


class UnknownObjectError(KeyError):
    """An object name the catalog does not hold; the message names it and the closest known names."""

    def __init__(self, name: str, known: Iterable[str]) -> None:
        self.name = name
        close = difflib.get_close_matches(name, list(known), n=3, cutoff=0.5)
        hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        self.message = f"unknown object {name!r}{hint}"
        super().__init__(self.message)

    def __str__(self) -> str:  # KeyError would repr() the message
        return self.message


@dataclass(frozen=True)
class ObjectSpec:
    """One catalogued object.

    ``labels`` are the phrases that name it (most specific first, e.g. ``("red mug", "mug", "cup")``);
    ``general_labels`` its categories; ``colors`` the colours covering a large visible part of it;
    ``shapes`` shape words ("round", "long", ...); ``functions`` what it is for, as verb phrases that fit
    "get something to {function}". ``extents`` is the axis-aligned bounding box of the mesh at rest (m).
    """

    name: str
    split: str
    labels: tuple[str, ...]
    general_labels: tuple[str, ...]
    colors: tuple[str, ...]
    shapes: tuple[str, ...]
    functions: tuple[str, ...]
    mass: float
    friction: float
    extents: tuple[float, float, float]
    rolling_friction: float = 0.0
    spinning_friction: float = 0.0
    #: True when the collision shape is a decomposition of a concave object (bowl, mug, ...).
    concave: bool = False

    def __post_init__(self) -> None:
        if self.split not in SPLITS:
            raise ValueError(f"object {self.name!r}: split {self.split!r} is not one of {SPLITS}")
        if not self.labels:
            raise ValueError(f"object {self.name!r}: needs at least one label phrase")
        if not self.mass > 0:
            raise ValueError(f"object {self.name!r}: mass {self.mass} must be > 0 kg")
        if not self.friction > 0:
            raise ValueError(f"object {self.name!r}: friction {self.friction} must be > 0")
        if len(self.extents) != 3 or min(self.extents) <= 0:
            raise ValueError(f"object {self.name!r}: extents {self.extents} must be 3 positive lengths")

    @property
    def label(self) -> str:
        """The most specific label phrase (what a caption would call it)."""
        return self.labels[0]
