"""The proposer A/B timing reports a median CPU time of real proposals with the load beside it."""

from __future__ import annotations

import pytest

from benchmarks.proposer_timing import main, measure


def test_one_scene_gives_a_median_with_the_load() -> None:
    result = measure(scenes=1, repeats=2)
    assert result["proposals"] == 2 and result["load_average_1min"] is not None
    assert result["median_cpu_ms"] is not None and result["median_cpu_ms"] > 0
    assert result["cloud_points_median"] is not None and result["cloud_points_median"] > 1000
    with pytest.raises(SystemExit):
        main(["--scenes", "0"])
