"""vlgrasp_env: Gymnasium environments for language-conditioned grasping in clutter (PyBullet, CPU).

Importing this package registers every environment id in :data:`ENV_IDS` with Gymnasium. It never imports
torch, so the environment can be used with any learning framework.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("vlgrasp")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"

#: Every environment id this package registers (filled in as environments are added).
ENV_IDS: tuple[str, ...] = ()

__all__ = ["ENV_IDS", "__version__"]
