"""VLGraspClutterEnv: spaces, check_env, rewards, episode ends, invalid actions, determinism, rendering."""

from __future__ import annotations

import importlib.util
from collections.abc import Iterator

import gymnasium as gym
import numpy as np
import pybullet as pb
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env

import vlgrasp_env
from vlgrasp_env.env import VLGraspClutterEnv
from vlgrasp_env.grasping.base import GraspSet, PointCloud
from vlgrasp_env.scene import Pose
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace

HAS_UR5E = importlib.util.find_spec("vlgrasp_env.robots.ur5e") is not None


class TopDownProposer:
    """Top-down grasps at the centre of each object's points (cheats with ``object_ids``; tests only).

    Per object: the closing axis along the points' minor horizontal principal axis and its perpendicular;
    width from the point spread along it. Deterministic; ``rng`` only shuffles nothing.
    """

    def __init__(self, max_grasps: int = 20, per_object: int = 2) -> None:
        self.max_grasps = max_grasps
        self.per_object = per_object

    def propose(
        self,
        cloud: PointCloud,
        workspace: Workspace = DEFAULT_WORKSPACE,
        rng: np.random.Generator | None = None,
    ) -> GraspSet:
        if len(cloud) == 0 or cloud.object_ids is None:
            return GraspSet()
        pos, quat, width, score = [], [], [], []
        for body in np.unique(cloud.object_ids):
            pts = cloud.points[cloud.object_ids == body]
            if len(pts) < 10:
                continue
            centre = pts.mean(axis=0)
            xy = pts[:, :2] - centre[:2]
            _, vecs = np.linalg.eigh(xy.T @ xy)
            top = float(np.percentile(pts[:, 2], 90))
            for j in range(self.per_object):
                axis = vecs[:, j]  # minor axis first
                spread = xy @ axis
                w = float(spread.max() - spread.min())
                yaw = float(np.arctan2(axis[1], axis[0]))
                # grasp frame: z down, x = closing axis
                q = pb.getQuaternionFromEuler((np.pi, 0.0, -yaw))
                m = np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3)
                if m[:, 0] @ np.array([axis[0], axis[1], 0.0]) < 0.9:
                    q = pb.getQuaternionFromEuler((np.pi, 0.0, yaw))
                z = max(top - 0.015, top * 0.5)
                pos.append((centre[0], centre[1], z))
                quat.append(q)
                width.append(min(w, 0.08))
                score.append(1.0 / (1 + j) - 0.01 * len(pos))
        if not pos:
            return GraspSet()
        order = np.argsort(-np.array(score), kind="stable")[: self.max_grasps]
        return GraspSet(
            np.array(pos)[order], np.array(quat)[order], np.array(width)[order], np.array(score)[order]
        )


def make(env_id: str = "VLGraspClutter-v0", **kwargs) -> gym.Env:
    if "UR5e" in env_id and not HAS_UR5E:
        pytest.skip("the UR5e robot module is not in this tree yet")
    kwargs.setdefault("proposer", TopDownProposer())
    return gym.make(env_id, **kwargs)


@pytest.fixture()
def env() -> Iterator[VLGraspClutterEnv]:
    e = make()
    yield e.unwrapped  # type: ignore[misc]
    e.close()


def oracle_action(env: VLGraspClutterEnv, obs: dict) -> int:
    ids = env.box_bodies
    rows = [i for i, b in enumerate(ids) if b in env.target_bodies]
    cand = np.flatnonzero(obs["box_grasp_map"][rows].any(axis=0)) if rows else np.zeros(0, int)
    return int(cand[0]) if len(cand) else 0


def test_env_ids_are_registered() -> None:
    assert "VLGraspClutter-v0" in vlgrasp_env.ENV_IDS
    for env_id in vlgrasp_env.ENV_IDS:
        assert gym.spec(env_id).entry_point == "vlgrasp_env.env:VLGraspClutterEnv"


# Gymnasium's checker builds several envs per id (one per render mode, one for close): the default id runs
# in the default suite, the variants (same class, other defaults) in the slow one.
@pytest.mark.parametrize(
    "env_id",
    [
        pytest.param(i, marks=() if i == "VLGraspClutter-v0" else pytest.mark.slow)
        for i in vlgrasp_env.ENV_IDS
    ],
)
def test_check_env_passes(env_id: str) -> None:
    e = make(env_id, render_mode="rgb_array", num_objects=3)
    try:
        check_env(e.unwrapped)
    finally:
        e.close()


@pytest.mark.parametrize("env_id", vlgrasp_env.ENV_IDS)
def test_observation_layout(env_id: str) -> None:
    e = make(env_id, num_objects=6)
    try:
        obs, info = e.reset(seed=3)
        n, k = len(obs["crops"]), len(obs["grasps"])
        assert obs["crops"].shape == (n, 64, 64, 3) and obs["crops"].dtype == np.uint8
        assert obs["box_positions"].shape == (n, 3) and obs["box_positions"].dtype == np.float32
        assert obs["grasps"].shape == (k, 7) and obs["grasps"].dtype == np.float32
        assert obs["box_grasp_map"].shape == (n, k) and obs["box_grasp_map"].dtype == np.int8
        assert isinstance(obs["instruction"], str) and obs["instruction"]
        assert obs in e.observation_space
        for key in ("is_success", "grasped", "targets", "num_grasps", "stage", "keyword", "keyword_type"):
            assert key in info
        mask = e.unwrapped.action_masks()
        assert mask.shape == (e.action_space.n,) and mask.sum() == k
        np.testing.assert_array_equal(info["action_mask"], mask)
        # every box centre lies inside the workspace, on or above the table
        ws = e.unwrapped.workspace
        assert np.all(ws.contains(obs["box_positions"], margin=0.01))
    finally:
        e.close()


def test_stage_two_has_more_objects_and_grasps(env: VLGraspClutterEnv) -> None:
    _, info1 = env.reset(seed=1, options={"stage": 1})
    assert info1["stage"] == 1 and info1["num_objects"] <= 8
    _, info2 = env.reset(seed=1, options={"stage": 2})
    assert info2["stage"] == 2 and 8 < info2["num_objects"] <= 15
    _, info3 = env.reset(seed=1, options={"stage": 1, "num_objects": 4})
    assert info3["num_objects"] <= 4


def test_targets_are_the_objects_satisfying_the_keyword(env: VLGraspClutterEnv) -> None:
    from vlgrasp_env.language import satisfies

    for seed in range(3):
        _, info = env.reset(seed=seed)
        assert info["targets"], "reset must leave a target in the scene"
        names = [o.name for o in env.scene.objects]
        satisfying = sorted(
            n for n in names if satisfies(env.catalog[n], info["keyword"], info["keyword_type"])
        )
        assert sorted(info["targets"]) == satisfying
        assert info["keyword"] in info["instruction"]


def test_invalid_actions_raise_value_error_naming_the_range(env: VLGraspClutterEnv) -> None:
    obs, _ = env.reset(seed=0)
    k = len(obs["grasps"])
    assert 0 < k < env.action_space.n  # the double proposes fewer than K_max: padded indices exist
    for bad in (-1, k, env.action_space.n, env.action_space.n + 5, 1.5, "0", None, True, np.array([1, 2])):
        with pytest.raises(ValueError, match=r"valid actions are the integers 0\.\.\d+"):
            env.step(bad)
    with pytest.raises(ValueError, match="padded index"):
        env.step(k)
    # a valid one still works after the errors
    env.step(np.int64(0))


def test_step_before_reset_and_after_end_raise() -> None:
    e = make().unwrapped
    try:
        with pytest.raises(ResetNeeded, match="reset"):
            e.step(0)
        e.reset(seed=0, options={"stage": 1})
        done, steps = False, 0
        while not done:
            _, _, term, trunc, _ = e.step(0)
            done, steps = term or trunc, steps + 1
            assert steps <= 5
        with pytest.raises(ResetNeeded, match="episode has ended"):
            e.step(0)
    finally:
        e.close()


def test_rewards_and_termination_follow_the_stage_rules(env: VLGraspClutterEnv) -> None:
    seen_success = False
    for stage in (1, 2):
        for seed in range(2):
            obs, info = env.reset(seed=seed, options={"stage": stage, "num_objects": 6})
            limit = 5 if stage == 1 else 8
            for t in range(limit):
                obs, r, term, trunc, info = env.step(oracle_action(env, obs))
                assert info["num_grasps"] == t + 1
                if info["grasped"] is None:
                    assert r == -1.0 and not term
                elif info["is_success"]:
                    assert r == 2.0 and term
                    seen_success = True
                elif stage == 1:
                    assert r == -1.0
                else:
                    assert -1.0 <= r < 0.0
                if term or trunc:
                    break
            assert term or trunc, "episodes end within the stage's grasp limit"
    assert seen_success


def test_same_seed_and_actions_give_identical_episodes() -> None:
    def run() -> list:
        e = make().unwrapped
        out = []
        obs, _ = e.reset(seed=11, options={"stage": 2, "num_objects": 8})
        out.append(obs)
        for _ in range(3):
            obs, r, term, trunc, _ = e.step(oracle_action(e, obs))
            out.append((obs, r))
            if term or trunc:
                break
        e.close()
        return out

    from gymnasium.utils.env_checker import data_equivalence

    assert data_equivalence(run(), run(), exact=True)


def test_rgb_array_render_writes_the_instruction() -> None:
    e = make(render_mode="rgb_array")
    try:
        e.reset(seed=0)
        frame = e.render()
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
        band = frame[:15].astype(int)
        assert (band > 200).any(), "the caption's white text is drawn at the top"
    finally:
        e.close()


def test_crop_sources_for_the_baselines() -> None:
    for source, n_expected in (("image", 1), ("grid", 9)):
        e = make(crop_source=source).unwrapped
        try:
            obs, _ = e.reset(seed=0)
            assert len(obs["crops"]) == n_expected
            m = obs["box_grasp_map"]
            assert m.shape == (n_expected, len(obs["grasps"]))
            assert np.all(m.sum(axis=0) == 1), "each grasp belongs to exactly one image / grid box"
        finally:
            e.close()


def test_bad_arguments_are_rejected() -> None:
    with pytest.raises(ValueError, match="crop_source"):
        VLGraspClutterEnv(proposer=TopDownProposer(), crop_source="pixels")
    with pytest.raises(ValueError, match="stage"):
        VLGraspClutterEnv(proposer=TopDownProposer(), stage=3)
    e = VLGraspClutterEnv(proposer=TopDownProposer())
    try:
        with pytest.raises(ValueError, match="unknown reset options"):
            e.reset(seed=0, options={"stagee": 2})
        with pytest.raises(ValueError, match="valid range"):
            e.reset(seed=0, options={"num_objects": 0})
    finally:
        e.close()


@pytest.mark.slow
@pytest.mark.parametrize("env_id", vlgrasp_env.ENV_IDS)
def test_check_env_passes_with_the_default_proposer(env_id: str) -> None:
    e = gym.make(env_id, render_mode="rgb_array")
    try:
        check_env(e.unwrapped)
    finally:
        e.close()


def test_an_explicit_instruction_sets_keyword_and_targets(env: VLGraspClutterEnv) -> None:
    obs, info = env.reset(seed=2, options={"instruction": "give me the banana", "num_objects": 5})
    assert obs["instruction"] == "give me the banana"
    assert info["keyword"] == "banana" and info["targets"] == ["banana"]
    with pytest.raises(ValueError, match="no training or novel template"):
        env.reset(seed=2, options={"instruction": "juggle three oranges"})


def test_every_wait_is_bounded(env: VLGraspClutterEnv) -> None:
    from vlgrasp_env.env import SETTLE_AFTER_GRASP
    from vlgrasp_env.robots.primitive import max_grasp_steps

    obs, _ = env.reset(seed=4, options={"stage": 2, "num_objects": 8})
    for action in range(3):
        obs, _, term, trunc, info = env.step(min(action, len(obs["grasps"]) - 1))
        assert 0 <= info["physics_steps"] <= max_grasp_steps()
        assert 0 < info["settle_steps"] <= SETTLE_AFTER_GRASP
        if term or trunc:
            break


def test_a_reset_that_cannot_give_a_winnable_episode_raises(monkeypatch: pytest.MonkeyPatch) -> None:
    from vlgrasp_env.task import UnwinnableResetError
    from vlgrasp_env.testcases import make_test_case

    env = make()
    inner = env.unwrapped
    drop = inner.world.drop

    def everything_falls(names: list[str], rng: np.random.Generator, layout: str) -> list[object]:
        drop(names, rng, layout)
        for obj in list(inner.world.scene.objects):
            inner.world.scene.remove_object(obj)
        return []

    monkeypatch.setattr(inner.world, "drop", everything_falls)
    with pytest.raises(UnwinnableResetError, match="no target stayed on the table in 4 drops"):
        env.reset(seed=0)
    monkeypatch.undo()
    off = make_test_case("give me the banana", [0], [("banana", Pose(0.5, 2.0, 0.05))], name="off")
    with pytest.raises(ValueError, match="lies off the table"):
        env.reset(seed=0, options={"test_case": off})
    _, info = env.reset(seed=0, options={"max_grasps": np.int64(3)})  # numpy ints are ints
    assert info["max_grasps"] == 3 and type(info["max_grasps"]) is int
    env.close()


def test_the_last_step_says_why_the_episode_ended() -> None:
    env = make()
    env.reset(seed=1, options={"stage": 2, "max_grasps": 1})
    _, _, terminated, truncated, info = env.step(0)
    assert truncated or terminated
    if terminated:
        assert info["end_reason"] == "target grasped"
    elif not info["targets"]:
        assert info["end_reason"] == "no target left on the table"
    else:
        assert info["end_reason"] == "grasp budget spent"
    _, info = env.reset(seed=1, options={"stage": 2})
    _, _, terminated, truncated, info = env.step(0)
    assert "end_reason" not in info or terminated or truncated  # only the last step says it
    env.close()


def test_observation_accessors_before_the_first_reset_say_to_reset() -> None:
    env = make().unwrapped
    for read in (lambda: env.point_cloud, lambda: env.top_view):
        with pytest.raises(ResetNeeded, match="call reset"):
            read()
    env.close()
