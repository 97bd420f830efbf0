"""Policy, encoder and training files are verified first: flipped bytes and crafted pickles are refused."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from tests.agents._damage import RunsCode, flip_byte_in_largest_member
from vlgrasp_agents.agents import DEFAULT_AGENT as DEFAULT_POLICY
from vlgrasp_agents.encoders.checkpoint import CheckpointError, read_checkpoint
from vlgrasp_agents.sac.agent import POLICY_FORMAT, AgentFileError, SACGraspAgent, read_policy_file


def test_a_flipped_byte_in_a_policy_file_is_refused_with_the_file_named(tmp_path: Path) -> None:
    damaged = tmp_path / "flipped.pt"
    member = flip_byte_in_largest_member(DEFAULT_POLICY, damaged)
    with pytest.raises(AgentFileError, match=rf"flipped\.pt is damaged.*{member}.*CRC"):
        SACGraspAgent.load(damaged)
    assert read_policy_file(DEFAULT_POLICY)["format"] == POLICY_FORMAT  # the intact file still reads


def test_a_crafted_policy_pickle_does_not_run(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    crafted = tmp_path / "crafted.pt"
    torch.save({"format": POLICY_FORMAT, "policy": RunsCode(marker)}, crafted)
    with pytest.raises(AgentFileError, match=r"crafted\.pt is not a policy file.*posix\.system"):
        SACGraspAgent.load(crafted)
    assert not marker.exists()


def test_a_policy_file_without_its_fields_names_the_missing_one(tmp_path: Path) -> None:
    partial = tmp_path / "partial.pt"
    torch.save({"format": POLICY_FORMAT, "state_dict": {}}, partial)
    with pytest.raises(AgentFileError, match=r"partial\.pt .* without the field 'policy'"):
        SACGraspAgent.load(partial)
    wrong = tmp_path / "wrong.pt"
    torch.save(
        {"format": POLICY_FORMAT, "policy": {}, "state_dict": {}, "max_boxes": "20", "max_grasps": 3}, wrong
    )
    with pytest.raises(AgentFileError, match="field 'max_boxes' is a str, not a int"):
        SACGraspAgent.load(wrong)


def test_a_flipped_byte_in_an_encoder_file_is_refused_without_an_expected_hash(tmp_path: Path) -> None:
    from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS

    damaged = tmp_path / "encoder.pt"
    flip_byte_in_largest_member(Path(DEFAULT_WEIGHTS), damaged)
    with pytest.raises(CheckpointError, match=r"encoder\.pt.*CRC"):
        read_checkpoint(damaged)
