import json
from pathlib import Path

import numpy as np
import pytest

from vlgrasp_env.atomic import atomic_path, write_json_atomic, write_text_atomic


def test_failed_writer_keeps_the_old_file_and_leaves_no_temp(tmp_path: Path) -> None:
    target = tmp_path / "result.json"
    write_json_atomic(target, {"ok": 1})
    with pytest.raises(RuntimeError), atomic_path(target) as temp:
        temp.write_text("half")
        raise RuntimeError("crash mid-write")
    assert json.loads(target.read_text()) == {"ok": 1}
    assert list(tmp_path.iterdir()) == [target]


def test_unserialisable_json_is_refused_before_anything_is_written(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b.json"
    with pytest.raises(TypeError):
        write_json_atomic(target, {"bad": object()})
    assert not target.exists()


def test_text_is_written_readable_by_everyone(tmp_path: Path) -> None:
    target = write_text_atomic(tmp_path / "x.txt", "hello\n")
    assert target.read_text() == "hello\n"
    assert target.stat().st_mode & 0o044 == 0o044


def test_nan_and_infinities_are_written_as_null_in_strict_json(tmp_path: Path) -> None:
    data = {
        "nan": float("nan"),
        "np_nan": np.float32("nan"),
        "inf": float("inf"),
        "neg_inf": np.float64("-inf"),
        "nested": {"values": [1.5, float("nan"), np.float32(2.0)], "pair": (np.int64(3), float("-inf"))},
        "array": np.array([0.5, np.nan]),
        "flag": np.bool_(True),
        "text": "NaN",
    }
    target = write_json_atomic(tmp_path / "r.json", data)
    text = target.read_text()

    def refuse(constant: str) -> None:
        raise ValueError(f"non-strict JSON constant {constant}")

    loaded = json.loads(text, parse_constant=refuse)
    assert loaded == {
        "nan": None,
        "np_nan": None,
        "inf": None,
        "neg_inf": None,
        "nested": {"values": [1.5, None, 2.0], "pair": [3, None]},
        "array": [0.5, None],
        "flag": True,
        "text": "NaN",
    }


def test_finite_values_are_written_exactly_as_before(tmp_path: Path) -> None:
    data = {"b": [1, 2.5, True, None, "x"], "a": {"c": -0.1, "d": 10**20}}
    target = write_json_atomic(tmp_path / "r.json", data, indent=1, sort_keys=True)
    assert target.read_text() == json.dumps(data, indent=1, sort_keys=True) + "\n"


def test_allow_nan_cannot_be_switched_back_on(tmp_path: Path) -> None:
    class Odd:
        pass

    target = tmp_path / "r.json"
    with pytest.raises(ValueError, match="JSON compliant"):
        write_json_atomic(target, {"x": Odd()}, allow_nan=True, default=lambda _: float("nan"))
    assert not target.exists()


def _dead_pid() -> int:
    """A process id that is not running: a child that has exited and been reaped."""
    import subprocess
    import sys

    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_a_killed_writers_temp_file_is_removed_by_the_next_write(tmp_path: Path) -> None:
    dead = _dead_pid()
    orphan = tmp_path / f".checkpoint.pt.{dead}.k3j9x_2a.pt"
    orphan.write_bytes(b"x" * 1000)
    live = tmp_path / f".episodes.csv.{__import__('os').getpid()}.abcdefgh.tmp"  # this process: still writing
    live.write_text("row")
    unrelated = tmp_path / ".hidden"
    unrelated.write_text("kept")
    write_text_atomic(tmp_path / "summary.json", "{}")
    assert not orphan.exists()
    assert live.exists() and unrelated.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, ".hidden", "summary.json"])


def test_temp_names_carry_the_writers_pid(tmp_path: Path) -> None:
    import os

    with atomic_path(tmp_path / "w.bin", suffix=".bin") as temp:
        assert temp.name.startswith(f".w.bin.{os.getpid()}.") and temp.name.endswith(".bin")


def test_a_write_that_fails_on_a_full_disk_says_so_and_keeps_the_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import shutil
    from collections import namedtuple

    from vlgrasp_env.atomic import DiskFullError

    target = write_text_atomic(tmp_path / "checkpoint.pt", "old")
    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda _: usage(100, 100, 0))
    with pytest.raises(
        DiskFullError, match=r"no space left on the disk of .*\(0 bytes free\).*previous file"
    ):
        with atomic_path(target) as temp:
            temp.write_text("half")
            raise RuntimeError("PytorchStreamWriter failed writing file data/0: unexpected pos 64")
    assert target.read_text() == "old"
    monkeypatch.undo()
    with pytest.raises(
        RuntimeError, match="unexpected pos"
    ):  # with room on the disk, the error is the writer's
        with atomic_path(target) as temp:
            raise RuntimeError("unexpected pos")
