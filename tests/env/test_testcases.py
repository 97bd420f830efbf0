"""Arrangement files: round trip, errors that name file and line, and the shipped seen/unseen cases."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlgrasp_env.scene import Pose
from vlgrasp_env.testcases import (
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


def test_ten_seen_and_five_unseen_cases_are_shipped() -> None:
    assert len(list_test_cases("seen")) == 10
    assert len(list_test_cases("unseen")) == 5
    with pytest.raises(ValueError, match="split"):
        list_test_cases("train")


@pytest.mark.parametrize("split", ["seen", "unseen"])
def test_shipped_cases_use_their_split_and_keywords(split: str) -> None:
    from vlgrasp_env.language import satisfies
    from vlgrasp_env.objects import ObjectCatalog

    catalog = ObjectCatalog.default()
    for path in list_test_cases(split):
        case = load_test_case(path, catalog)
        assert all(catalog[o.reference].split == split for o in case.objects), path
        keyword, kind = case.keyword(catalog)
        assert keyword is not None, f"{path}: instruction {case.instruction!r} fits no template"
        flags = [satisfies(catalog[o.reference], keyword, kind) for o in case.objects]
        assert sorted(np.flatnonzero(flags).tolist()) == sorted(case.targets), path


@pytest.mark.parametrize("split", ["seen", "unseen"])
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
                np.linalg.norm(np.subtract(Pose.from_body(obj.body, sim.client).position, o.pose.position))
                for obj, o in zip(objs, case.objects, strict=True)
            )
            assert moved < 0.02, f"{path}: an object settled {moved:.3f} m away from its saved pose"
    finally:
        sim.close()
