"""arcpath.files: the one writability check every output uses."""

from __future__ import annotations

import os
import pathlib

import pytest

from arcpath.files import nearest_existing, unwritable_reason


def test_nearest_existing_walks_up_to_a_directory_that_exists(tmp_path):
    assert nearest_existing(tmp_path / "a" / "b" / "c.rrd") == tmp_path
    assert nearest_existing(tmp_path) == tmp_path


def test_a_file_in_the_way_is_not_a_directory(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    assert nearest_existing(blocker / "sub" / "out.png") == blocker
    assert unwritable_reason(blocker) == f"{blocker} is not a directory"


def test_a_writable_directory_has_no_reason_and_keeps_no_probe(tmp_path):
    assert unwritable_reason(tmp_path) is None
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root can write anywhere")
def test_a_read_only_directory_says_why(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        assert unwritable_reason(locked) == "Permission denied"
    finally:
        locked.chmod(0o700)


def test_a_read_only_file_system_is_caught_even_for_root():
    proc = pathlib.Path("/proc/self")  # a kernel file system no one may create files in
    if not proc.is_dir():
        pytest.skip("needs /proc")
    assert unwritable_reason(proc) is not None
