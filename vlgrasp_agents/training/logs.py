"""A run folder's CSV logs: their columns, and reading them when a crash may have cut the last row.

``episodes.csv`` has one row per episode and ``validation.csv`` one per validation; both are appended a row
at a time, so a process killed mid-write leaves a last row without its newline. :func:`read_log` returns
the whole rows and says which lines were not whole, so resume (which must find every row its checkpoint
has written) and plotting (which draws what is whole) each decide what that means. Torch-free.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

EPISODE_COLUMNS = (
    "episode",
    "stage",
    "seed",
    "instruction",
    "keyword",
    "keyword_type",
    "grasps",
    "reward",
    "success",
    "timesteps",
)
VALIDATION_COLUMNS = ("episode", "timesteps", "success_rate", "motion_number", "scenes")


class RunLogError(ValueError):
    """A run's log is missing, not text, or not the log it should be; the message names the file."""


@dataclass
class RunLog:
    """The whole rows of a log (column -> text) and the line numbers of rows that were not whole."""

    rows: list[dict[str, str]] = field(default_factory=list)
    broken_lines: list[int] = field(default_factory=list)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return text == ""  # an empty cell: no value (motion_number of a validation without successes)
    return True


def read_log(path: Path, columns: tuple[str, ...], numeric: tuple[str, ...] = ("episode",)) -> RunLog:
    """Read a run log; a row is whole when it ends with a newline, has every column and its ``numeric``
    columns parse as numbers. :class:`RunLogError` when the file is missing, not UTF-8 or its header
    lacks one of ``columns`` (a header may hold more: rows keep every column it names)."""
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise RunLogError(f"{path} is missing: the run's log is gone; restore it or start anew") from None
    except UnicodeDecodeError as error:
        raise RunLogError(f"{path} is not UTF-8 text ({error}); restore it or start a new run") from None
    lines = text.splitlines(keepends=True)
    header = next(csv.reader(lines[:1]), [])
    lacking = [name for name in columns if name not in header]
    if lacking:
        raise RunLogError(f"{path} has no column(s) {', '.join(lacking)} in its header; restore it")
    log = RunLog()
    for number, line in enumerate(lines[1:], start=2):
        cells = next(csv.reader([line]), [])
        row = dict(zip(header, cells, strict=False))
        whole = line.endswith("\n") and len(cells) == len(header)
        if whole and all(_is_number(row[name]) for name in numeric) and row["episode"].isdigit():
            log.rows.append(row)
        else:
            log.broken_lines.append(number)
    return log
