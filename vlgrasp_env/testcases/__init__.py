"""Test arrangements: the reader/writer of the arrangement format and the shipped seen/unseen cases.

Format (the public VLG repository's ``testing_cases/*.txt``; docs/testcases.md)::

    <instruction>
    <indices of the target objects in the list below, space separated>
    <object reference> x y z roll pitch yaw      # one line per object: the drop pose (m, rad)

An object reference is a catalog name, a path to a URDF for external object sets, a GraspNet-1Billion
object id as the paper's files write it (``assets/simplified_objects/015.urdf``, or just ``015``), or one
of ThinkGrasp's unseen object files (``assets/unseen_objects_40/017_softball.urdf``, or ``017_softball``).
Paths are looked up under ``assets`` when one is given (the public references start with ``assets/``, so
both the folder holding ``simplified_objects/`` or ``unseen_objects_40/`` and its parent work), then next
to the file. A path that exists nowhere but names an id or a ThinkGrasp file is played by its catalog
object from ``vlg_ids.VLG_OBJECTS`` or ``thinkgrasp_ids.THINKGRASP_OBJECTS``; the loaded objects keep the
reference as written (``ArrangedObject.source``) and say whether they are stand-ins. Every reference that
resolves to nothing is reported in one error, with its line.

Blank lines and lines starting with ``#`` after the second are ignored. Poses must lie on the table
(``DEFAULT_WORKSPACE``, with ``POSE_MARGIN`` of slack in x and y for settled poses near the edge), target
indices must be distinct, and a file holds at most ``MAX_OBJECTS`` objects, the environment's limit.
Objects are dropped in file order, each settled before the next; the shipped cases store settled poses,
lowest first, so that dropping them rebuilds the pile they were generated from.

Size: the parser of one file format, its error messages and its writer stay together.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vlgrasp_env.atomic import write_text_atomic
from vlgrasp_env.scene import Pose
from vlgrasp_env.testcases import thinkgrasp_ids, vlg_ids
from vlgrasp_env.testcases.thinkgrasp_ids import ThinkGraspObject, thinkgrasp_stem
from vlgrasp_env.testcases.vlg_ids import VlgObject, name_key, vlg_id
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace

HERE = Path(__file__).parent
SPLITS = ("seen", "unseen")
#: Folders of shipped arrangements: the paper's two splits, and heavy clutter (30 seen objects, beyond the
#: paper; played with a budget of ``HEAVY_MAX_GRASPS`` grasps).
CASE_SETS = (*SPLITS, "heavy")
HEAVY_MAX_GRASPS = 50
#: An arrangement of this many objects or more is heavy clutter, played with ``HEAVY_MAX_GRASPS`` grasps.
HEAVY_OBJECTS = 30
#: The most objects one arrangement may hold: ``reset(options={"num_objects": n})`` accepts 1 to 40.
MAX_OBJECTS = 40
#: Slack (m) beyond the workspace's x/y limits for saved poses: a settled pile can rest on the very edge.
POSE_MARGIN = 0.01


class TestCaseError(ValueError):
    """A malformed arrangement file; the message starts with ``file:line:``."""

    __test__ = False  # not a pytest test class


@dataclass(frozen=True)
class ArrangedObject:
    """One object line: what to load (catalog name or URDF path) and its drop pose."""

    reference: str
    pose: Pose
    #: The reference as the file wrote it, when the VLG id table replaced it ("" otherwise).
    source: str = field(default="", compare=False)
    #: True when ``reference`` only has the size of the object the file names (the id table had no analogue).
    stand_in: bool = field(default=False, compare=False)


@dataclass(frozen=True)
class TestCase:
    """One arrangement: instruction, target indices into ``objects``, and each object's drop pose."""

    __test__ = False  # not a pytest test class

    instruction: str
    targets: tuple[int, ...]
    objects: tuple[ArrangedObject, ...]
    name: str = ""
    path: Path | None = field(default=None, compare=False)
    #: The file's instruction: differs from ``instruction`` when loading rewrote it for the id table's
    #: objects, equal to it otherwise (left empty, it is set to ``instruction``).
    original_instruction: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        # a case built in code gets the checks a file gets: what fails here would give an unwinnable episode
        where = str(self.path or self.name or "test case")
        if not self.instruction.strip():
            raise TestCaseError(f"{where}: the instruction is empty")
        if not self.original_instruction:
            object.__setattr__(self, "original_instruction", self.instruction)
        if not self.objects:
            raise TestCaseError(f"{where}: no objects")
        if len(self.objects) > MAX_OBJECTS:
            raise TestCaseError(
                f"{where}: {len(self.objects)} objects, more than {MAX_OBJECTS}, the most an environment "
                "scene holds"
            )
        for index, obj in enumerate(self.objects):
            values = [float(v) for v in (*obj.pose.position, obj.pose.roll, obj.pose.pitch, obj.pose.yaw)]
            if not all(math.isfinite(v) for v in values):
                raise TestCaseError(
                    f"{where}: object {index} ({obj.reference!r}) has a non-finite pose {values}"
                )
        if not self.targets:
            raise TestCaseError(f"{where}: no target index")
        twice = sorted({t for t in self.targets if self.targets.count(t) > 1})
        if twice:
            raise TestCaseError(f"{where}: target indices {twice} are listed more than once")
        for t in self.targets:
            if not 0 <= t < len(self.objects):
                raise TestCaseError(f"{where}: target index {t} outside [0, {len(self.objects) - 1}]")

    def check_poses(self, workspace: Workspace = DEFAULT_WORKSPACE) -> None:
        """Raise :class:`TestCaseError` if a drop pose lies off ``workspace``'s table, under or above it."""
        where = str(self.path or self.name or "test case")
        for index, obj in enumerate(self.objects):
            problem = _pose_problem(obj.reference, [obj.pose.x, obj.pose.y, obj.pose.z], workspace)
            if problem is not None:
                raise TestCaseError(f"{where}: object {index}: {problem}")

    @property
    def target_references(self) -> tuple[str, ...]:
        return tuple(self.objects[i].reference for i in self.targets)

    @property
    def stand_ins(self) -> tuple[int, ...]:
        """Indices of the objects played by a stand-in of similar size rather than an analogue."""
        return tuple(i for i, obj in enumerate(self.objects) if obj.stand_in)

    def keyword(self, catalog: Any) -> tuple[str | None, str | None]:
        """The keyword and keyword type the instruction was made from, if a known template fits it."""
        return parse_keyword(self.instruction, catalog)

    def keyword_objects(self, catalog: Any) -> tuple[int, ...]:
        """Indices of the catalog objects that satisfy the instruction's keyword.

        Equal to ``targets`` when the arrangement is unambiguous; an extra index is an object that answers
        the instruction too but does not count as a success.
        """
        from vlgrasp_env.language import satisfies

        keyword, kind = self.keyword(catalog)
        if keyword is None or kind is None:
            return ()
        return tuple(
            i
            for i, obj in enumerate(self.objects)
            if obj.reference in catalog and satisfies(catalog[obj.reference], keyword, kind)
        )


#: A row of either id table: what the loader reads of it.
TableRow = VlgObject | ThinkGraspObject


def table_lookup(reference: str) -> TableRow | None:
    """The id-table row a reference names: a GraspNet-1Billion id (VLG's files) or a ThinkGrasp file."""
    return vlg_ids.lookup(reference) or thinkgrasp_ids.lookup(reference)


def _table_file(row: TableRow) -> str:
    return thinkgrasp_ids.TABLE if isinstance(row, ThinkGraspObject) else "vlgrasp_env/testcases/vlg_ids.py"


def grasp_budget(case: TestCase) -> int | None:
    """The grasp budget a case is played with: ``HEAVY_MAX_GRASPS`` for heavy clutter (``HEAVY_OBJECTS``
    objects or more), else None (the env's test-case budget, 8)."""
    return HEAVY_MAX_GRASPS if len(case.objects) >= HEAVY_OBJECTS else None


def _template_regex(pattern: str) -> re.Pattern[str]:
    body = re.escape(pattern).replace(r"\{keyword\}", "(?P<kw>.+?)").replace(r"\ a\ ", r"\ an?\ ")
    return re.compile(rf"^\s*{body}\s*[.!?]?\s*$", re.IGNORECASE)


def file_templates() -> tuple[Any, ...]:
    """Phrasings that public arrangement files use and no template of ours has: ThinkGrasp's "grasp a
    ball" asks for a general label without the "object" of "grasp a {keyword} object". They are only read,
    never sampled, so training and the novel-template test do not change."""
    from vlgrasp_env.language import Template

    return (Template("grasp a {keyword}", ("label", "general_label")),)


def parse_keyword(text: str, catalog: Any) -> tuple[str | None, str | None]:
    """Match ``text`` against the training and novel templates, then ``file_templates()``; the keyword must
    be in the catalog's table."""
    from vlgrasp_env.language import TEMPLATE_SETS, keyword_table

    table = keyword_table(catalog.specs()) if hasattr(catalog, "specs") else {}
    for templates in (*TEMPLATE_SETS.values(), file_templates()):
        for template in templates:
            match = _template_regex(template.pattern).match(text)
            if not match:
                continue
            kw = match.group("kw").strip()
            for kind in template.keyword_types:
                if kw in table.get(kind, ()):
                    return kw, kind
    return None, None


def _fail(path: Path, line: int, message: str) -> TestCaseError:
    return TestCaseError(f"{path}:{line}: {message}")


def _pose_problem(ref: str, values: list[float], ws: Workspace) -> str | None:
    """What makes a drop pose unable to give a winnable episode (off the table, under it, far above it),
    or None."""
    x, y, z = values[:3]
    if z < ws.z[0]:
        return f"{ref!r} at z = {z:.4f} m is below the table top (z >= {ws.z[0]} m)"
    if z > ws.z[1]:
        return f"{ref!r} at z = {z:.4f} m is above the workspace (z <= {ws.z[1]} m)"
    m = POSE_MARGIN
    if not (ws.x[0] - m <= x <= ws.x[1] + m and ws.y[0] - m <= y <= ws.y[1] + m):
        return (
            f"{ref!r} at (x, y) = ({x:.4f}, {y:.4f}) m lies off the table: the workspace is x in "
            f"[{ws.x[0]}, {ws.x[1]}], y in [{ws.y[0]}, {ws.y[1]}] m, plus {m} m"
        )
    return None


def _candidates(ref: str, path: Path, assets: Path | None) -> list[Path]:
    """Where a URDF reference may live: under ``assets`` (without its first folder, since the paper writes
    ``assets/...``; as written; from the folder's parent), then next to the arrangement file."""
    p = Path(ref)
    if p.is_absolute():
        return [p]
    out = []
    if assets is not None:
        if len(p.parts) > 1:
            out.append(assets.joinpath(*p.parts[1:]))
        out += [assets / p, assets.parent / p]
    out.append(path.parent / p)
    return list(dict.fromkeys(out))


def _from_table(row: TableRow, ref: str, pose: Pose, catalog: Any) -> ArrangedObject | str:
    if catalog is not None and row.catalog_name not in catalog:
        return (
            f"{row.title()} maps to {row.catalog_name!r}, which the catalog does not hold; give the default "
            f"catalog, or change its row in {_table_file(row)}"
        )
    return ArrangedObject(row.catalog_name, pose, source=ref, stand_in=row.stand_in)


def _unmapped(ref: str) -> str:
    """Why a public file's reference has no catalog object, and the fix ("" for other references)."""
    if vlg_id(ref) is not None:
        return f"; VLG id {vlg_id(ref)} is not in the id table (vlgrasp_env/testcases/vlg_ids.py)"
    stem = thinkgrasp_stem(ref)
    if stem is not None:
        return (
            f"; ThinkGrasp object {stem} is not in the name table: add a row naming the catalog object that "
            f"plays it to {thinkgrasp_ids.TABLE}, or pass assets=DIR to load its URDF"
        )
    return ""


def _resolve(ref: str, pose: Pose, path: Path, catalog: Any, assets: Path | None) -> ArrangedObject | str:
    """The object a reference names, or why it names none (a message for the combined error)."""
    if ref.endswith(".urdf") or "/" in ref:
        tried = _candidates(ref, path, assets)
        for file in tried:
            if file.is_file():
                return ArrangedObject(str(file.resolve()), pose)
        row = table_lookup(ref) if assets is None else None
        if row is not None:
            return _from_table(row, ref, pose, catalog)
        message = f"object file {ref!r} does not exist (looked at {', '.join(str(f) for f in tried)})"
        return message + (_unmapped(ref) if assets is None else "")
    if catalog is not None and ref in catalog:
        return ArrangedObject(ref, pose)
    row = table_lookup(ref)
    if row is not None:
        return _from_table(row, ref, pose, catalog)
    if catalog is None:
        return ArrangedObject(ref, pose)
    from difflib import get_close_matches

    names = list(catalog.names()) if hasattr(catalog, "names") else []
    close = get_close_matches(ref, names, n=3)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    return f"unknown object {ref!r}{hint}"


def _missing_error(path: Path, missing: list[tuple[int, str]], assets: Path | None) -> TestCaseError:
    """One error for every reference that resolved to nothing, each line in ``file:line: why`` form."""
    lines = [f"{path}:{number}: {message}" for number, message in missing]
    if len(missing) > 1:
        lines.append(f"{path}: {len(missing)} object references resolve to nothing")
    if assets is not None and any("does not exist" in m for _, m in missing):
        lines.append(f"(assets folder: {assets})")
    else:
        folders = [f for f in ("simplified_objects", "unseen_objects_40") if any(f in m for _, m in missing)]
        if folders:
            held = " or ".join(f"{f}/" for f in folders)
            lines.append(f"(pass assets=DIR, the folder holding {held}, to load the original URDFs)")
    return TestCaseError("\n".join(lines))


def _label_rewrite(instruction: str, rows: list[TableRow], catalog: Any) -> str | None:
    """The instruction with a public file's object name replaced by its catalog object's label.

    "give me the thera_med" names an object the catalog does not know; when every target is that object,
    the scene holds its catalog analogue, so the instruction asks for the analogue by its label.
    """
    from vlgrasp_env.language import TEMPLATE_SETS

    for templates in (*TEMPLATE_SETS.values(), file_templates()):
        for template in templates:
            if "label" not in template.keyword_types:
                continue
            match = _template_regex(template.pattern).match(instruction)
            if not match:
                continue
            key = name_key(match.group("kw"))
            if not all(key in row.names() for row in rows):
                continue
            label = catalog[rows[0].catalog_name].label
            if all(label in catalog[row.catalog_name].labels for row in rows):
                return instruction[: match.start("kw")] + label + instruction[match.end("kw") :]
    return None


def _check_mapped_targets(
    path: Path, instruction: str, targets: tuple[int, ...], objects: list[ArrangedObject], catalog: Any
) -> tuple[str, str]:
    """Targets played by catalog objects must answer the instruction, or the episode is unwinnable.

    Returns the instruction to use and the original one when it had to name the analogue instead.
    """
    from vlgrasp_env.language import satisfies

    original = ""
    keyword, kind = parse_keyword(instruction, catalog)
    if keyword is None:
        rows = [table_lookup(objects[t].source) for t in targets]
        if all(row is not None for row in rows):
            rewritten = _label_rewrite(instruction, [r for r in rows if r is not None], catalog)
            if rewritten is not None:
                original, instruction = instruction, rewritten
                keyword, kind = parse_keyword(instruction, catalog)
    if keyword is None or kind is None:
        raise _fail(
            path,
            1,
            f"no template with a catalog keyword fits the instruction {instruction!r}, so the targets that "
            "an id table maps cannot be checked against it",
        )
    bad = [
        t
        for t in targets
        if objects[t].reference in catalog and not satisfies(catalog[objects[t].reference], keyword, kind)
    ]
    if bad:
        wrong = [f"{t} ({objects[t].source or objects[t].reference} -> {objects[t].reference})" for t in bad]
        tables = sorted({_table_file(r) for t in bad if (r := table_lookup(objects[t].source)) is not None})
        raise _fail(
            path,
            2,
            f"targets {', '.join(wrong)} do not satisfy the {kind} {keyword!r} of {instruction!r}; fix their "
            f"rows in {' or '.join(tables) or 'the id table'}",
        )
    return instruction, original


def parse_test_case(
    text: str,
    path: Path,
    catalog: Any = None,
    assets: str | os.PathLike[str] | None = None,
    workspace: Workspace = DEFAULT_WORKSPACE,
) -> TestCase:
    """Parse arrangement ``text`` (``path`` names it in errors and resolves relative URDF paths).

    ``assets`` is the folder of an external object set such as the paper's ``assets/``; without it,
    GraspNet-1Billion ids and ThinkGrasp files that name no existing file are played by the id tables'
    catalog objects.
    """
    assets_dir = _assets_folder(assets)
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise _fail(path, 1, "line 1 must hold the instruction, found nothing")
    instruction = lines[0].strip()
    bad = sorted({c for c in instruction if not (c.isprintable() and ord(c) < 128)})
    if bad:
        raise _fail(path, 1, f"the instruction holds characters outside printable ASCII: {bad}")
    if len(lines) < 2 or not lines[1].strip():
        raise _fail(path, 2, "line 2 must hold the target indices (integers), found nothing")
    try:
        targets = tuple(int(tok) for tok in lines[1].split())
    except ValueError:
        raise _fail(path, 2, f"target indices must be integers, got {lines[1].strip()!r}") from None
    twice = sorted({t for t in targets if targets.count(t) > 1})
    if twice:
        raise _fail(path, 2, f"target indices {twice} are listed more than once")
    objects: list[ArrangedObject] = []
    missing: list[tuple[int, str]] = []
    for number, raw in enumerate(lines[2:], start=3):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = line.split()
        if len(fields) != 7:
            raise _fail(
                path, number, f"expected '<object> x y z roll pitch yaw' (7 fields), got {len(fields)}"
            )
        ref = fields[0]
        try:
            values = [float(v) for v in fields[1:]]
        except ValueError:
            raise _fail(
                path, number, f"pose of {ref!r} must be 6 numbers, got {' '.join(fields[1:])!r}"
            ) from None
        if not all(math.isfinite(v) for v in values):
            raise _fail(path, number, f"pose of {ref!r} holds a non-finite number")
        problem = _pose_problem(ref, values, workspace)
        if problem is not None:
            raise _fail(path, number, problem)
        if len(objects) == MAX_OBJECTS:
            raise _fail(path, number, f"more than {MAX_OBJECTS} objects, the most an environment scene holds")
        pose = Pose(*values)
        resolved = _resolve(ref, pose, path, catalog, assets_dir)
        if isinstance(resolved, str):
            missing.append((number, resolved))
            resolved = ArrangedObject(ref, pose)
        objects.append(resolved)
    if missing:
        raise _missing_error(path, missing, assets_dir)
    if not objects:
        raise _fail(path, len(lines) + 1, "no object lines")
    for t in targets:
        if not 0 <= t < len(objects):
            raise _fail(path, 2, f"target index {t} is outside the valid range [0, {len(objects) - 1}]")
    original = ""
    if any(objects[t].source for t in targets):
        from vlgrasp_env.objects import ObjectCatalog

        checking = catalog if catalog is not None else ObjectCatalog.default()
        instruction, original = _check_mapped_targets(path, instruction, targets, objects, checking)
    return TestCase(
        instruction, targets, tuple(objects), name=path.stem, path=path, original_instruction=original
    )


def _assets_folder(assets: str | os.PathLike[str] | None) -> Path | None:
    if assets is None:
        return None
    folder = Path(assets)
    if not folder.is_dir():
        raise TestCaseError(f"{folder}: the assets folder does not exist (or is not a folder)")
    return folder


def load_test_case(
    path: str | os.PathLike[str],
    catalog: Any = None,
    assets: str | os.PathLike[str] | None = None,
    workspace: Workspace = DEFAULT_WORKSPACE,
) -> TestCase:
    """Read one arrangement file; errors name the file and the line (``assets``: see ``parse_test_case``)."""
    p = Path(path)
    if p.is_dir():
        raise TestCaseError(f"{p}: is a folder, not an arrangement file (list its cases with glob('*.txt'))")
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TestCaseError(f"{p}: no such arrangement file") from None
    except UnicodeDecodeError as exc:
        raise TestCaseError(f"{p}: not UTF-8 text ({exc})") from None
    except OSError as exc:
        raise TestCaseError(f"{p}: cannot be read ({exc.strerror or exc})") from None
    return parse_test_case(text, p, catalog, assets=assets, workspace=workspace)


def format_test_case(case: TestCase) -> str:
    lines = [case.instruction, " ".join(str(t) for t in case.targets)]
    for obj in case.objects:
        p = obj.pose
        nums = " ".join(f"{v:.6f}" for v in (p.x, p.y, p.z, p.roll, p.pitch, p.yaw))
        lines.append(f"{obj.reference} {nums}")
    return "\n".join(lines) + "\n"


def save_test_case(case: TestCase, path: str | os.PathLike[str]) -> Path:
    """Write ``case`` atomically (temporary file, then rename)."""
    return write_text_atomic(path, format_test_case(case))


def list_test_cases(split: str) -> list[Path]:
    """The shipped arrangement files of ``split`` ("seen", "unseen" or "heavy"), sorted by name."""
    if split not in CASE_SETS:
        raise ValueError(f"split {split!r} is not one of {CASE_SETS}")
    return sorted((HERE / split).glob("*.txt"))


def load_split(split: str, catalog: Any = None) -> list[TestCase]:
    return [load_test_case(p, catalog) for p in list_test_cases(split)]


def make_test_case(
    instruction: str, targets: Iterable[int], objects: Iterable[tuple[str, Pose]], name: str = ""
) -> TestCase:
    return TestCase(instruction, tuple(targets), tuple(ArrangedObject(r, p) for r, p in objects), name=name)


__all__ = [
    "CASE_SETS",
    "HEAVY_MAX_GRASPS",
    "HEAVY_OBJECTS",
    "MAX_OBJECTS",
    "POSE_MARGIN",
    "ArrangedObject",
    "TestCase",
    "TestCaseError",
    "file_templates",
    "format_test_case",
    "grasp_budget",
    "list_test_cases",
    "load_split",
    "load_test_case",
    "make_test_case",
    "parse_keyword",
    "parse_test_case",
    "save_test_case",
    "table_lookup",
]
