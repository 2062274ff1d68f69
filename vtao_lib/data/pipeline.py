"""The dataset stages as commands: capture a shard, process a shard, merge the shards into vtao.h5.

    python -m vtao_lib.data.pipeline capture --config CFG --shard I --raw-root DIR --manifest FILE
    python -m vtao_lib.data.pipeline process --config CFG --manifest FILE --out SHARD.h5
    python -m vtao_lib.data.pipeline merge --config CFG --out vtao.h5 SHARD.h5 ...

Trajectory k belongs to shard k % dataset.capture.shards. Capture keeps complete trajectories already
under the raw root, so an interrupted shard resumes where it stopped; the manifest (written last,
atomically) lists the shard's trajectories.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from vtao_lib.atomic import write_atomic
from vtao_lib.config import Config, load_config
from vtao_lib.data.capture import capture_shard
from vtao_lib.data.process import process_paths
from vtao_lib.data.store import merge_shards, write_shard
from vtao_lib.provenance import provenance, require_commit


def shard_trajectories(cfg: Config, shard: int) -> list[int]:
    """Trajectory ids of one shard."""
    n = cfg.dataset.capture.shards
    if not 0 <= shard < n:
        raise ValueError(f"shard {shard}: expected 0 <= shard < dataset.capture.shards ({n})")
    return list(range(shard, cfg.dataset.capture.trajectories, n))


def _log(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", flush=True)


def _write_json_atomic(path: Path, data: dict) -> None:
    write_atomic(path, lambda f: f.write(json.dumps(data, indent=1) + "\n"), binary=False)


def capture(cfg: Config, shard: int, raw_root: Path, manifest: Path) -> None:
    ids = shard_trajectories(cfg, shard)
    _log(f"shard {shard}: capturing {len(ids)} trajectories into {raw_root}")
    paths = capture_shard(cfg.dataset.capture, cfg.seed, ids, raw_root, log=_log)
    _write_json_atomic(manifest, {"shard": shard, "trajectories": [str(p) for p in paths]})


def process(cfg: Config, manifest: Path, out: Path) -> None:
    paths = [Path(p) for p in json.loads(manifest.read_text())["trajectories"]]
    _log(f"processing {len(paths)} trajectories from {manifest}")
    demos = process_paths(paths, cfg.dataset.processing, log=_log)
    attrs = provenance(cfg, "vtao_lib.data.pipeline process") | {"frame_rate": cfg.dataset.capture.rgb_hz}
    write_shard(out, demos, attrs)
    _log(f"wrote {out}: {sum(len(d['timestamps']) for d in demos)} frames")


def merge(cfg: Config, shards: list[Path], out: Path) -> None:
    attrs = provenance(cfg, "vtao_lib.data.pipeline merge") | {"frame_rate": cfg.dataset.capture.rgb_hz}
    merge_shards(shards, out, cfg.dataset.processing.validation_fraction, cfg.seed, attrs)
    _log(f"wrote {out} from {len(shards)} shards")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="stage", required=True)
    for name in ("capture", "process", "merge"):
        stage = sub.add_parser(name)
        stage.add_argument("--config", type=Path, required=True)
        if name == "capture":
            stage.add_argument("--shard", type=int, required=True)
            stage.add_argument("--raw-root", type=Path, required=True)
        if name in ("capture", "process"):
            stage.add_argument("--manifest", type=Path, required=True)
        if name in ("process", "merge"):
            stage.add_argument("--out", type=Path, required=True)
        if name == "merge":
            stage.add_argument("shards", type=Path, nargs="+")
    args = parser.parse_args(argv)
    require_commit(f"vtao_lib.data.pipeline {args.stage}")
    cfg = load_config(args.config)
    if args.stage == "capture":
        capture(cfg, args.shard, args.raw_root, args.manifest)
    elif args.stage == "process":
        process(cfg, args.manifest, args.out)
    else:
        merge(cfg, args.shards, args.out)


if __name__ == "__main__":
    sys.exit(main())
