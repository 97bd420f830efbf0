"""The early-exit benchmark plays each attempt both ways and reports agreement, steps and time."""

from __future__ import annotations

from benchmarks.early_exit import compare


def test_both_ways_agree_on_a_random_pile_and_the_early_exit_is_restored() -> None:
    result = compare(scenes=1, dev=None)
    assert result["attempts"] >= 1 and result["random_piles"] == 1 and result["dev_arrangements"] == 0
    assert result["same_outcome"] == 1.0 and result["differing"] == []
    assert result["mean_steps"]["early_exit"] <= result["mean_steps"]["full"]
    assert result["load_average_1min"] is not None
