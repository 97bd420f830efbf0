"""One process per run folder: a second ``vlgrasp train`` (or ``--resume``) on a folder in use is refused.

Why: two trainings writing one folder interleave their logs and overwrite each other's config, checkpoint
and summary, and both exit 0. The lock is an exclusive ``flock`` on ``<run>/.lock``, which the kernel
releases when its holder exits for any reason (SIGKILL and power cuts included), so a lock left by a dead
process never blocks a new one: the file's contents (pid, host, command, start time) only serve the
message that names the holder. Where ``fcntl`` is missing (Windows), a lock file whose pid no longer
runs is taken over instead.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from vlgrasp_env.atomic import process_running

LOCK_NAME = ".lock"


class RunFolderLocked(RuntimeError):
    """Another process is training in this run folder; the message names it."""


def _holder(path: Path) -> str:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return f"pid {data['pid']} on {data['host']} since {data['started']} ({data['command']})"
    except (OSError, ValueError, KeyError, TypeError):
        return "another process"


def _describe() -> dict[str, Any]:
    return {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "started": time.strftime("%Y-%m-%d %H:%M:%S"),
        "command": " ".join(sys.argv)[:300] or "python",
    }


@contextmanager
def run_folder_lock(run_dir: str | os.PathLike[str]) -> Iterator[None]:
    """Hold ``run_dir``'s lock for the block; :class:`RunFolderLocked` names the holder if it is taken."""
    folder = Path(run_dir)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / LOCK_NAME
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        with _pid_file_lock(path):
            yield
        return
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RunFolderLocked(
                f"{folder} is in use by {_holder(path)}: wait for it to finish or stop it, or train in "
                "another --run-dir"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, (json.dumps(_describe()) + "\n").encode())
        try:
            yield
        finally:
            os.ftruncate(fd, 0)  # an unheld lock names no one
    finally:
        os.close(fd)  # releases the flock


@contextmanager
def _pid_file_lock(path: Path) -> Iterator[None]:  # pragma: no cover - Windows
    for _ in range(2):
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            break
        except FileExistsError:
            try:
                pid = int(json.loads(path.read_text(encoding="utf-8"))["pid"])
            except (OSError, ValueError, KeyError, TypeError):
                pid = -1
            if pid > 0 and process_running(pid):
                raise RunFolderLocked(f"{path.parent} is in use by {_holder(path)}") from None
            path.unlink(missing_ok=True)  # stale: its holder died
    else:
        raise RunFolderLocked(f"{path.parent}: could not take the lock {path}")
    with os.fdopen(fd, "w", encoding="utf-8") as handle:
        handle.write(json.dumps(_describe()) + "\n")
    try:
        yield
    finally:
        path.unlink(missing_ok=True)
