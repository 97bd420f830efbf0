"""open3d imports without a system libusb-1.0 (the libusb-package wheel supplies it)."""

from __future__ import annotations

import subprocess
import sys


def test_open3d_imports_through_the_loader_in_a_fresh_interpreter() -> None:
    code = (
        "from vlgrasp_env.grasping._open3d import import_open3d, preload_libusb\n"
        "path = preload_libusb()\n"
        "o3d = import_open3d()\n"
        "print(path, o3d.__version__)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    path = result.stdout.split()[0]
    assert path == "None" or path.endswith((".so", ".so.0", ".dylib", ".dll"))


def test_the_proposer_module_imports_in_a_fresh_interpreter() -> None:
    code = "import vlgrasp_env.grasping.cloud as c; print(c.o3d.__version__)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
