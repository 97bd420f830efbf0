"""Behaviour cloning of the oracle: successful sequences only, grasps the policy can see, a usable policy."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from vlgrasp_agents.encoders import load_default_encoder
from vlgrasp_agents.sac.agent import SACGraspAgent
from vlgrasp_agents.training.cloning import CloningConfig, clone, collect, main
from vlgrasp_agents.training.config import load_config

SMOKE = {"stage1_episodes": 2, "stage2_episodes": 2, "validation_scenes": 2}


def test_collected_sequences_are_successful_and_within_the_policys_grasps() -> None:
    config = load_config("smoke", **SMOKE)
    demos = collect(config, 2, load_default_encoder(), progress=False)
    assert demos.sequences == 2 and demos.oracle_successes >= 2 and demos.episodes >= 2
    assert len(demos.states) == len(demos.actions) >= 2
    assert all(0 <= a < config.train_grasps for a in demos.actions)
    first = demos.states[0]
    assert first["box_features"].shape[0] == config.max_boxes
    assert first["grasps"].shape[0] == config.train_grasps


def test_cloning_writes_a_policy_that_acts_and_records_its_encoder(tmp_path: Path) -> None:
    config = load_config("smoke", **SMOKE)
    cloning = CloningConfig(sequences=2, epochs=2, validate_every=1)
    run = clone(tmp_path / "bc", config, cloning, progress=False)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["demonstrations"]["sequences"] == 2 and len(summary["history"]) == 2
    assert summary["encoder_sha256"] and summary["best_validation"]["epoch"] in (1, 2)
    assert len((run / "validation.csv").read_text().splitlines()) == 1 + 2
    agent = SACGraspAgent.load(run / "best_policy.pt")
    assert agent.metadata["trained_by"].startswith("behaviour cloning")


def test_bad_cloning_flags_name_the_problem(tmp_path: Path) -> None:
    with pytest.raises(SystemExit):
        main(["--run-dir", str(tmp_path), "--epochs", "0"])
