"""The clutter benchmark's failure classes: each attempt gets the class its report and owner imply."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from benchmarks.clutter_grasps import FAILURE_CLASSES, NO_GRASP_CAUSES, classify, no_grasp_cause, summarise


def attempt(**fields: Any) -> dict[str, Any]:
    base: dict[str, Any] = {
        "outcome": "failed",
        "grasped": None,
        "owner": 5,
        "owner_name": "banana",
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
        attempt(outcome="other", on_target=False, grasps_assigned_to_target=0, grasped="pear"),
        attempt(outcome="target", grasped="banana"),
    ]
    for a in tries:
        a["class"] = classify(a)
    summary = summarise([{"success": True, "attempts": tries}])
    assert summary["failed_fraction"] == pytest.approx(1 / 3) and summary["motions"] == 3.0
    assert summary["target_lift_rate"] == pytest.approx(1 / 2)
    assert summary["failures"]["slip during lift"] == 1 and sum(summary["failures"].values()) == 1
    assert summary["visible_target_box_with_grasp_rate"] == pytest.approx(2 / 3)
    assert summary["outcomes"] == {
        "lifted the grasp's object": 1,
        "lifted another object": 1,
        "lifted nothing": 1,
    }


def test_the_failures_of_test_arrangements_are_listed_per_arrangement() -> None:
    def classified(**fields: Any) -> dict[str, Any]:
        a = attempt(**fields)
        a["class"] = classify(a)
        return a

    slip, lift = classified(touching_after_close=[[5, 2]]), classified(outcome="target")
    summary = summarise(
        [
            {"case": "09_drill", "success": True, "attempts": [slip, slip, lift]},
            {"case": "09_drill", "success": True, "attempts": [slip, lift]},
            {"case": "02_eat", "success": True, "attempts": [lift]},
            {"case": None, "success": True, "attempts": [slip, lift]},  # a random scene
        ]
    )
    assert summary["failures_by_case"] == {"09_drill": {"slip during lift": 3}}


class _Proposer:
    def __init__(self, causes: dict[int, str]) -> None:
        self.causes = causes

    def diagnose(self, cloud: object, body: int, workspace: object) -> str:
        return self.causes[body]


class _Env:
    """What ``no_grasp_cause`` reads of the env: boxes, targets, owners and the proposer."""

    def __init__(
        self, boxes: list[int], targets: set[int], owners: list[int], causes: dict[int, str]
    ) -> None:
        self.box_bodies = np.array(boxes)
        self.target_bodies = targets
        self._owners = np.array(owners)
        self.proposer = _Proposer(causes)
        self.point_cloud = None
        self.workspace = None

    def grasp_owners(self) -> np.ndarray:
        return self._owners


def test_a_visible_target_without_a_grasp_gets_the_latest_stage_any_target_reached() -> None:
    causes = {5: "every fit on it collides", 6: "missed by sampling", 7: "too few points"}
    grasp_map = np.array([[1, 0], [0, 0], [0, 0]], dtype=np.int8)  # box 4 owns grasp 0
    observation = {"box_grasp_map": grasp_map}
    env = _Env([4, 5, 6], {5, 6}, [4, 8], causes)
    assert no_grasp_cause(env, observation) == "missed by sampling"  # type: ignore[arg-type]
    env = _Env([4, 5, 7], {5, 7}, [4, 8], causes)
    assert no_grasp_cause(env, observation) == "every fit on it collides"  # type: ignore[arg-type]
    env = _Env([4, 5, 6], {5}, [4, 5], causes)  # a grasp lies on the target, but its box owns none
    assert no_grasp_cause(env, observation) == NO_GRASP_CAUSES[0]  # type: ignore[arg-type]
    env = _Env([4, 5, 6], {4}, [4, 8], causes)  # the target's box owns a grasp
    assert no_grasp_cause(env, observation) is None  # type: ignore[arg-type]
    env = _Env([4, 5, 6], {9}, [4, 8], causes)  # no target visible
    assert no_grasp_cause(env, observation) is None  # type: ignore[arg-type]


def test_an_attempt_records_the_grasps_geometry_and_its_owners_name() -> None:
    from benchmarks.clutter_grasps import grasp_geometry
    from vlgrasp_env.env import VLGraspClutterEnv

    env = VLGraspClutterEnv()
    try:
        env.reset(seed=3, options={"stage": 2})
        owners = env.grasp_owners()
        action = int(np.flatnonzero(owners >= 0)[0])
        geometry = grasp_geometry(env, action, int(owners[action]))
        names = {o.body: o.name for o in env.scene.objects}  # type: ignore[union-attr]
        assert geometry["owner_name"] == names[int(owners[action])]
        assert geometry["width"] == round(float(env.grasp_set.widths[action]), 4)
        assert 0.0 <= geometry["tilt_deg"] <= 90.0
        assert -0.01 < geometry["depth_below_top"] < 0.3  # the centre lies within its owner's height
        # the owner is smaller than the workspace, and a grasp on it lies within its reach
        assert 0.0 <= geometry["com_offset"] < 0.15
        assert grasp_geometry(env, action, -1)["com_offset"] is None
        assert grasp_geometry(env, action, -1)["owner_name"] is None
    finally:
        env.close()


def test_target_grasps_are_counted_per_score_band() -> None:
    from benchmarks.clutter_grasps import lift_by_score

    attempts = [
        attempt(score=0.2, outcome="failed", **{"class": "slip during lift"}),
        attempt(score=0.6, outcome="target", **{"class": None}),
        attempt(score=1.0, outcome="target", **{"class": None}),
        attempt(score=0.95, outcome="failed", **{"class": "slip during lift"}),
        attempt(outcome="target", **{"class": None}),  # recorded before scores were: in no band
    ]
    assert lift_by_score(attempts) == {
        "0.0-0.5": {"attempts": 1, "lifted_target": 0, "slips": 1},
        "0.5-0.9": {"attempts": 1, "lifted_target": 1, "slips": 0},
        "0.9-1.0": {"attempts": 2, "lifted_target": 1, "slips": 1},
    }


def test_target_grasps_are_counted_per_band_of_distance_from_the_centre_of_mass() -> None:
    from benchmarks.clutter_grasps import lift_by_com_offset

    attempts = [
        attempt(com_offset=0.005, outcome="target", **{"class": None}),
        attempt(com_offset=0.02, outcome="target", **{"class": None}),  # a bound belongs to the band above
        attempt(com_offset=0.05, outcome="failed", **{"class": "not between the pads"}),
        attempt(com_offset=0.09, outcome="failed", **{"class": "slip during lift"}),
        attempt(com_offset=None, outcome="target", **{"class": None}),  # no owner in the scene: in no band
    ]
    assert lift_by_com_offset(attempts) == {
        "0-2 cm": {"attempts": 1, "lifted_target": 1, "slips": 0},
        "2-4 cm": {"attempts": 1, "lifted_target": 1, "slips": 0},
        "4-6 cm": {"attempts": 1, "lifted_target": 0, "slips": 0},
        "6+ cm": {"attempts": 1, "lifted_target": 0, "slips": 1},
    }


def test_dev_arrangements_are_played_under_their_folder_names(tmp_path: Any, monkeypatch: Any) -> None:
    import json

    import benchmarks.common
    from benchmarks.clutter_grasps import main
    from vlgrasp_env.testcases import list_test_cases

    dev = tmp_path / "dev" / "s1"
    dev.mkdir(parents=True)
    (dev / "00_case.txt").write_text(list_test_cases("seen")[0].read_text(encoding="utf-8"), encoding="utf-8")
    monkeypatch.setattr(benchmarks.common, "RESULTS", tmp_path / "results")
    assert main(["--runs", "0", "--scenes", "0", "--dev", str(tmp_path / "dev"), "--dev-runs", "1"]) == 0
    result = json.loads((tmp_path / "results" / "clutter_grasps.json").read_text(encoding="utf-8"))
    assert result["dev_arrangements"] == 1
    (episode,) = result["episodes"]["dev"]
    assert episode["case"] == "s1/00_case"
    assert result["summary"]["dev"]["episodes"] == 1


def test_a_dev_folder_without_arrangements_is_refused(tmp_path: Any, capsys: Any) -> None:
    from benchmarks.clutter_grasps import main

    with pytest.raises(SystemExit):
        main(["--runs", "0", "--dev", str(tmp_path)])
    assert f"no arrangement files (*.txt) under {tmp_path}" in capsys.readouterr().err


def test_a_negative_clearing_limit_other_than_minus_one_is_refused(capsys: Any) -> None:
    from benchmarks.clutter_grasps import main

    with pytest.raises(SystemExit):
        main(["--runs", "0", "--scenes", "0", "--max-clears", "-2"])
    assert "--max-clears must be >= 0, or -1 for no limit, got -2" in capsys.readouterr().err


def test_what_if_values_hold_for_the_run_only() -> None:
    from benchmarks.clutter_grasps import what_if
    from vlgrasp_env.robots import primitive, robotiq

    force, spin = primitive.GRIP_FORCE, robotiq.PAD_SPINNING_FRICTION
    with pytest.raises(RuntimeError), what_if({"grip_force": 2 * force, "pad_spinning_friction": 0.5}):
        assert primitive.GRIP_FORCE == 2 * force and robotiq.PAD_SPINNING_FRICTION == 0.5
        raise RuntimeError("the run failed")
    assert primitive.GRIP_FORCE == force and robotiq.PAD_SPINNING_FRICTION == spin


def test_the_outline_switch_turns_the_check_off_for_new_proposers_during_the_run_only() -> None:
    from benchmarks.clutter_grasps import what_if
    from vlgrasp_env.grasping import AntipodalGraspProposer

    with what_if({"outline_check": 0.0}):
        assert AntipodalGraspProposer().outline_check is False
    assert AntipodalGraspProposer().outline_check is True


def test_a_what_if_value_must_be_positive(capsys: Any) -> None:
    from benchmarks.clutter_grasps import main

    with pytest.raises(SystemExit):
        main(["--runs", "0", "--scenes", "0", "--grip-force", "0"])
    assert "--grip-force must be a positive number, got 0.0" in capsys.readouterr().err


def test_a_run_records_its_what_if_values_and_the_resting_rule(tmp_path: Any, monkeypatch: Any) -> None:
    import json

    import benchmarks.common
    from benchmarks.clutter_grasps import main
    from vlgrasp_env.robots import primitive

    force = primitive.GRIP_FORCE
    monkeypatch.setattr(benchmarks.common, "RESULTS", tmp_path)
    argv = ["--runs", "0", "--scenes", "1", "--grip-force", "35", "--clear-resting", "--name", "what_if"]
    assert main(argv) == 0
    result = json.loads((tmp_path / "what_if.json").read_text(encoding="utf-8"))
    assert result["what_if"] == {"grip_force": 35.0} and result["clear_resting"] is True
    assert primitive.GRIP_FORCE == force


def test_a_body_settled_on_a_target_is_found_resting_on_it() -> None:
    from benchmarks.clutter_grasps import resting_on
    from vlgrasp_env.env import VLGraspClutterEnv

    env = VLGraspClutterEnv()
    try:
        env.reset(seed=3, options={"stage": 2})
        bullet = env.sim.bullet
        target = next(iter(env.target_bodies))
        other = next(b for b in env.scene.bodies if b not in env.target_bodies)  # type: ignore[union-attr]
        quaternion = (0.0, 0.0, 0.0, 1.0)
        bullet.resetBasePositionAndOrientation(other, (0.3, 0.2, 0.3), quaternion)  # off the pile, in the air
        assert other not in resting_on(env, env.target_bodies)
        top = bullet.getAABB(target)[1][2]
        x, y, _ = env.body_position(target)
        bullet.resetBasePositionAndOrientation(other, (x, y, top + 0.05), quaternion)
        # the env leaves a settled pile asleep: wake the dropped body so that it falls
        bullet.changeDynamics(other, -1, activationState=bullet.ACTIVATION_STATE_WAKE_UP)
        for _ in range(240):  # let it fall and come to rest
            bullet.stepSimulation()
        assert other in resting_on(env, env.target_bodies)
    finally:
        env.close()


def test_target_grasps_are_counted_with_and_without_a_body_lying_on_the_target() -> None:
    from benchmarks.clutter_grasps import lift_by_load

    attempts = [
        attempt(bodies_on_owner=0, outcome="target", **{"class": None}),
        attempt(bodies_on_owner=1, outcome="failed", **{"class": "slip during lift"}),
        attempt(bodies_on_owner=3, outcome="target", **{"class": None}),
        attempt(bodies_on_owner=None, outcome="target", **{"class": None}),  # owner not in the scene
    ]
    assert lift_by_load(attempts) == {
        "nothing on it": {"attempts": 1, "lifted_target": 1, "slips": 0},
        "a body on it": {"attempts": 2, "lifted_target": 1, "slips": 1},
    }
