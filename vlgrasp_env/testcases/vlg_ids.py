"""The public VLG test files name objects by GraspNet-1Billion id; this table maps each id to the catalog.

The paper's ``testing_cases/*.txt`` reference ``assets/simplified_objects/<id>.urdf``, where ``<id>`` is a
GraspNet-1Billion object number (``000``-``087``). Without those meshes, ``load_test_case`` looks each id up
here and places the named catalog object instead, so the paper's arrangements run on the procedural catalog.

What each id is comes from public facts only: the GraspNet-1Billion object list (``graspnet_name``) and the
VLG repository's ``constants.py`` (``LABEL``/``LABEL_DIR_MAP`` give ``vlg_label``; ``KEYWORD_DIR_MAP`` is
reproduced by the tests). Every row maps to a *seen* catalog object, because GraspNet objects are the
paper's seen set. ``stand_in`` is False when the catalog object is the same kind of thing (it answers to
the GraspNet object's own name or a plain synonym) and True when it only has a similar size and keeps the
VLG keywords of the id (a bowl becomes the lunch box, a container; a yellow toy-airplane part a yellow toy
block). Stand-ins avoid attributes that VLG does not give the id, where the catalog allows it, so that in
the paper's ten files exactly the targets answer each instruction (two exceptions are listed in
``docs/testcases.md``).

``docs/testcases.md`` carries this table as Markdown (``markdown_table()``); a test keeps the two equal.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import PurePosixPath, PureWindowsPath


@dataclass(frozen=True)
class VlgObject:
    """One GraspNet-1Billion object and the catalog object that plays it."""

    id: str
    graspnet_name: str
    catalog_name: str
    stand_in: bool
    #: The name the VLG code gives it in ``LABEL`` (its "give me the ..." keyword), if any.
    vlg_label: str = ""
    note: str = ""

    def names(self) -> tuple[str, ...]:
        """Phrases an instruction may use for this object (VLG label, GraspNet name), normalised."""
        return tuple(dict.fromkeys(name_key(n) for n in (self.vlg_label, self.graspnet_name) if n))

    def title(self) -> str:
        """How error messages name the row."""
        return f"VLG object {self.id} ({self.graspnet_name})"


def name_key(text: str) -> str:
    """How instructions and table names are compared: lower case, ``_`` as a space, single spaces."""
    return " ".join(text.lower().replace("_", " ").split())


A, S = False, True  # analogue / stand-in, to keep the rows short

# id, GraspNet-1Billion name, catalog name, stand-in, VLG label, note
_ROWS: tuple[tuple[str, str, str, bool, str, str], ...] = (
    ("000", "cracker_box", "cracker_box", A, "", ""),
    ("001", "sugar_box", "cracker_box", S, "", "the catalog's sugar box is an unseen object"),
    ("002", "tomato_soup_can", "ketchup_bottle", S, "tomato soup can", "catalog cans are drinks"),
    ("003", "mustard_bottle", "ketchup_bottle", S, "", "the catalog's mustard bottle is unseen"),
    ("004", "potted_meat_can", "cracker_box", S, "", "food package"),
    ("005", "banana", "banana", A, "banana", ""),
    ("006", "bowl", "lunch_box", S, "", "catalog bowls are unseen; keeps 'container'"),
    ("007", "mug", "red_mug", A, "red mug", "also answers 'cup' here"),
    ("008", "power_drill", "power_drill", A, "power drill", ""),
    ("009", "scissors", "scissors", A, "", ""),
    ("010", "chips_can", "ketchup_bottle", S, "", "tall food package"),
    ("011", "strawberry", "strawberry", A, "strawberry", ""),
    ("012", "apple", "red_apple", A, "apple", ""),
    ("013", "lemon", "lemon", A, "lemon", ""),
    ("014", "peach", "peach", A, "peach", ""),
    ("015", "pear", "pear", A, "pear", ""),
    ("016", "orange", "orange", A, "orange", ""),
    ("017", "plum", "plum", A, "", ""),
    ("018", "knife", "knife", A, "knife", ""),
    ("019", "phillips_screwdriver", "phillips_screwdriver", A, "", ""),
    ("020", "flat_screwdriver", "flat_screwdriver", A, "flat screwdriver", ""),
    ("021", "racquetball", "racquetball", A, "racquetball", ""),
    ("022", "b_cups", "green_cup", A, "cup", "plastic cup"),
    ("023", "d_cups", "paper_cup", A, "", ""),
    ("024", "a_toy_airplane", "toy_airplane", A, "toy airplane", ""),
    ("025", "c_toy_airplane", "blue_cylinder_block", S, "", "toy-airplane part; keeps 'toy'"),
    ("026", "d_toy_airplane", "blue_block", S, "", "toy-airplane part; keeps 'toy'"),
    ("027", "f_toy_airplane", "green_block", S, "", "toy-airplane part; keeps 'toy'"),
    ("028", "h_toy_airplane", "yellow_block", S, "", "toy-airplane part; keeps 'toy', 'yellow'"),
    ("029", "i_toy_airplane", "green_triangle_block", S, "", "toy-airplane part; keeps 'toy'"),
    ("030", "j_toy_airplane", "orange_bar_block", S, "", "toy-airplane part; keeps 'toy'"),
    ("031", "k_toy_airplane", "yellow_block", S, "", "toy-airplane part; keeps 'toy', 'yellow'"),
    ("032", "padlock", "tape_measure", S, "", "small heavy hand-sized object"),
    ("033", "dragon", "rubber_duck", S, "", "figurine"),
    ("034", "secret_repair", "glue_stick", S, "", "small cosmetics tube"),
    ("035", "jvr_cleaning_foam", "ketchup_bottle", S, "", "bottle"),
    ("036", "dabao_wash_soup", "ketchup_bottle", S, "", "bottle"),
    ("037", "nzskincare_mouth_rinse", "ketchup_bottle", S, "", "bottle"),
    ("038", "dabao_sod", "glue_stick", S, "dabao sod", "small cosmetics bottle"),
    ("039", "soap_box", "tape_measure", S, "", "small box"),
    ("040", "kispa_cleanser", "ketchup_bottle", S, "", "bottle"),
    ("041", "darlie_toothpaste", "toothpaste", A, "toothpaste", ""),
    ("042", "nivea_men_oil_control", "glue_stick", S, "", "small cosmetics tube"),
    ("043", "baoke_marker", "blue_pen", S, "", "marker; catalog markers are unseen"),
    ("044", "hosjam", "puzzle_cube", S, "", "small object of unknown kind"),
    ("045", "pitcher_cap", "computer_mouse", S, "", "hand-sized lid"),
    ("046", "dish", "lunch_box", S, "", "flat dish"),
    ("047", "white_mouse", "computer_mouse", A, "", ""),
    ("048", "camel", "rubber_duck", S, "", "figurine"),
    ("049", "deer", "rubber_duck", S, "", "figurine"),
    ("050", "zebra", "rubber_duck", S, "", "figurine"),
    ("051", "large_elephant", "rubber_duck", S, "", "figurine"),
    ("052", "rhinocero", "rubber_duck", S, "", "figurine"),
    ("053", "small_elephant", "rubber_duck", S, "", "figurine"),
    ("054", "monkey", "rubber_duck", S, "", "figurine"),
    ("055", "giraffe", "rubber_duck", S, "", "figurine"),
    ("056", "gorilla", "rubber_duck", S, "", "figurine"),
    ("057", "weiquan", "juice_bottle", S, "", "bottled drink; VLG's only 'drink' object"),
    ("058", "darlie_box", "stapler", S, "darlie box", "toothpaste box; the toothpaste label stays unique"),
    ("059", "soap", "eraser", S, "", "small bar"),
    ("060", "black_mouse", "computer_mouse", A, "", ""),
    ("061", "dabao_facewash", "phone", S, "dabao facewash", "flat tube"),
    ("062", "pantene", "ketchup_bottle", S, "pantene", "shampoo bottle"),
    ("063", "head_shoulders_supreme", "ketchup_bottle", S, "", "shampoo bottle"),
    ("064", "thera_med", "toothpaste", A, "", "toothpaste brand"),
    ("065", "dove", "eraser", S, "", "small bar"),
    ("066", "head_shoulders_care", "ketchup_bottle", S, "head shoulders", "shampoo bottle"),
    ("067", "lion", "rubber_duck", S, "", "figurine"),
    ("068", "coconut_juice_box", "juice_box", A, "", ""),
    ("069", "hippo", "rubber_duck", S, "", "figurine"),
    ("070", "tape", "tape", A, "tape", "also answers 'round' here"),
    ("071", "rubiks_cube", "puzzle_cube", A, "", ""),
    ("072", "peeler_cover", "eraser", S, "", "small plastic part"),
    ("073", "peeler", "spoon", S, "", "kitchen utensil"),
    ("074", "ice_cube_mould", "phone", S, "", "flat tray"),
    ("075", "bar_clamp", "orange_bar_block", S, "", "VLG counts it as a toy"),
    ("076", "climbing_hold", "green_triangle_block", S, "", "VLG counts it as a toy"),
    ("077", "endstop_holder", "blue_block", S, "", "VLG counts it as a toy"),
    ("078", "gearbox", "dice", S, "", "VLG counts it as a toy"),
    ("079", "mount1", "green_block", S, "", "VLG counts it as a toy"),
    ("080", "mount2", "blue_block", S, "", "VLG counts it as a toy"),
    ("081", "nozzle", "blue_cylinder_block", S, "", "VLG counts it as a toy"),
    ("082", "part1", "puzzle_cube", S, "", "VLG counts it as a toy"),
    ("083", "part3", "green_triangle_block", S, "", "VLG counts it as a toy"),
    ("084", "pawn", "blue_cylinder_block", S, "", "VLG counts it as a toy"),
    ("085", "pipe_connector", "green_block", S, "", "VLG counts it as a toy"),
    ("086", "turbine_housing", "dice", S, "", "VLG counts it as a toy"),
    ("087", "vase", "blue_cylinder_block", S, "", "VLG counts it as a toy"),
)

#: GraspNet-1Billion id -> the catalog object that plays it (the one table the loader uses).
VLG_OBJECTS: Mapping[str, VlgObject] = {row[0]: VlgObject(*row) for row in _ROWS}

_ID = re.compile(r"^\d{3}$")


def urdf_stem(reference: str) -> str:
    """A reference's file name without ``.urdf``, whichever separator the file was written with."""
    name = PureWindowsPath(reference).name if "\\" in reference else PurePosixPath(reference).name
    return name[: -len(".urdf")] if name.endswith(".urdf") else name


def vlg_id(reference: str) -> str | None:
    """The GraspNet id a reference names (``assets/simplified_objects/015.urdf`` or ``015``), else None."""
    stem = urdf_stem(reference)
    return stem if _ID.match(stem) else None


def lookup(reference: str) -> VlgObject | None:
    """The table row of the id ``reference`` names, or None (not an id, or an id the table lacks)."""
    key = vlg_id(reference)
    return VLG_OBJECTS.get(key) if key is not None else None


def markdown_table() -> str:
    """The table as Markdown, the form ``docs/testcases.md`` carries."""
    lines = [
        "| id | GraspNet-1Billion name | VLG label | catalog object | kind | note |",
        "|---|---|---|---|---|---|",
    ]
    for o in VLG_OBJECTS.values():
        kind = "stand-in" if o.stand_in else "analogue"
        lines.append(f"| {o.id} | {o.graspnet_name} | {o.vlg_label} | {o.catalog_name} | {kind} | {o.note} |")
    return "\n".join(lines) + "\n"


__all__ = ["VLG_OBJECTS", "VlgObject", "lookup", "markdown_table", "name_key", "vlg_id"]
