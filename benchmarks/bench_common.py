"""What every benchmark shares: judging a value against its target, and printing/writing the JSON."""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from vtao_lib.atomic import write_atomic


def check_target(targets: dict[str, tuple[str, float]], name: str, value: float) -> dict:
    """{"value", "target" (e.g. ">= 1.6"), "met"} of ``value`` against ``targets[name] = (op, threshold)``."""
    op, threshold = targets[name]
    met = value >= threshold if op == ">=" else value <= threshold
    return {"value": value, "target": f"{op} {threshold:g}", "met": bool(met)}


def write_text(path: str | Path, text: str) -> Path:
    """``text`` to ``path``, atomically."""
    return write_atomic(path, lambda f: f.write(text), binary=False)


def emit_json(result: dict, out: str | Path | None) -> None:
    """Print ``result`` as indented JSON and, with ``out``, also write it there atomically."""
    text = json.dumps(result, indent=2) + "\n"
    if out is not None:
        write_text(out, text)
    sys.stdout.write(text)


@contextmanager
def stdout_for_json_only() -> Iterator[None]:
    """Send file descriptor 1 to stderr for the block: PyBullet's C code prints there, and stdout must
    carry the JSON alone."""
    json_fd = os.dup(1)
    sys.stdout.flush()
    os.dup2(2, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(json_fd, 1)
        os.close(json_fd)
