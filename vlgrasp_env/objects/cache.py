"""Where generated object assets are kept, and the key that keeps a changed generator from reading them.

URDFs and meshes go to ``$VLGRASP_CACHE`` (default ``~/.cache/vlgrasp``) under a folder named by the catalog
version and a hash of the generator sources; the same version always gives byte-identical files.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

#: Bump when the geometry or physics of the procedural catalog changes on purpose.
CATALOG_VERSION = "1"
_GENERATOR_SOURCES = ("shapes.py", "urdf.py", "models.py", "library.py")


def cache_root() -> Path:
    """Where generated assets go: ``$VLGRASP_CACHE`` or ``~/.cache/vlgrasp``."""
    env = os.environ.get("VLGRASP_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "vlgrasp"


@functools.lru_cache(maxsize=1)
def generator_hash() -> str:
    """Short hash of the generator source files, part of the cache key."""
    h = hashlib.sha256(CATALOG_VERSION.encode())
    here = Path(__file__).parent
    for name in _GENERATOR_SOURCES:
        h.update((here / name).read_bytes())
    return h.hexdigest()[:12]
