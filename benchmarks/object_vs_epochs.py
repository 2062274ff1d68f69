"""Object understanding against pre-training length: a variant's held-out O error after more epochs.

The workflow's encoder of ``--variant`` (``artifacts/<profile>/pretrain/<variant>``) is copied to a folder of
its own (the workflow's stays as it is) and its training extended to each of ``--epochs`` in turn (the
pre-training resumes from its checkpoint: the same settings but the epoch count); after each, the mean
validation error of the model with every token visible and of the training-mean predictor, in position (cm),
rotation (deg) and size (cm), as ``object_understanding.py`` measures them. One JSON object: a row per epoch
count, written after each (so an interrupted run keeps its rows and resumes), with issue 14's targets
(ratio <= 1/2 in position and rotation, <= 1/3 in size) judged on each row.

    python benchmarks/object_vs_epochs.py --variant VTAO --epochs 16 24 32 \
        --out results/benchmarks/object_vs_epochs_VTAO.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import torch  # noqa: E402
from bench_common import check_target, emit_json, with_provenance, write_text  # noqa: E402
from object_understanding import ERRORS, TARGETS, variant_errors  # noqa: E402

from vtao_lib.config import load_config  # noqa: E402
from vtao_lib.models.encoder import ENCODER  # noqa: E402
from vtao_lib.pretrain import METADATA, pretrain  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def measured_row(epochs: int, run: Path, dataset: Path, seed: int) -> dict:
    """The O errors of the encoder in ``run`` after ``epochs`` epochs, with the targets judged."""
    errors = variant_errors(run / ENCODER, dataset, seed)
    seconds = json.loads((run / METADATA).read_text())["seconds"]
    targets = {e: check_target(TARGETS, e, errors["ratio"][e]) for e in ERRORS}
    return {"epochs": epochs, "train_seconds": seconds, **errors, "targets": targets}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "config" / "default.yaml"))
    parser.add_argument("--variant", default="VTAO")
    parser.add_argument("--epochs", type=int, nargs="+", required=True, help="epoch counts, increasing")
    parser.add_argument("--artifacts", default=str(ROOT / "artifacts"), help="the workflow's artifacts")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = load_config(args.config)
    art = Path(args.artifacts) / cfg.name
    dataset, source = art / "dataset" / "vtao.h5", art / "pretrain" / args.variant
    if not (source / ENCODER).is_file():
        sys.exit(f"{source / ENCODER}: no encoder; run the workflow's pretrain rule for {args.variant} first")
    if sorted(set(args.epochs)) != args.epochs or args.epochs[0] <= cfg.pretrain.epochs:
        sys.exit(f"--epochs: expected increasing counts above the profile's {cfg.pretrain.epochs}")
    run = art / "object_vs_epochs" / args.variant
    if not run.exists():
        shutil.copytree(source, run)
    started = time.perf_counter()
    result = json.loads(args.out.read_text()) if args.out.exists() else {"rows": []}
    result |= {"config": args.config, "profile": cfg.name, "variant": args.variant, "dataset": str(dataset)}
    done = {row["epochs"] for row in result["rows"]}
    if cfg.pretrain.epochs not in done:  # the workflow's encoder, before any extension
        result["rows"].append(measured_row(cfg.pretrain.epochs, source, dataset, cfg.seed))
    for epochs in args.epochs:
        if epochs in done:
            continue
        longer = dataclasses.replace(cfg, pretrain=dataclasses.replace(cfg.pretrain, epochs=epochs))
        pretrain(longer, args.variant, dataset, run, log=lambda line: print(line, file=sys.stderr))
        result["rows"].append(measured_row(epochs, run, dataset, cfg.seed))
        result["wall_s"] = round(time.perf_counter() - started, 1)
        write_text(args.out, json.dumps(with_provenance(result), indent=2) + "\n")
        print(f"{epochs} epochs: {json.dumps(result['rows'][-1]['ratio'])}", file=sys.stderr, flush=True)
    emit_json(result, args.out)


if __name__ == "__main__":
    main()
