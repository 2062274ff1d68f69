"""Atomic writes: an interrupted write leaves the old file (or folder) whole and no temporary behind."""

import pytest

from vtao_lib.atomic import replacing_folder, write_atomic


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "sub" / "table.csv"
    write_atomic(path, lambda f: f.write("a,b\n1,2\n"), binary=False)
    assert path.read_text() == "a,b\n1,2\n"

    def half_then_fail(f):
        f.write("a,b\n3,")
        raise KeyboardInterrupt  # an interruption mid-write

    with pytest.raises(KeyboardInterrupt):
        write_atomic(path, half_then_fail, binary=False)
    assert path.read_text() == "a,b\n1,2\n"
    assert sorted(p.name for p in path.parent.iterdir()) == ["table.csv"]
    write_atomic(path, lambda f: f.write(b"\x00\x01"))
    assert path.read_bytes() == b"\x00\x01"


def test_a_failed_folder_write_keeps_the_old_folder_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "bottle"
    with replacing_folder(path) as folder:
        (folder / "body.stl").write_text("old")
    with pytest.raises(KeyboardInterrupt), replacing_folder(path) as folder:
        (folder / "body.stl").write_text("half")
        raise KeyboardInterrupt
    assert [p.name for p in tmp_path.iterdir()] == ["bottle"]
    assert [p.name for p in path.iterdir()] == ["body.stl"] and (path / "body.stl").read_text() == "old"
    with replacing_folder(path) as folder:
        (folder / "cap.stl").write_text("new")
    assert [p.name for p in tmp_path.iterdir()] == ["bottle"]
    assert [p.name for p in path.iterdir()] == ["cap.stl"]  # the whole folder replaced, not merged
