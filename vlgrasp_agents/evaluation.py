"""Evaluation on test arrangements, the way the paper's Table I counts.

Each arrangement is run ``runs`` times. A run succeeds when a target is grasped within the episode's grasp
budget (8 for test cases). The motion number is the mean number of grasps over the successful runs only.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from vlgrasp_agents.baselines.base import NativePolicy

FrameSink = Callable[[np.ndarray], None]


@dataclass(frozen=True)
class EpisodeResult:
    case: str
    run: int
    success: bool
    grasps: int
    instruction: str
    targets: tuple[str, ...]
    grasped: tuple[str | None, ...]
    total_reward: float


@dataclass
class EvaluationReport:
    episodes: list[EpisodeResult] = field(default_factory=list)

    @property
    def success_rate(self) -> float:
        return float(np.mean([e.success for e in self.episodes])) if self.episodes else float("nan")

    @property
    def motion_number(self) -> float:
        """Mean grasps over successful runs (NaN when none succeeded)."""
        counts = [e.grasps for e in self.episodes if e.success]
        return float(np.mean(counts)) if counts else float("nan")

    def per_case(self) -> dict[str, dict[str, float]]:
        cases: dict[str, EvaluationReport] = {}
        for episode in self.episodes:
            cases.setdefault(episode.case, EvaluationReport()).episodes.append(episode)
        return {
            name: {"success_rate": r.success_rate, "motion_number": r.motion_number, "runs": len(r.episodes)}
            for name, r in cases.items()
        }

    def summary(self) -> dict[str, Any]:
        return {
            "success_rate": self.success_rate,
            "motion_number": self.motion_number,
            "episodes": len(self.episodes),
            "per_case": self.per_case(),
        }

    def to_json(self) -> dict[str, Any]:
        return {**self.summary(), "runs": [asdict(e) for e in self.episodes]}


def run_episode(
    env: Any,
    policy: NativePolicy,
    seed: int,
    options: dict[str, Any] | None = None,
    case_name: str = "",
    run: int = 0,
    frame_sink: FrameSink | None = None,
) -> EpisodeResult:
    """One episode of ``policy`` in a native-observation env; frames go to ``frame_sink`` if given."""
    observation, info = env.reset(seed=seed, options=options)
    targets = tuple(info.get("targets", ()))  # the env lists targets still in the scene: keep the reset's
    policy.reset(seed)
    if frame_sink is not None:
        frame_sink(env.render())
    grasped: list[str | None] = []
    total_reward = 0.0
    terminated = truncated = False
    while not (terminated or truncated):
        action = policy.act(observation, env.unwrapped.action_masks())
        observation, reward, terminated, truncated, info = env.step(action)
        total_reward += float(reward)
        grasped.append(info.get("grasped"))
        if frame_sink is not None:
            frame_sink(env.render())
    return EpisodeResult(
        case=case_name,
        run=run,
        success=bool(info.get("is_success", False)),
        grasps=int(info.get("num_grasps", len(grasped))),
        instruction=str(observation.get("instruction", info.get("instruction", ""))),
        targets=targets,
        grasped=tuple(grasped),
        total_reward=total_reward,
    )


def evaluate(
    env: Any,
    policy: NativePolicy,
    cases: Sequence[str | os.PathLike[str]],
    runs: int = 15,
    seed: int = 0,
    progress: bool = True,
) -> EvaluationReport:
    """Run every case ``runs`` times; run r of every case uses seed ``seed + r``."""
    report = EvaluationReport()
    jobs: Iterable[tuple[str | os.PathLike[str], int]] = [(c, r) for c in cases for r in range(runs)]
    for case, run in tqdm(list(jobs), desc="evaluate", disable=not progress, unit="run"):
        report.episodes.append(
            run_episode(env, policy, seed + run, {"test_case": case}, case_name=Path(case).stem, run=run)
        )
    return report
