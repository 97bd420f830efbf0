"""The scripted oracle's choice: the best target grasp, unless it is weak and a touching neighbour can be
cleared with a strong one."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from vlgrasp_agents.baselines.oracle import CLEARING_SCORE, MAX_CLEARS, WEAK_TARGET_SCORE, oracle_action
from vlgrasp_env.grasping.base import GraspSet, PointCloud

TARGET, NEIGHBOUR, FAR = 5, 6, 7
UPRIGHT = [0.0, 0.0, 0.0, 1.0]


class FakeEnv(SimpleNamespace):
    """What ``oracle_action`` reads from the env: three bodies in a row, the neighbour touching the target
    (5 mm apart) and the far body 20 cm away; grasp i lies on body i of (target, neighbour, far)."""

    def __init__(self, scores: list[float]) -> None:
        xs = {TARGET: 0.0, NEIGHBOUR: 0.045, FAR: 0.25}
        points = np.array([[xs[b] + dx, 0.0, 0.02] for b in xs for dx in (-0.02, 0.0, 0.02)])
        ids = np.repeat(list(xs), 3)
        centres = np.array([[xs[b], 0.0, 0.02] for b in xs])
        super().__init__(
            box_bodies=np.array(list(xs)),
            target_bodies={TARGET},
            grasp_set=GraspSet(centres, np.tile(UPRIGHT, (3, 1)), np.full(3, 0.04), np.array(scores)),
            point_cloud=PointCloud(points, object_ids=ids),
            scene=SimpleNamespace(bodies=list(xs)),
            _positions=centres,
        )

    def grasp_owners(self) -> np.ndarray:
        return self.box_bodies.copy()

    def body_position(self, body: int) -> np.ndarray:
        return self._positions[list(self.box_bodies).index(body)]

    def observation(self) -> dict[str, Any]:
        return {"box_grasp_map": np.eye(3, dtype=np.int8), "box_positions": self._positions}


def choose(
    scores: list[float],
    failed: list[tuple[np.ndarray, np.ndarray]] | None = None,
    cleared: int = 0,
    max_clears: int | None = MAX_CLEARS,
) -> tuple[int, str]:
    env = FakeEnv(scores)
    return oracle_action(
        env,  # type: ignore[arg-type]
        env.observation(),
        failed or [],
        cleared=cleared,
        max_clears=max_clears,
    )


def test_a_good_target_grasp_is_taken_even_when_a_neighbour_has_a_better_one() -> None:
    assert choose([WEAK_TARGET_SCORE + 0.05, 1.0, 1.0]) == (0, "target")


def test_a_weak_target_grasp_gives_way_to_clearing_the_touching_neighbour() -> None:
    assert choose([0.25, CLEARING_SCORE, 1.0]) == (1, "clear")


def test_no_clearing_without_a_strong_grasp_on_a_touching_neighbour() -> None:
    # the far body's perfect grasp does not count: it is not in the target's way
    assert choose([0.25, CLEARING_SCORE - 0.05, 1.0]) == (0, "target")


def test_a_neighbour_grasp_that_already_failed_is_not_tried_again() -> None:
    env = FakeEnv([0.25, 1.0, 1.0])
    failed = [(env.grasp_set.positions[1].copy(), env.grasp_set.quaternions[1].copy())]
    assert choose([0.25, 1.0, 1.0], failed) == (0, "target")


def test_after_max_clears_the_weak_target_grasp_is_tried() -> None:
    assert choose([0.25, 1.0, 1.0], cleared=MAX_CLEARS - 1) == (1, "clear")
    assert choose([0.25, 1.0, 1.0], cleared=MAX_CLEARS) == (0, "target")
    assert choose([0.25, 1.0, 1.0], cleared=5, max_clears=None) == (1, "clear")
    assert choose([0.25, 1.0, 1.0], max_clears=0) == (0, "target")
