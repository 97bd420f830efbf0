"""The env's behaviour version: the key under which played episodes and trained policies are kept.

Results cached per episode (``benchmarks.table1``) and training records are keyed by the digest of the
version of the robot that played them, so an env that plays a seed differently never serves episodes of
the old one, and a change that plays every seed as before (a refactor, a faster proposer with the same
candidates, a docstring) keeps every cached episode and every Table I row valid.

What keeps the version honest is ``tests/env/test_recorded_episode.py``: it replays recorded episodes of
both robots (each observation's arrays compared bit for bit through a digest) and compares the digests of
the object catalog (every object's attributes and generated files) and of the shipped arrangements with
the recording. A behaviour change that leaves ``ENV_VERSION`` as it was fails there; so does a new
version without a new recording (``python -m tests.env.test_recorded_episode --record``). A change that
only one robot's episodes show (its own module) bumps that robot's entry in ``ROBOT_VERSIONS`` alone.
"""

from __future__ import annotations

import dataclasses
import hashlib
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

PACKAGE = Path(__file__).resolve().parent
#: Raised whenever any seed plays differently on either robot (objects, proposer, physics, renders, task).
ENV_VERSION = 4
#: Raised when only that robot's episodes play differently.
ROBOT_VERSIONS: dict[str, int] = {"floating": 1, "ur5e": 1}


def _engine_version() -> str:
    try:
        return version("pybullet")
    except PackageNotFoundError:  # a source build of PyBullet: its version is unknown, not absent
        return "unknown"


def env_fingerprint(robot: str = "floating") -> str:
    """Hex SHA-256 of the env version as ``robot`` plays it: ``ENV_VERSION``, the robot's own version and
    the PyBullet version (another engine may step the same world otherwise)."""
    if robot not in ROBOT_VERSIONS:
        raise ValueError(f"unknown robot kind {robot!r}; valid kinds: {', '.join(ROBOT_VERSIONS)}")
    key = f"vlgrasp env {ENV_VERSION} robot {robot} {ROBOT_VERSIONS[robot]} pybullet {_engine_version()}"
    return hashlib.sha256(key.encode()).hexdigest()


def env_fingerprints() -> dict[str, str]:
    """Every robot kind's :func:`env_fingerprint`."""
    return {robot: env_fingerprint(robot) for robot in ROBOT_VERSIONS}


#: The libraries the observation's numbers come from (besides PyBullet, which the env digest names).
NUMERIC_LIBRARIES = ("numpy", "scipy", "open3d", "numba")


def platform_fingerprint() -> str:
    """A short digest of what episodes may still depend on beyond the env's version: the CPU architecture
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


def catalog_digest(catalog: Any = None) -> str:
    """Hex SHA-256 of what the env builds its objects from: every object's attributes (name, split,
    language, mass, friction, extents, ...) and the bytes of its generated URDF and meshes."""
    from vlgrasp_env.objects.catalog import ObjectCatalog

    catalog = ObjectCatalog.default() if catalog is None else catalog
    digest = hashlib.sha256()
    for name in sorted(catalog):
        digest.update(repr(dataclasses.astuple(catalog[name])).encode() + b"\n")
        folder = Path(catalog.urdf_path(name)).parent
        for path in sorted(p for p in folder.rglob("*") if p.is_file()):
            digest.update(path.relative_to(folder).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def arrangements_digest() -> str:
    """Hex SHA-256 of the shipped test arrangements (``vlgrasp_env/testcases/*/*.txt``), names and bytes."""
    digest = hashlib.sha256()
    root = PACKAGE / "testcases"
    for path in sorted(root.glob("*/*.txt")):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()
