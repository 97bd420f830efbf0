"""Arrangement files: round trip, errors that name file and line, and the shipped seen/unseen cases."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from vlgrasp_env.language import satisfies
from vlgrasp_env.scene import Pose
from vlgrasp_env.testcases import (
    TestCase,
    TestCaseError,
    list_test_cases,
    load_test_case,
    make_test_case,
    parse_keyword,
    save_test_case,
)

GOOD = "give me the banana\n0\nbanana 0.5 0.0 0.2 0 0 1.57\nred_apple 0.45 0.05 0.2 0.1 0 0\n"


def test_round_trip(tmp_path: Path) -> None:
    case = make_test_case(
        "I need a fruit", [0, 2], [("banana", Pose(0.5, 0.0, 0.03, 0, 0, 1.0))] * 3, name="case"
    )
    path = save_test_case(case, tmp_path / "sub" / "case.txt")
    loaded = load_test_case(path)
    assert loaded == case and loaded.targets == (0, 2) and loaded.path == path
    assert not list(path.parent.glob(".*.tmp")), "no temporary file left behind"


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("", 1, "instruction"),
        ("give me the banana\n", 2, "target indices"),
        ("give me the banana\nzero\nbanana 0 0 0 0 0 0\n", 2, "integers"),
        ("give me the banana\n0\nbanana 0.5 0.0 0.2 0 0\n", 3, "7 fields"),
        ("give me the banana\n0\nbanana 0.5 0.0 0.2 0 0 1.57\nred_apple 0.5 x 0.2 0 0 0\n", 4, "6 numbers"),
        ("give me the banana\n0\nbanana 0.5 0.0 nan 0 0 1.57\n", 3, "non-finite"),
        ("give me the banana\n3\nbanana 0.5 0.0 0.2 0 0 1.57\n", 2, r"valid range \[0, 0\]"),
        ("give me the banana\n0\nmeshes/none.urdf 0.5 0.0 0.2 0 0 1.57\n", 3, "does not exist"),
        ("give me the banana\n0\n", 3, "no object lines"),
    ],
)
def test_malformed_files_name_file_and_line(tmp_path: Path, text: str, line: int, message: str) -> None:
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(TestCaseError, match=rf"bad\.txt:{line}: .*{message}"):
        load_test_case(path)


def test_unknown_catalog_name_is_reported_with_suggestions(tmp_path: Path) -> None:
    from vlgrasp_env.objects import ObjectCatalog

    path = tmp_path / "typo.txt"
    path.write_text(GOOD.replace("red_apple", "red_aple"))
    with pytest.raises(TestCaseError, match=r"typo\.txt:4: unknown object 'red_aple'.*red_apple"):
        load_test_case(path, ObjectCatalog.default())


def test_urdf_references_resolve_relative_to_the_file(tmp_path: Path) -> None:
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "thing.urdf").write_text("<robot name='t'/>")
    path = tmp_path / "ext.txt"
    path.write_text("give me the thing\n0\nmeshes/thing.urdf 0.5 0 0.2 0 0 0\n")
    case = load_test_case(path)
    assert Path(case.objects[0].reference) == (tmp_path / "meshes" / "thing.urdf").resolve()


def test_keyword_is_recovered_from_the_templates() -> None:
    from vlgrasp_env.objects import ObjectCatalog

    catalog = ObjectCatalog.default()
    assert parse_keyword("give me the banana", catalog) == ("banana", "label")
    assert parse_keyword("Please pass me the banana", catalog) == ("banana", "label")
    assert parse_keyword("get something to eat", catalog) == ("eat", "function")
    assert parse_keyword("make me a sandwich", catalog) == (None, None)


def test_ten_seen_five_unseen_and_five_heavy_cases_are_shipped() -> None:
    assert len(list_test_cases("seen")) == 10
    assert len(list_test_cases("unseen")) == 5
    assert len(list_test_cases("heavy")) == 5
    with pytest.raises(ValueError, match="split"):
        list_test_cases("train")


@pytest.mark.parametrize("split", ["seen", "unseen", "heavy"])
def test_shipped_cases_use_their_split_and_keywords(split: str) -> None:
    from vlgrasp_env.language import satisfies
    from vlgrasp_env.objects import ObjectCatalog

    catalog = ObjectCatalog.default()
    objects = "unseen" if split == "unseen" else "seen"
    for path in list_test_cases(split):
        case = load_test_case(path, catalog)
        assert all(catalog[o.reference].split == objects for o in case.objects), path
        assert len(case.objects) == (30 if split == "heavy" else 15), path
        keyword, kind = case.keyword(catalog)
        assert keyword is not None, f"{path}: instruction {case.instruction!r} fits no template"
        flags = [satisfies(catalog[o.reference], keyword, kind) for o in case.objects]
        assert sorted(np.flatnonzero(flags).tolist()) == sorted(case.targets), path


@pytest.mark.parametrize("split", ["seen", "unseen", "heavy"])
def test_shipped_cases_load_and_settle_in_place(split: str) -> None:
    from vlgrasp_env.objects import ObjectCatalog
    from vlgrasp_env.scene import Scene
    from vlgrasp_env.sim import Sim

    catalog = ObjectCatalog.default()
    sim = Sim()
    try:
        for path in list_test_cases(split):
            case = load_test_case(path, catalog)
            sim.reset_world()
            scene = Scene(sim, catalog)
            objs = scene.place_sequentially([(o.reference, o.pose) for o in case.objects])
            assert not scene.remove_fallen(), f"{path}: an object left the table"
            moved = max(
                np.linalg.norm(np.subtract(Pose.from_body(obj.body, sim).position, o.pose.position))
                for obj, o in zip(objs, case.objects, strict=True)
            )
            assert moved < 0.02, f"{path}: an object settled {moved:.3f} m away from its saved pose"
    finally:
        sim.close()


# -- the public VLG files ---------------------------------------------------------------------------------

VLG_DIR = Path(__file__).parents[1] / "data" / "vlg_testing_cases"
#: What the ten files of the VLG repository's testing_cases/ hold: instruction, targets, object lines.
VLG_FILES = {
    "case00-round": ("grasp a round object", (1, 2), 15),
    "case01-eat": ("get something to eat", (0, 1, 2), 15),
    "case02-container": ("get something to hold other things", (1,), 14),
    "case03-round": ("I want a round object", (0, 1, 2), 15),
    "case04-cup": ("give me the cup", (0,), 15),
    "case05-cup": ("I need a cup", (0,), 15),
    "case06-fruit": ("I need a fruit", (0, 1, 2), 15),
    "case07-drink": ("get something to drink", (0,), 15),
    "case08-thera_med": ("give me the thera_med", (2,), 15),
    "case09-pear": ("give me the pear", (0,), 15),
}
#: Non-targets that answer the instruction too once mapped (the catalog's mug is a cup, its tape round).
VLG_EXTRA_MATCHES = {"case03-round": (12,), "case04-cup": (12,), "case05-cup": (8,)}
#: VLG's constants.py: KEYWORD_DIR_MAP (keyword -> ids), with the keyword type its templates give it.
VLG_KEYWORD_IDS = {
    ("fruit", "general_label"): ["005", "011", "012", "013", "014", "015", "016", "017"],
    ("container", "general_label"): ["006", "007", "022"],
    ("toy", "general_label"): [f"{i:03d}" for i in (24, 26, 27, 28, 29, 30, 31, *range(75, 88))],
    ("cup", "general_label"): ["022"],
    ("yellow", "color_shape"): ["005", "013", "028", "031"],
    ("red", "color_shape"): ["011", "012"],
    ("round", "color_shape"): ["016", "017", "021"],
    ("eat", "function"): ["005", "011", "012", "013", "014", "015", "016", "017"],
    ("drink", "function"): ["057"],
    ("play", "function"): ["024", "026", "027", "028", "029", "030", "031"],
    ("hold other things", "function"): ["006", "007", "022"],
}
#: VLG's constants.py: LABEL_DIR_MAP (ids) and LABEL (their names), zipped.
VLG_LABEL_IDS = "002 005 007 008 011 012 013 014 015 016 018 020 021 022 024 038 041 058 061 062 066 070"
VLG_LABEL_NAMES = (
    "tomato soup can, banana, red mug, power drill, strawberry, apple, lemon, peach, pear, orange, knife, "
    "flat screwdriver, racquetball, cup, toy airplane, dabao sod, toothpaste, darlie box, dabao facewash, "
    "pantene, head shoulders, tape"
)
VLG_LABELS = dict(zip(VLG_LABEL_IDS.split(), VLG_LABEL_NAMES.split(", "), strict=True))


def _vlg_ids(path: Path) -> list[str]:
    return [line.split()[0].split("/")[-1][:3] for line in path.read_text().splitlines()[2:] if line.strip()]


def _mock_assets(root: Path, ids: set[str]) -> Path:
    folder = root / "simplified_objects"
    folder.mkdir(parents=True)
    for i in sorted(ids):
        (folder / f"{i}.urdf").write_text(f"<robot name='{i}'/>")
    return root


def test_the_ten_vlg_files_are_the_public_ones() -> None:
    paths = sorted(VLG_DIR.glob("*.txt"))
    assert [p.stem for p in paths] == sorted(VLG_FILES)
    for path in paths:
        instruction, targets, count = VLG_FILES[path.stem]
        lines = [line for line in path.read_text().splitlines() if line.strip()]
        assert lines[0] == instruction and tuple(int(t) for t in lines[1].split()) == targets, path
        assert len(lines) - 2 == count, path
        for line in lines[2:]:
            ref, *pose = line.split()
            assert ref.startswith("assets/simplified_objects/") and ref.endswith(".urdf") and len(pose) == 6
            assert float(pose[2]) == pytest.approx(0.2), "the paper drops every object from z = 0.2 m"


def test_vlg_files_load_through_the_id_table() -> None:
    from vlgrasp_env.objects import ObjectCatalog
    from vlgrasp_env.testcases.vlg_ids import VLG_OBJECTS

    catalog = ObjectCatalog.default()
    for path in sorted(VLG_DIR.glob("*.txt")):
        case = load_test_case(path, catalog)
        ids = _vlg_ids(path)
        assert [o.reference for o in case.objects] == [VLG_OBJECTS[i].catalog_name for i in ids], path
        assert all(o.source.endswith(f"/{i}.urdf") for o, i in zip(case.objects, ids, strict=True))
        assert case.stand_ins == tuple(k for k, i in enumerate(ids) if VLG_OBJECTS[i].stand_in)
        assert all(catalog[o.reference].split == "seen" for o in case.objects), path
        keyword, kind = case.keyword(catalog)
        assert keyword is not None and kind is not None, path
        assert all(satisfies(catalog[case.objects[t].reference], keyword, kind) for t in case.targets), path
        extra = tuple(i for i in case.keyword_objects(catalog) if i not in case.targets)
        assert extra == VLG_EXTRA_MATCHES.get(path.stem, ()), (path, [case.objects[i] for i in extra])
    thera = load_test_case(VLG_DIR / "case08-thera_med.txt", catalog)
    assert thera.instruction == "give me the toothpaste"
    assert thera.original_instruction == "give me the thera_med"
    pear = load_test_case(VLG_DIR / "case09-pear.txt")
    assert pear.original_instruction == pear.instruction  # nothing was rewritten


@pytest.mark.parametrize("layout", ["assets", "parent", "other_name"])
def test_vlg_files_load_from_an_assets_folder(tmp_path: Path, layout: str) -> None:
    paths = sorted(VLG_DIR.glob("*.txt"))
    ids = {i for p in paths for i in _vlg_ids(p)}
    if layout == "other_name":  # the folder holding simplified_objects/, whatever its name
        assets = _mock_assets(tmp_path / "vlg_meshes", ids)
    else:
        assets = _mock_assets(tmp_path / "assets", ids)
    given = tmp_path if layout == "parent" else assets
    for path in paths:
        case = load_test_case(path, assets=given)
        expected = [(assets / "simplified_objects" / f"{i}.urdf").resolve() for i in _vlg_ids(path)]
        assert [Path(o.reference) for o in case.objects] == expected, path
        assert case.stand_ins == () and case.instruction == VLG_FILES[path.stem][0]
        assert case.targets == VLG_FILES[path.stem][1]


def test_every_missing_reference_is_reported_in_one_error(tmp_path: Path) -> None:
    from vlgrasp_env.objects import ObjectCatalog

    path = tmp_path / "many.txt"
    path.write_text(
        "give me the banana\n0\nbanana 0.5 0 0.2 0 0 0\n"
        "red_aple 0.5 0 0.2 0 0 0\n"
        "meshes/none.urdf 0.5 0 0.2 0 0 0\n"
        "\n"
        "assets/simplified_objects/999.urdf 0.5 0 0.2 0 0 0\n"
    )
    with pytest.raises(TestCaseError) as err:
        load_test_case(path, ObjectCatalog.default())
    message = str(err.value)
    assert re.search(r"many\.txt:4: unknown object 'red_aple'.*red_apple", message)
    assert re.search(r"many\.txt:5: object file 'meshes/none\.urdf' does not exist", message)
    assert re.search(r"many\.txt:7: .*999\.urdf.* VLG id 999 is not in the id table", message)
    assert "3 object references" in message and "assets=DIR" in message


def test_missing_urdfs_of_an_assets_folder_are_reported_together(tmp_path: Path) -> None:
    path = VLG_DIR / "case09-pear.txt"
    ids = _vlg_ids(path)
    assets = _mock_assets(tmp_path / "assets", set(ids[:10]))
    with pytest.raises(TestCaseError) as err:
        load_test_case(path, assets=assets)
    message = str(err.value)
    absent = [(n, i) for n, i in enumerate(ids, start=3) if i not in ids[:10]]
    assert absent and f"{len(absent)} object references resolve to nothing" in message
    for number, i in absent:
        assert re.search(rf"case09-pear\.txt:{number}: object file '.*/{i}\.urdf' does not exist", message)
    with pytest.raises(TestCaseError, match="assets folder does not exist"):
        load_test_case(path, assets=tmp_path / "nowhere")


def test_a_mapped_target_must_answer_the_instruction(monkeypatch: pytest.MonkeyPatch) -> None:
    from dataclasses import replace

    from vlgrasp_env.objects import ObjectCatalog
    from vlgrasp_env.testcases import vlg_ids

    monkeypatch.setitem(
        vlg_ids.VLG_OBJECTS, "015", replace(vlg_ids.VLG_OBJECTS["015"], catalog_name="wrench")
    )
    with pytest.raises(TestCaseError, match=r"case09-pear\.txt:2: targets 0 \(.*015\.urdf -> wrench\)"):
        load_test_case(VLG_DIR / "case09-pear.txt", ObjectCatalog.default())


def test_ids_alone_and_stand_ins_are_marked(tmp_path: Path) -> None:
    path = tmp_path / "ids.txt"
    path.write_text("get something to hold other things\n1\n015 0.5 0 0.2 0 0 0\n006 0.4 0 0.2 0 0 0\n")
    case = load_test_case(path)
    assert [o.reference for o in case.objects] == ["pear", "lunch_box"]
    assert case.stand_ins == (1,) and [o.source for o in case.objects] == ["015", "006"]
    (tmp_path / "015.urdf").write_text("<robot name='pear'/>")
    beside = tmp_path / "beside.txt"
    beside.write_text("give me the pear\n0\n015.urdf 0.5 0 0.2 0 0 0\n")
    assert load_test_case(beside).objects[0].reference == str((tmp_path / "015.urdf").resolve())


def test_the_id_table_follows_graspnet_and_vlg() -> None:
    from vlgrasp_env.objects import ObjectCatalog
    from vlgrasp_env.testcases.vlg_ids import VLG_OBJECTS, lookup

    catalog = ObjectCatalog.default()
    assert list(VLG_OBJECTS) == [f"{i:03d}" for i in range(88)], "GraspNet-1Billion objects 000-087"
    assert all(catalog[o.catalog_name].split == "seen" for o in VLG_OBJECTS.values())
    assert {i: o.vlg_label for i, o in VLG_OBJECTS.items() if o.vlg_label} == VLG_LABELS
    for (keyword, kind), ids in VLG_KEYWORD_IDS.items():
        wrong = [i for i in ids if not satisfies(catalog[VLG_OBJECTS[i].catalog_name], keyword, kind)]
        assert not wrong, f"{keyword!r}: {[(i, VLG_OBJECTS[i].catalog_name) for i in wrong]}"
    for i, label in VLG_LABELS.items():
        row = VLG_OBJECTS[i]
        assert row.stand_in or label in catalog[row.catalog_name].labels, (i, row.catalog_name)
    assert lookup("assets/simplified_objects/015.urdf") is VLG_OBJECTS["015"] and lookup("banana") is None


def test_the_docs_carry_the_id_table() -> None:
    from vlgrasp_env.testcases.vlg_ids import markdown_table

    doc = (Path(__file__).parents[2] / "docs" / "testcases.md").read_text()
    assert markdown_table() in doc, "regenerate the table in docs/testcases.md with vlg_ids.markdown_table()"


def _fallen_per_file(folder: Path) -> dict[Path, tuple[bool, int]]:
    """Per arrangement file: whether a target left the table when its objects were placed, and how many
    objects did."""
    from vlgrasp_env.objects import ObjectCatalog
    from vlgrasp_env.scene import Scene
    from vlgrasp_env.sim import Sim

    catalog = ObjectCatalog.default()
    sim = Sim()
    out = {}
    try:
        for path in sorted(folder.glob("*.txt")):
            case = load_test_case(path, catalog)
            sim.reset_world()
            scene = Scene(sim, catalog)
            objs = scene.place_sequentially([(o.reference, o.pose) for o in case.objects])
            gone = {obj.body for obj in scene.remove_fallen()}
            out[path] = (bool(gone & {objs[t].body for t in case.targets}), len(gone))
    finally:
        sim.close()
    return out


def test_vlg_files_settle_with_their_targets_on_the_table() -> None:
    for path, (target_gone, gone) in _fallen_per_file(VLG_DIR).items():
        assert not target_gone, f"{path}: a target left the table"
        assert gone <= 1, f"{path}: {gone} objects left the table"


# -- ThinkGrasp's heavy-clutter files ----------------------------------------------------------------------

TG_DIR = Path(__file__).parents[1] / "data" / "thinkgrasp_heavy_unseen"
#: What the six files of ThinkGrasp's heavy_unseen/ hold: instruction, target, the target's object file.
TG_FILES = {
    "case00-round": ("grasp a ball", (2,), "017_softball"),
    "case01-round_hard": ("grasp a ball", (17,), "019_tennis_ball"),
    "case02-container": ("get something to hold other things", (7,), "015_yellow_bowl"),
    "case03-container_hard": ("get something to hold other things", (0,), "016_yellow_cup"),
    "case04-fruit": ("I need a fruit", (0,), "037_mango"),
    "case05-fruit_hard": ("I need a fruit", (0,), "037_mango"),
}
#: ThinkGrasp's constants.py: UNSEEN_KEYWORD_DIR_MAP (keyword -> files), with the keyword type its templates
#: give it; its general label "suger" is the catalog's label "sugar".
TG_KEYWORD_FILES = {
    ("sugar", "label"): ["suger_1", "suger_2"],
    ("container", "general_label"): ["soap_dish", "yellow_cup"],
    ("yellow", "color_shape"): ["yellow_bowl", "yellow_cup"],
    ("red", "color_shape"): ["red_marker"],
    ("clean", "function"): ["bleach_cleanser", "blue_moon", "magic_clean", "shampoo"],
}


def _tg_stems(path: Path) -> list[str]:
    return [line.split()[0].split("/")[-1][:-5] for line in path.read_text().splitlines()[2:] if line.strip()]


def test_the_six_thinkgrasp_files_are_the_public_ones() -> None:
    paths = sorted(TG_DIR.glob("*.txt"))
    assert [p.stem for p in paths] == sorted(TG_FILES)
    for path in paths:
        instruction, targets, target_file = TG_FILES[path.stem]
        lines = [line for line in path.read_text().splitlines() if line.strip()]
        assert lines[0] == instruction and tuple(int(t) for t in lines[1].split()) == targets, path
        assert len(lines) - 2 == 30, path
        assert _tg_stems(path)[targets[0]] == target_file, path
        for line in lines[2:]:
            ref, *pose = line.split()
            assert ref.startswith("assets/unseen_objects_40/") and ref.endswith(".urdf") and len(pose) == 6
            assert float(pose[2]) == pytest.approx(0.2), "ThinkGrasp drops every object from z = 0.2 m"


def test_thinkgrasp_files_load_through_the_name_table_and_only_the_target_answers() -> None:
    from vlgrasp_env.objects import ObjectCatalog
    from vlgrasp_env.testcases.thinkgrasp_ids import THINKGRASP_OBJECTS

    catalog = ObjectCatalog.default()
    for path in sorted(TG_DIR.glob("*.txt")):
        case = load_test_case(path, catalog)
        stems = _tg_stems(path)
        assert len(case.objects) == 30 and case.targets == TG_FILES[path.stem][1], path
        assert [o.reference for o in case.objects] == [THINKGRASP_OBJECTS[s].catalog_name for s in stems]
        assert all(o.source.endswith(f"/{s}.urdf") for o, s in zip(case.objects, stems, strict=True))
        assert case.stand_ins == () and case.instruction == TG_FILES[path.stem][0]
        assert case.original_instruction == case.instruction, "nothing is rewritten"
        assert case.keyword_objects(catalog) == case.targets, (path, case.keyword(catalog))
        unseen = {o.reference for o in case.objects if catalog[o.reference].split == "unseen"}
        assert {o.reference for o in case.objects} - unseen <= {"tennis_ball"}, path


def test_the_name_table_follows_thinkgrasp() -> None:
    from vlgrasp_env.objects import ObjectCatalog
    from vlgrasp_env.testcases.thinkgrasp_ids import ADDED_OBJECTS, THINKGRASP_OBJECTS, lookup

    catalog = ObjectCatalog.default()
    stems = sorted({s for p in TG_DIR.glob("*.txt") for s in _tg_stems(p)})
    assert list(THINKGRASP_OBJECTS) == stems, "one row per object file the six files name"
    by_name = {stem.split("_", 1)[1]: row for stem, row in THINKGRASP_OBJECTS.items()}
    for (keyword, kind), names in TG_KEYWORD_FILES.items():
        wrong = [n for n in names if not satisfies(catalog[by_name[n].catalog_name], keyword, kind)]
        assert not wrong, f"{keyword!r}: {wrong}"
    for row in THINKGRASP_OBJECTS.values():
        label = row.label.replace("suger", "sugar")
        assert not label or label in catalog[row.catalog_name].labels, row
    assert len(ADDED_OBJECTS) == 12 and all(catalog[n].split == "unseen" for n in ADDED_OBJECTS)
    assert lookup("assets/unseen_objects_40/017_softball.urdf") is THINKGRASP_OBJECTS["017_softball"]
    assert lookup("017_softball") is THINKGRASP_OBJECTS["017_softball"] and lookup("softball") is None


def test_the_docs_carry_the_name_table() -> None:
    from vlgrasp_env.testcases.thinkgrasp_ids import markdown_table

    doc = (Path(__file__).parents[2] / "docs" / "testcases.md").read_text()
    assert markdown_table() in doc, "paste thinkgrasp_ids.markdown_table() into docs/testcases.md"


@pytest.mark.parametrize("layout", ["assets", "parent"])
def test_thinkgrasp_files_load_from_an_assets_folder(tmp_path: Path, layout: str) -> None:
    stems = {s for p in TG_DIR.glob("*.txt") for s in _tg_stems(p)}
    folder = tmp_path / "assets" / "unseen_objects_40"
    folder.mkdir(parents=True)
    for stem in stems:
        (folder / f"{stem}.urdf").write_text(f"<robot name='{stem}'/>")
    given = tmp_path if layout == "parent" else tmp_path / "assets"
    for path in sorted(TG_DIR.glob("*.txt")):
        case = load_test_case(path, assets=given)
        expected = [(folder / f"{s}.urdf").resolve() for s in _tg_stems(path)]
        assert [Path(o.reference) for o in case.objects] == expected, path
        assert case.targets == TG_FILES[path.stem][1]


def test_a_thinkgrasp_file_the_table_lacks_is_named_with_its_line_and_the_fix(tmp_path: Path) -> None:
    from vlgrasp_env.objects import ObjectCatalog

    path = tmp_path / "mine.txt"
    path.write_text(
        "grasp a ball\n0\nassets/unseen_objects_40/017_softball.urdf 0.5 0 0.2 0 0 0\n"
        "assets/unseen_objects_40/031_spoon.urdf 0.5 0 0.2 0 0 0\n"
    )
    with pytest.raises(TestCaseError) as err:
        load_test_case(path, ObjectCatalog.default())
    message = str(err.value)
    assert re.search(r"mine\.txt:4: object file '.*/031_spoon\.urdf' does not exist", message)
    assert "ThinkGrasp object 031_spoon is not in the name table" in message
    assert "vlgrasp_env/testcases/thinkgrasp_ids.py" in message
    assert "folder holding unseen_objects_40/" in message


def test_a_thinkgrasp_target_must_answer_the_instruction(monkeypatch: pytest.MonkeyPatch) -> None:
    from dataclasses import replace

    from vlgrasp_env.objects import ObjectCatalog
    from vlgrasp_env.testcases import thinkgrasp_ids

    row = thinkgrasp_ids.THINKGRASP_OBJECTS["037_mango"]
    monkeypatch.setitem(thinkgrasp_ids.THINKGRASP_OBJECTS, "037_mango", replace(row, catalog_name="battery"))
    pattern = r"case04-fruit\.txt:2: targets 0 \(.*037_mango\.urdf -> battery\).*thinkgrasp_ids\.py"
    with pytest.raises(TestCaseError, match=pattern):
        load_test_case(TG_DIR / "case04-fruit.txt", ObjectCatalog.default())


def test_thinkgrasp_files_settle_with_their_targets_on_the_table() -> None:
    settled = _fallen_per_file(TG_DIR)
    assert len(settled) == 6
    for path, (target_gone, gone) in settled.items():
        assert not target_gone, f"{path}: a target left the table"
        assert gone <= 5, f"{path}: {gone} of 30 objects left the table"


# -- arrangements that cannot give a winnable episode -----------------------------------------------------


@pytest.mark.parametrize(
    ("pose", "message"),
    [
        ("0.9 0.0 0.2", r"\(x, y\) = \(0\.9000, 0\.0000\) m lies off the table"),
        ("0.5 -0.3 0.2", "lies off the table"),
        ("0.5 0.0 -0.05", "below the table top"),
        ("0.5 0.0 0.6", "above the workspace"),
    ],
)
def test_poses_off_or_under_the_table_are_rejected(tmp_path: Path, pose: str, message: str) -> None:
    path = tmp_path / "off.txt"
    path.write_text(f"give me the banana\n1\nred_apple 0.5 0 0.2 0 0 0\nbanana {pose} 0 0 0\n")
    with pytest.raises(TestCaseError, match=rf"off\.txt:4: 'banana' at .*{message}"):
        load_test_case(path)


def test_poses_on_the_workspace_edge_are_kept(tmp_path: Path) -> None:
    path = tmp_path / "edge.txt"
    path.write_text("give me the banana\n0\nbanana 0.728 -0.229 0.0 0 0 0\n")
    assert load_test_case(path).objects[0].pose.x == pytest.approx(0.728)


def test_duplicate_target_indices_are_rejected(tmp_path: Path) -> None:
    path = tmp_path / "dup.txt"
    path.write_text("I need a fruit\n0 1 0\nbanana 0.5 0 0.2 0 0 0\nred_apple 0.45 0 0.2 0 0 0\n")
    with pytest.raises(TestCaseError, match=r"dup\.txt:2: target indices \[0\] are listed more than once"):
        load_test_case(path)
    with pytest.raises(TestCaseError, match="more than once"):
        make_test_case("I need a fruit", [1, 1], [("banana", Pose(0.5, 0, 0.2, 0, 0, 0))] * 2)


def test_more_objects_than_the_environment_holds_are_rejected(tmp_path: Path) -> None:
    path = tmp_path / "crowd.txt"
    path.write_text("give me the banana\n0\n" + "banana 0.5 0 0.2 0 0 0\n" * 41)
    with pytest.raises(TestCaseError, match=r"crowd\.txt:43: more than 40 objects"):
        load_test_case(path)
    path.write_text("give me the banana\n0\n" + "banana 0.5 0 0.2 0 0 0\n" * 40)
    assert len(load_test_case(path).objects) == 40

    from vlgrasp_env.testcases import MAX_OBJECTS

    assert MAX_OBJECTS == 40, "reset(options={'num_objects': n}) accepts 1 to 40"


def test_a_folder_is_not_an_arrangement_file(tmp_path: Path) -> None:
    with pytest.raises(TestCaseError, match="is a folder"):
        load_test_case(tmp_path)


def test_reset_and_the_cli_pass_the_assets_folder_through(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import gymnasium as gym

    from vlgrasp_agents.cli import main

    path = sorted(VLG_DIR.glob("*.txt"))[0]
    env = gym.make("VLGraspClutter-v0")
    try:
        with pytest.raises(TestCaseError, match="assets folder does not exist"):
            env.reset(options={"test_case": str(path), "assets": str(tmp_path / "nowhere")})
        with pytest.raises(ValueError, match="only applies with"):
            env.reset(options={"assets": str(tmp_path)})
    finally:
        env.close()
    args = ["evaluate", "random", "--cases", str(path), "--runs", "1", "--assets", str(tmp_path / "nowhere")]
    assert main(args) == 2  # the CLI reports the user's error in one line
    assert "assets folder does not exist" in capsys.readouterr().err


def test_cases_built_in_code_are_checked_like_files() -> None:
    banana = ("banana", Pose(0.5, 0.0, 0.05))
    with pytest.raises(TestCaseError, match=r"object 1 \('banana'\) has a non-finite pose"):
        make_test_case("give me the banana", [0], [banana, ("banana", Pose(0.5, float("nan"), 0.05))])
    with pytest.raises(TestCaseError, match="41 objects, more than 40"):
        make_test_case("give me the banana", [0], [banana] * 41)
    with pytest.raises(TestCaseError, match="no objects"):
        TestCase("give me the banana", (0,), ())
    off_table = make_test_case("give me the banana", [0], [("banana", Pose(3.0, 0.0, 0.05))], name="off")
    with pytest.raises(TestCaseError, match="lies off the table"):
        off_table.check_poses()
