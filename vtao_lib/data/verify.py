"""The whole-file check of a dataset file (a shard or vtao.h5) that a workflow job runs before it reads it:
the schema, then every array read in full, so a checksum that fails anywhere, in a part no job reads too,
stops the job naming the file, the part and the command that rebuilds it.

    python -m vtao_lib.data.verify vtao.h5 --rule dataset             # the merged dataset
    python -m vtao_lib.data.verify shard_0.h5 shard_1.h5 --rule process --shards
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Mapping
from pathlib import Path

import h5py

from vtao_lib.data.store import DatasetSchemaError, check_schema, open_h5, read_array

WORKFLOW_COMMAND = "VTAO_WORKFLOW_COMMAND"  # the running workflow's command line, set for its jobs
BLOCK_BYTES = 64 * 2**20  # an array is read in blocks of about this many bytes


def rebuild_command(rule: str, environ: Mapping[str, str] = os.environ) -> str:
    """The command that reruns ``rule`` and every job after it: the workflow's own command line (as its
    jobs find it in ``VTAO_WORKFLOW_COMMAND``) with ``--forcerun rule``."""
    base = environ.get(WORKFLOW_COMMAND) or "snakemake --cores 2 --configfile <the profile that built it>"
    return f"{base} --forcerun {rule}"


def _read_whole(array: h5py.Dataset, where: str) -> int:
    """Reads every element of ``array`` (block by block along its first axis); the bytes read."""
    if array.shape is None or array.ndim == 0 or array.shape[0] == 0:
        read_array(array, where)
        return array.nbytes
    row = array.dtype.itemsize * math.prod(array.shape[1:])
    step = max(1, BLOCK_BYTES // max(row, 1))
    for start in range(0, array.shape[0], step):
        read_array(array, where, slice(start, start + step))
    return array.nbytes


def verify_file(path: str | Path, shard: bool = False) -> dict:
    """Raise DatasetSchemaError (naming ``path`` and the part) unless the file follows the schema (masks
    required unless ``shard``) and every array reads back with its checksum; its counts otherwise."""
    with open_h5(path) as h5:
        try:
            check_schema(h5, require_masks=not shard)
            names: list[str] = []
            h5.visititems(lambda name, node: names.append(name) if isinstance(node, h5py.Dataset) else None)
        except (OSError, KeyError, RuntimeError) as err:  # a damaged header or index, not an array
            raise DatasetSchemaError(f"{path}: its structure cannot be read ({err})") from err
        read = sum(_read_whole(h5[name], f"{path}: {name.removeprefix('data/')}") for name in names)
        return {"demos": len(h5["data"]), "arrays": len(names), "bytes": read}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("files", type=Path, nargs="+")
    parser.add_argument("--rule", required=True, help="the workflow rule that writes these files")
    parser.add_argument("--shards", action="store_true", help="the files are shards (no train/valid masks)")
    args = parser.parse_args(argv)
    for path in args.files:
        start = time.perf_counter()
        try:
            counts = verify_file(path, shard=args.shards)
        except (DatasetSchemaError, FileNotFoundError) as err:
            sys.exit(f"{err}\nthe command that rebuilds it: {rebuild_command(args.rule)}")
        seconds = time.perf_counter() - start
        print(
            f"{path}: {counts['demos']} demos, {counts['arrays']} arrays, "
            f"{counts['bytes'] / 1e6:.1f} MB read, every checksum holds ({seconds:.1f} s)",
            flush=True,
        )


if __name__ == "__main__":
    main()
