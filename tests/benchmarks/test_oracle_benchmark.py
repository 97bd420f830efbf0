"""``benchmarks.oracle``'s options: the clearing limit is checked before any episode runs."""

from __future__ import annotations

from typing import Any

import pytest


def test_a_negative_clearing_limit_other_than_minus_one_is_refused(capsys: Any) -> None:
    from benchmarks.oracle import main

    with pytest.raises(SystemExit):
        main(["--cases", "seen", "--max-clears", "-3"])
    assert "--max-clears must be >= 0, or -1 for no limit, got -3" in capsys.readouterr().err


def test_with_no_clears_allowed_the_oracle_takes_its_weak_target_grasp_instead() -> None:
    from benchmarks.oracle import run_episode
    from vlgrasp_env.env import VLGraspClutterEnv
    from vlgrasp_env.testcases import list_test_cases, load_test_case

    env = VLGraspClutterEnv()
    try:
        path = next(p for p in list_test_cases("seen") if p.stem.endswith("banana"))
        case = load_test_case(path, env.catalog)
        default = run_episode(env, case, 0, "oracle")
        never = run_episode(env, case, 0, "oracle", max_clears=0)
    finally:
        env.close()
    assert default["attempts"][0]["rule"] == "clear"  # its best banana grasp is weak: a neighbour goes first
    assert all(a["rule"] != "clear" for a in never["attempts"])
    assert never["attempts"][0]["rule"] in ("target", "owner")


def test_cases_take_a_folder_of_arrangement_files_and_refuse_anything_else(
    capsys: Any, tmp_path: Any
) -> None:
    import argparse

    from benchmarks.oracle import main, parse_case_sets

    folder = tmp_path / "thinkgrasp_heavy_unseen"
    folder.mkdir()
    with pytest.raises(SystemExit):
        main(["--cases", str(folder)])
    assert "holds no arrangement files" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--cases", "seen,nowhere"])
    assert "'nowhere' is not one of seen, unseen, heavy nor a folder" in capsys.readouterr().err
    (folder / "a.txt").write_text("give me the banana\n0\nbanana 0.5 0 0.05 0 0 0\n")
    sets = parse_case_sets(argparse.ArgumentParser(), f"heavy,{folder}")
    assert list(sets) == ["heavy", "thinkgrasp_heavy_unseen"] and sets["thinkgrasp_heavy_unseen"] == [
        folder / "a.txt"
    ]
