"""The procedural object set: what each object is called, what it is for, and how its geometry is built.

Geometry builders live in :mod:`vlgrasp_env.objects.models`; this module is the table that gives each model
its names, language attributes, split and physics. Seen and unseen objects are separate instances, and the
unseen split holds categories (markers, cleaners, bowls, ...) that never appear in training.

Rows use ``|`` to separate several phrases in one field ("red mug|mug|cup"). Geometry is only built (and
trimesh only imported) when a URDF or the extents are missing from the cache.
"""

from __future__ import annotations

import functools
import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vlgrasp_env.objects.catalog import CATALOG_VERSION, ObjectCatalog, cache_root, generator_hash
from vlgrasp_env.objects.spec import ObjectSpec

if TYPE_CHECKING:
    from vlgrasp_env.objects.shapes import Part

#: Rolling/spinning friction (Bullet units, m): round things get enough to stop within a second or two.
ROUND_ROLLING = 0.002
FLAT_ROLLING = 0.0002
SPINNING = 0.002


@dataclass(frozen=True)
class ObjectDef:
    """One row of the table: attributes plus the model function (in ``models``) and its arguments."""

    name: str
    split: str
    labels: tuple[str, ...]
    general_labels: tuple[str, ...]
    colors: tuple[str, ...]
    shapes: tuple[str, ...]
    functions: tuple[str, ...]
    mass: float
    friction: float
    model: str
    args: dict[str, Any] = field(default_factory=dict)
    rolls: bool = False
    concave: bool = False


DEFS: list[ObjectDef] = []


def _words(field_: str) -> tuple[str, ...]:
    return tuple(w.strip() for w in field_.split("|") if w.strip())


def _add(
    name: str,
    split: str,
    labels: str,
    general: str,
    colors: str,
    shapes: str,
    functions: str,
    mass: float,
    friction: float,
    model: str,
    rolls: bool = False,
    concave: bool = False,
    **args: Any,
) -> None:
    DEFS.append(
        ObjectDef(
            name, split, _words(labels), _words(general), _words(colors), _words(shapes), _words(functions),
            mass, friction, model, dict(args), rolls, concave,
        )
    )  # fmt: skip


S, U = "seen", "unseen"
EAT, DRINK, PLAY, HOLD = "eat", "drink", "play", "hold other things"

# fmt: off
# ---- fruit -----------------------------------------------------------------------------------------------
_add("banana", S, "banana", "fruit", "yellow", "long", EAT, 0.12, 0.8, "banana")
_add("red_apple", S, "red apple|apple", "fruit", "red", "round", EAT, 0.18, 0.7, "apple",
     rolls=True, skin="red")
# ---- drinks ----------------------------------------------------------------------------------------------
_add("cola_can", S, "cola can|red can|can", "drink", "red", "cylindrical", DRINK, 0.35, 0.6, "can",
     body="red", band="white")
# ---- cups and containers ---------------------------------------------------------------------------------
_add("red_mug", S, "red mug|mug|cup", "cup|container", "red", "", f"{DRINK}|{HOLD}", 0.3, 0.8, "mug",
     concave=True, body="red")
# ---- toys ------------------------------------------------------------------------------------------------
_add("red_block", S, "red block|block", "toy", "red", "cubic", PLAY, 0.05, 0.7, "block", col="red")
# fmt: on


def _by_name() -> dict[str, ObjectDef]:
    out: dict[str, ObjectDef] = {}
    for d in DEFS:
        if d.name in out:
            raise ValueError(f"duplicate object name {d.name!r} in the procedural catalog")
        out[d.name] = d
    return out


_DEFS_BY_NAME = _by_name()


@functools.cache
def parts(name: str) -> tuple[Part, ...]:
    """The geometry of one object (built once per process)."""
    from vlgrasp_env.objects import models

    d = _DEFS_BY_NAME[name]
    return tuple(getattr(models, d.model)(**d.args))


def _extents(name: str) -> tuple[float, float, float]:
    from vlgrasp_env.objects.urdf import centred

    _, ext = centred(parts(name))
    return (round(float(ext[0]), 4), round(float(ext[1]), 4), round(float(ext[2]), 4))


def _spec(d: ObjectDef, extents: tuple[float, float, float]) -> ObjectSpec:
    return ObjectSpec(
        name=d.name,
        split=d.split,
        labels=d.labels,
        general_labels=d.general_labels,
        colors=d.colors,
        shapes=d.shapes,
        functions=d.functions,
        mass=d.mass,
        friction=d.friction,
        extents=extents,
        rolling_friction=ROUND_ROLLING if d.rolls else FLAT_ROLLING,
        spinning_friction=SPINNING,
        concave=d.concave,
    )


def asset_dir() -> Path:
    """Folder of this catalog version's generated URDFs."""
    return cache_root() / "objects" / f"v{CATALOG_VERSION}-{generator_hash()}"


def build_urdf(name: str, directory: Path | None = None) -> Path:
    """Generate (or find) the URDF of one procedural object."""
    target = directory or asset_dir()
    urdf = target / name / f"{name}.urdf"
    if urdf.exists():
        return urdf
    from vlgrasp_env.objects.urdf import Dynamics, write_object

    d = _DEFS_BY_NAME[name]
    spec = _spec(d, _extents(name))
    dyn = Dynamics(spec.mass, spec.friction, spec.rolling_friction, spec.spinning_friction)
    return write_object(target, name, list(parts(name)), dyn)


def _cached_extents() -> dict[str, tuple[float, float, float]]:
    """Extents of every object, from ``extents.json`` in the asset folder or computed (and then saved)."""
    path = asset_dir() / "extents.json"
    try:
        data = json.loads(path.read_text())
        if set(data) == set(_DEFS_BY_NAME):
            return {k: (float(v[0]), float(v[1]), float(v[2])) for k, v in data.items()}
    except (OSError, ValueError, TypeError, IndexError):
        pass
    out = {name: _extents(name) for name in sorted(_DEFS_BY_NAME)}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".extents-", suffix=".json")
        with os.fdopen(fd, "w") as f:
            json.dump(out, f, indent=1, sort_keys=True)
        os.replace(tmp, path)
    except OSError:  # a read-only cache still gives a working catalog
        pass
    return out


def procedural_catalog() -> ObjectCatalog:
    """Specs for every row, and a catalog that writes each URDF when first asked for it."""
    extents = _cached_extents()
    specs = {d.name: _spec(d, extents[d.name]) for d in DEFS}
    return ObjectCatalog(specs, build_urdf, source="procedural")


__all__ = ["DEFS", "ObjectDef", "asset_dir", "build_urdf", "parts", "procedural_catalog"]
