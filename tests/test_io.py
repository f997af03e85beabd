"""Atomic file output (tableclear._io)."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from tableclear import UserInputError
from tableclear._io import atomic_write_text


def test_written_files_get_the_mode_open_would_give(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        out = atomic_write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o640
    assert out.read_text() == "x"


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "a.txt"
    target.write_text("old")

    def boom(f: object) -> None:
        raise RuntimeError("boom")

    from tableclear._io import atomic_write

    with pytest.raises(RuntimeError):
        atomic_write(target, boom)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_unwritable_paths_are_user_errors_that_name_the_path(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for bad in (blocker / "a.txt", tmp_path):
        with pytest.raises(UserInputError, match="cannot write"):
            atomic_write_text(bad, "x")
    assert [p.name for p in tmp_path.iterdir()] == ["file"]
