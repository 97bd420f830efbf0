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
    salt = f"pybullet {fingerprint._engine_version()} robot floating"
    assert digest == tree_fingerprint(
        PACKAGE, salt, exclude={fingerprint.SELF, *fingerprint.ROBOT_ONLY["ur5e"]}
    )


def test_each_robot_kind_leaves_out_the_modules_only_the_other_kinds_run(tmp_path: Path) -> None:
    from vlgrasp_env.fingerprint import ROBOT_ONLY, env_fingerprints
    from vlgrasp_env.robots import ROBOT_KINDS

    assert set(ROBOT_ONLY) == set(ROBOT_KINDS)
    assert all((PACKAGE / path).is_file() for paths in ROBOT_ONLY.values() for path in paths)
    digests = env_fingerprints()
    assert digests["floating"] != digests["ur5e"]
    tree = tmp_path / "env"
    shutil.copytree(PACKAGE, tree, ignore=shutil.ignore_patterns("__pycache__"))
    floating = tree_fingerprint(tree, "s", exclude=ROBOT_ONLY["ur5e"])
    (tree / ROBOT_ONLY["ur5e"][0]).write_text("# another arm\n", encoding="utf-8")
    assert (
        tree_fingerprint(tree, "s", exclude=ROBOT_ONLY["ur5e"]) == floating
    )  # the arm's file: not floating's
    assert tree_fingerprint(tree, "s") != tree_fingerprint(PACKAGE, "s")
    try:
        env_fingerprint("panda")
    except ValueError as error:
        assert "panda" in str(error) and "floating" in str(error)
    else:
        raise AssertionError("an unknown robot kind was accepted")


def test_the_whole_package_digest_of_old_records_is_the_package_hashed_as_before(tmp_path: Path) -> None:
    import hashlib

    from vlgrasp_env import fingerprint

    then = {path: bytes.fromhex(digest) for path, digest in fingerprint.WHOLE_PACKAGE_FILES_THEN.items()}
    salt = f"pybullet {fingerprint._engine_version()}"
    assert fingerprint.whole_package_fingerprint() == tree_fingerprint(PACKAGE, salt, file_digests=then)
    assert fingerprint.SELF in then and all((PACKAGE / path).is_file() for path in then)
    # the UR5e's module changed since: only the floating gripper's records hold episodes of the env now
    assert fingerprint.robots_unchanged_since_whole_package() == ("floating",)
    tree = tmp_path / "env"
    (tree / "robots").mkdir(parents=True)
    (tree / "robots" / "ur5e.py").write_text("ARM = 1\n", encoding="utf-8")
    same = {"robots/ur5e.py": hashlib.sha256(b"ARM = 1\n").digest()}
    assert tree_fingerprint(tree, salt, file_digests=same) == tree_fingerprint(tree, salt)
    assert tree_fingerprint(tree, salt, file_digests={"robots/ur5e.py": b"\0" * 32}) != tree_fingerprint(
        tree, salt
    )
