import json

import pytest

from vlgrasp_agents.cli import main


def test_version_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["version"]) == 0
    assert capsys.readouterr().out.startswith("vlgrasp ")


def test_demo_reports_versions(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    assert main(["demo", "--out", str(tmp_path)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["vlgrasp_env"] and "status" in report


def test_unknown_command_exits_with_usage() -> None:
    with pytest.raises(SystemExit) as excinfo:
        main(["no-such-command"])
    assert excinfo.value.code == 2
