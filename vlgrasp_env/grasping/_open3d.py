"""Import open3d on machines without the system library libusb-1.0.

open3d's extension links against ``libusb-1.0.so.0`` and fails to import where the system does not ship it
(fresh Debian and many containers). The pip package ``libusb-package`` (a base dependency) carries a copy;
loading it into the global symbol namespace before ``import open3d`` satisfies the link, so nothing has to
be installed with apt. A system copy, when present, is used as is.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from types import ModuleType


def preload_libusb() -> str | None:
    """Load a libusb-1.0 into the global namespace; returns the path loaded (None: the system has one)."""
    if ctypes.util.find_library("usb-1.0"):
        return None
    try:
        import libusb_package
    except ImportError as error:  # pragma: no cover - a base dependency, only missing in broken installs
        raise ImportError(
            "open3d needs libusb-1.0: install the system library (apt install libusb-1.0-0) or the pip "
            "package libusb-package (pip install libusb-package)"
        ) from error
    path = libusb_package.get_library_path()
    if path is None:  # pragma: no cover - wheels for this platform always ship the library
        raise ImportError("libusb-package ships no libusb-1.0 for this platform; apt install libusb-1.0-0")
    ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
    return str(path)


def import_open3d() -> ModuleType:
    """``import open3d`` after making sure libusb-1.0 can be found."""
    preload_libusb()
    import open3d

    return open3d
