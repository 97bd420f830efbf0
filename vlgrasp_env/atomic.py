"""Atomic file writes: a reader, or a crash, never leaves a half-written checkpoint, result or asset.

Everything the project writes goes through :func:`atomic_path`: the writer fills a temporary file in the
target's own folder (same file system, so the final ``os.replace`` is atomic), and the target appears only
once the writer has finished without an exception.

A process killed mid-write (SIGKILL, power cut) cannot delete its temporary file, which may be as large as
the target. Temporary names carry the writer's process id (``.NAME.<pid>.XXXXXXXX.tmp``), so the next write
into that folder removes those whose writer is no longer running; a live writer's file is never touched.
"""

from __future__ import annotations

import errno
import json
import math
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np


@contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``, on failure it is deleted.

    ``suffix`` lets writers that pick a format from the file name (imageio, ``np.savez``) see the right one.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_orphaned_temps(target.parent)
    handle, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.{os.getpid()}.", suffix=suffix)
    os.close(handle)
    temp = Path(name)
    try:
        try:
            yield temp
            os.chmod(temp, 0o644)  # mkstemp makes 0600 files; results and assets are meant to be shared
            _fsync(
                temp
            )  # the bytes reach the disk before the name points at them (a power cut keeps the old)
        except Exception as error:
            full = _disk_full(target.parent, error)
            if full is not None:
                raise full from error
            raise
        os.replace(temp, target)
        _fsync(target.parent)
    finally:
        temp.unlink(missing_ok=True)


class DiskFullError(OSError):
    """A write failed because the disk is full; the previous file, if any, is kept."""


#: Below this many free bytes a failed write is reported as a full disk (writers such as torch.save
#: report it in their own words, e.g. "unexpected pos", rather than as ENOSPC).
_NEARLY_FULL = 1 << 20


def _disk_full(folder: Path, error: BaseException) -> DiskFullError | None:
    """A :class:`DiskFullError` naming ``folder`` when ``error`` came from a full disk, else None."""
    nospace = isinstance(error, OSError) and error.errno == errno.ENOSPC
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        free = None
    if not nospace and (free is None or free >= _NEARLY_FULL):
        return None
    left = "" if free is None else f" ({free} bytes free)"
    return DiskFullError(
        errno.ENOSPC,
        f"no space left on the disk of {folder}{left}: the write failed ({type(error).__name__}: "
        f"{str(error)[:120]}) and the previous file is kept; free some space and run again (a training "
        "run continues with --resume)",
    )


#: ``.NAME.<pid>.<8 random characters from mkstemp><suffix>``: a temporary file of :func:`atomic_path`.
_TEMP_NAME = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.[a-z0-9_]{8}(?:\.[^/]*)?$")


def process_running(pid: int) -> bool:
    """Whether a process with this id exists (one we may not signal exists too)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def remove_orphaned_temps(folder: str | os.PathLike[str]) -> list[Path]:
    """Delete the temporary files in ``folder`` left by writers that were killed; returns what went.

    Only names of :func:`atomic_path`'s pattern are considered, and only those whose process id no longer
    runs on this machine: another process writing into the folder at the same time keeps its file.
    """
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        match = _TEMP_NAME.match(entry.name)
        if match is None or process_running(int(match["pid"])) or not entry.is_file(follow_symlinks=False):
            continue
        try:
            os.unlink(entry.path)
        except OSError:
            continue  # another writer's cleanup won the race, or the folder is read-only
        removed.append(Path(entry.path))
    return removed


def _fsync(path: Path) -> None:
    """Flush a file (or a folder's entry list) to disk; folders cannot be opened on some platforms."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    with atomic_path(path) as temp:
        temp.write_text(text, encoding="utf-8")
    return Path(path)


def strict_json_value(data: Any) -> Any:
    """``data`` with every NaN or infinite float (numpy scalars included) replaced by ``None``.

    Python's ``json`` writes them as bare ``NaN`` / ``Infinity``, which strict parsers (JavaScript, jq,
    most other languages) reject; ``null`` is what JSON has for "no number". Dicts, lists, tuples and numpy
    arrays are walked; other objects are returned unchanged for :func:`json.dumps` to judge.
    """
    if isinstance(data, bool | int | str) or data is None:
        return data
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {key: strict_json_value(value) for key, value in data.items()}
    if isinstance(data, list | tuple):
        return [strict_json_value(value) for value in data]
    if isinstance(data, np.generic | np.ndarray):
        return strict_json_value(data.tolist())
    return data


def write_json_atomic(path: str | os.PathLike[str], data: Any, **dump_kwargs: Any) -> Path:
    """Strict JSON with a trailing newline: NaN and infinities become ``null`` (see
    :func:`strict_json_value`). ``dump_kwargs`` go to :func:`json.dumps` (default: indent=2); ``allow_nan``
    is always False, so nothing a strict parser would reject can be written.
    """
    dump_kwargs.setdefault("indent", 2)
    dump_kwargs["allow_nan"] = False
    return write_text_atomic(path, json.dumps(strict_json_value(data), **dump_kwargs) + "\n")
