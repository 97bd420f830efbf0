"""The env fingerprint follows the declared behaviour version, the robot and the engine; the catalog and
arrangement digests follow what the env is built from."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest

from vlgrasp_env import fingerprint
from vlgrasp_env.fingerprint import ROBOT_VERSIONS, catalog_digest, env_fingerprint, env_fingerprints


def test_the_fingerprint_follows_the_versions_and_the_engine(monkeypatch: pytest.MonkeyPatch) -> None:
    from vlgrasp_env.robots import ROBOT_KINDS

    assert set(ROBOT_VERSIONS) == set(ROBOT_KINDS)
    before = env_fingerprints()
    assert len(before["floating"]) == 64 and before["floating"] != before["ur5e"]
    monkeypatch.setattr(fingerprint, "ROBOT_VERSIONS", {**ROBOT_VERSIONS, "ur5e": ROBOT_VERSIONS["ur5e"] + 1})
    after = env_fingerprints()
    assert after["floating"] == before["floating"] and after["ur5e"] != before["ur5e"]  # the arm's alone
    monkeypatch.setattr(fingerprint, "ENV_VERSION", fingerprint.ENV_VERSION + 1)
    assert env_fingerprint("floating") != before["floating"]
    monkeypatch.setattr(fingerprint, "_engine_version", lambda: "9.9.9")
    assert env_fingerprint("floating") != after["floating"]  # another engine


def test_an_unknown_robot_kind_is_named_with_the_valid_ones() -> None:
    with pytest.raises(ValueError, match=r"panda.*floating"):
        env_fingerprint("panda")


def test_the_catalog_digest_follows_an_object_s_attributes_and_files(tmp_path: Path) -> None:
    from vlgrasp_env.objects.catalog import ObjectCatalog

    catalog = ObjectCatalog.default()
    before = catalog_digest(catalog)
    assert catalog_digest(catalog) == before

    class Edited(dict):  # type: ignore[type-arg]
        """The catalog with one object's mass changed, or one of its files."""

        def __init__(self, folder: Path | None = None, mass: float | None = None) -> None:
            super().__init__({n: catalog[n] for n in catalog})
            self.folder = folder
            if mass is not None:
                self["banana"] = dataclasses.replace(catalog["banana"], mass=mass)

        def urdf_path(self, name: str) -> Path:
            path = Path(catalog.urdf_path(name))
            return self.folder / path.name if self.folder is not None and name == "banana" else path

    assert catalog_digest(Edited()) == before
    assert catalog_digest(Edited(mass=catalog["banana"].mass * 2)) != before
    copy = tmp_path / "banana"
    shutil.copytree(Path(catalog.urdf_path("banana")).parent, copy)
    assert catalog_digest(Edited(folder=copy)) == before
    mesh = next(copy.glob("*.obj"))
    mesh.write_bytes(mesh.read_bytes() + b"\n")
    assert catalog_digest(Edited(folder=copy)) != before
