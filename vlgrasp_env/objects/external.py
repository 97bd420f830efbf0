"""External catalogs: a folder of URDFs described by a JSON metadata file (format in docs/objects.md).

Only the name, URDF path, split and label phrases are required; mass, friction and extents are read from
the URDF with PyBullet when the file does not give them. Every problem is reported with the file, the
object (index and name) and the field, so a hand-written file is quick to fix.

Each URDF is parsed (XML with a ``<robot>`` root, every mesh file present) and loaded once with PyBullet
while the catalog is built: a broken file fails here, naming it, instead of failing every later reset.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ElementTree
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from vlgrasp_env.objects.spec import SPLITS, ObjectSpec
from vlgrasp_env.sim import data_path

REQUIRED = ("name", "urdf", "split", "labels")
WORD_LISTS = ("labels", "general_labels", "colors", "shapes", "functions")
NUMBERS = ("mass", "friction", "rolling_friction", "spinning_friction")
OPTIONAL = ("general_labels", "colors", "shapes", "functions", *NUMBERS, "extents", "concave")
FIELDS = (*REQUIRED, *OPTIONAL)


class MetadataError(ValueError):
    """A metadata file that cannot be used; the message names the file, object and field."""


def _where(path: Path, index: int | None = None, name: object = None, field: str | None = None) -> str:
    out = str(path)
    if index is not None:
        out += f": objects[{index}]"
        if isinstance(name, str):
            out += f" ({name!r})"
    if field is not None:
        out += f": field {field!r}"
    return out


def _words(value: Any, where: str, required: bool) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(w, str) and w.strip() for w in value):
        raise MetadataError(f"{where} must be a list of non-empty strings, got {value!r}")
    if required and not value:
        raise MetadataError(f"{where} must name at least one label phrase")
    return tuple(w.strip() for w in value)


def _number(value: Any, where: str, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MetadataError(f"{where} must be a number, got {value!r}")
    if not lo <= float(value) <= hi:
        raise MetadataError(f"{where} = {value} is outside the valid range [{lo}, {hi}]")
    return float(value)


_RANGES = {"mass": (1e-4, 50.0), "friction": (1e-3, 5.0), "rolling_friction": (0.0, 1.0),
           "spinning_friction": (0.0, 1.0)}  # fmt: skip


def _check_urdf(urdf: Path, where: str) -> None:
    """The URDF is XML with a ``<robot>`` root and every mesh it names exists, next to it or in PyBullet's
    data folder, as PyBullet looks for it (its own error for either problem names no file)."""
    try:
        root = ElementTree.parse(urdf).getroot()
    except ElementTree.ParseError as exc:
        raise MetadataError(f"{where}: {urdf} is not a valid XML (URDF) file: {exc}") from exc
    except OSError as exc:
        raise MetadataError(f"{where}: cannot read {urdf} ({exc.strerror})") from exc
    if root.tag != "robot":
        raise MetadataError(f"{where}: {urdf} is not a URDF: its root element is <{root.tag}>, not <robot>")
    if root.find("link") is None:
        raise MetadataError(f"{where}: {urdf} has no <link> element")
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename", "")
        if not filename:
            raise MetadataError(f"{where}: {urdf} has a <mesh> without a filename")
        relative = filename.removeprefix("package://").removeprefix("file://")
        mesh_path = Path(relative) if Path(relative).is_absolute() else urdf.parent / relative
        if not mesh_path.is_file() and not (data_path() / relative).is_file():
            raise MetadataError(
                f"{where}: {urdf} names the mesh {filename!r}, but {mesh_path} does not exist; add the "
                "file or fix the path (relative to the URDF's folder)"
            )


def _urdf_physics(urdf: Path) -> tuple[float, float, tuple[float, float, float]]:
    """Mass, lateral friction and AABB extents (PyBullet's, collision margin included) of a URDF."""
    from vlgrasp_env.sim import Sim

    sim = Sim()
    try:
        bullet = sim.bullet
        body = bullet.loadURDF(str(urdf))
        info = bullet.getDynamicsInfo(body, -1)
        lo, hi = bullet.getAABB(body, -1)
        extents = (hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2])
        return float(info[0]), float(info[1]), (float(extents[0]), float(extents[1]), float(extents[2]))
    finally:
        sim.close()


def _parse_object(entry: Any, index: int, folder: Path, path: Path) -> tuple[ObjectSpec, Path]:
    if not isinstance(entry, Mapping):
        raise MetadataError(f"{_where(path, index)} must be an object with fields {list(REQUIRED)}")
    name = entry.get("name")
    for field in REQUIRED:
        if field not in entry:
            raise MetadataError(f"{_where(path, index, name, field)} is missing (required: {list(REQUIRED)})")
    unknown = sorted(set(entry) - set(FIELDS))
    if unknown:
        raise MetadataError(
            f"{_where(path, index, name, unknown[0])} is not a known field; valid: {list(FIELDS)}"
        )
    if not isinstance(name, str) or not name.strip():
        raise MetadataError(f"{_where(path, index, None, 'name')} must be a non-empty string, got {name!r}")
    if entry["split"] not in SPLITS:
        raise MetadataError(
            f"{_where(path, index, name, 'split')} = {entry['split']!r} must be one of {SPLITS}"
        )
    urdf_field = entry["urdf"]
    if not isinstance(urdf_field, str) or not urdf_field:
        raise MetadataError(f"{_where(path, index, name, 'urdf')} must be a path string, got {urdf_field!r}")
    urdf = (folder / urdf_field).resolve()
    if not urdf.is_file():
        raise MetadataError(f"{_where(path, index, name, 'urdf')}: file {urdf} does not exist")
    words = {
        f: _words(entry.get(f, []), _where(path, index, name, f), required=f == "labels") for f in WORD_LISTS
    }
    numbers = {f: _number(entry[f], _where(path, index, name, f), *_RANGES[f]) for f in NUMBERS if f in entry}
    extents = entry.get("extents")
    if extents is not None:
        where = _where(path, index, name, "extents")
        if not isinstance(extents, list) or len(extents) != 3:
            raise MetadataError(f"{where} must be a list of 3 lengths in metres, got {extents!r}")
        extents = tuple(_number(v, where, 1e-4, 2.0) for v in extents)
    concave = entry.get("concave", False)
    if not isinstance(concave, bool):
        raise MetadataError(f"{_where(path, index, name, 'concave')} must be true or false, got {concave!r}")
    _check_urdf(urdf, _where(path, index, name, "urdf"))
    try:  # loaded even when the metadata gives the physics: scenes load it the same way later
        mass, friction, aabb = _urdf_physics(urdf)
    except Exception as exc:  # PyBullet raises a bare error for unreadable files
        raise MetadataError(
            f"{_where(path, index, name, 'urdf')}: PyBullet cannot load {urdf}: {exc}"
        ) from exc
    if "mass" not in numbers or "friction" not in numbers or extents is None:
        numbers.setdefault("mass", mass)
        numbers.setdefault("friction", friction)
        extents = extents or aabb
    spec = ObjectSpec(
        name=name,
        split=entry["split"],
        labels=words["labels"],
        general_labels=words["general_labels"],
        colors=words["colors"],
        shapes=words["shapes"],
        functions=words["functions"],
        mass=numbers["mass"],
        friction=numbers["friction"],
        extents=(float(extents[0]), float(extents[1]), float(extents[2])),
        rolling_friction=numbers.get("rolling_friction", 0.0),
        spinning_friction=numbers.get("spinning_friction", 0.0),
        concave=concave,
    )
    return spec, urdf


def load_external(folder: Path, labels_file: Path) -> tuple[dict[str, ObjectSpec], Callable[[str], Path]]:
    """Read the metadata file and check every entry (URDF paths are relative to ``folder``): the specs and
    the resolver of :meth:`~vlgrasp_env.objects.catalog.ObjectCatalog.from_directory`."""
    if not folder.is_dir():
        raise MetadataError(f"{folder}: object folder does not exist")
    try:
        text = labels_file.read_text(encoding="utf-8")
    except OSError as exc:
        raise MetadataError(f"{labels_file}: cannot read metadata file ({exc.strerror})") from exc
    except UnicodeDecodeError as exc:
        raise MetadataError(
            f"{labels_file}: not a UTF-8 text file (byte {exc.start}); the metadata file must be JSON text"
        ) from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MetadataError(
            f"{labels_file}: line {exc.lineno}, column {exc.colno}: invalid JSON ({exc.msg})"
        ) from exc
    if not isinstance(data, Mapping) or not isinstance(data.get("objects"), list):
        raise MetadataError(f"{labels_file}: field 'objects' must be a list of objects at the top level")
    specs: dict[str, ObjectSpec] = {}
    paths: dict[str, Path] = {}
    for index, entry in enumerate(data["objects"]):
        spec, urdf = _parse_object(entry, index, folder, labels_file)
        if spec.name in specs:
            raise MetadataError(f"{_where(labels_file, index, spec.name, 'name')} is a duplicate name")
        specs[spec.name] = spec
        paths[spec.name] = urdf
    if not specs:
        raise MetadataError(f"{labels_file}: field 'objects' is empty")
    return specs, paths.__getitem__
