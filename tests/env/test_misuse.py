"""Misuse of the env: failed resets, closed envs, bad reset options and actions, broken external objects."""

from __future__ import annotations

import json
import shutil
from collections.abc import Iterator
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ClosedEnvironmentError, ResetNeeded

from tests.env.test_env import TopDownProposer, make
from vlgrasp_env.env import VLGraspClutterEnv
from vlgrasp_env.objects import ObjectCatalog
from vlgrasp_env.objects.external import MetadataError
from vlgrasp_env.scene import ObjectLoadError
from vlgrasp_env.wrappers import FixedSizeObservation, PaddedActionAsFailure


@pytest.fixture()
def env() -> Iterator[gym.Env]:
    e = make(num_objects=3)
    yield e
    e.close()


# ------------------------------------------------------------------------------------------- failed reset


def test_a_failed_first_reset_leaves_the_made_env_resettable(env: gym.Env) -> None:
    with pytest.raises(ValueError, match="stage"):
        env.reset(seed=0, options={"stage": 5})
    with pytest.raises(ResetNeeded, match="reset"):
        env.step(0)
    obs, _ = env.reset(seed=0)
    for _ in range(2):  # the checker's data-reuse check used to raise TypeError here, after the grasp ran
        obs, _, term, trunc, _ = env.step(0)
        assert obs in env.observation_space
        if term or trunc:
            break


def test_a_failed_later_reset_ends_the_episode(env: gym.Env) -> None:
    env.reset(seed=0)
    with pytest.raises(ValueError, match="num_objects"):
        env.reset(seed=1, options={"num_objects": 2.0})
    with pytest.raises(ResetNeeded, match="reset"):
        env.step(0)
    assert not env.unwrapped.action_masks().any()
    env.reset(seed=0)
    env.step(0)


def test_the_made_env_spec_rebuilds_the_same_wrappers(env: gym.Env) -> None:
    again = gym.make(env.spec)
    try:
        assert type(again).__name__ == type(env).__name__ == "ResettableEnvChecker"
        assert again.spec.additional_wrappers == env.spec.additional_wrappers
    finally:
        again.close()


# ------------------------------------------------------------------------------------------- closed env


def test_a_closed_env_raises_on_every_use_and_never_touches_another_world() -> None:
    a = make(num_objects=3)
    padded = FixedSizeObservation(a)
    padded.reset(seed=0)
    a.close()
    b = make(num_objects=3)
    try:
        b.reset(seed=1)
        bodies = sorted(b.unwrapped.scene.bodies)
        native = a.unwrapped
        for call in (
            lambda: a.reset(seed=0),
            lambda: native.reset(seed=0),
            lambda: native.step(0),
            lambda: native.render(),
            lambda: native.action_masks(),
            lambda: native.grasp_set,
            lambda: native.body_position(0),
            lambda: padded.action_masks(),
            lambda: PaddedActionAsFailure(a).step(0),
        ):
            with pytest.raises(ClosedEnvironmentError, match="make a new env"):
                call()
        assert sorted(b.unwrapped.scene.bodies) == bodies
        b.step(0)  # b's world is intact
        a.close()  # closing twice is harmless
    finally:
        b.close()


# ------------------------------------------------------------------------------------------- reset options


@pytest.mark.parametrize(
    ("options", "pattern"),
    [
        ({"stage": "2"}, r"options\['stage'\] = '2' is not an int; valid: 1 or 2"),
        ({"stage": 2.7}, r"options\['stage'\] = 2.7 is not an int"),
        ({"stage": True}, r"options\['stage'\] = True is not an int"),
        ({"stage": None}, r"options\['stage'\] = None is not an int"),
        ({"stage": 3}, r"options\['stage'\] = 3 is not a stage; valid: 1 or 2"),
        ({"num_objects": 2.0}, r"options\['num_objects'\] = 2.0 is not an int; valid: an int in \[1, 40\]"),
        ({"num_objects": 41}, r"options\['num_objects'\] = 41 is outside the valid range"),
        ({"instruction": 123}, r"must be a str or a vlgrasp_env.language.Instruction"),
        ({"instruction": "give me the bänana"}, r"characters \['ä'\] are not allowed"),
        ({"test_case": "seen/00", "stage": 2}, r"\['stage'\] cannot be combined with options\['test_case'\]"),
        ({"test_case": "seen/00", "num_objects": 5}, r"\['num_objects'\] cannot be combined"),
        ({"test_case": "seen/00", "instruction": 123}, r"with a test case it must be a str"),
        ({"max_grasps": 0}, r"options\['max_grasps'\] = 0: the grasp budget of the episode must be an int"),
        ({"max_grasps": 5.0}, r"options\['max_grasps'\] = 5.0"),
    ],
)
def test_bad_reset_options_name_the_option_and_the_valid_values(
    env: gym.Env, options: dict, pattern: str
) -> None:
    with pytest.raises(ValueError, match=pattern):
        env.reset(seed=0, options=options)


def test_a_grasp_budget_option_ends_the_episode_after_that_many_grasps(env: gym.Env) -> None:
    _, info = env.reset(seed=0, options={"stage": 1, "num_objects": 6})
    assert info["max_grasps"] == 5
    _, info = env.reset(seed=0, options={"stage": 1, "num_objects": 6, "max_grasps": 1})
    assert info["max_grasps"] == 1
    _, _, terminated, truncated, _ = env.step(0)
    assert terminated or truncated


def test_numpy_integers_are_valid_options(env: gym.Env) -> None:
    _, info = env.reset(seed=0, options={"stage": np.int64(1), "num_objects": np.int32(3)})
    assert info["stage"] == 1 and info["num_objects"] <= 3


@pytest.mark.parametrize("text", ["GIVE ME THE BANANA!", "Give me the banana!!", "give me the banana ."])
def test_instructions_ignore_case_and_trailing_punctuation(env: gym.Env, text: str) -> None:
    obs, info = env.reset(seed=2, options={"instruction": text, "num_objects": 5})
    assert obs["instruction"] == text
    assert info["keyword"] == "banana" and info["targets"] == ["banana"]


# ------------------------------------------------------------------------------------------- actions


@pytest.mark.parametrize(
    "action", [10**20, -(10**20), np.uint64(2**64 - 1), np.array([10**20], dtype=object)]
)
def test_huge_integer_actions_are_out_of_range(env: gym.Env, action: object) -> None:
    env.reset(seed=0)
    with pytest.raises(ValueError, match="is out of range; valid actions"):
        env.unwrapped.step(action)


# ------------------------------------------------------------------------------------------- external objects


def _banana_folder(tmp_path: Path) -> tuple[Path, Path]:
    src = ObjectCatalog.default().urdf_path("banana").parent
    folder = tmp_path / "assets"
    shutil.copytree(src, folder / "banana")
    labels = tmp_path / "labels.json"
    entry = {"name": "banana", "urdf": "banana/banana.urdf", "split": "seen", "labels": ["banana"],
             "mass": 0.12, "friction": 0.8, "extents": [0.2, 0.05, 0.04]}  # fmt: skip
    labels.write_text(json.dumps({"objects": [entry]}))
    return folder, labels


def test_a_urdf_with_a_missing_mesh_is_rejected_naming_the_file(tmp_path: Path) -> None:
    folder, labels = _banana_folder(tmp_path)
    (folder / "banana" / "collision.obj").unlink()
    with pytest.raises(MetadataError, match=r"banana\.urdf names the mesh 'collision.obj'.*does not exist"):
        ObjectCatalog.from_directory(folder, labels)


@pytest.mark.parametrize(
    ("content", "pattern"),
    [
        (b"this is not xml", "not a valid XML"),
        (b"\xff\xfe\x00\x01binary", "not a valid XML"),
        (b'<?xml version="1.0"?><sdf><model/></sdf>', "root element is <sdf>, not <robot>"),
    ],
)
def test_a_urdf_that_is_not_a_urdf_is_rejected_naming_the_file(
    tmp_path: Path, content: bytes, pattern: str
) -> None:
    folder, labels = _banana_folder(tmp_path)
    urdf = folder / "banana" / "banana.urdf"
    urdf.write_bytes(content)
    with pytest.raises(MetadataError, match=pattern) as info:
        ObjectCatalog.from_directory(folder, labels)
    assert str(urdf) in str(info.value) and "objects[0] ('banana')" in str(info.value)


def test_a_binary_metadata_file_is_rejected_naming_the_file(tmp_path: Path) -> None:
    folder, labels = _banana_folder(tmp_path)
    labels.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    with pytest.raises(MetadataError, match="not a UTF-8 text file") as info:
        ObjectCatalog.from_directory(folder, labels)
    assert str(labels) in str(info.value)


def test_a_reset_that_cannot_load_an_object_names_it_and_leaves_the_env_resettable(tmp_path: Path) -> None:
    folder, labels = _banana_folder(tmp_path)
    catalog = ObjectCatalog.from_directory(folder, labels)
    urdf = folder / "banana" / "banana.urdf"
    good = urdf.read_bytes()
    e = VLGraspClutterEnv(proposer=TopDownProposer(), catalog=catalog, num_objects=1)
    try:
        urdf.write_text("broken after the catalog was built")
        with pytest.raises(ObjectLoadError, match=r"object 'banana'.*banana\.urdf"):
            e.reset(seed=0, options={"instruction": "give me the banana"})
        with pytest.raises(ResetNeeded):
            e.step(0)
        urdf.write_bytes(good)
        _, info = e.reset(seed=0, options={"instruction": "give me the banana"})
        assert info["targets"] == ["banana"]
    finally:
        e.close()
