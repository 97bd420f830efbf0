"""Command-line flags made from a dataclass, so a parser can never drift from the config it fills.

Each field ``some_name`` becomes ``--some-name`` of the field's type (``tuple[int, ...]`` takes several
values); its default is None ("not given"), so a caller can layer flags over a preset or a file. Help text
comes from ``field(metadata={"help": ...})`` when there is one, and the allowed values from
``metadata={"choices": (...)}``.
"""

from __future__ import annotations

import argparse
import dataclasses
import typing
from typing import Any


def add_dataclass_arguments(
    parser: argparse.ArgumentParser, cls: type[Any], exclude: tuple[str, ...] = ()
) -> list[str]:
    """Add one flag per field of dataclass ``cls``; returns the field names added."""
    types = typing.get_type_hints(cls)
    added = []
    for f in dataclasses.fields(cls):
        if f.name in exclude:
            continue
        flag = "--" + f.name.replace("_", "-")
        default = f.default if f.default is not dataclasses.MISSING else None
        shown = "" if default in ("", None) else f" (default: {default})"  # an empty default: "not set"
        help_text = f"{f.metadata.get('help', '')}{shown}".strip()
        choices = f.metadata.get("choices")
        want = types[f.name]
        if want == tuple[int, ...]:
            parser.add_argument(flag, type=int, nargs="+", default=None, help=help_text, dest=f.name)
        elif want is bool:
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=None, help=help_text)
        else:
            parser.add_argument(flag, type=want, default=None, help=help_text, dest=f.name, choices=choices)
        added.append(f.name)
    return added


def given_arguments(args: argparse.Namespace, cls: type[Any]) -> dict[str, Any]:
    """The fields of ``cls`` that were given on the command line."""
    return {
        f.name: getattr(args, f.name)
        for f in dataclasses.fields(cls)
        if getattr(args, f.name, None) is not None
    }


def flag_line(values: dict[str, Any], defaults: dict[str, Any]) -> list[str]:
    """``--flag value`` tokens for the values that differ from ``defaults`` (the inverse of the parser)."""
    parts: list[str] = []
    for key, value in values.items():
        if defaults.get(key) == value:
            continue
        parts.append(f"--{key.replace('_', '-')}")
        parts += [str(v) for v in value] if isinstance(value, list | tuple) else [str(value)]
    return parts
