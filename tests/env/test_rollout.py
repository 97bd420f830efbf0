"""One rollout: episodes are played by ``vlgrasp_env.rollout.rollout`` alone, with hooks for what callers
record; no other loop in the packages or benchmarks steps an env."""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from vlgrasp_env.rollout import Transition, rollout

ROOT = Path(__file__).resolve().parents[2]


class Countdown(gym.Env[int, np.int64]):
    """Three steps, then terminated; action 1 is valid only while ``open``; reward = the step count."""

    action_space = gym.spaces.Discrete(2)
    observation_space = gym.spaces.Discrete(10)

    def __init__(self, open_actions: bool = True) -> None:
        self.open, self.t = open_actions, 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self.t = 0
        return 0, {"reset": True, "seed": seed}

    def step(self, action: Any) -> tuple[int, float, bool, bool, dict[str, Any]]:
        self.t += 1
        done = self.t == 3
        return (
            self.t,
            float(self.t),
            done,
            False,
            {"is_success": done, "end_reason": "target grasped" if done else ""},
        )

    def action_masks(self) -> np.ndarray:
        return np.array([True, self.open])


def test_a_rollout_plays_to_the_end_and_calls_its_hooks_in_order() -> None:
    calls: list[Any] = []
    played = rollout(
        Countdown(),
        lambda obs, mask: calls.append(("act", obs, list(mask))) or 1,
        seed=5,
        on_reset=lambda obs, info: calls.append(("reset", obs, info["seed"])),
        on_step=lambda step: calls.append(("step", step.observation, step.next_observation)),
        keep=True,
    )
    assert calls == [
        ("reset", 0, 5),
        ("act", 0, [True, True]),
        ("step", 0, 1),
        ("act", 1, [True, True]),
        ("step", 1, 2),
        ("act", 2, [True, True]),
        ("step", 2, 3),
    ]
    assert played.steps == 3 and played.total_reward == 6.0 and played.success
    assert played.end_reason == "target grasped" and played.final_observation == 3
    assert [t.action for t in played.transitions] == [1, 1, 1] and all(
        isinstance(t, Transition) for t in played.transitions
    )
    assert set(played.timings) == {"reset_s", "act_s", "env_step_s"}


def test_a_rollout_stops_after_max_steps() -> None:
    played = rollout(Countdown(), lambda obs, mask: 0, max_steps=1)
    assert played.steps == 1 and played.end_reason == "" and not played.success


def test_a_rollout_with_no_valid_action_ends_before_acting() -> None:
    played = rollout(Countdown(), lambda obs, mask: pytest.fail("acted"), mask=lambda obs: np.zeros(2, bool))
    assert played.steps == 0 and played.end_reason == "no grasp proposed" and not played.success


def _steps_in_loops(path: Path) -> list[int]:
    """Lines where a loop body calls ``<something>.step(...)`` on anything but a simulator, an optimizer
    or a learning-rate schedule."""
    found = []
    for loop in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if not isinstance(loop, ast.For | ast.While):
            continue
        for node in ast.walk(loop):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "step"
            ):
                receiver = ast.unparse(node.func.value)
                if not receiver.endswith("sim") and not ("optimizer" in receiver or "scheduler" in receiver):
                    found.append(node.lineno)
    return sorted(set(found))


def test_no_loop_outside_the_rollout_steps_an_env() -> None:
    files = [p for d in ("vlgrasp_env", "vlgrasp_agents", "benchmarks") for p in (ROOT / d).rglob("*.py")]
    offenders = {
        str(p.relative_to(ROOT)): lines
        for p in files
        if p.name != "rollout.py" and (lines := _steps_in_loops(p))
    }
    assert offenders == {}, f"play episodes through vlgrasp_env.rollout.rollout instead: {offenders}"
