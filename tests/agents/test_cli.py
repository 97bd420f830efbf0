import json
from pathlib import Path

import imageio.v2 as imageio
import pytest

from vlgrasp_agents.cli import main, resolve_cases


def test_version_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["version"]) == 0
    assert capsys.readouterr().out.startswith("vlgrasp ")


def test_demo_writes_a_gif_and_a_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--policy", "random", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary == json.loads(capsys.readouterr().out)
    assert 1 <= summary["motions"] <= 8
    assert summary["instruction"] and summary["targets"]
    frames = imageio.mimread(tmp_path / "episode.gif")
    assert len(frames) == summary["motions"] + 1


def test_cases_expand_splits_and_refuse_missing_files(tmp_path: Path) -> None:
    assert len(resolve_cases(["seen"])) == 10
    assert len(resolve_cases(["unseen"])) == 5
    with pytest.raises(SystemExit, match="no arrangement file"):
        resolve_cases([str(tmp_path / "nope.txt")])


def test_unknown_command_exits_with_usage() -> None:
    with pytest.raises(SystemExit) as excinfo:
        main(["no-such-command"])
    assert excinfo.value.code == 2
