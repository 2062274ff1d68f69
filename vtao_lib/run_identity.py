"""What a checkpoint was trained from, and what happens to one that no longer matches its run.

A checkpoint's identity is its settings and the content hash of every input file it was trained from (the
dataset, an encoder, the stage-1 policy). A rerun resumes a checkpoint only when both match; otherwise the
old run's files are set aside, renamed into a ``stale-<UTC time>/`` folder beside them (never deleted), and
training starts fresh. So a changed input or setting reruns; it never resumes stale weights or fails.
"""

from __future__ import annotations

import hashlib
import os
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

DIGEST_CHUNK = 1 << 20  # bytes read at a time


def file_digest(path: str | os.PathLike | None) -> str | None:
    """The sha256 of a file's content (None for no file)."""
    if path is None:
        return None
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(DIGEST_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def input_digests(inputs: Mapping[str, str | os.PathLike | None]) -> dict[str, str | None]:
    """{name: sha256 of the file} of a run's input files."""
    return {name: file_digest(path) for name, path in inputs.items()}


def differences(stored: Mapping, current: Mapping) -> list[str]:
    """The keys of ``current`` whose value ``stored`` does not share, sorted."""
    return sorted(key for key, value in current.items() if stored.get(key) != value)


def without_added_defaults(stored: Mapping, current: Mapping, defaults: Mapping) -> dict:
    """``current`` without the entries, at any depth, that ``stored`` lacks and that hold their ``defaults``
    value: settings added to the schema after ``stored`` was written, at the value that keeps the behaviour
    it was written under. Compare the result with ``stored``."""
    kept = {}
    for key, value in current.items():
        if key not in stored:
            if key in defaults and defaults[key] == value:
                continue
        elif isinstance(value, Mapping) and isinstance(stored[key], Mapping):
            value = without_added_defaults(stored[key], value, defaults.get(key, {}))
        kept[key] = value
    return kept


def set_aside(folder: str | os.PathLike, names: Iterable[str], log: Callable[[str], None] = print) -> Path:
    """Move the entries ``names`` of ``folder`` that exist into ``folder/stale-<UTC time>/``; its path."""
    folder = Path(folder)
    stale = folder / time.strftime("stale-%Y%m%dT%H%M%SZ", time.gmtime())
    while stale.exists():  # two set-asides within one second
        stale = stale.with_name(stale.name + "_")
    moved = [name for name in names if (folder / name).exists()]
    stale.mkdir(parents=True)
    for name in moved:
        os.replace(folder / name, stale / name)
    log(f"set aside {', '.join(moved) or 'nothing'} of {folder} into {stale.name}/")
    return stale
