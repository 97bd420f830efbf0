"""A digest of everything that decides how an episode plays out: the env's own files and the physics engine.

Results cached per episode (``benchmarks.table1``) are keyed by the policy and by this digest, so a change
to the grasp proposer, the primitive, the objects or the arrangements never serves episodes played on the
old env. It hashes file contents (not timestamps), so a fresh clone of the same commit has the same digest.
"""

from __future__ import annotations

import functools
import hashlib
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
#: Files that do not change behaviour: byte code and the type-checking marker.
IGNORED_SUFFIXES = (".pyc", ".pyo", ".typed")


def _engine_version() -> str:
    try:
        return version("pybullet")
    except PackageNotFoundError:  # a source build of PyBullet: its version is unknown, not absent
        return "unknown"


def tree_fingerprint(folder: Path, salt: str = "") -> str:
    """Hex SHA-256 over ``salt`` and every file under ``folder`` (relative path and contents, sorted)."""
    digest = hashlib.sha256(salt.encode() + b"\n")
    files = sorted(
        p
        for p in folder.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix not in IGNORED_SUFFIXES
    )
    for path in files:
        digest.update(path.relative_to(folder).as_posix().encode() + b"\0")
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


@functools.lru_cache(maxsize=1)
def env_fingerprint() -> str:
    """The env package's :func:`tree_fingerprint`, salted with the PyBullet version."""
    return tree_fingerprint(PACKAGE, f"pybullet {_engine_version()}")
