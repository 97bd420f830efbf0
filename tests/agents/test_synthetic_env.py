"""SyntheticGroundingEnv settings that cannot be sampled raise a clear error instead of hanging."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp_agents.common import synthetic
from vlgrasp_agents.common.synthetic import SyntheticGroundingEnv, max_separated_points


def crowded(n: int, **kwargs: object) -> SyntheticGroundingEnv:
    return SyntheticGroundingEnv(max_boxes=n, max_grasps=4 * n, n_objects=(n, n), **kwargs)  # type: ignore[arg-type]


def test_settings_that_can_never_fit_are_refused_by_the_constructor() -> None:
    with pytest.raises(ValueError, match=r"up to 40 cannot be placed 0.08 m apart.*lower n_objects"):
        crowded(40)
    with pytest.raises(ValueError, match=r"cannot be placed 0.6 m apart"):
        SyntheticGroundingEnv(n_objects=(2, 3), min_separation=0.6)


def test_a_jammed_placement_raises_instead_of_hanging(monkeypatch: pytest.MonkeyPatch) -> None:
    # 30 centres 8 cm apart pass the packing bound but random placement jams at about 20-23
    monkeypatch.setattr(synthetic, "MAX_DRAWS_PER_SCENE", 3000)
    env = crowded(30)
    with pytest.raises(ValueError, match=r"could not place 30 objects 0.08 m apart.*3000 random draws"):
        env.reset(seed=0)


def test_twenty_objects_reset_and_keep_their_separation() -> None:
    env = crowded(20)
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        xy = obs["box_positions"][obs["box_mask"] > 0, :2].astype(np.float64)
        assert len(xy) == 20
        gaps = np.linalg.norm(xy[:, None] - xy[None], axis=-1) + np.eye(20)
        assert gaps.min() >= 0.08 - 1e-6


def test_packing_bound_counts_a_grid_and_refuses_bad_separation() -> None:
    assert max_separated_points(1.0, 1.0, 1.0) >= 4  # the four corners
    assert max_separated_points(0.388, 0.388, 0.08) == 37
    with pytest.raises(ValueError, match="separation must be > 0"):
        max_separated_points(1.0, 1.0, 0.0)
