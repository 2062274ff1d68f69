"""Model speed: pre-training samples/s and RL feature frames/s of the VTAO transformer, two model sizes.

Prints one JSON object and, with ``--out``, also writes it atomically. For each profile (the default CPU
size and the paper's size, their ``pretrain`` sections and ``env.image_size``), for each torch thread
count of ``--threads``, on the CPU:

* ``train_samples_per_s``: one pre-training step (masked forward, loss, backward, AdamW with MAE's betas
  (0.9, 0.95) and the profile's lr and weight decay) at the profile's batch size (32 default, 8 paper).
* ``inference_frames_per_s``: ``fusion_features`` at batch 64 (eval, ``torch.inference_mode``, no
  masking), the encoder pass the frozen RL policy makes; ``inference_bf16_frames_per_s`` the same under
  CPU bfloat16 autocast, for comparison (the models themselves are float32).

Each measurement is the median of ``--repeats`` repeats after one warm-up call; a repeat runs as many
calls as fill ``MIN_REPEAT_S`` (at least one). ``gflop_per_frame`` counts the encoder's matrix products
(torch's FlopCounterMode) so that ``inference_gflop_per_s`` shows how close a run is to the cores' peak.

Usage: ``python benchmarks/model_speed.py [--variant VTAO] [--threads 1 2] [--repeats 3] [--out FILE]``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import torch
from bench_common import check_target, emit_json, verdict  # noqa: E402
from torch.utils.flop_counter import FlopCounterMode

from vtao_lib.config import load_config
from vtao_lib.models import build_model, model_summary

PROFILES = {"default": "config/default.yaml", "paper": "config/paper.yaml"}
INFERENCE_BATCH = 64
MIN_REPEAT_S = 1.0
SEED = 0
TARGETS = {"default_inference_frames_per_s": (">=", 1000.0)}


def random_batch(n: int, image_size: int, generator: torch.Generator) -> dict[str, torch.Tensor]:
    """A pre-training batch of the data interface's shapes (values random; speed does not depend on them)."""
    return {
        "rgb": torch.rand(n, 3, image_size, image_size, generator=generator),
        "tactile": (torch.rand(n, 40, generator=generator) > 0.5).float(),
        "joint_pos": torch.randn(n, 48, generator=generator) * 0.3,
        "future_actions": torch.randn(n, 5, 48, generator=generator) * 0.3,
        "future_valid": torch.ones(n, 5, dtype=torch.bool),
        "object_state": torch.randn(n, 9, generator=generator) * 0.05,
    }


def repeat_rate(call, items_per_call: int, repeats: int) -> dict:
    """Items/s of ``call``: one warm-up, then the median of ``repeats`` timed repeats."""
    start = time.perf_counter()
    call()
    calls = max(1, round(MIN_REPEAT_S / (time.perf_counter() - start)))
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            call()
        rates.append(items_per_call * calls / (time.perf_counter() - start))
    return {
        "median": round(statistics.median(rates), 2),
        "repeats": [round(r, 2) for r in rates],
        "calls": calls,
    }


def training_rate(model, pretrain_cfg, batch: dict, repeats: int) -> dict:
    model.train()
    optimiser = torch.optim.AdamW(
        model.parameters(),
        lr=pretrain_cfg.learning_rate,
        betas=(0.9, 0.95),
        weight_decay=pretrain_cfg.weight_decay,
    )
    generator = torch.Generator().manual_seed(SEED)

    def step() -> None:
        loss = model(batch, generator)[0]
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()

    return repeat_rate(step, batch["rgb"].shape[0], repeats)


def inference_rate(model, batch: dict, repeats: int, bf16: bool) -> dict:
    model.eval()
    autocast = torch.autocast("cpu", dtype=torch.bfloat16) if bf16 else contextlib.nullcontext()

    def features() -> None:
        with torch.inference_mode(), autocast:
            model.fusion_features(batch["rgb"], batch["tactile"], batch["joint_pos"])

    return repeat_rate(features, batch["rgb"].shape[0], repeats)


def gflop_per_frame(model, batch: dict) -> float:
    """Encoder GFLOP per frame of fusion_features (train mode: the eval fast path hides its matmuls)."""
    model.train()
    with torch.no_grad(), FlopCounterMode(display=False) as counter:
        model.fusion_features(batch["rgb"][:1], batch["tactile"][:1], batch["joint_pos"][:1])
    return counter.get_total_flops() / 1e9


def measure_profile(config_path: str, variant: str, threads: list[int], repeats: int) -> dict:
    cfg = load_config(config_path)
    image_size = cfg.env.image_size
    torch.manual_seed(SEED)
    model = build_model(variant, cfg.pretrain, image_size)
    generator = torch.Generator().manual_seed(SEED)
    train_batch = random_batch(cfg.pretrain.batch_size, image_size, generator)
    inference_batch = random_batch(INFERENCE_BATCH, image_size, generator)
    gflop = gflop_per_frame(model, inference_batch)
    by_threads = {}
    for n in threads:
        torch.set_num_threads(n)
        inference = inference_rate(model, inference_batch, repeats, bf16=False)
        by_threads[str(n)] = {
            "train_samples_per_s": training_rate(model, cfg.pretrain, train_batch, repeats),
            "inference_frames_per_s": inference,
            "inference_gflop_per_s": round(inference["median"] * gflop, 1),
            "inference_bf16_frames_per_s": inference_rate(model, inference_batch, repeats, bf16=True),
        }
    m = cfg.pretrain.model
    return {
        "config": config_path,
        "image_size": image_size,
        "model": {k: getattr(m, k) for k in ("patch_size", "embed_dim", "depth", "num_heads", "decoder_dim")},
        "train_batch_size": cfg.pretrain.batch_size,
        "inference_batch_size": INFERENCE_BATCH,
        "summary": model_summary(model),
        "gflop_per_frame": round(gflop, 4),
        "threads": by_threads,
    }


def machine_info() -> dict:
    return {
        "nproc": len(os.sched_getaffinity(0)),
        "load_average_1_5_15": [round(x, 2) for x in os.getloadavg()],
        "python": platform.python_version(),
        "torch": torch.__version__,
        "processor": platform.processor() or platform.machine(),
    }


def run(variant: str, threads: list[int], repeats: int) -> dict:
    started = time.perf_counter()
    machine = machine_info()
    profiles = {name: measure_profile(path, variant, threads, repeats) for name, path in PROFILES.items()}
    default = profiles["default"]["threads"]
    targets = {
        f"default_inference_frames_per_s_threads_{n}": check_target(
            TARGETS, "default_inference_frames_per_s", default[str(n)]["inference_frames_per_s"]["median"]
        )
        for n in threads
    }
    return {
        "benchmark": "model_speed",
        "config": list(PROFILES.values()),
        "variant": variant,
        "device": "cpu",
        "repeats": repeats,
        "seed": SEED,
        "machine": machine,
        "profiles": profiles,
        "targets": targets,
        **verdict(targets, started),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--variant", default="VTAO", help="pre-trained variant to time (default: %(default)s)"
    )
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="torch thread counts")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats per measurement")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here (atomically)")
    args = parser.parse_args(argv)
    if args.repeats < 1 or min(args.threads) < 1:
        parser.error("--repeats and --threads: expected positive numbers")
    emit_json(run(args.variant, args.threads, args.repeats), args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
