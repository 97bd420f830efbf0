"""The object catalog: contents, URDF files, physics in PyBullet, determinism and external catalogs."""

from __future__ import annotations

import json
import re
import shutil
import statistics
import time
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from vlgrasp_env.objects import ObjectCatalog, ObjectSpec, UnknownObjectError, library
from vlgrasp_env.objects.__main__ import main as cli_main
from vlgrasp_env.objects.checks import drop_all, holds_ball
from vlgrasp_env.objects.external import MetadataError


@pytest.fixture(scope="module")
def catalog() -> ObjectCatalog:
    return ObjectCatalog.default()


# ------------------------------------------------------------------------------------------- contents


def test_split_sizes_and_names(catalog: ObjectCatalog) -> None:
    seen, unseen = catalog.names("seen"), catalog.names("unseen")
    assert len(seen) >= 66 and len(unseen) >= 17
    assert seen == sorted(seen) and catalog.names() == sorted(catalog)
    assert not set(seen) & set(unseen)
    assert len(catalog) == len(seen) + len(unseen)


def test_no_unseen_object_in_the_seen_split(catalog: ObjectCatalog) -> None:
    assert all(catalog[n].split == "seen" for n in catalog.names("seen"))
    assert all(catalog[n].split == "unseen" for n in catalog.names("unseen"))


def test_default_is_cached(catalog: ObjectCatalog) -> None:
    t0 = time.perf_counter()
    again = ObjectCatalog.default()
    assert again is catalog and time.perf_counter() - t0 < 0.01


@pytest.mark.parametrize("name", library.procedural_names())
def test_spec_is_physically_plausible(catalog: ObjectCatalog, name: str) -> None:
    spec = catalog[name]
    assert isinstance(spec, ObjectSpec) and spec.labels
    assert 0.02 <= spec.mass <= 0.6, "realistic mass"
    assert 0.5 <= spec.friction <= 1.0
    assert 0.04 <= max(spec.extents) <= 0.20, "longest side 4-20 cm"
    assert min(spec.extents) <= 0.082, "some width must fit the 85 mm gripper stroke"
    assert spec.rolling_friction > 0 and spec.spinning_friction > 0


def test_unknown_name_is_a_key_error_naming_it_and_close_matches(catalog: ObjectCatalog) -> None:
    with pytest.raises(UnknownObjectError, match=r"'bananna'.*'banana'") as info:
        catalog["bananna"]
    assert isinstance(info.value, KeyError)
    with pytest.raises(KeyError, match="zebra"):
        catalog.urdf_path("zebra")
    assert "banana" in catalog and "zebra" not in catalog
    with pytest.raises(ValueError, match="split"):
        catalog.names("train")


# ------------------------------------------------------------------------------------------- URDF files


def test_urdf_has_one_material_per_visual_part_and_several_colours(catalog: ObjectCatalog) -> None:
    text = catalog.urdf_path("banana").read_text()
    visuals = re.findall(r"<visual ", text)
    colours = set(re.findall(r'<color rgba="([^"]+)"', text))
    assert len(visuals) == len(re.findall(r"<material ", text)) >= 3
    assert len(colours) >= 2


def test_concave_objects_are_decomposed_and_convex_ones_are_not(catalog: ObjectCatalog) -> None:
    def pieces(name: str) -> int:
        collision = catalog.urdf_path(name).parent / "collision.obj"
        return sum(1 for line in collision.read_text().splitlines() if line.startswith("o "))

    assert pieces("blue_bowl") > 10 and pieces("red_mug") > 10
    assert pieces("red_block") == 1


def test_base_frame_is_the_bounding_box_centre(catalog: ObjectCatalog) -> None:
    client = pb.connect(pb.DIRECT)
    try:
        for name in ("red_mug", "banana", "two_color_hammer"):
            body = pb.loadURDF(str(catalog.urdf_path(name)), [0.1, 0.2, 0.3], physicsClientId=client)
            pos, _ = pb.getBasePositionAndOrientation(body, physicsClientId=client)
            lo, hi = pb.getAABB(body, physicsClientId=client)
            np.testing.assert_allclose(pos, [0.1, 0.2, 0.3], atol=1e-6)
            np.testing.assert_allclose((np.add(lo, hi)) / 2, pos, atol=0.004)
            np.testing.assert_allclose(np.subtract(hi, lo), catalog[name].extents, atol=0.01)
    finally:
        pb.disconnect(client)


def test_building_twice_gives_byte_identical_files(tmp_path: Path) -> None:
    names = ["banana", "red_mug", "tape", "yellow_bowl"]
    for k in range(2):
        library.parts.cache_clear()
        for name in names:
            library.build_urdf(name, tmp_path / f"b{k}")
    for name in names:
        for a in sorted((tmp_path / "b0" / name).iterdir()):
            assert a.read_bytes() == (tmp_path / "b1" / name / a.name).read_bytes(), a.name


def test_loading_a_built_object_is_fast(catalog: ObjectCatalog) -> None:
    paths = catalog.build_all()
    client = pb.connect(pb.DIRECT)
    try:
        times = []
        for path in paths[::5]:
            t0 = time.perf_counter()
            pb.loadURDF(str(path), physicsClientId=client)
            times.append(time.perf_counter() - t0)
    finally:
        pb.disconnect(client)
    assert statistics.median(times) < 0.2 and max(times) < 1.0


# ------------------------------------------------------------------------------------------- physics


def test_every_object_drops_and_rests_inside_the_workspace_within_2s(catalog: ObjectCatalog) -> None:
    results = drop_all(catalog, catalog.names(), seed=0, seconds=2.0)
    bad = [(r.name, r.rest_time, r.position) for r in results if not r.ok]
    assert not bad, bad


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_every_object_rests_for_more_drop_orientations(catalog: ObjectCatalog, seed: int) -> None:
    results = drop_all(catalog, catalog.names(), seed=seed, seconds=2.0)
    bad = [(r.name, r.rest_time, r.position) for r in results if not r.ok]
    assert not bad, bad


@pytest.mark.parametrize("name", [s.name for s in ObjectCatalog.default().specs() if s.concave])
def test_concave_objects_hold_a_small_ball(catalog: ObjectCatalog, name: str) -> None:
    assert holds_ball(catalog, name)


@pytest.mark.parametrize("name", ["phone", "red_block"])
def test_flat_objects_do_not_hold_a_ball(catalog: ObjectCatalog, name: str) -> None:
    assert not holds_ball(catalog, name)


# ------------------------------------------------------------------------------------------- external


def _external_folder(catalog: ObjectCatalog, tmp_path: Path) -> Path:
    folder = tmp_path / "assets"
    for name, target in (("banana", "simplified_objects/005"), ("red_mug", "simplified_objects/007")):
        src = catalog.urdf_path(name).parent
        shutil.copytree(src, folder / target)
        (folder / target / f"{name}.urdf").rename(folder / target / "model.urdf")
    return folder


def _write(path: Path, data: object) -> Path:
    path.write_text(json.dumps(data, indent=1))
    return path


GOOD = {
    "objects": [
        {"name": "banana", "urdf": "simplified_objects/005/model.urdf", "split": "seen", "labels": ["banana"],
         "general_labels": ["fruit"], "colors": ["yellow"], "functions": ["eat"], "mass": 0.12},
        {"name": "red mug", "urdf": "simplified_objects/007/model.urdf", "split": "unseen",
         "labels": ["red mug", "mug"], "general_labels": ["container"], "colors": ["red"],
         "functions": ["hold other things"]},
    ]
}  # fmt: skip


def test_external_catalog_loads_and_reads_missing_physics_from_the_urdf(
    catalog: ObjectCatalog, tmp_path: Path
) -> None:
    folder = _external_folder(catalog, tmp_path)
    ext = ObjectCatalog.from_directory(folder, _write(tmp_path / "labels.json", GOOD))
    assert ext.names() == ["banana", "red mug"] and ext.names("unseen") == ["red mug"]
    assert ext["banana"].mass == pytest.approx(0.12)
    assert ext["red mug"].mass == pytest.approx(catalog["red_mug"].mass, rel=1e-3)
    np.testing.assert_allclose(ext["red mug"].extents, catalog["red_mug"].extents, atol=0.01)
    assert ext.urdf_path("banana") == (folder / "simplified_objects/005/model.urdf").resolve()
    with pytest.raises(UnknownObjectError):
        ext.urdf_path("red_mug")


def _broken(index: int, **changes: object) -> dict:
    data = json.loads(json.dumps(GOOD))
    for key, value in changes.items():
        if value is None:
            del data["objects"][index][key]
        else:
            data["objects"][index][key] = value
    return data


@pytest.mark.parametrize(
    ("data", "field"),
    [
        (_broken(1, labels=None), "labels"),
        (_broken(0, labels="banana"), "labels"),
        (_broken(0, labels=[]), "labels"),
        (_broken(1, split="train"), "split"),
        (_broken(0, mass=-1), "mass"),
        (_broken(0, friction="high"), "friction"),
        (_broken(0, urdf="missing/model.urdf"), "urdf"),
        (_broken(0, colour=["yellow"]), "colour"),
        (_broken(1, extents=[0.1, 0.1]), "extents"),
        ({"things": []}, "objects"),
    ],
)
def test_malformed_metadata_names_the_file_and_the_field(
    catalog: ObjectCatalog, tmp_path: Path, data: dict, field: str
) -> None:
    folder = _external_folder(catalog, tmp_path)
    path = _write(tmp_path / "labels.json", data)
    with pytest.raises(MetadataError) as info:
        ObjectCatalog.from_directory(folder, path)
    message = str(info.value)
    assert str(path) in message and f"'{field}'" in message


def test_invalid_json_names_the_file_and_line(catalog: ObjectCatalog, tmp_path: Path) -> None:
    folder = _external_folder(catalog, tmp_path)
    path = tmp_path / "labels.json"
    path.write_text('{\n  "objects": [\n    {"name": "banana",,}\n  ]\n}\n')
    with pytest.raises(MetadataError, match=rf"{re.escape(str(path))}: line 3"):
        ObjectCatalog.from_directory(folder, path)


# ------------------------------------------------------------------------------------------- command line


def test_info_json_counts_splits_and_keyword_types(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_main(["info", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["objects"]["seen"] >= 66 and out["objects"]["unseen"] >= 17
    assert set(out["keywords"]["seen"]) == {"label", "general_label", "color_shape", "function", "total"}
    assert "clean" in out["unseen_only_keywords"]["function"]


def test_docs_table_matches_the_catalog(catalog: ObjectCatalog) -> None:
    from vlgrasp_env.objects.__main__ import markdown_table

    docs = (Path(__file__).parents[2] / "docs" / "objects.md").read_text()
    assert markdown_table(catalog) in docs, "regenerate with: python -m vlgrasp_env.objects table"


@pytest.mark.slow
def test_full_build_is_fast_and_byte_identical() -> None:
    from vlgrasp_env.objects.__main__ import build_report

    report = build_report(progress=False)
    assert report["byte_identical"] and report["objects"] == len(library.procedural_names())
    assert max(report["build_seconds"]) < 180 and report["load_seconds"]["max"] < 0.2


def test_a_read_only_cache_falls_back_to_the_temp_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import tempfile

    from vlgrasp_env.objects import urdf

    cache = tmp_path / "cache"
    real_write = urdf.write_object

    def write(directory: Path, *args: object) -> Path:
        if cache in directory.parents:
            raise PermissionError(13, "read-only", str(directory))
        return real_write(directory, *args)

    monkeypatch.setenv("VLGRASP_CACHE", str(cache))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    monkeypatch.setattr(urdf, "write_object", write)
    path = library.build_urdf("red_block")
    assert path.is_file() and (tmp_path / "tmp") in path.parents
