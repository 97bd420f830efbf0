"""The shipped agent: its file matches the published SHA-256, it acts on a real observation, its card is
the one the record generates."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import gymnasium as gym
import pytest

from vlgrasp_agents.agents import DEFAULT_AGENT, DEFAULT_AGENT_INFO, load_default_agent
from vlgrasp_agents.agents.ship import CARD, render_card
from vlgrasp_agents.sac.agent import AgentFileError, SACGraspAgent, sha256_of


def test_the_shipped_file_matches_its_record_and_fits_the_size_limit() -> None:
    info = json.loads(DEFAULT_AGENT_INFO.read_text())
    assert sha256_of(DEFAULT_AGENT) == info["sha256"]
    assert DEFAULT_AGENT.stat().st_size <= 20 * 2**20


def test_the_model_card_is_generated_from_the_record() -> None:
    assert CARD.read_text() == render_card(json.loads(DEFAULT_AGENT_INFO.read_text()))


def test_the_shipped_agent_acts_on_a_native_observation() -> None:
    agent = load_default_agent(seed=0)
    env = gym.make("VLGraspClutter-v0")
    try:
        obs, _ = env.reset(seed=3, options={"stage": 2})
        mask = env.unwrapped.action_masks()
        assert mask[agent.act(obs, mask)]
        attention = agent.last_attention
        assert attention is not None and attention.shape[1] == agent.max_boxes  # padded boxes get zero
        n = len(obs["crops"])
        assert attention[0, :n].sum() == pytest.approx(1.0, abs=1e-4) and not attention[0, n:].any()
    finally:
        env.close()


def test_a_changed_copy_fails_the_checksum(tmp_path: Path) -> None:
    copy = tmp_path / "agent.pt"
    shutil.copyfile(DEFAULT_AGENT, copy)
    data = bytearray(copy.read_bytes())
    data[len(data) // 2] ^= 0xFF
    copy.write_bytes(bytes(data))
    with pytest.raises(AgentFileError, match="SHA-256"):
        SACGraspAgent.load(copy, sha256=json.loads(DEFAULT_AGENT_INFO.read_text())["sha256"])


def test_the_shipped_agent_is_refused_beside_another_encoder(monkeypatch: pytest.MonkeyPatch) -> None:
    import vlgrasp_agents.agents as agents

    info = json.loads(DEFAULT_AGENT_INFO.read_text())
    monkeypatch.setattr(agents, "default_agent_info", lambda: {**info, "encoder_sha256": "0" * 64})
    with pytest.raises(AgentFileError, match="trained with encoder"):
        load_default_agent()
