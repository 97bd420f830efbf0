"""``benchmarks.object_grasps``: one object alone, its best grasps executed; names are checked first."""

from __future__ import annotations

from typing import Any

import pytest


def test_an_unknown_object_is_refused_before_anything_runs(capsys: Any) -> None:
    from benchmarks.object_grasps import main

    with pytest.raises(SystemExit):
        main(["--objects", "mangoo"])
    assert "--objects: unknown ['mangoo']" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--objects", "mango", "--added"])


def test_a_lone_ball_is_lifted_and_counted_per_object() -> None:
    from benchmarks.object_grasps import measure

    result = measure(["white_ball"], poses=1, seed=0, progress=False)
    row = result["per_object"]["white_ball"]
    assert result["trials"] == row["poses"] == 1 and row["poses_without_candidates"] == 0
    assert row["top1_success"] == 1.0 and result["top1_success"] == 1.0
