"""What every benchmark shares: judging a value against its target, and printing/writing the JSON."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable, Iterator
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


def verdict(targets: dict[str, dict], started: float) -> dict:
    """The closing keys of a benchmark's JSON: every target met or not, the load beside it (this machine is
    shared) and the wall time since ``started`` (``time.perf_counter``)."""
    return {
        "all_met": all(t["met"] for t in targets.values()),
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
        "wall_s": round(time.perf_counter() - started, 1),
    }


def counted_main(
    doc: str, run: Callable[[str, int], dict], count: str, default: int, help: str, argv: list[str] | None
) -> int:
    """A benchmark's command line: ``--config``, a positive count ``--<count>`` and ``--out``; the JSON of
    ``run(config, count)`` on stdout alone (and in ``--out``)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--config", default="config/default.yaml", help="YAML profile (default: %(default)s)")
    parser.add_argument(f"--{count}", type=int, default=default, help=help)
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here (atomically)")
    args = parser.parse_args(argv)
    value = getattr(args, count)
    if value < 1:
        parser.error(f"--{count}: expected a positive number, got {value}")
    with stdout_for_json_only():
        result = run(args.config, value)
    emit_json(result, args.out)
    return 0
