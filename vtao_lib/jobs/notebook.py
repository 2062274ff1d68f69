"""A workflow job's notebook run: papermill writes the executed notebook under a temporary name beside its
output and it is renamed into place only when the run succeeds, so a failed or killed run leaves the last
good notebook (or none), never a partial one; the partial one of a failed run is kept as
``<output>.failed.ipynb`` beside it, for its traceback.

    python -m vtao_lib.jobs.notebook INPUT.ipynb OUTPUT.ipynb [papermill options: -p NAME VALUE, -y YAML ...]
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

PAPERMILL = [sys.executable, "-m", "papermill", "--kernel", "python3"]


def run_notebook(source: str, output: str, options: list[str]) -> int:
    """papermill ``source`` into a temporary file renamed onto ``output`` on success; its exit status."""
    out = Path(output)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.{os.getpid()}.tmp.ipynb")
    try:
        status = subprocess.call([*PAPERMILL, source, str(tmp), *options])
        if status == 0:
            os.replace(tmp, out)
        elif tmp.exists():
            os.replace(tmp, out.with_name(f"{out.stem}.failed.ipynb"))
        return status
    finally:
        tmp.unlink(missing_ok=True)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    return run_notebook(args[0], args[1], args[2:])


if __name__ == "__main__":
    raise SystemExit(main())
