"""The random-scene benchmark refuses policy files it cannot label or run, before any episode."""

from __future__ import annotations

import json
from typing import Any

import pytest

from benchmarks.random_scenes import main


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--vlg-file", "prior"], "give LABEL=FILE"),
        (["--checkpoint", "vlg="], "give LABEL=FILE"),
        (["--vlg-file", "prior=runs/B/best_policy.pt"], "name at least one"),
    ],
)
def test_a_policy_file_without_a_label_or_a_mode_is_refused(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit):
        main(argv)
    assert message in capsys.readouterr().err


def test_unseen_scenes_hold_only_unseen_objects_and_say_so(tmp_path: Any, monkeypatch: Any) -> None:
    import benchmarks.common
    import benchmarks.random_scenes

    played: list[set[str]] = []
    unseen: set[str] = set()
    real = benchmarks.random_scenes.run_episode

    def recording(env: Any, *args: Any, **kwargs: Any) -> Any:
        record = real(env, *args, **kwargs)
        inner = env.unwrapped
        played.append({obj.name for obj in inner.scene.objects})
        unseen.update(inner.catalog.names(split="unseen"))
        return record

    monkeypatch.setattr(benchmarks.common, "RESULTS", tmp_path)
    monkeypatch.setattr(benchmarks.random_scenes, "run_episode", recording)
    assert main(["--scenes", "1", "--policies", "random", "--split", "unseen", "--out", "u"]) == 0
    result = json.loads((tmp_path / "u.json").read_text(encoding="utf-8"))
    assert result["split"] == "unseen" and result["random"]["episodes"] == 1
    assert played and played[0] <= unseen


def test_other_encoder_weights_need_a_trained_file_for_vlg(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--encoder", "weights.pt", "--vlg-modes", "greedy"])
    assert "--encoder with vlg needs --checkpoint vlg=FILE" in capsys.readouterr().err
