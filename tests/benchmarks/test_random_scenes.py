"""The random-scene benchmark refuses policy files it cannot label or run, before any episode."""

from __future__ import annotations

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
