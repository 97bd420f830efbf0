"""The second stage's noise sweep: the held-out phrasings and the choice rule."""

from __future__ import annotations

import pytest

from benchmarks.text_refit import choose, held_out_phrasings, main
from vlgrasp_agents.encoders.texts import PRETRAIN_PHRASINGS
from vlgrasp_env.language import KEYWORD_TYPES


def test_every_keyword_type_keeps_and_holds_out_phrasings_and_none_is_both() -> None:
    kept, held = held_out_phrasings()
    assert not set(kept) & set(held)
    assert set(kept) | set(held) == set(PRETRAIN_PHRASINGS)
    for kind in KEYWORD_TYPES:
        assert any(kind in t.keyword_types for t in kept)
        assert any(kind in t.keyword_types for t in held)


def level(noise: float, train: float, held: float) -> dict[str, object]:
    return {"noise": noise, "train_templates": {"top1": train}, "held_out_phrasings": {"top1": held}}


def test_the_choice_is_the_best_held_out_score_above_the_floor() -> None:
    assert choose([level(0.0, 0.93, 0.87), level(0.03, 0.92, 0.89), level(0.08, 0.89, 0.95)]) == 0.03
    assert choose([level(0.0, 0.85, 0.8)]) is None


@pytest.mark.parametrize("flags", [["--steps", "0"], ["--noise", "-0.1"], ["--weights", "missing.pt"]])
def test_bad_options_are_refused(flags: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(flags)
    assert flags[0] in capsys.readouterr().err
