"""The pretraining recipe's printed command parses back to the same recipe (flags come from the dataclass)."""

from __future__ import annotations

from dataclasses import asdict, fields
from pathlib import Path

from vlgrasp_agents.common.dataclass_cli import given_arguments
from vlgrasp_agents.encoders.pretrain import Recipe, build_parser, reproducing_command


def test_the_reproducing_command_parses_back_to_the_recipe() -> None:
    recipe = Recipe(weight_decay=1e-3, word_dropout=0.1, epochs=3, lr=5e-4, text_noise=0.05)
    command = reproducing_command(recipe, Path("out.pt")).split()
    assert command[:3] == ["python", "-m", "vlgrasp_agents.encoders.pretrain"]
    args = build_parser().parse_args(command[3:])
    assert Recipe(**given_arguments(args, Recipe)) == recipe


def test_every_recipe_field_but_the_crop_size_is_a_flag() -> None:
    parser = build_parser()
    dests = {a.dest for a in parser._actions}
    assert {f.name for f in fields(Recipe)} - {"crop_size"} <= dests
    assert asdict(Recipe(**given_arguments(parser.parse_args(["--out", "x.pt"]), Recipe))) == asdict(Recipe())
