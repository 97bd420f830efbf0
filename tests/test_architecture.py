"""docs/architecture.md names every module of both packages, and nothing that is not there."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def tree_modules() -> set[str]:
    out = set()
    for package in ("vlgrasp_env", "vlgrasp_agents"):
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            out.add(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return out


def test_the_module_list_matches_the_tree() -> None:
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    listed = set(re.findall(r"^\| `(vlgrasp_(?:env|agents)[\w.]*)` \|", text, flags=re.M))
    tree = tree_modules()
    assert not tree - listed, f"modules missing from docs/architecture.md: {sorted(tree - listed)}"
    assert not listed - tree, f"docs/architecture.md lists modules that do not exist: {sorted(listed - tree)}"
