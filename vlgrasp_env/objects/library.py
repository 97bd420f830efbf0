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
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vlgrasp_env.atomic import write_json_atomic
from vlgrasp_env.objects.cache import CATALOG_VERSION, cache_root, generator_hash
from vlgrasp_env.objects.spec import ObjectSpec

if TYPE_CHECKING:
    from vlgrasp_env.objects.shapes import Part

#: Rolling/spinning friction (Bullet units, m): round things get enough to stop within a second or two.
ROUND_ROLLING = 0.005
FLAT_ROLLING = 0.003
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
EAT, DRINK, PLAY, HOLD, CUT = "eat", "drink", "play", "hold other things", "cut"
WRITE, FIX, STICK, CLEAN = "write", "fix things", "stick things together", "clean"

# fmt: off
# name, split, labels, general labels, colours, shapes, functions, mass (kg), friction, model, [physics], args
# ---- fruit and vegetables --------------------------------------------------------------------------------
_add("banana", S, "banana", "fruit", "yellow", "long", EAT, 0.12, 0.8, "banana")
_add("red_apple", S, "red apple|apple", "fruit", "red", "round", EAT, 0.18, 0.7, "apple", rolls=True,
     skin="red")
_add("green_apple", S, "green apple|apple", "fruit", "green", "round", EAT, 0.17, 0.7, "apple", rolls=True,
     skin="lime")
_add("orange", S, "orange", "fruit", "orange", "round", EAT, 0.2, 0.8, "round_fruit", rolls=True,
     skin="orange", radii=(0.036, 0.036, 0.034))
_add("lemon", S, "lemon", "fruit", "yellow", "", EAT, 0.1, 0.8, "lemon", rolls=True)
_add("peach", S, "peach", "fruit", "", "round", EAT, 0.15, 0.8, "round_fruit", rolls=True, skin="peach",
     radii=(0.034, 0.032, 0.032), leaf=True)
_add("pear", S, "pear", "fruit", "green", "", EAT, 0.18, 0.7, "pear", rolls=True)
_add("strawberry", S, "strawberry", "fruit", "red", "", EAT, 0.03, 0.8, "strawberry", rolls=True)
_add("plum", S, "plum", "fruit", "purple", "round", EAT, 0.07, 0.8, "round_fruit", rolls=True, skin="purple",
     radii=(0.027, 0.025, 0.025))
_add("lime", S, "lime", "fruit", "green", "round", EAT, 0.07, 0.8, "round_fruit", rolls=True, skin="green",
     radii=(0.026, 0.024, 0.023), stem=False)
_add("tomato", S, "tomato", "vegetable", "red", "round", EAT, 0.12, 0.8, "round_fruit", rolls=True,
     skin="red", radii=(0.033, 0.033, 0.027), leaf=True)
_add("carrot", S, "carrot", "vegetable", "orange", "long", EAT, 0.07, 0.8, "carrot", rolls=True)
_add("eggplant", S, "eggplant", "vegetable", "purple", "long", EAT, 0.25, 0.8, "eggplant", rolls=True)
_add("yellow_pepper", S, "yellow pepper|bell pepper|pepper", "vegetable", "yellow", "", EAT, 0.16, 0.8,
     "bell_pepper", skin="yellow")
# ---- drinks and food -------------------------------------------------------------------------------------
_add("cola_can", S, "cola can|red can|can", "drink", "red", "cylindrical", DRINK, 0.35, 0.6, "can",
     rolls=True, body="red", band="white")
_add("green_can", S, "lemon soda can|green can|can", "drink", "green", "cylindrical", DRINK, 0.35, 0.6, "can",
     rolls=True, body="green", band="yellow")
_add("blue_can", S, "energy drink can|blue can|can", "drink", "blue", "cylindrical", DRINK, 0.3, 0.6, "can",
     rolls=True, body="blue", band="silver")
_add("water_bottle", S, "water bottle|bottle", "drink", "blue", "cylindrical", DRINK, 0.45, 0.6, "bottle",
     rolls=True, body="light_blue", cap="blue", label="white")
_add("juice_bottle", S, "orange juice bottle|juice bottle|bottle", "drink", "orange", "cylindrical", DRINK,
     0.45, 0.6, "bottle", body="orange", cap="green", label="yellow", height=0.17, radius=0.03)
_add("milk_carton", S, "milk carton|milk", "drink", "white", "", DRINK, 0.4, 0.7, "carton", rolls=True,
     body="white", accent="blue")
_add("juice_box", S, "juice box", "drink", "green", "", DRINK, 0.2, 0.7, "juice_box", body="green",
     accent="orange")
_add("ketchup_bottle", S, "ketchup bottle|ketchup", "food", "red", "", "", 0.35, 0.7, "squeeze_bottle",
     rolls=True, body="red", cap="white")
_add("cracker_box", S, "cracker box|crackers", "food", "red|yellow", "", EAT, 0.2, 0.7, "printed_box",
     extents=(0.16, 0.055, 0.12), body="red", stripe="yellow", top="yellow")
_add("toothpaste", S, "toothpaste", "toiletry", "white", "long", "brush teeth", 0.12, 0.7, "tube_pack",
     body="white", cap="red")
# ---- cups and containers ---------------------------------------------------------------------------------
_add("red_mug", S, "red mug|mug|cup", "cup|container", "red", "", HOLD, 0.3, 0.8, "mug", concave=True,
     body="red")
_add("blue_mug", S, "blue mug|mug|cup", "cup|container", "blue", "", HOLD, 0.3, 0.8, "mug", concave=True,
     body="blue")
_add("yellow_mug", S, "yellow mug|mug|cup", "cup|container", "yellow", "", HOLD, 0.3, 0.8, "mug",
     concave=True, body="yellow")
_add("paper_cup", S, "paper cup|cup", "cup|container", "white", "", HOLD, 0.03, 0.7, "cup", concave=True,
     body="white", rim="tan", top_r=0.037, bottom_r=0.027, h=0.09)
_add("green_cup", S, "green cup|plastic cup|cup", "cup|container", "green", "", HOLD, 0.05, 0.7, "cup",
     concave=True, body="green", top_r=0.036, bottom_r=0.029, h=0.11)
_add("jam_jar", S, "jam jar|jar", "container|food", "red", "cylindrical", HOLD, 0.35, 0.7, "jar", rolls=True,
     glass="dark_red", lid="gold")
_add("lunch_box", S, "lunch box|food box", "container", "blue", "", HOLD, 0.25, 0.7, "lunch_box",
     body="light_blue", lid="blue")
_add("pen_holder", S, "pen holder|pencil cup", "container|stationery", "black", "cylindrical", HOLD, 0.15,
     0.7, "pen_holder", rolls=True, concave=True, body="black")
# ---- toys ------------------------------------------------------------------------------------------------
_add("red_block", S, "red block|block", "toy", "red", "cubic", PLAY, 0.05, 0.7, "block", col="red")
_add("blue_block", S, "blue block|block", "toy", "blue", "cubic", PLAY, 0.05, 0.7, "block", col="blue")
_add("green_block", S, "green block|block", "toy", "green", "cubic", PLAY, 0.05, 0.7, "block", col="green")
_add("yellow_block", S, "yellow block|block", "toy", "yellow", "cubic", PLAY, 0.05, 0.7, "block",
     col="yellow")
_add("blue_cylinder_block", S, "blue cylinder|cylinder block|block", "toy", "blue", "cylindrical", PLAY, 0.04,
     0.7, "block_shape", col="blue", kind="cylinder")
_add("green_triangle_block", S, "green triangle|triangle block|block", "toy", "green", "", PLAY, 0.04, 0.7,
     "block_shape", col="green", kind="triangle")
_add("orange_bar_block", S, "orange bar|bar block|block", "toy", "orange", "long", PLAY, 0.05, 0.7,
     "block_shape", col="orange", kind="bar")
_add("racquetball", S, "racquetball|blue ball|ball", "toy|ball", "blue", "round", PLAY, 0.04, 0.9, "ball",
     rolls=True, col="blue", radius=0.0285)
_add("tennis_ball", S, "tennis ball|ball", "toy|ball", "yellow", "round", PLAY, 0.058, 0.8, "ball",
     rolls=True, col="lime", radius=0.033, seam="white", stripes=True)
_add("baseball", S, "baseball|ball", "toy|ball", "white", "round", PLAY, 0.145, 0.7, "ball", rolls=True,
     col="white", radius=0.037, seam="red", stripes=True)
_add("golf_ball", S, "golf ball|ball", "toy|ball", "white", "round", PLAY, 0.046, 0.6, "ball", rolls=True,
     col="white", radius=0.0215)
_add("bouncy_ball", S, "bouncy ball|orange ball|ball", "toy|ball", "orange", "round", PLAY, 0.03, 0.9, "ball",
     rolls=True, col="orange", radius=0.024, seam="yellow")
_add("toy_car", S, "toy car|car", "toy", "red", "", PLAY, 0.12, 0.8, "toy_car", body="red",
     cabin="light_blue")
_add("toy_truck", S, "toy truck|truck", "toy", "blue|yellow", "", PLAY, 0.15, 0.8, "toy_truck", body="blue",
     cargo="yellow")
_add("toy_airplane", S, "toy airplane|airplane", "toy", "white|blue", "", PLAY, 0.08, 0.7, "toy_airplane",
     body="white", wings="blue")
_add("rubber_duck", S, "rubber duck|duck", "toy", "yellow", "", PLAY, 0.04, 0.8, "rubber_duck")
_add("puzzle_cube", S, "puzzle cube|rubik's cube", "toy", "", "cubic", PLAY, 0.09, 0.7, "rubik_cube")
_add("dice", S, "dice|die", "toy", "white", "cubic", PLAY, 0.03, 0.6, "dice", body="white", pips="black")
_add("spinning_top", S, "spinning top", "toy", "red", "round", PLAY, 0.04, 0.7, "spinning_top",
     body="red", stripe="yellow")
_add("yo_yo", S, "yo-yo", "toy", "green", "round", PLAY, 0.05, 0.7, "yo_yo", col="green")
# ---- tools and kitchen utensils --------------------------------------------------------------------------
_add("flat_screwdriver", S, "flat screwdriver|screwdriver", "tool", "red", "long", FIX, 0.08, 0.7,
     "screwdriver", rolls=True, handle="red", tip="flat")
_add("phillips_screwdriver", S, "phillips screwdriver|screwdriver", "tool", "yellow", "long", FIX, 0.08, 0.7,
     "screwdriver", rolls=True, handle="yellow", tip="cross")
_add("wrench", S, "wrench|spanner", "tool", "", "long", FIX, 0.15, 0.6, "wrench", col="silver")
_add("pliers", S, "pliers", "tool", "blue", "", FIX, 0.2, 0.7, "pliers", handles="blue")
_add("power_drill", S, "power drill|drill", "tool", "yellow|black", "", FIX, 0.6, 0.8, "power_drill",
     rolls=True, body="yellow", accent="black")
_add("knife", S, "knife", "tool|utensil", "", "long", CUT, 0.08, 0.6, "knife", handle="black")
_add("scissors", S, "scissors", "tool|stationery", "orange", "", CUT, 0.06, 0.7, "scissors",
     handles="orange")
_add("tape", S, "tape|roll of tape", "tool|stationery", "", "round", STICK, 0.1, 0.8, "tape_roll",
     col="cream", core="tan")
_add("tape_measure", S, "tape measure", "tool", "yellow", "", "measure", 0.2, 0.8, "tape_measure",
     case="yellow")
_add("spatula", S, "spatula|turner", "utensil", "black", "long", "cook", 0.06, 0.7, "spatula", handle="black",
     blade="dark_grey")
_add("spoon", S, "spoon", "utensil", "", "long", "", 0.04, 0.6, "spoon", col="silver")
_add("fork", S, "fork", "utensil", "", "long", "", 0.04, 0.6, "fork", col="silver")
# ---- stationery and electronics --------------------------------------------------------------------------
_add("blue_pen", S, "blue pen|pen", "stationery", "blue", "long", WRITE, 0.02, 0.7, "pen", rolls=True,
     body="blue", cap="white", radius=0.0055)
_add("pencil", S, "pencil", "stationery", "yellow", "long", WRITE, 0.02, 0.7, "pencil", wood="yellow")
_add("eraser", S, "eraser", "stationery", "pink", "", "", 0.02, 0.9, "eraser", body="pink",
     sleeve="blue")
_add("glue_stick", S, "glue stick|glue", "stationery", "purple", "cylindrical", STICK, 0.03, 0.7,
     "glue_stick", rolls=True, body="purple", cap="purple")
_add("stapler", S, "stapler", "stationery", "black", "", "", 0.25, 0.7, "stapler", body="black", base="grey")
_add("phone", S, "phone|smartphone", "device", "black", "", "call someone", 0.18, 0.6, "phone",
     body="dark_grey", screen="navy")
_add("computer_mouse", S, "computer mouse|mouse", "device", "", "", "", 0.09, 0.7, "computer_mouse",
     rolls=True, body="light_grey", buttons="dark_grey")
# ---- unseen: new categories and new instances ------------------------------------------------------------
_add("black_marker", U, "black marker|marker", "stationery", "black", "long", WRITE, 0.02, 0.7, "pen",
     rolls=True, body="black", cap="black", radius=0.0075, length=0.13)
_add("red_marker", U, "red marker|marker", "stationery", "red", "long", WRITE, 0.02, 0.7, "pen", rolls=True,
     body="white", cap="red", radius=0.0075, length=0.13)
_add("green_marker", U, "green marker|marker", "stationery", "green", "long", WRITE, 0.02, 0.7, "pen",
     rolls=True, body="green", cap="dark_green", radius=0.0075, length=0.13)
_add("bleach_cleanser", U, "bleach cleanser|cleanser|bottle", "cleaner", "white", "", CLEAN, 0.6, 0.6,
     "bleach_bottle", rolls=True, body="white", cap="blue")
_add("spray_bottle", U, "spray bottle|spray cleaner", "cleaner", "green", "", CLEAN, 0.45, 0.6,
     "spray_bottle", rolls=True, body="green", head="white")
_add("sponge", U, "sponge", "cleaner", "yellow|green", "", CLEAN, 0.02, 1.0, "sponge", top="yellow",
     scourer="green")
_add("scrub_brush", U, "scrub brush|brush", "cleaner", "", "", CLEAN, 0.12, 0.8, "scrub_brush", handle="tan",
     bristles="white")
_add("two_color_hammer", U, "two color hammer|hammer", "tool", "black", "long", FIX, 0.45, 0.7, "hammer",
     handle="orange", head="dark_grey")
_add("small_clamp", U, "small clamp|clamp", "tool", "orange", "", FIX, 0.08, 0.8, "clamp", col="orange")
_add("yellow_bowl", U, "yellow bowl|bowl", "container", "yellow", "round", HOLD, 0.2, 0.7, "bowl",
     concave=True, body="yellow", inside="cream")
_add("blue_bowl", U, "blue bowl|bowl", "container", "blue", "round", HOLD, 0.2, 0.7, "bowl", concave=True,
     body="blue")
_add("yellow_cup", U, "yellow cup|cup", "cup|container", "yellow", "", HOLD, 0.05, 0.7, "cup", concave=True,
     body="yellow", top_r=0.037, bottom_r=0.03, h=0.1)
_add("soap_dish", U, "soap dish", "container", "white", "", HOLD, 0.08, 0.7, "dish", concave=True,
     body="white")
_add("remote_controller", U, "remote controller|remote", "device", "black", "long", "", 0.12, 0.7, "remote",
     body="black", buttons="grey")
_add("kiwi", U, "kiwi", "fruit", "brown", "round", EAT, 0.08, 0.9, "round_fruit", rolls=True, skin="brown",
     radii=(0.032, 0.025, 0.024), stem=False)
_add("toy_boat", U, "toy boat|boat", "toy", "red|white", "", PLAY, 0.08, 0.7, "toy_boat", hull="white",
     cabin="red")
_add("mustard_bottle", U, "mustard bottle|mustard", "food", "yellow", "", "", 0.35, 0.7, "squeeze_bottle",
     rolls=True, body="yellow", cap="red")
_add("sugar_box", U, "sugar box|sugar", "food", "white|blue", "", EAT, 0.4, 0.7, "printed_box", extents=(0.09,
     0.045, 0.16), body="white", stripe="blue")
_add("pink_tea_box", U, "pink tea box|tea box", "food|drink", "pink", "", DRINK, 0.1, 0.7, "printed_box",
     extents=(0.13, 0.065, 0.075), body="pink", stripe="white")
# ---- unseen: the objects ThinkGrasp's heavy-clutter files add (docs/testcases.md) ------------------------
# Appended after every other row: the encoder corpus draws each row's instances by its index in DEFS.
_add("insect_repellent", U, "insect repellent|repellent", "toiletry", "green", "cylindrical",
     "keep insects away", 0.2, 0.6, "aerosol_can", rolls=True, body="green", cap="white", label="yellow")
_add("magic_clean", U, "magic clean|bathroom cleaner", "cleaner", "white", "", CLEAN, 0.45, 0.6,
     "trigger_cleaner", rolls=True, body="white", head="blue")
_add("gelatin_box", U, "gelatin box|gelatin", "food", "red", "", EAT, 0.09, 0.7, "printed_box",
     extents=(0.085, 0.073, 0.028), body="red", stripe="white")
_add("shampoo", U, "shampoo", "toiletry", "purple", "", f"{CLEAN}|wash hair", 0.45, 0.6,
     "flip_cap_bottle", rolls=True, body="purple", cap="white")
_add("blue_moon", U, "blue moon|laundry detergent", "cleaner", "blue", "", CLEAN, 0.6, 0.6, "bleach_bottle",
     rolls=True, body="blue", cap="light_blue")
_add("red_backpack", U, "red backpack|backpack|bag", "bag", "red", "", "carry things", 0.25, 0.9, "backpack",
     body="red", accent="black")
_add("mango", U, "mango", "fruit", "yellow", "", EAT, 0.2, 0.8, "round_fruit", rolls=True, skin="yellow",
     radii=(0.05, 0.034, 0.031))
_add("battery", U, "AA battery|battery", "device", "black", "cylindrical", "", 0.023, 0.6, "battery",
     rolls=True, body="black", band="gold")
_add("softball", U, "softball|yellow ball|ball", "toy|ball", "yellow", "round", PLAY, 0.18, 0.8, "ball",
     rolls=True, col="yellow", radius=0.04, seam="red", stripes=True)
_add("white_ball", U, "white ball|ball", "toy|ball", "white", "round", PLAY, 0.05, 0.8, "ball", rolls=True,
     col="white", radius=0.03)
_add("blue_ball", U, "blue ball|ball", "toy|ball", "blue", "round", PLAY, 0.06, 0.8, "ball", rolls=True,
     col="blue", radius=0.036, seam="yellow")
_add("sugar_cube_box", U, "sugar cube box|sugar box|sugar", "food", "white", "", EAT, 0.5, 0.7, "printed_box",
     extents=(0.11, 0.07, 0.05), body="white", stripe="red")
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
    try:
        return write_object(target, name, list(parts(name)), dyn)
    except PermissionError:
        if directory is not None:
            raise
        # A read-only cache (shared install): build into the temp folder instead of failing.
        fallback = Path(tempfile.gettempdir()) / "vlgrasp" / target.name
        return write_object(fallback, name, list(parts(name)), dyn)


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
        write_json_atomic(path, out, indent=1, sort_keys=True)
    except OSError:  # a read-only cache still gives a working catalog
        pass
    return out


def procedural_parts() -> tuple[dict[str, ObjectSpec], Callable[[str], Path]]:
    """Specs for every row, and the resolver that writes each URDF when first asked for it (what
    :meth:`~vlgrasp_env.objects.catalog.ObjectCatalog.default` is made of)."""
    extents = _cached_extents()
    specs = {d.name: _spec(d, extents[d.name]) for d in DEFS}
    return specs, build_urdf


def procedural_names() -> list[str]:
    """Sorted names of the procedural objects (no geometry is built)."""
    return sorted(_DEFS_BY_NAME)


__all__ = ["DEFS", "ObjectDef", "asset_dir", "build_urdf", "parts", "procedural_names", "procedural_parts"]
