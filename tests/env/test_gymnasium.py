"""Gymnasium integrations: sync and async vector envs with the default settings, and RecordVideo."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import vlgrasp_env
from tests.env.test_env import TopDownProposer


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vector_envs_work_with_the_default_vector_settings(mode: str) -> None:
    envs = gym.make_vec(
        "VLGraspClutter-v0", num_envs=2, vectorization_mode=mode, proposer=TopDownProposer(), num_objects=3
    )
    try:
        obs, info = envs.reset(seed=[0, 1])
        assert len(obs["crops"]) == 2 and len(obs["instruction"]) == 2
        first = list(obs["instruction"])
        obs, reward, _, _, info = envs.step(np.zeros(2, dtype=np.int64))
        assert reward.shape == (2,) and list(info["num_grasps"]) == [1, 1]
        assert list(obs["instruction"]) == first  # same episodes, instructions passed on
        for env_obs in zip(*(obs[key] for key in ("crops", "grasps", "box_grasp_map")), strict=True):
            crops, grasps, bgm = env_obs
            assert bgm.shape == (len(crops), len(grasps))
    finally:
        envs.close()


def test_async_keeps_the_callers_vector_kwargs() -> None:
    envs = gym.make_vec(
        "VLGraspClutter-v0",
        num_envs=2,
        vectorization_mode="async",
        vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP},
        proposer=TopDownProposer(),
        num_objects=3,
    )
    try:
        assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
        assert envs.spec is not None and envs.spec.kwargs["vector_kwargs"]["shared_memory"] is False
    finally:
        envs.close()


def test_the_async_default_does_not_depend_on_the_order_gymnasium_pops_in() -> None:
    from vlgrasp_env import _SpecKwargs

    for order in (("vectorization_mode", "vector_kwargs"), ("vector_kwargs", "vectorization_mode")):
        given = {"copy": False}
        kwargs = _SpecKwargs(stage=2)
        popped = {key: kwargs.pop(key, "async" if key == "vectorization_mode" else given) for key in order}
        assert popped["vector_kwargs"] == {"copy": False, "shared_memory": False}, order
        assert given == {"copy": False}  # the caller's dict is left as it was
    sync = _SpecKwargs(stage=2)
    assert sync.pop("vector_kwargs", {}) == {} and sync.pop("vectorization_mode", "sync") == "sync"


def test_make_and_spec_kwargs_are_unchanged_by_the_vector_defaults() -> None:
    assert gym.spec("VLGraspClutterPile-v0").kwargs == {"stage": 2}
    env = gym.make("VLGraspClutterPile-v0", proposer=TopDownProposer())
    try:
        assert env.unwrapped.default_stage == 2
    finally:
        env.close()
    assert set(vlgrasp_env.ENV_IDS) <= set(gym.registry)


@pytest.mark.skipif(importlib.util.find_spec("moviepy") is None, reason="RecordVideo needs moviepy")
def test_record_video_writes_an_episode(tmp_path: Path) -> None:
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(
        gym.make("VLGraspClutter-v0", render_mode="rgb_array", proposer=TopDownProposer(), num_objects=3),
        video_folder=str(tmp_path / "videos"),
        episode_trigger=lambda episode: True,
        name_prefix="grasp",
    )
    try:
        env.reset(seed=0)
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(0)
            done = term or trunc
    finally:
        env.close()
    videos = sorted((tmp_path / "videos").glob("grasp-episode-0.mp4"))
    assert videos and videos[0].stat().st_size > 1000
