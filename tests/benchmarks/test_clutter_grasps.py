"""The clutter benchmark's failure classes: each attempt gets the class its report and owner imply."""

from __future__ import annotations

from typing import Any

import pytest

from benchmarks.clutter_grasps import FAILURE_CLASSES, classify, summarise


def attempt(**fields: Any) -> dict[str, Any]:
    base: dict[str, Any] = {
        "outcome": "failed",
        "owner": 5,
        "on_target": True,
        "reason": "empty",
        "blocked": False,
        "touching_after_close": [],
        "target_visible": True,
        "grasps_on_target": 3,
        "grasps_assigned_to_target": 3,
    }
    return base | fields


@pytest.mark.parametrize(
    ("fields", "expected"),
    [
        ({"outcome": "target"}, None),
        ({"outcome": "other", "on_target": False}, None),  # clearing a neighbour on purpose
        ({"outcome": "other"}, "lifted the wrong object"),
        ({"reason": "collision"}, "pre-grasp collision"),
        ({"reason": "unreachable"}, "unreachable"),
        ({"touching_after_close": [[5, 2]]}, "slip during lift"),
        ({"touching_after_close": [[5, 2], [8, 1]], "blocked": True}, "slip during lift"),
        ({"touching_after_close": [[8, 1]], "blocked": True}, "blocked descent"),
        ({"touching_after_close": [[8, 2]]}, "closed on a neighbour"),
        ({"touching_after_close": [[5, 1]]}, "not between the pads"),
        ({"touching_after_close": []}, "not between the pads"),
    ],
)
def test_each_attempt_gets_one_class(fields: dict[str, Any], expected: str | None) -> None:
    name = classify(attempt(**fields))
    assert name == expected and (name is None or name in FAILURE_CLASSES)


def test_summary_counts_failures_lift_rate_and_target_coverage() -> None:
    tries = [
        attempt(touching_after_close=[[5, 2]]),
        attempt(outcome="other", on_target=False, grasps_assigned_to_target=0),
        attempt(outcome="target"),
    ]
    for a in tries:
        a["class"] = classify(a)
    summary = summarise([{"success": True, "attempts": tries}])
    assert summary["failed_fraction"] == pytest.approx(1 / 3) and summary["motions"] == 3.0
    assert summary["target_lift_rate"] == pytest.approx(1 / 2)
    assert summary["failures"]["slip during lift"] == 1 and sum(summary["failures"].values()) == 1
    assert summary["visible_target_box_with_grasp_rate"] == pytest.approx(2 / 3)
