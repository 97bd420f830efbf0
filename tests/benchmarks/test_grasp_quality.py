"""grasp_quality's margin test and per-object table: the nudge's size, the rebuilt piles, bad options."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from benchmarks import grasp_quality as gq
from vlgrasp_env.objects import ObjectCatalog


def test_a_nudge_moves_one_millimetre_and_turns_one_degree() -> None:
    rng = np.random.default_rng(0)
    position = np.array([0.5, 0.1, 0.03])
    quaternion = Rotation.from_euler("xyz", [180.0, 0.0, 30.0], degrees=True).as_quat()
    for _ in range(20):
        moved, turned = gq.nudged(position, quaternion, rng)
        assert np.linalg.norm(moved - position) == pytest.approx(gq.MARGIN_SHIFT)
        angle = (Rotation.from_quat(turned) * Rotation.from_quat(quaternion).inv()).magnitude()
        assert np.degrees(angle) == pytest.approx(gq.MARGIN_TURN_DEG)


def test_replicas_rebuild_the_pile_exactly_and_only_one_holds_the_idle_robot() -> None:
    catalog = ObjectCatalog.default()
    bench = gq.Bench(catalog, seed=0)
    replicas = gq.Replicas(catalog)
    try:
        bench.scene.drop_cluttered(["banana", "pear", "red_mug", "tape"], bench.rng)
        states = replicas.rebuild(bench)
        want = [bench.sim.body_pose(o.body) for o in bench.scene.objects]
        for world, scene in zip(replicas.worlds, replicas.scenes, strict=True):
            got = [world.sim.body_pose(o.body) for o in scene.objects]
            assert [o.name for o in scene.objects] == [o.name for o in bench.scene.objects]
            np.testing.assert_allclose([p for p, _ in got], [p for p, _ in want], atol=1e-9)
            np.testing.assert_allclose([q for _, q in got], [q for _, q in want], atol=1e-9)
        counts = [world.sim.body_count() for world in replicas.worlds]
        assert counts[1] > counts[0]  # the idle UR5e's arm and gripper
        replicas.discard(states)
    finally:
        replicas.close()
        bench.world.close()


def test_the_per_object_table_holds_each_objects_rates() -> None:
    tally = gq.Tally()
    tally.per_object = {"pear": [True, False], "banana": [True, True]}
    tally.per_object_top10 = {"pear": [0.5, 0.3], "banana": [1.0, 0.9]}
    table = gq.per_object_table(tally, {"pear": "seen", "banana": "unseen"})
    assert list(table) == ["banana", "pear"]
    assert table["pear"] == {"split": "seen", "poses": 2, "top1": 0.5, "top10": 0.4}


def test_an_unknown_object_is_named(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        gq.main(["--objects", "banana,no_such_thing", "--scenes", "0"])
    assert "no_such_thing" in capsys.readouterr().err
