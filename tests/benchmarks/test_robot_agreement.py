"""Robot agreement: the per-arrangement and disturbance summaries, and the episode mode's arguments."""

from __future__ import annotations

import pytest

from benchmarks.robot_agreement import main, others_moved, per_case_agreement


def record(case: str, floating: int | None, ur5e: int | None, moved: float) -> dict[str, object]:
    return {"case": case, "floating": floating, "ur5e": ur5e, "floating_moved_m": moved, "ur5e_moved_m": 0.0}


def test_agreement_is_summarised_per_arrangement_and_disturbance_per_outcome() -> None:
    records = [record("a", 5, 5, 0.01), record("a", None, 7, 0.03), record("b", None, None, 0.05)]
    cases = per_case_agreement(records)
    assert cases["a"] == {"grasps": 2, "agreement": 0.5, "floating_lifts": 1, "ur5e_lifts": 2}
    assert cases["b"]["agreement"] == 1.0 and cases["b"]["ur5e_lifts"] == 0
    moved = others_moved(records)
    assert moved["floating"]["failed_median"] == pytest.approx(0.04)  # the two attempts that lifted nothing
    assert moved["floating"]["lifted_mean"] == pytest.approx(0.01)
    assert moved["ur5e"]["failed_mean"] == 0.0


def test_the_episode_mode_needs_the_arrangements(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--episodes", "2"])
    assert "give --cases too" in capsys.readouterr().err


def test_first_attempts_are_compared_only_where_choice_and_contacts_match() -> None:
    from benchmarks.robot_agreement import first_attempt_pairs

    floating = {
        ("a", 0): (3, True, ((7, 2),)),
        ("a", 1): (3, True, ((7, 2),)),
        ("b", 0): (1, False, ((4, 1),)),
        ("c", 0): (2, True, ((5, 2),)),
    }
    arm = {
        ("a", 0): (3, False, ((7, 2),)),  # same grasp, same contacts, dropped in the lift
        ("a", 1): (3, True, ((7, 1),)),  # other contacts: not compared
        ("b", 0): (1, True, ((4, 1),)),
        ("c", 0): (0, True, ((5, 2),)),  # another choice: not compared
    }
    pairs = first_attempt_pairs(floating, arm)
    assert (pairs["episodes"], pairs["same_choice"], pairs["same_contacts_after_close"]) == (4, 3, 2)
    assert pairs["lifted_with_same_contacts"] == {"both": 0, "floating only": 1, "ur5e only": 1, "neither": 0}
    assert pairs["floating_only_cases"] == ["a seed 0"]


def test_each_robot_gets_a_world_of_its_own_holding_the_same_scene() -> None:
    import numpy as np

    from benchmarks.robot_agreement import ROBOTS, build_scene
    from vlgrasp_env.objects import ObjectCatalog
    from vlgrasp_env.world import World

    catalog = ObjectCatalog.default()
    spec = ("drop", catalog.names("seen")[:4], False, 7)
    worlds = [World(catalog, robot=kind) for kind in ROBOTS]
    try:
        built = [build_scene(world, spec) for world in worlds]
        poses = [[pose.position for _, pose in scene.poses()] for scene, _ in built]
        assert len(poses[0]) == 4
        assert np.array_equal(poses[0], poses[1])  # the same drop settles the same in both worlds
        kinds = [type(world.robot).__name__ for world in worlds]
        assert kinds == ["FloatingGripper", "UR5eGripper"]  # one robot per world, added after the objects
    finally:
        for world in worlds:
            world.close()
