"""Pre-training of one variant's VTAO encoder (paper, Method B; Experiments, implementation details).

``pretrain`` trains the masked VTAO transformer of a variant on the train split of a VTAO dataset with
AdamW (MAE's betas (0.9, 0.95)) and writes, under its output folder:

* ``checkpoint.pt`` after every epoch (model and optimizer state, the loss history, the statistics);
* ``losses.csv``: one train and one valid row per epoch (loss terms, seconds, samples/s) and
  ``tensorboard/`` with the same scalars (``losses/train_total``, ``losses/valid_img``, ...);
* at the end ``encoder.pt`` (what :func:`load_encoder` needs) and last ``metadata.json``, which marks a
  finished run.

Reproducibility: the model is initialised from ``cfg.seed``; epoch e draws its training frames and its
masks from generators seeded by (seed, e), and validation uses the same masks every epoch. An epoch's
result therefore depends only on (seed, epoch, weights, optimizer state): a run resumed from its
checkpoint ends with the same weights as an uninterrupted one, bit for bit on the CPU. On CUDA the data
and masks are the same but some kernels (e.g. the backward of gather and of attention) accumulate in a
nondeterministic order, so the weights agree only to rounding.

A checkpoint resumes only the run it belongs to: the same variant, settings and dataset content (its
sha256). Otherwise it is set aside into ``stale-<time>/`` with the files it wrote, and training starts
fresh (``vtao_lib.run_identity``).

Variants without pre-training (VTA-Scr, Base, Base+Obj) have no encoder and are refused.

CLI: ``python -m vtao_lib.pretrain --config CFG --variant NAME --dataset PATH --out DIR``.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from torch import Tensor
from torch.utils.data import DataLoader, Subset
from tqdm import tqdm

from vtao_lib.atomic import write_atomic
from vtao_lib.cli import method_parser
from vtao_lib.config import (
    Config,
    load_config,
    to_dict,
)
from vtao_lib.data.dataset import VTAODataset
from vtao_lib.data.store import DatasetSchemaError
from vtao_lib.experiments import Variant, get_variant
from vtao_lib.models import VTAOModel, build_model, model_summary
from vtao_lib.models.encoder import ENCODER, ENCODER_FORMAT, resolve_device
from vtao_lib.provenance import provenance, require_commit
from vtao_lib.run_identity import differences, input_digests, set_aside

CHECKPOINT, METADATA, LOSSES = "checkpoint.pt", "metadata.json", "losses.csv"
TENSORBOARD = "tensorboard"
TERMS = ("img", "tac", "act", "obj")
CSV_COLUMNS = ("epoch", "split", "total", *TERMS, "seconds", "samples_per_s")
BETAS = (0.9, 0.95)
FRAMES_STREAM, MASKING_STREAM, VALID_STREAM = 0, 1, 2  # independent random streams of one seed
CREATED_BY = "vtao_lib.pretrain"


# ----- data ---------------------------------------------------------------------------------------------
def needed_keys(variant: Variant) -> tuple[str, ...]:
    """The dataset arrays the variant's pre-training reads."""
    uses = {"rgb": variant.vision, "tactile": variant.tactile_hands, "joint_pos": variant.action_hands}
    uses["object_state"] = variant.object
    return tuple(key for key, used in uses.items() if used)


def open_splits(cfg: Config, variant: Variant, path: Path) -> dict[str, VTAODataset]:
    """The train and valid splits, checked against what the variant needs; a clear ValueError if not."""
    size = cfg.dataset.processing.image_size
    require = ("rgb",) if variant.vision else ()
    try:
        return {
            split: VTAODataset(
                path, variant.horizon, split, require, size if variant.vision else None, in_memory=True
            )
            for split in ("train", "valid")
        }
    except DatasetSchemaError as err:
        sized = f", rgb at dataset.processing.image_size = {size} px" if variant.vision else ""
        raise ValueError(
            f"variant {variant.name} cannot be pre-trained on dataset {path}: it needs "
            f"{', '.join(needed_keys(variant))}{sized}; {err}"
        ) from err


def to_device(batch: dict, device: torch.device) -> dict[str, Tensor]:
    """The batch's tensors on ``device`` (the demo and frame ids too, as collated tensors)."""
    return {key: value.to(device) for key, value in batch.items() if isinstance(value, Tensor)}


def seeded(seed: int, stream: int, epoch: int = 0, device: str | torch.device = "cpu") -> torch.Generator:
    """A generator for one (seed, stream, epoch), independent of the others."""
    state = int(np.random.SeedSequence([seed, stream, epoch]).generate_state(1, np.uint64)[0])
    return torch.Generator(device=device).manual_seed(state)


def epoch_frames(num_frames: int, frames_per_epoch: int, generator: torch.Generator) -> Tensor:
    """Indices of the frames one epoch trains on: ``frames_per_epoch`` (0: all) in random order."""
    count = frames_per_epoch or num_frames
    order = [torch.randperm(num_frames, generator=generator) for _ in range(math.ceil(count / num_frames))]
    return torch.cat(order)[:count]  # [count]


# ----- one epoch ----------------------------------------------------------------------------------------
class LossMeter:
    """Frame-weighted means of the total loss and its terms over an epoch."""

    def __init__(self):
        self.frames, self.sums = 0, {}

    def add(self, total: Tensor, terms: dict[str, Tensor], n: int) -> None:
        self.frames += n
        for name, value in {"total": total, **terms}.items():
            self.sums[name] = self.sums.get(name, 0.0) + float(value) * n

    def means(self) -> dict[str, float]:
        return {name: value / self.frames for name, value in self.sums.items()}


class NonFiniteError(RuntimeError):
    """Training met a non-finite loss or weight; nothing after the last finite checkpoint is written."""


def check_finite_loss(loss: Tensor, batch: dict, where: str) -> None:
    """Stop on a NaN or infinite loss, naming the batch's trajectories (a corrupt frame is in one of them)."""
    if not torch.isfinite(loss):
        demos = sorted({int(d) for d in batch["demo"]})
        raise NonFiniteError(
            f"{where}: non-finite loss {loss.item()} on a batch of trajectories {demos}; stopped, and no "
            f"checkpoint was written after it"
        )


def batch_losses(model: VTAOModel, loader: DataLoader, generator: torch.Generator, device, where: str):
    """(batch, loss, terms) of each batch of ``loader``, masks from ``generator``; non-finite losses fail."""
    for batch in loader:
        batch = to_device(batch, device)
        loss, terms, _, _ = model(batch, generator)
        check_finite_loss(loss, batch, f"{model.variant.name} {where}")
        yield batch, loss, terms


def train_epoch(model, optimizer, loader, generator, device, bar: tqdm) -> dict[str, float]:
    """One pass over ``loader`` with AdamW steps; the epoch's mean losses."""
    model.train()
    meter = LossMeter()
    for batch, loss, terms in batch_losses(model, loader, generator, device, "training"):
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        n = len(batch["tactile"])
        meter.add(loss.detach(), {k: v.detach() for k, v in terms.items()}, n)
        bar.update(n)
        bar.set_postfix({name: f"{value:.3f}" for name, value in meter.means().items()}, refresh=False)
    return meter.means()


@torch.no_grad()
def validate(model: VTAOModel, loader: DataLoader, generator: torch.Generator, device) -> dict[str, float]:
    """The mean losses over ``loader`` without training (masks from ``generator``)."""
    model.eval()
    meter = LossMeter()
    for batch, loss, terms in batch_losses(model, loader, generator, device, "validation"):
        meter.add(loss, terms, len(batch["tactile"]))
    return meter.means()


def loss_row(epoch: int, split: str, means: dict[str, float], frames: int, seconds: float) -> dict:
    """One losses.csv row; a term the variant lacks is left empty."""
    row = {"epoch": epoch, "split": split, **{name: means.get(name, "") for name in ("total", *TERMS)}}
    return {**row, "seconds": round(seconds, 3), "samples_per_s": round(frames / max(seconds, 1e-9), 1)}


# ----- files --------------------------------------------------------------------------------------------
def write_losses(path: Path, rows: list[dict]) -> None:
    def write(f):
        writer = csv.DictWriter(f, CSV_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)

    write_atomic(path, write, binary=False)


def training_definition(config: dict) -> dict:
    """The settings (of a ``to_dict`` config) a resumed run must share with its checkpoint: all of
    ``pretrain`` but epochs (a run may be extended) and threads, the seed and the image size."""
    pretrain = {k: v for k, v in config["pretrain"].items() if k not in ("epochs", "threads")}
    return {"seed": config["seed"], "image_size": config["dataset"]["processing"]["image_size"], **pretrain}


def resumable_checkpoint(
    out: Path, cfg: Config, variant: Variant, inputs: dict, log: Callable
) -> dict | None:
    """``out``'s checkpoint when it continues this run: the same variant, settings (``training_definition``)
    and input digests, and no more epochs than asked. Any other is set aside (``run_identity.set_aside``,
    with the losses and curves it wrote) and None returned: training starts fresh."""
    path = out / CHECKPOINT
    if not path.exists():
        return None
    state = torch.load(path, map_location="cpu", weights_only=True)  # load_state_dict moves it
    stored = {"variant": state["variant"], **training_definition(state["config"]), **state.get("inputs", {})}
    current = {"variant": variant.name, **training_definition(to_dict(cfg)), **inputs}
    differ = differences(stored, current)
    if state["epoch"] > cfg.pretrain.epochs:
        differ.append(f"epochs ({state['epoch']} done, {cfg.pretrain.epochs} asked)")
    if not differ:
        return state
    log(f"{variant.name}: {path} was trained with another {', '.join(differ)}; starting fresh")
    set_aside(out, (CHECKPOINT, LOSSES, TENSORBOARD, ENCODER, METADATA), log)
    return None


# ----- training -----------------------------------------------------------------------------------------
def pretrain(
    cfg: Config, variant_name: str, dataset_path: str | Path, out_dir: str | Path, log: Callable = print
) -> Path:
    """Pre-train ``variant_name``'s encoder on ``dataset_path`` into ``out_dir``; the encoder.pt path.

    Resumes from ``out_dir/checkpoint.pt`` when there is one; returns at once when the run is finished.
    """
    variant = get_variant(variant_name)
    if not variant.pretrained:
        raise ValueError(f"variant {variant.name} has no pre-trained encoder (it is trained by RL only)")
    dataset_path, out = Path(dataset_path), Path(out_dir)
    epochs = cfg.pretrain.epochs
    if not dataset_path.is_file():
        raise FileNotFoundError(f"{dataset_path}: no such dataset file")
    inputs = input_digests({"dataset": dataset_path})
    state = resumable_checkpoint(out, cfg, variant, inputs, log)
    finished = state is not None and state["epoch"] == epochs
    if finished and (out / METADATA).exists() and (out / ENCODER).exists():
        log(f"{variant.name}: up to date, not retrained: {out} holds all {epochs} epochs of this run")
        return out / ENCODER
    if finished:
        log(
            f"{variant.name}: {out} holds all {epochs} epochs of this run; "
            "its encoder written again from them"
        )
    (out / METADATA).unlink(missing_ok=True)  # an extended run is unfinished again
    if cfg.pretrain.threads:
        torch.set_num_threads(cfg.pretrain.threads)

    fresh_folder = not out.exists() or not any(out.iterdir())  # Snakemake makes the folder of its outputs
    try:
        splits = open_splits(cfg, variant, dataset_path)
        return _train(cfg, variant, splits, state, inputs, dataset_path, out, log)
    except BaseException:
        if fresh_folder and not (out / CHECKPOINT).exists():
            shutil.rmtree(out, ignore_errors=True)  # leave nothing behind a run that wrote no epoch
        raise


def _train(
    cfg: Config,
    variant: Variant,
    splits: dict,
    state: dict | None,
    inputs: dict,
    dataset_path,
    out: Path,
    log,
) -> Path:
    """The epochs ``pretrain`` still has to run, a checkpoint after each; then the encoder."""
    device, epochs = resolve_device(cfg.device), cfg.pretrain.epochs
    out.mkdir(parents=True, exist_ok=True)
    if state is None:
        stats = splits["train"].statistics()
        statistics = {k: (torch.from_numpy(s["mean"]), torch.from_numpy(s["std"])) for k, s in stats.items()}
        history = []
    else:
        statistics, history = state["statistics"], state["history"]
        if state["epoch"] < epochs:
            log(f"{variant.name}: resuming {out / CHECKPOINT} after epoch {state['epoch']} of {epochs}")
    image_size = cfg.dataset.processing.image_size
    with torch.random.fork_rng(devices=[]):  # the initial weights depend on cfg.seed only
        torch.manual_seed(cfg.seed)
        model = build_model(variant, cfg.pretrain, image_size, statistics).to(device)
    p = cfg.pretrain
    optimizer = torch.optim.AdamW(
        model.parameters(), lr=p.learning_rate, betas=BETAS, weight_decay=p.weight_decay
    )
    if state is not None:
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
    done = 0 if state is None else state["epoch"]
    commit = provenance(cfg, CREATED_BY)["commit"]
    from torch.utils.tensorboard import SummaryWriter  # slow to import: only when training

    with SummaryWriter(str(out / TENSORBOARD), purge_step=done + 1) as board:
        for epoch in range(done + 1, epochs + 1):
            rows = run_epoch(cfg, model, optimizer, splits, epoch, device)
            bad = [name for name, weight in model.state_dict().items() if not torch.isfinite(weight).all()]
            if bad:
                raise NonFiniteError(
                    f"{variant.name} epoch {epoch}: non-finite weights ({bad[0]} and {len(bad) - 1} more); "
                    f"the checkpoint of epoch {epoch - 1} is kept"
                )
            history += rows
            checkpoint = {
                "model": model.state_dict(), "optimizer": optimizer.state_dict(), "epoch": epoch,
                "variant": variant.name, "statistics": statistics, "image_size": image_size,
                "config": to_dict(cfg), "commit": commit, "history": history, "inputs": inputs,
            }  # fmt: skip
            write_atomic(out / CHECKPOINT, lambda f, c=checkpoint: torch.save(c, f))
            write_losses(out / LOSSES, history)
            for row in rows:
                for name in ("total", *TERMS):
                    if row[name] != "":
                        board.add_scalar(f"losses/{row['split']}_{name}", row[name], epoch)
            log(f"{variant.name} epoch {epoch}: train {rows[0]['total']:.4f}, valid {rows[1]['total']:.4f}")
    write_losses(out / LOSSES, history)
    return finish(cfg, model, statistics, history, dataset_path, out)


def run_epoch(cfg: Config, model, optimizer, splits: dict, epoch: int, device: torch.device) -> list[dict]:
    """Train on epoch ``epoch``'s frames and masks, then validate: the train and valid losses rows."""
    p, seed = cfg.pretrain, cfg.seed
    frames = epoch_frames(len(splits["train"]), p.frames_per_epoch, seeded(seed, FRAMES_STREAM, epoch))
    loader = DataLoader(Subset(splits["train"], frames.tolist()), p.batch_size)
    start = time.perf_counter()
    with tqdm(total=len(frames), desc=f"{model.variant.name} epoch {epoch}/{p.epochs}", unit="frame") as bar:
        masking = seeded(seed, MASKING_STREAM, epoch, device)
        train = train_epoch(model, optimizer, loader, masking, device, bar)
    middle = time.perf_counter()
    valid_loader = DataLoader(splits["valid"], p.batch_size)
    valid = validate(model, valid_loader, seeded(seed, VALID_STREAM, device=device), device)
    return [
        loss_row(epoch, "train", train, len(frames), middle - start),
        loss_row(epoch, "valid", valid, len(splits["valid"]), time.perf_counter() - middle),
    ]


def write_encoder(cfg: Config, model: VTAOModel, statistics, path: Path) -> Path:
    """``model`` as an encoder file (``models.encoder.load_model`` reads it), written atomically."""
    encoder = {
        "format": ENCODER_FORMAT, "variant": model.variant.name, "pretrain": to_dict(cfg.pretrain),
        "image_size": model.image_size, "statistics": statistics,
        "state_dict": {k: v.cpu() for k, v in model.state_dict().items()},
    }  # fmt: skip
    return write_atomic(path, lambda f: torch.save(encoder, f))


def finish(
    cfg: Config, model: VTAOModel, statistics, history: list[dict], dataset_path: Path, out: Path
) -> Path:
    """Write encoder.pt, then metadata.json (which marks the run as finished); the encoder.pt path."""
    write_encoder(cfg, model, statistics, out / ENCODER)
    rows = {split: [row for row in history if row["split"] == split] for split in ("train", "valid")}
    metadata = {
        "variant": model.variant.name,
        "epochs": cfg.pretrain.epochs,
        "final_losses": {
            s: {k: r[-1][k] for k in ("total", *TERMS) if r[-1][k] != ""} for s, r in rows.items()
        },
        "train_samples_per_s": round(float(np.median([r["samples_per_s"] for r in rows["train"]])), 1),
        "seconds": round(sum(row["seconds"] for row in history), 1),
        "device": str(next(model.parameters()).device),
        "dataset": str(dataset_path),
        "model": model_summary(model),
        **provenance(cfg, CREATED_BY),
    }
    write_atomic(out / METADATA, lambda f: f.write(json.dumps(metadata, indent=2) + "\n"), binary=False)
    return out / ENCODER


def main(argv: list[str] | None = None) -> None:
    parser = method_parser(__doc__, seed=False)
    parser.add_argument("--dataset", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    require_commit("vtao_lib.pretrain")
    pretrain(load_config(args.config), args.variant, args.dataset, args.out)


if __name__ == "__main__":
    sys.exit(main())
