"""The shipped, trained VLG agent: ``load_default_agent()``.

``vlg_default.pt`` is a policy file written by ``vlgrasp train`` (the policy that scored best on the
validation scenes of the run); ``vlg_default.json`` records its SHA-256, the run's config, wall time and
evaluation, and ``MODEL_CARD.md`` is generated from it (``python -m vlgrasp_agents.agents.model_card``).
The reproducing command is in the model card.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from vlgrasp_agents.sac.agent import AgentFileError, SACGraspAgent

HERE = Path(__file__).parent
DEFAULT_AGENT = HERE / "vlg_default.pt"
DEFAULT_AGENT_INFO = HERE / "vlg_default.json"


def default_agent_info() -> dict[str, Any]:
    """The shipped agent's record (SHA-256, config, training and evaluation figures)."""
    if not DEFAULT_AGENT_INFO.is_file():
        raise AgentFileError(
            f"{DEFAULT_AGENT_INFO} is missing: this installation has no shipped agent; train one with "
            "`vlgrasp train` and pass its best_policy.pt as checkpoint"
        )
    data: dict[str, Any] = json.loads(DEFAULT_AGENT_INFO.read_text(encoding="utf-8"))
    return data


def load_default_agent(
    seed: int = 0,
    max_grasps: int | None = None,
    deterministic: bool | None = None,
    avoid_failed: bool | None = None,
) -> SACGraspAgent:
    """The shipped VLG agent with the embedded encoder; its SHA-256 is checked against the record.

    The acting mode (greedy or sampling, passing over failed grasps or not) defaults to the one recorded in
    ``vlg_default.json``, chosen on random scenes that neither training nor the test arrangements use.
    """
    from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS_SHA256

    info = default_agent_info()
    if info.get("encoder_sha256") != DEFAULT_WEIGHTS_SHA256:
        raise AgentFileError(
            f"{DEFAULT_AGENT_INFO}: the shipped agent was trained with encoder "
            f"{info.get('encoder_sha256')!r}, but the default encoder is {DEFAULT_WEIGHTS_SHA256!r}; "
            "retrain it (`vlgrasp train`) and ship it (`python -m vlgrasp_agents.agents.ship`)"
        )
    from vlgrasp_agents.encoders import load_default_encoder

    mode = info.get("acting", {})
    return SACGraspAgent.load(
        DEFAULT_AGENT,
        # the record says these are the weights it trained beside, whatever path its training config named
        encoder=load_default_encoder(),
        sha256=info["sha256"],
        max_grasps=mode.get("max_grasps") if max_grasps is None else max_grasps,
        deterministic=bool(mode.get("deterministic", True)) if deterministic is None else deterministic,
        avoid_failed=bool(mode.get("avoid_failed", False)) if avoid_failed is None else avoid_failed,
        seed=seed,
    )


__all__ = ["DEFAULT_AGENT", "DEFAULT_AGENT_INFO", "default_agent_info", "load_default_agent"]
