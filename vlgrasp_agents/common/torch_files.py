"""Reading ``torch.save`` files that may be damaged or hostile: CRCs first, then an allow-listed unpickler.

Why both checks. ``torch.load`` reads a zip archive without checking its members' CRC-32s, so a flipped byte
in a weight tensor loads as a wrong number (a critic weight off by 850 acts, silently). :func:`verify_archive`
asks :mod:`zipfile` to check every member before anything is unpickled. And ``weights_only=False`` runs any
callable a pickle names: a crafted ``.pt`` could run code before its format field is even read. Every file
here is loaded with ``weights_only=True`` and the globals its format needs (:data:`POLICY_GLOBALS`); anything
else is refused with the global named, before it is unpickled.
"""

from __future__ import annotations

import importlib
import os
import sys
import zipfile
import zlib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import torch

#: What numpy arrays, scalars and generators pickle as (replay buffers, RNG states, gymnasium spaces).
NUMPY_GLOBALS = (
    "numpy._core.multiarray._reconstruct",
    "numpy._core.multiarray.scalar",
    "numpy.core.multiarray._reconstruct",  # the same, as numpy 1.x names it
    "numpy.core.multiarray.scalar",
    "numpy.ndarray",
    "numpy.dtype",
    "numpy.random._pickle.__generator_ctor",
    "numpy.random._pickle.__bit_generator_ctor",
    "numpy.random._pcg64.PCG64",
    "numpy.random._mt19937.MT19937",
    "numpy.random.bit_generator.SeedSequence",
    "numpy.random.bit_generator.__pyx_unpickle_SeedSequence",
)

#: What a policy file pickles besides tensors and numpy values: the policy's constructor arguments
#: (gymnasium spaces, SB3's dummy schedule, which pickles as ``getattr(BasePolicy, "_dummy_schedule")``).
#: Its activation and fusion classes are allowed as torch's activations and any other ``torch.nn.Module``
#: subclass of a module already imported (:func:`allowed_globals`): a user's own fusion class loads once
#: its module is imported.
POLICY_GLOBALS = (
    *NUMPY_GLOBALS,
    "gymnasium.spaces.dict.Dict",
    "gymnasium.spaces.box.Box",
    "gymnasium.spaces.discrete.Discrete",
    "gymnasium.spaces.multi_binary.MultiBinary",
    "vlgrasp_env.env.GraspIndexSpace",
    "stable_baselines3.common.policies.BasePolicy",
    "builtins.getattr",
)


ACTIVATIONS = "torch.nn.modules.activation"


def _numpy_dtype_classes() -> set[type]:
    import numpy as np

    return {type(np.dtype(code)) for code in "?bBhHiIlLqQefdgFDGSUVO"}


def _resolve(name: str) -> Any:
    """The object a pickle's dotted global names, looked up in already-imported modules only (None when
    no imported module holds it): resolving a name never imports, so it never runs a module's code."""
    parts = name.split(".")
    for cut in range(len(parts) - 1, 0, -1):
        module = sys.modules.get(".".join(parts[:cut]))
        if module is None:
            continue
        value: Any = module
        for attribute in parts[cut:]:
            value = getattr(value, attribute, None)
            if value is None:
                return None
        return value
    return None


def _import_owner(name: str) -> None:
    """Import the module of a global the format allows (numpy, gymnasium, SB3, vlgrasp: known modules)."""
    parts = name.split(".")
    for cut in range(len(parts) - 1, 0, -1):
        try:
            importlib.import_module(".".join(parts[:cut]))
            return
        except ImportError:
            continue


def allowed_globals(path: Path, allowed_names: Iterable[str], error: type[Exception], what: str) -> list[Any]:
    """The objects ``path``'s pickle needs beyond torch's defaults, each either named in ``allowed_names``
    or a ``torch.nn.Module`` subclass of an imported module; any other global raises ``error``."""
    names = set(allowed_names)
    # numpy dtypes are built as instances of their classes (BUILD), which torch wants allowed as objects
    objects: list[Any] = list(_numpy_dtype_classes()) if "numpy.dtype" in names else []
    for name in torch.serialization.get_unsafe_globals_in_checkpoint(path):
        if name in names:
            _import_owner(name)
        value = _resolve(name)
        is_module_class = (
            isinstance(value, type)
            and issubclass(value, torch.nn.Module)
            # torch's own: only activations (a policy's activation_fn); others: fusion classes, yours too
            and (not value.__module__.startswith("torch") or value.__module__ == ACTIVATIONS)
        )
        if value is not None and (name in names or is_module_class):
            objects.append(value)
            continue
        hint = (
            f"; if it is your own module class, import {name.rsplit('.', 1)[0]} before loading "
            "(vlgrasp evaluate --policy-module MODULE)"
            if value is None
            else ""
        )
        raise error(
            f"{path} is not a {what}: its pickle asks for {name}, which a {what} never holds; it was not "
            f"written by vlgrasp (or was altered) and is not loaded, because it could run code{hint}"
        )
    return objects


def verify_archive(path: str | os.PathLike[str]) -> str | None:
    """Why ``path`` is not an intact zip archive (a member's CRC-32 or the archive itself), or None."""
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
    except (zipfile.BadZipFile, zipfile.LargeZipFile) as error:
        return f"not a complete zip archive ({error})"
    except (zlib.error, OSError, EOFError, ValueError, NotImplementedError) as error:
        return f"the zip archive cannot be read ({type(error).__name__}: {error})"
    if bad is not None:
        return f"member {bad!r} fails its CRC-32 check (the bytes changed after it was written)"
    return None


def load_torch_file(
    path: str | os.PathLike[str],
    error: type[Exception],
    what: str,
    allowed_names: Iterable[str] = POLICY_GLOBALS,
) -> Any:
    """``torch.load`` of a verified archive with ``weights_only=True`` and only the globals
    :func:`allowed_globals` lets through; failures raise ``error`` with a message that names ``path`` and
    says what is wrong with it (``what`` says what the file should be)."""
    file = Path(path)
    reason = verify_archive(file)
    if reason is not None:
        raise error(f"{file} is damaged, not a readable {what}: {reason}; restore the file or write it again")
    try:
        objects = allowed_globals(file, allowed_names, error, what)
    except error:
        raise
    except Exception as exc:  # the pickle itself is unreadable
        raise error(f"{file} is not a readable {what} ({type(exc).__name__}: {_first_line(exc)})") from exc
    try:
        with torch.serialization.safe_globals(objects):
            return torch.load(file, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for bad pickles
        raise error(f"{file} is not a readable {what} ({type(exc).__name__}: {_first_line(exc)})") from exc


def _first_line(error: BaseException) -> str:
    """The part of an error a person needs: torch's unpickler error without its advice on weights_only."""
    text = str(error)
    marker = "WeightsUnpickler error:"
    if marker in text:
        text = text.split(marker, 1)[1].strip()
    return (text.splitlines() or [""])[0][:200]
