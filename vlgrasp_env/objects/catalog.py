"""The object catalog: language attributes for every object and a URDF file for each on demand.

The default catalog is procedural (:mod:`vlgrasp_env.objects.library`): URDFs are generated the first time
they are asked for into a cache folder keyed by the catalog version and a hash of the generator sources, so
a changed generator never reads stale files and the same version always gives byte-identical files.
External catalogs (a folder of URDFs plus a metadata file) go through the same interface.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

from vlgrasp_env.objects.cache import CATALOG_VERSION, cache_root, generator_hash  # noqa: F401 (re-exported)
from vlgrasp_env.objects.spec import SPLITS, ObjectSpec, UnknownObjectError


class ObjectCatalog(Mapping[str, ObjectSpec]):
    """Name -> :class:`ObjectSpec`, plus :meth:`urdf_path` to get a loadable file for each object.

    ``resolve`` maps a name to its URDF path, building it if needed; the catalog itself stays immutable.
    """

    def __init__(self, specs: Mapping[str, ObjectSpec], resolve: Callable[[str], Path], source: str) -> None:
        self._specs = dict(sorted(specs.items()))
        self._resolve = resolve
        self.source = source

    # ------------------------------------------------------------------ constructors
    @staticmethod
    def default() -> ObjectCatalog:
        """The procedural catalog (cached: calling it again is free)."""
        return _default_catalog()

    @staticmethod
    def from_directory(path: str | os.PathLike[str], labels_file: str | os.PathLike[str]) -> ObjectCatalog:
        """A folder of URDFs described by a metadata file (format: docs/objects.md)."""
        from vlgrasp_env.objects.external import load_external

        specs, resolve = load_external(Path(path), Path(labels_file))
        return ObjectCatalog(specs, resolve, source=f"external:{Path(path)}")

    # ------------------------------------------------------------------ mapping
    def __getitem__(self, name: str) -> ObjectSpec:
        try:
            return self._specs[name]
        except KeyError:
            raise UnknownObjectError(name, self._specs) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)

    def __contains__(self, name: object) -> bool:
        return name in self._specs

    def __repr__(self) -> str:
        counts = {s: len(self.names(s)) for s in SPLITS}
        return f"ObjectCatalog({self.source}, {counts})"

    # ------------------------------------------------------------------ queries
    def names(self, split: str | None = None) -> list[str]:
        """Sorted object names, all or of one split ("seen" / "unseen")."""
        if split is not None and split not in SPLITS:
            raise ValueError(f"split {split!r} is not one of {SPLITS} (or None for all)")
        return [n for n, s in self._specs.items() if split is None or s.split == split]

    def specs(self, split: str | None = None) -> list[ObjectSpec]:
        return [self._specs[n] for n in self.names(split)]

    def urdf_path(self, name: str) -> Path:
        """A URDF for ``pybullet.loadURDF``; procedural objects are generated on first use."""
        if name not in self._specs:
            raise UnknownObjectError(name, self._specs)
        return self._resolve(name)

    def build_all(self, progress: bool = False) -> list[Path]:
        """Make sure every URDF exists (generating what is missing) and return their paths."""
        names = self.names()
        if progress:
            from tqdm import tqdm

            return [self.urdf_path(n) for n in tqdm(names, desc="objects", unit="obj")]
        return [self.urdf_path(n) for n in names]


@functools.lru_cache(maxsize=1)
def _default_catalog() -> ObjectCatalog:
    from vlgrasp_env.objects import library

    return ObjectCatalog(*library.procedural_parts(), source="procedural")
