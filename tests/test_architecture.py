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


def _module_files() -> dict[str, Path]:
    out = {}
    for package in ("vlgrasp_env", "vlgrasp_agents"):
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports, at the top or inside a function (a lazy import still
    ties the two together); a module's own packages are left out."""
    import ast

    files = _module_files()

    def owner(name: str) -> str | None:
        while name and name not in files:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {}
    for module, path in files.items():
        edges: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module, *(f"{node.module}.{alias.name}" for alias in node.names)]
            else:
                continue
            edges |= {t for n in names if (t := owner(n)) and t != module and not module.startswith(t + ".")}
        graph[module] = edges
    return graph


def test_the_import_graph_has_no_circles() -> None:
    graph = import_graph()
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    circles: list[list[str]] = []

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in sorted(graph[module]):
            if state.get(target) == 1:
                circles.append([*path[path.index(target) :], target])
            elif target not in state:
                visit(target, [*path, target])
        state[module] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
    assert not circles, "import circles: " + "; ".join(" -> ".join(c) for c in circles)


def test_the_simulator_layer_imports_nothing_above_it() -> None:
    graph = import_graph()
    upward = {
        module: sorted(t for t in targets if not t.startswith("vlgrasp_env.sim"))
        for module, targets in graph.items()
        if module.startswith("vlgrasp_env.sim")
    }
    assert not any(upward.values()), f"vlgrasp_env.sim imports higher layers: {upward}"
