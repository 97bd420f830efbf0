"""Damaging files the way disks and people do: one flipped byte inside a stored member, a crafted pickle."""

from __future__ import annotations

import os
import struct
import zipfile
from pathlib import Path
from typing import Any


def flip_byte_in_largest_member(path: Path, out: Path) -> str:
    """Copy ``path`` to ``out`` with one byte flipped in the middle of its largest zip member's data (a
    weight tensor in a torch.save archive); returns that member's name."""
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as archive:
        info = max(archive.infolist(), key=lambda i: i.compress_size)
    name_length, extra_length = struct.unpack("<HH", data[info.header_offset + 26 : info.header_offset + 30])
    start = info.header_offset + 30 + name_length + extra_length
    data[start + info.compress_size // 2] ^= 0x40
    out.write_bytes(bytes(data))
    return info.filename


class RunsCode:
    """Pickles as a call of ``os.system``: loading it with a full unpickler would create ``marker``."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return (os.system, (f"touch {self.marker}",))
