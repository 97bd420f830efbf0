"""ThinkGrasp's heavy-clutter files name objects by URDF file; this table maps each file to the catalog.

ThinkGrasp (CoRL 2024) plays six files of 30 unseen objects (``heavy_unseen/*.txt`` in its repository).
Their object lines reference ``assets/unseen_objects_40/<NNN>_<name>.urdf``. Without those meshes,
``load_test_case`` looks the file's stem (``017_softball``) up here and places the named catalog object,
so the files run on the procedural catalog; with ``assets`` the original URDFs load instead.

What each file is comes from public facts only: its name, and ThinkGrasp's ``constants.py``
(``UNSEEN_LABEL``/``UNSEEN_LABEL_DIR_MAP`` give ``label``; ``UNSEEN_KEYWORD_DIR_MAP`` is reproduced by the
tests). Every row is the same kind of object as the file names (an analogue, never a size stand-in).
Twelve catalog objects were made for these files (``added``); the other rows were catalog objects already,
all unseen except the tennis ball. ``docs/testcases.md`` carries this table as Markdown
(``markdown_table()``); a test keeps the two equal.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

from vlgrasp_env.testcases.vlg_ids import name_key, urdf_stem

#: Where the table lives, for error messages that say which row to fix.
TABLE = "vlgrasp_env/testcases/thinkgrasp_ids.py"


@dataclass(frozen=True)
class ThinkGraspObject:
    """One object file of ThinkGrasp's ``unseen_objects_40`` and the catalog object that plays it."""

    stem: str
    catalog_name: str
    #: True when the catalog object was made for these files.
    added: bool
    #: The name ThinkGrasp's ``UNSEEN_LABEL`` gives it, if any.
    label: str = ""
    note: str = ""
    #: Every row is an analogue (the same kind of object); kept for the loader's common row interface.
    stand_in: bool = False

    def names(self) -> tuple[str, ...]:
        """Phrases an instruction may use for this object (its label, its file name), normalised."""
        name = self.stem.split("_", 1)[1]
        return tuple(dict.fromkeys(name_key(n) for n in (self.label, name) if n))

    def title(self) -> str:
        """How error messages name the row."""
        return f"ThinkGrasp object {self.stem}"


Y, N = True, False  # added for these files / a catalog object already

# file stem, catalog name, added, ThinkGrasp label, note
_ROWS: tuple[tuple[str, str, bool, str, str], ...] = (
    ("000_black_marker", "black_marker", N, "black marker", ""),
    ("001_bleach_cleanser", "bleach_cleanser", N, "bleach cleanser", ""),
    ("002_blue_moon", "blue_moon", Y, "blue moon", "a laundry-detergent bottle (Blue Moon is the brand)"),
    ("003_gelatin_box", "gelatin_box", Y, "gelatin box", ""),
    ("004_magic_clean", "magic_clean", Y, "magic clean", "a bathroom-cleaner spray"),
    ("005_pink_tea_box", "pink_tea_box", N, "pink tea box", ""),
    ("006_red_marker", "red_marker", N, "red marker", ""),
    ("007_remote_controller_1", "remote_controller", N, "remote controller", ""),
    ("008_repellent", "insect_repellent", Y, "repellent", "a spray can"),
    ("009_shampoo", "shampoo", Y, "shampoo", ""),
    ("010_small_clamp", "small_clamp", N, "small clamp", ""),
    ("011_soap_dish", "soap_dish", N, "soap dish", ""),
    ("012_suger_1", "sugar_box", N, "suger", "ThinkGrasp spells sugar 'suger'"),
    ("013_suger_2", "sugar_cube_box", Y, "suger", "a second sugar box, smaller than the first"),
    ("014_two_color_hammer", "two_color_hammer", N, "two color hammer", ""),
    ("015_yellow_bowl", "yellow_bowl", N, "yellow bowl", ""),
    ("016_yellow_cup", "yellow_cup", N, "yellow cup", ""),
    ("017_softball", "softball", Y, "", "8.0 cm across, not a regulation 9.7 cm: the gripper opens 85 mm"),
    ("019_tennis_ball", "tennis_ball", N, "", "a seen object: the catalog's one tennis ball"),
    ("025_red_backpack", "red_backpack", Y, "", "a small backpack (19 cm): it carries things, no container"),
    ("026_white_ball", "white_ball", Y, "", ""),
    ("027_blue_ball", "blue_ball", Y, "", ""),
    ("028_battery", "battery", Y, "", "an AA cell"),
    ("037_mango", "mango", Y, "", ""),
)

#: File stem -> the catalog object that plays it (the table the loader uses).
THINKGRASP_OBJECTS: Mapping[str, ThinkGraspObject] = {row[0]: ThinkGraspObject(*row) for row in _ROWS}
#: The catalog objects made for these files, in table order.
ADDED_OBJECTS: tuple[str, ...] = tuple(o.catalog_name for o in THINKGRASP_OBJECTS.values() if o.added)

_STEM = re.compile(r"^\d{3}_[a-z0-9_]+$")


def thinkgrasp_stem(reference: str) -> str | None:
    """The ``<NNN>_<name>`` stem a reference names (``assets/unseen_objects_40/017_softball.urdf`` or
    ``017_softball``), else None."""
    stem = urdf_stem(reference)
    return stem if _STEM.match(stem) else None


def lookup(reference: str) -> ThinkGraspObject | None:
    """The table row of the file ``reference`` names, or None (not such a file, or one the table lacks)."""
    stem = thinkgrasp_stem(reference)
    return THINKGRASP_OBJECTS.get(stem) if stem is not None else None


def markdown_table() -> str:
    """The table as Markdown, the form ``docs/testcases.md`` carries."""
    lines = [
        "| file | ThinkGrasp label | catalog object | made for these files | note |",
        "|---|---|---|---|---|",
    ]
    for o in THINKGRASP_OBJECTS.values():
        made = "yes" if o.added else ""
        lines.append(f"| {o.stem} | {o.label} | {o.catalog_name} | {made} | {o.note} |")
    return "\n".join(lines) + "\n"


__all__ = [
    "ADDED_OBJECTS",
    "TABLE",
    "THINKGRASP_OBJECTS",
    "ThinkGraspObject",
    "lookup",
    "markdown_table",
    "thinkgrasp_stem",
]
