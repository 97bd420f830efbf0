"""FixedSizeObservation: the shared fixed-size layout, padding, masks, and SB3's env checker."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.error import ResetNeeded

from tests.env.test_env import TopDownProposer, make
from vlgrasp_env.wrappers import FixedSizeObservation, decode_instruction, encode_instruction


def wrapped(max_boxes: int = 20, max_grasps: int = 100, **kwargs) -> FixedSizeObservation:
    kwargs.setdefault("num_objects", 3)
    return FixedSizeObservation(
        make(proposer=TopDownProposer(max_grasps=12), **kwargs), max_boxes, max_grasps
    )


def test_instruction_bytes_round_trip() -> None:
    code = encode_instruction("give me the red mug, please!")
    assert code.shape == (128,) and code.dtype == np.uint8
    assert decode_instruction(code) == "give me the red mug, please!"
    long = encode_instruction("é" * 100)  # 200 bytes: cut on a character boundary
    assert decode_instruction(long) == "é" * 64


def test_layout_padding_and_masks() -> None:
    env = wrapped()
    try:
        obs, info = env.reset(seed=0)
        native = env.unwrapped._observation()
        n, k = len(native["crops"]), len(native["grasps"])
        assert obs in env.observation_space
        assert obs["crops"].shape == (20, 64, 64, 3) and obs["grasps"].shape == (100, 7)
        assert obs["box_grasp_map"].shape == (20, 100) and obs["instruction"].shape == (128,)
        assert obs["box_mask"].sum() == n and obs["grasp_mask"].sum() == k
        np.testing.assert_array_equal(obs["crops"][:n], native["crops"])
        assert (
            not obs["crops"][n:].any() and not obs["grasps"][k:].any() and not obs["box_grasp_map"][n:].any()
        )
        np.testing.assert_array_equal(obs["box_grasp_map"][:n, :k], native["box_grasp_map"])
        assert decode_instruction(obs["instruction"]) == native["instruction"]
        assert env.action_masks().sum() == k and info["action_mask"].shape == (100,)
        with pytest.raises(ValueError, match="padded index"):
            env.step(k)
    finally:
        env.close()


def test_cutting_keeps_the_first_boxes_and_grasps() -> None:
    env = wrapped(max_boxes=2, max_grasps=3)
    try:
        obs, _ = env.reset(seed=0)
        native = env.unwrapped._observation()
        assert obs["box_mask"].tolist() == [1, 1] and obs["grasp_mask"].tolist() == [1, 1, 1]
        np.testing.assert_array_equal(obs["grasps"], native["grasps"][:3])
        assert env.action_space.n == 3
    finally:
        env.close()


def test_stable_baselines3_env_checker_passes() -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = wrapped()
    try:
        sb3_checker.check_env(env, warn=True)
    finally:
        env.close()


# ------------------------------------------------------------------------------------------- padded actions


def test_a_padded_action_is_a_failed_attempt_that_leaves_the_scene_unchanged() -> None:
    from gymnasium.utils.env_checker import data_equivalence

    from vlgrasp_env.wrappers import PaddedActionAsFailure

    env = PaddedActionAsFailure(make(num_objects=3, proposer=TopDownProposer(max_grasps=12)))
    try:
        obs, info = env.reset(seed=0)
        native = env.unwrapped
        k = len(obs["grasps"])
        assert 0 < k < env.action_space.n and info["padded_action"] is False
        poses = native.scene.poses()
        for t in range(1, 6):  # stage I: 5 grasps
            before = obs
            obs, reward, term, trunc, info = env.step(k)
            assert reward == -1.0 and not term and info["padded_action"] and info["outcome"] == "failed"
            assert info["num_grasps"] == t and info["grasped"] is None and not info["is_success"]
            assert data_equivalence(obs, before, exact=True) and native.scene.poses() == poses
            assert trunc == (t == 5)
        with pytest.raises(ResetNeeded, match="episode has ended"):
            env.step(k)
        env.reset(seed=0)
        with pytest.raises(ValueError, match="padded index"):
            native.step(k)  # the native env keeps raising
        with pytest.raises(ValueError, match="out of range"):
            env.step(env.action_space.n)  # outside Discrete(n): still an error
        _, _, _, _, info = env.step(0)  # a real grasp after a padded one
        assert info["padded_action"] is False and info["num_grasps"] == 1
    finally:
        env.close()


def test_padded_actions_on_the_fixed_size_layout_count_against_the_budget() -> None:
    from vlgrasp_env.wrappers import PaddedActionAsFailure

    env = PaddedActionAsFailure(wrapped(max_grasps=30))
    try:
        obs, _ = env.reset(seed=1, options={"stage": 2, "num_objects": 4})
        k = int(obs["grasp_mask"].sum())
        assert k < 30
        for t in range(1, 9):  # stage II: 8 grasps
            obs, reward, term, trunc, info = env.step(29)
            assert reward == -1.0 and obs in env.observation_space and not term
            assert info["num_grasps"] == t and trunc == (t == 8)
            assert env.action_masks().sum() == int(obs["grasp_mask"].sum()) == k
    finally:
        env.close()
