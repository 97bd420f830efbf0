import json
from pathlib import Path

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
