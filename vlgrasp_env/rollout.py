"""One episode, played: the project's only loop that steps an env.

Evaluation, the demo, validation, the trainer and its actor process, behaviour cloning, the oracle's
benchmarks and the speed benchmarks all play episodes through :func:`rollout`; what each of them records
(a replay buffer, frames, per-attempt diagnostics, timings) is a hook, so the order of reset, action
choice and step, and what ends an episode, are the same for all of them.

An episode ends when the env terminates or truncates it, or before an action when no grasp is valid
(``end_reason`` "no grasp proposed"; the env also truncates then, so this only happens at the reset). Any
Gymnasium env with a discrete action space works; ``mask`` says which actions are valid (default: the
unwrapped env's ``action_masks()``, the sb3-contrib convention).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: Chooses an action from an observation and the mask of valid actions.
Act = Callable[[Any, NDArray[np.bool_]], int]


@dataclass(frozen=True)
class Transition:
    """One step: the observation it was chosen on, the action and what the env answered."""

    observation: Any
    action: int
    reward: float
    next_observation: Any
    terminated: bool
    truncated: bool
    info: dict[str, Any]

    @property
    def done(self) -> bool:
        return self.terminated or self.truncated


@dataclass
class Rollout:
    """What an episode gave: the reset's observation and info, its transitions (when kept), the summed
    reward, why it ended, and wall-clock seconds of the reset, the action choices and the env steps."""

    observation: Any
    reset_info: dict[str, Any]
    transitions: list[Transition] = field(default_factory=list)
    steps: int = 0
    total_reward: float = 0.0
    last_info: dict[str, Any] = field(default_factory=dict)
    #: The observation the episode ended on (the reset's when no step was taken).
    final_observation: Any = None
    end_reason: str = ""
    timings: dict[str, float] = field(
        default_factory=lambda: {"reset_s": 0.0, "act_s": 0.0, "env_step_s": 0.0}
    )

    @property
    def success(self) -> bool:
        return bool(self.last_info.get("is_success", False))


def rollout(
    env: Any,
    act: Act,
    *,
    seed: int | None = None,
    options: dict[str, Any] | None = None,
    mask: Callable[[Any], NDArray[np.bool_]] | None = None,
    on_reset: Callable[[Any, dict[str, Any]], None] | None = None,
    on_step: Callable[[Transition], None] | None = None,
    keep: bool = False,
    max_steps: int | None = None,
) -> Rollout:
    """Reset ``env`` with ``seed`` and ``options`` and play ``act`` until the episode ends (or after
    ``max_steps`` steps: a benchmark of first attempts; ``end_reason`` is then "").

    ``on_reset(observation, info)`` runs after the reset, ``on_step(transition)`` after every step (before
    the next action is chosen); ``keep`` stores every transition in the result."""
    valid = mask if mask is not None else (lambda _obs: env.unwrapped.action_masks())
    t0 = time.perf_counter()
    observation, info = env.reset(seed=seed, options=options)
    result = Rollout(observation, info, last_info=info, final_observation=observation)
    result.timings["reset_s"] = time.perf_counter() - t0
    if on_reset is not None:
        on_reset(observation, info)
    done = False
    while not done and (max_steps is None or result.steps < max_steps):
        m = valid(observation)
        if not np.asarray(m).any():
            result.end_reason = "no grasp proposed"
            break
        t0 = time.perf_counter()
        action = int(act(observation, m))
        t1 = time.perf_counter()
        next_observation, reward, terminated, truncated, info = env.step(action)
        result.timings["act_s"] += t1 - t0
        result.timings["env_step_s"] += time.perf_counter() - t1
        step = Transition(
            observation, action, float(reward), next_observation, bool(terminated), bool(truncated), info
        )
        result.steps += 1
        result.total_reward += step.reward
        result.last_info, result.final_observation = info, next_observation
        if keep:
            result.transitions.append(step)
        if on_step is not None:
            on_step(step)
        observation, done = next_observation, step.done
    if done:
        result.end_reason = str(result.last_info.get("end_reason", ""))
    return result
