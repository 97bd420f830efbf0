"""Test arrangements: the reader/writer of the arrangement format and the shipped seen/unseen cases.

Format (DESIGN.md §5, the public VLG repository's ``testing_cases/*.txt``)::

    <instruction>
    <indices of the target objects in the list below, space separated>
    <object reference> x y z roll pitch yaw      # one line per object: the drop pose (m, rad)

An object reference is a catalog name, or a path to a URDF (relative paths are taken from the file's
folder) for external object sets. Blank lines and lines starting with ``#`` after the second are ignored.
Objects are dropped in file order, each settled before the next; the shipped cases store settled poses,
lowest first, so that dropping them rebuilds the pile they were generated from.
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

HERE = Path(__file__).parent
SPLITS = ("seen", "unseen")


class TestCaseError(ValueError):
    """A malformed arrangement file; the message starts with ``file:line:``."""

    __test__ = False  # not a pytest test class


@dataclass(frozen=True)
class ArrangedObject:
    reference: str
    pose: Pose


@dataclass(frozen=True)
class TestCase:
    """One arrangement: instruction, target indices into ``objects``, and each object's drop pose."""

    __test__ = False  # not a pytest test class

    instruction: str
    targets: tuple[int, ...]
    objects: tuple[ArrangedObject, ...]
    name: str = ""
    path: Path | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        where = str(self.path or self.name or "test case")
        if not self.instruction.strip():
            raise TestCaseError(f"{where}: the instruction is empty")
        if not self.targets:
            raise TestCaseError(f"{where}: no target index")
        for t in self.targets:
            if not 0 <= t < len(self.objects):
                raise TestCaseError(f"{where}: target index {t} outside [0, {len(self.objects) - 1}]")

    @property
    def target_references(self) -> tuple[str, ...]:
        return tuple(self.objects[i].reference for i in self.targets)

    def keyword(self, catalog: Any) -> tuple[str | None, str | None]:
        """The keyword and keyword type the instruction was made from, if a known template fits it."""
        return parse_keyword(self.instruction, catalog)


def _template_regex(pattern: str) -> re.Pattern[str]:
    body = re.escape(pattern).replace(r"\{keyword\}", "(?P<kw>.+?)").replace(r"\ a\ ", r"\ an?\ ")
    return re.compile(rf"^\s*{body}\s*[.!?]?\s*$", re.IGNORECASE)


def parse_keyword(text: str, catalog: Any) -> tuple[str | None, str | None]:
    """Match ``text`` against the training and novel templates; the keyword must be in the catalog's table."""
    from vlgrasp_env.language import TEMPLATE_SETS, keyword_table

    table = keyword_table(catalog.specs()) if hasattr(catalog, "specs") else {}
    for templates in TEMPLATE_SETS.values():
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


def parse_test_case(text: str, path: Path, catalog: Any = None) -> TestCase:
    """Parse arrangement ``text`` (``path`` only names it in errors and resolves relative URDF paths)."""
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
    objects: list[ArrangedObject] = []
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
        if ref.endswith(".urdf") or "/" in ref:
            file = Path(ref) if Path(ref).is_absolute() else (path.parent / ref)
            if not file.is_file():
                raise _fail(path, number, f"object file {ref!r} does not exist (looked at {file})")
            ref = str(file.resolve())
        elif catalog is not None and ref not in catalog:
            names = list(catalog.names()) if hasattr(catalog, "names") else []
            from difflib import get_close_matches

            close = get_close_matches(ref, names, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise _fail(path, number, f"unknown object {ref!r}{hint}")
        objects.append(ArrangedObject(ref, Pose(*values)))
    if not objects:
        raise _fail(path, len(lines) + 1, "no object lines")
    for t in targets:
        if not 0 <= t < len(objects):
            raise _fail(path, 2, f"target index {t} is outside the valid range [0, {len(objects) - 1}]")
    return TestCase(instruction, targets, tuple(objects), name=path.stem, path=path)


def load_test_case(path: str | os.PathLike[str], catalog: Any = None) -> TestCase:
    """Read one arrangement file; errors name the file and the line."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TestCaseError(f"{p}: no such arrangement file") from None
    except UnicodeDecodeError as exc:
        raise TestCaseError(f"{p}: not UTF-8 text ({exc})") from None
    return parse_test_case(text, p, catalog)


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
    """The shipped arrangement files of ``split`` ("seen" or "unseen"), sorted by name."""
    if split not in SPLITS:
        raise ValueError(f"split {split!r} is not one of {SPLITS}")
    return sorted((HERE / split).glob("*.txt"))


def load_split(split: str, catalog: Any = None) -> list[TestCase]:
    return [load_test_case(p, catalog) for p in list_test_cases(split)]


def make_test_case(
    instruction: str, targets: Iterable[int], objects: Iterable[tuple[str, Pose]], name: str = ""
) -> TestCase:
    return TestCase(instruction, tuple(targets), tuple(ArrangedObject(r, p) for r, p in objects), name=name)


__all__ = [
    "ArrangedObject",
    "TestCase",
    "TestCaseError",
    "format_test_case",
    "list_test_cases",
    "load_split",
    "load_test_case",
    "make_test_case",
    "parse_keyword",
    "parse_test_case",
    "save_test_case",
]
