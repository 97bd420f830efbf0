"""The same training on any x86 CPU with AVX2: torch's kernels pinned to one instruction set.

Why: with the env's episodes independent of the CPU (``vlgrasp_env.fixed_order``), what is left is the
learner. torch picks its vectorised kernels by the CPU's capability (AVX2, AVX-512) and MKL picks its
matrix-product code by CPU model and vendor; measured here, a smoke training with ``MKL_CBWR=AVX2`` or
with ``ATEN_CPU_CAPABILITY=default`` ends with other weights than with the defaults, so two machines
train two policies from the same seed. MKL's Conditional Numerical Reproducibility (``MKL_CBWR``) and
torch's ``ATEN_CPU_CAPABILITY`` fix both to AVX2 code, which every such CPU runs alike. Both are read when
torch loads, so :func:`pin_cpu_kernels` must run before the first ``import torch``; ``vlgrasp train`` calls
it, and the child processes inherit the setting. A value the user set is kept.
"""

from __future__ import annotations

import os
import sys

#: The settings, and the value each is given when unset.
PINNED = {"MKL_CBWR": "AVX2", "ATEN_CPU_CAPABILITY": "avx2"}


def _has_avx2() -> bool:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            return any(line.startswith("flags") and " avx2" in line for line in handle)
    except OSError:
        return False


def pin_cpu_kernels() -> dict[str, str]:
    """Set :data:`PINNED` where unset, on a CPU with AVX2 and before torch is imported; returns what is in
    effect (empty when nothing could be pinned: no AVX2, or torch already loaded with its own choice)."""
    if "torch" in sys.modules or not _has_avx2():
        return {key: os.environ[key] for key in PINNED if key in os.environ}
    for key, value in PINNED.items():
        os.environ.setdefault(key, value)
    return {key: os.environ[key] for key in PINNED}


def kernel_settings() -> dict[str, str | None]:
    """What a run records: torch's CPU capability and the MKL reproducibility setting in effect."""
    import torch

    return {
        "torch_cpu_capability": str(torch.backends.cpu.get_cpu_capability()),
        "mkl_cbwr": os.environ.get("MKL_CBWR"),
    }
