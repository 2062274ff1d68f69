"""Atomic writes: an interrupted write leaves the old file whole and no temporary file behind."""

import pytest

from vtao_lib.atomic import write_atomic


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
