import json
from pathlib import Path

import imageio.v2 as imageio
import pytest

from vlgrasp_agents.cli import main, resolve_cases


def test_version_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["version"]) == 0
    assert capsys.readouterr().out.startswith("vlgrasp ")


def test_demo_writes_a_gif_an_mp4_and_a_summary(tmp_path: Path) -> None:
    assert main(["demo", "--policy", "random", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert 1 <= summary["motions"] <= 8
    assert summary["instruction"] and summary["targets"]
    frames = imageio.mimread(tmp_path / "episode.gif", memtest=False)
    # a start frame, a chosen frame and an outcome frame per grasp, phases while grasping, a final frame
    assert len(frames) >= 2 * summary["motions"] + 2
    assert len(frames) == summary["frames"]
    assert frames[0].shape[0] >= 480
    assert (tmp_path / "episode.mp4").stat().st_size > 10_000


def test_demo_on_a_random_scene_with_an_instruction(tmp_path: Path) -> None:
    args = ["demo", "--policy", "random", "--out", str(tmp_path), "--instruction", "give me the banana"]
    assert main(args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["instruction"] == "give me the banana"
    assert summary["targets"] == ["banana"]


def test_cases_expand_splits_and_refuse_missing_files(tmp_path: Path) -> None:
    assert len(resolve_cases(["seen"])) == 10
    assert len(resolve_cases(["unseen"])) == 5
    assert len(resolve_cases(["heavy"])) == 5
    with pytest.raises(SystemExit, match="no arrangement file"):
        resolve_cases([str(tmp_path / "nope.txt")])


def test_heavy_cases_are_played_with_their_budget_of_50_grasps(tmp_path: Path) -> None:
    out = tmp_path / "heavy.json"
    heavy = str(resolve_cases(["heavy"])[3])  # a copy outside the shipped folder would be a seen case
    assert main(["evaluate", "random", "--cases", heavy, "--runs", "1", "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert list(result["splits"]) == ["heavy"] and 1 <= result["runs"][0]["grasps"] <= 50


def test_unknown_command_exits_with_usage() -> None:
    with pytest.raises(SystemExit) as excinfo:
        main(["no-such-command"])
    assert excinfo.value.code == 2


def test_clip_grounding_takes_other_encoder_weights_and_other_policies_refuse_them(tmp_path: Path) -> None:
    from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS, GROUNDING_WEIGHTS

    case = str(resolve_cases(["seen"])[0])
    plain, given = tmp_path / "plain.json", tmp_path / "given.json"
    common = ["evaluate", "clip-grounding", "--cases", case, "--runs", "1", "--workers", "1"]
    assert main([*common, "--out", str(plain)]) == 0
    assert main([*common, "--encoder", str(GROUNDING_WEIGHTS), "--out", str(given)]) == 0
    with_weights = json.loads(given.read_text())
    assert with_weights["encoder"] == str(GROUNDING_WEIGHTS)
    # the default is the grounding encoder: the same weights, the same episode
    assert with_weights["runs"] == json.loads(plain.read_text())["runs"]
    with pytest.raises(SystemExit, match="does not take --encoder"):
        main(["evaluate", "random", "--cases", case, "--runs", "1", "--encoder", str(DEFAULT_WEIGHTS)])
    with pytest.raises(SystemExit, match=r"missing\.pt"):
        main([*common, "--encoder", str(tmp_path / "missing.pt")])
