"""The env fingerprint follows the files' contents, not their byte code or where the tree lies."""

from __future__ import annotations

import shutil
from pathlib import Path

from vlgrasp_env.fingerprint import PACKAGE, env_fingerprint, tree_fingerprint


def test_a_changed_file_changes_the_fingerprint_and_byte_code_does_not(tmp_path: Path) -> None:
    tree = tmp_path / "env"
    (tree / "grasping").mkdir(parents=True)
    (tree / "grasping" / "antipodal.py").write_text("FRICTION = 0.5\n", encoding="utf-8")
    (tree / "cases.txt").write_text("00_round\n", encoding="utf-8")
    before = tree_fingerprint(tree, "pybullet 3.2.7")
    (tree / "__pycache__").mkdir()
    (tree / "__pycache__" / "antipodal.cpython-312.pyc").write_bytes(b"\0" * 16)
    assert tree_fingerprint(tree, "pybullet 3.2.7") == before
    moved = tmp_path / "elsewhere"
    shutil.copytree(tree, moved)
    assert tree_fingerprint(moved, "pybullet 3.2.7") == before
    (tree / "grasping" / "antipodal.py").write_text("FRICTION = 0.6\n", encoding="utf-8")
    assert tree_fingerprint(tree, "pybullet 3.2.7") != before
    assert tree_fingerprint(moved, "pybullet 3.3.0") != before  # another engine


def test_the_env_fingerprint_covers_the_package_and_the_engine() -> None:
    from vlgrasp_env import fingerprint

    digest = env_fingerprint()
    assert len(digest) == 64 and int(digest, 16) >= 0
    assert digest == tree_fingerprint(PACKAGE, f"pybullet {fingerprint._engine_version()}")
