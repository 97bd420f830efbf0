"""Digests of everything that decides how an episode plays out: the env's own files and the physics engine.

Results cached per episode (``benchmarks.table1``) are keyed by the policy and by the digest of the robot
that played them, so a change to the grasp proposer, the primitive, the objects or the arrangements never
serves episodes played on the old env. Each robot kind's digest leaves out the modules only the other kinds
run (``ROBOT_ONLY``): a change to the UR5e arm replays the UR5e's episodes and keeps the floating
gripper's. It hashes file contents (not timestamps), so a fresh clone of the same commit has the same
digest.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Collection, Mapping
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
#: Files that do not change behaviour: byte code and the type-checking marker.
IGNORED_SUFFIXES = (".pyc", ".pyo", ".typed")
#: This module: it computes the digests and decides nothing about an episode.
SELF = "fingerprint.py"
#: The modules (relative to the package) that only one robot kind runs; every other file is shared.
ROBOT_ONLY: dict[str, tuple[str, ...]] = {
    "floating": ("robots/floating.py",),
    "ur5e": ("robots/ur5e.py",),
}


def _engine_version() -> str:
    try:
        return version("pybullet")
    except PackageNotFoundError:  # a source build of PyBullet: its version is unknown, not absent
        return "unknown"


def tree_fingerprint(
    folder: Path,
    salt: str = "",
    exclude: Collection[str] = (),
    file_digests: Mapping[str, bytes] | None = None,
) -> str:
    """Hex SHA-256 over ``salt`` and every file under ``folder`` (relative path and contents' SHA-256,
    sorted), except those whose relative POSIX path is in ``exclude``; ``file_digests`` gives the
    contents' SHA-256 of files as they were (by relative path) in place of their contents now."""
    given = file_digests or {}
    digest = hashlib.sha256(salt.encode() + b"\n")
    files = sorted(
        p
        for p in folder.rglob("*")
        if p.is_file()
        and "__pycache__" not in p.parts
        and p.suffix not in IGNORED_SUFFIXES
        and p.relative_to(folder).as_posix() not in exclude
    )
    for path in files:
        name = path.relative_to(folder).as_posix()
        digest.update(name.encode() + b"\0")
        digest.update(given[name] if name in given else hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


@functools.cache
def env_fingerprint(robot: str = "floating") -> str:
    """The env package's :func:`tree_fingerprint` as ``robot`` runs it: the shared files and its own
    module, salted with the PyBullet version and the robot's name."""
    if robot not in ROBOT_ONLY:
        raise ValueError(f"unknown robot kind {robot!r}; valid kinds: {', '.join(ROBOT_ONLY)}")
    return tree_fingerprint(PACKAGE, f"pybullet {_engine_version()} robot {robot}", exclude=_left_out(robot))


def _left_out(robot: str) -> set[str]:
    """The files ``robot``'s digest does not cover: this module and the other kinds' own modules."""
    return {SELF} | {path for kind, paths in ROBOT_ONLY.items() if kind != robot for path in paths}


#: The libraries the observation's numbers come from (besides PyBullet, which the env digest names).
NUMERIC_LIBRARIES = ("numpy", "scipy", "open3d", "numba")


def platform_fingerprint() -> str:
    """A short digest of what episodes may still depend on beyond the env's files: the CPU architecture
    and the numerical libraries' versions. Between CPUs of one architecture episodes are identical (the
    observation path avoids CPU-dependent BLAS kernels: :mod:`vlgrasp_env.fixed_order`, checked by
    ``tests/env/test_recorded_episode.py`` under another BLAS core, numba target and numpy SIMD level);
    across architectures, or another build of open3d, the last bits may not be, so caches of played
    episodes are kept apart by this digest."""
    import platform

    parts = [platform.machine()]
    for name in NUMERIC_LIBRARIES:
        try:
            parts.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            parts.append(f"{name} unknown")
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def env_fingerprints() -> dict[str, str]:
    """Every robot kind's :func:`env_fingerprint`."""
    return {robot: env_fingerprint(robot) for robot in ROBOT_ONLY}


#: The files changed since records carried one digest of the whole package, with the SHA-256 of their
#: contents then: this module, and the UR5e's (it loads its gripper first now).
WHOLE_PACKAGE_FILES_THEN = {
    SELF: "557a5977caa1737d442d8cd30a162fe7bc2febe5589077127e2e4eab409292dc",
    "robots/ur5e.py": "a395d2488c2f94acb287b29a721e3be8ef264b83fd64d9617ad777e9d844793d",
}


def whole_package_fingerprint() -> str:
    """The one digest that records written before the digests were per robot carry, as it would be for
    the package now with the files changed since as they were then (``WHOLE_PACKAGE_FILES_THEN``). Equal
    to a record's digest means every other file is as it was when the record was made."""
    then = {path: bytes.fromhex(digest) for path, digest in WHOLE_PACKAGE_FILES_THEN.items()}
    return tree_fingerprint(PACKAGE, f"pybullet {_engine_version()}", file_digests=then)


def robots_unchanged_since_whole_package() -> tuple[str, ...]:
    """The robot kinds whose own digest covers none of the files changed since the whole-package digest:
    their records of that digest hold episodes of the env as it is now (``benchmarks.fingerprint_migration``
    re-keys them; the other kinds' must be played again)."""
    return tuple(kind for kind in ROBOT_ONLY if set(WHOLE_PACKAGE_FILES_THEN) <= _left_out(kind))
