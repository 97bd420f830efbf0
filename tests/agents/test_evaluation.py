"""Counting rules of the evaluation (Table I) and the reference baselines, on a tiny scripted env."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest
import torch

from vlgrasp_agents.baselines import CLIPGroundingPolicy, RandomPolicy, valid_indices
from vlgrasp_agents.evaluation import EvaluationReport, evaluate


class ScriptedEnv:
    """Grasp i picks object i; object 0 is the target; the case name sets how many grasps exist."""

    def __init__(self, max_grasps: int = 8) -> None:
        self.max_grasps = max_grasps
        self.unwrapped = self

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        self.k = 4
        self.n = 0
        self.valid = np.ones(6, dtype=bool)
        self.valid[self.k :] = False
        return self._obs(), {}

    def _obs(self) -> dict[str, Any]:
        crops = np.zeros((self.k, 8, 8, 3), dtype=np.uint8)
        crops[:, :, :, 0] = np.arange(self.k, dtype=np.uint8)[:, None, None] * 60
        return {"crops": crops, "instruction": "give me the red one", "box_grasp_map": np.eye(self.k, 6)}

    def action_masks(self) -> np.ndarray:
        return self.valid.copy()

    def render(self) -> np.ndarray:
        return np.zeros((4, 4, 3), dtype=np.uint8)

    def step(self, action: int):
        assert self.valid[action], "policy chose an invalid grasp"
        self.n += 1
        self.valid[action] = False
        success = action == 0
        truncated = not success and self.n >= self.max_grasps
        info = {"is_success": success, "num_grasps": self.n, "grasped": f"obj{action}", "targets": ("obj0",)}
        return self._obs(), 2.0 if success else -1.0, success, truncated, info


class RedIsSimilar:
    """A stand-in encoder: image feature = redness, text feature = 1."""

    dim = 1
    logit_scale = 1.0

    def encode_images(self, crops: np.ndarray) -> torch.Tensor:
        return torch.tensor(crops[:, 0, 0, :1], dtype=torch.float32) * -1.0 + 255.0

    def encode_text(self, texts: Sequence[str]) -> torch.Tensor:
        return torch.ones(len(texts), 1)

    def similarity(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        return a @ b.T


def test_clip_grounding_picks_a_grasp_of_the_most_similar_box() -> None:
    report = evaluate(ScriptedEnv(), CLIPGroundingPolicy(RedIsSimilar()), ["a", "b"], runs=3, progress=False)
    assert report.success_rate == 1.0
    assert report.motion_number == 1.0
    assert set(report.per_case()) == {"a", "b"}


def test_random_policy_counts_motions_over_successes_only() -> None:
    report = evaluate(ScriptedEnv(max_grasps=2), RandomPolicy(seed=3), ["case"], runs=40, progress=False)
    successes = [e for e in report.episodes if e.success]
    assert 0 < len(successes) < 40
    assert report.motion_number == pytest.approx(np.mean([e.grasps for e in successes]))
    assert all(e.grasps <= 2 for e in report.episodes)


def test_empty_report_is_nan_not_an_error() -> None:
    assert np.isnan(EvaluationReport().success_rate)
    assert np.isnan(EvaluationReport().motion_number)


def test_valid_indices_refuses_an_empty_mask() -> None:
    with pytest.raises(ValueError, match="no valid grasp"):
        valid_indices(np.zeros(3, dtype=bool))


def test_two_workers_give_the_same_report_as_one() -> None:
    import functools

    from vlgrasp_agents.evaluation import PolicySpec, make_eval_env
    from vlgrasp_env.testcases import list_test_cases

    cases = list_test_cases("seen")[:1]
    factory = functools.partial(make_eval_env, split="seen")
    spec = PolicySpec("random", seed=3)
    one = evaluate(factory, spec, cases, runs=2, progress=False)
    two = evaluate(factory, spec, cases, runs=2, progress=False, workers=2)
    assert [e.case for e in one.episodes] == [c.stem for c in cases for _ in range(2)]
    assert one.to_json() == two.to_json()


def test_workers_need_a_policy_spec_and_an_env_factory() -> None:
    with pytest.raises(TypeError, match="PolicySpec"):
        evaluate(lambda: None, RandomPolicy(0), ["x.txt"], runs=1, progress=False, workers=2)
    with pytest.raises(ValueError, match="workers"):
        evaluate(lambda: None, RandomPolicy(0), ["x.txt"], runs=1, progress=False, workers=0)


def test_a_cached_evaluation_resumes_without_redoing_finished_episodes(tmp_path: Any) -> None:
    cases = ["seen/a.txt", "seen/b.txt"]
    first = evaluate(ScriptedEnv(), RandomPolicy(1), cases, runs=3, progress=False, cache=tmp_path)
    assert len(list(tmp_path.glob("*.json"))) == 6

    class MustNotAct(RandomPolicy):
        def act(self, observation: dict[str, Any], action_mask: np.ndarray) -> int:
            raise AssertionError("a cached episode was run again")

    (tmp_path / "seen-b-run2-seed2-train.json").unlink()  # as if killed before the last episode
    again = evaluate(ScriptedEnv(), RandomPolicy(1), cases, runs=3, progress=False, cache=tmp_path)
    assert again.to_json() == first.to_json()
    cached = evaluate(ScriptedEnv(), MustNotAct(1), cases, runs=3, progress=False, cache=tmp_path)
    assert cached.to_json() == first.to_json()


def test_a_grasp_budget_ends_every_episode_after_that_many_grasps(tmp_path: Any) -> None:
    import functools

    from vlgrasp_agents.evaluation import make_eval_env
    from vlgrasp_env.testcases import list_test_cases

    cases = list_test_cases("seen")[:1]
    factory = functools.partial(make_eval_env, split="seen")
    report = evaluate(factory, RandomPolicy(2), cases, runs=2, progress=False, max_grasps=1, cache=tmp_path)
    assert [e.grasps for e in report.episodes] == [1, 1]
    assert all(p.name.endswith("-budget1.json") for p in tmp_path.glob("*.json"))
