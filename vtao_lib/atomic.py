"""Atomic writes: a file (or a folder) is written beside its destination and renamed onto it, so a reader
(or a rerun after an interruption) sees the old one or the whole new one, never half of one."""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO


@contextmanager
def replacing(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path``: renamed onto ``path`` when the block ends, removed on an error."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")  # same folder: os.replace stays atomic
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextmanager
def replacing_folder(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary folder beside ``path``, put in its place when the block ends, removed on an error. A folder
    already at ``path`` is renamed aside first (and back if the second rename fails), then removed: ``path``
    holds the old folder or the whole new one, and for the instant between the two renames neither."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp, old = (path.with_name(f".{path.name}.{os.getpid()}.{what}") for what in ("tmp", "old"))
    for leftover in (tmp, old):
        shutil.rmtree(leftover, ignore_errors=True)
    tmp.mkdir()
    try:
        yield tmp
        if path.exists():
            os.replace(path, old)
        try:
            os.replace(tmp, path)
        except BaseException:
            if old.exists():
                os.replace(old, path)
            raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    shutil.rmtree(old, ignore_errors=True)


def write_atomic(path: str | os.PathLike, write: Callable[[IO], object], binary: bool = True) -> Path:
    """``write(file)`` fills a temporary file (binary, or text with newlines as written) renamed onto path."""
    with replacing(path) as tmp, open(tmp, "wb" if binary else "w", newline=None if binary else "") as f:
        write(f)
    return Path(path)
