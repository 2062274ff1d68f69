"""What the dataset's images say about O: two references for the pre-trained encoders' object errors.

* ``cnn``: a small convolutional regressor trained *supervised* on O from the rgb frame alone (train split),
  evaluated on the validation frames. It is not the paper's method: it bounds from below what a 96 px
  frame of this capture lets a model of this size learn about the bottle's pose and size, so that an
  encoder's error can be read against what is learnable rather than against zero.
* ``probe`` (with ``--encoder``): ridge regression of O on a frozen pre-trained encoder's fusion feature
  h_fs (what RL reads), full input: how much of O the representation holds, decoder aside.

Errors are those of ``benchmarks/object_understanding.py`` (position cm, rotation deg, size cm; mean over the
validation frames) and their ratio to the training-mean predictor. Prints one JSON object (``--out``: also
written atomically).

    python benchmarks/object_ceiling.py --dataset artifacts/default/dataset/vtao.h5 \\
        --encoder artifacts/default/pretrain/VTAO --out FILE.json
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np
import torch
from bench_common import emit_json  # noqa: E402
from torch import nn
from torch.utils.data import DataLoader

from vtao_lib.data.dataset import VTAODataset
from vtao_lib.figures.pretrain import object_state_errors
from vtao_lib.models.encoder import load_encoder

ERRORS = ("position_cm", "rotation_deg", "size_cm")
RIDGE = 1e-2  # on standardised features


def mean_errors(predicted: np.ndarray, true: np.ndarray) -> dict[str, float]:
    """Mean position (cm), rotation (deg) and size (cm) errors of [N, 9] predictions."""
    table = object_state_errors(predicted, true)
    return {e: round(float(table[e].mean()), 3) for e in ERRORS}


def with_ratio(errors: dict[str, float], mean: dict[str, float]) -> dict:
    return {"errors": errors, "ratio": {e: round(errors[e] / mean[e], 3) for e in ERRORS}}


class ObjectCNN(nn.Module):
    """rgb [B, 3, S, S] in [0, 1] -> standardised O [B, 9]: four stride-2 convolutions and two layers."""

    def __init__(self, width: int = 32):
        super().__init__()
        w = width
        layers, channels = [], 3
        for out in (w, 2 * w, 4 * w, 4 * w):
            layers += [nn.Conv2d(channels, out, 3, stride=2, padding=1), nn.GroupNorm(8, out), nn.GELU()]
            channels = out
        self.features = nn.Sequential(*layers, nn.AdaptiveAvgPool2d(4), nn.Flatten())  # [B, 16 * 4w]
        self.head = nn.Sequential(nn.Linear(16 * channels, 256), nn.GELU(), nn.Linear(256, 9))

    def forward(self, rgb: torch.Tensor) -> torch.Tensor:
        return self.head(self.features(rgb))


def train_cnn(train: VTAODataset, valid: VTAODataset, epochs: int, seed: int, batch_size: int = 64) -> dict:
    """Fit ObjectCNN to the train split's O for ``epochs``; validation errors after each epoch."""
    torch.manual_seed(seed)
    stats = train.statistics()["object_state"]
    shift, scale = torch.from_numpy(stats["mean"]), torch.from_numpy(stats["std"])  # [9]
    model = ObjectCNN()
    optimizer = torch.optim.AdamW(model.parameters(), lr=1e-3, weight_decay=1e-4)
    loader = DataLoader(train, batch_size, shuffle=True, generator=torch.Generator().manual_seed(seed))
    curve, started = [], time.perf_counter()
    for epoch in range(1, epochs + 1):
        model.train()
        for batch in loader:
            loss = nn.functional.mse_loss(model(batch["rgb"]), (batch["object_state"] - shift) / scale)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
        predicted, true = predict_cnn(model, valid, shift, scale)
        curve.append({"epoch": epoch, "frames": epoch * len(train), **mean_errors(predicted, true)})
        curve[-1]["seconds"] = round(time.perf_counter() - started, 1)
        print(curve[-1], file=sys.stderr, flush=True)
    return {"curve": curve, "final": {e: curve[-1][e] for e in ERRORS}}


def predict_cnn(model: ObjectCNN, data: VTAODataset, shift, scale) -> tuple[np.ndarray, np.ndarray]:
    model.eval()
    predicted, true = [], []
    with torch.inference_mode():
        for batch in DataLoader(data, 256):
            predicted.append(model(batch["rgb"]) * scale + shift)
            true.append(batch["object_state"])
    return torch.cat(predicted).double().numpy(), torch.cat(true).double().numpy()


def encoder_features(encoder_path: Path, data: VTAODataset) -> tuple[np.ndarray, np.ndarray]:
    """h_fs [N, D] of every frame (full input: rgb, tactile, joints) and O [N, 9]."""
    encoder = load_encoder(encoder_path)
    features, states = [], []
    for batch in DataLoader(data, 256):
        features.append(encoder(batch["rgb"], batch["tactile"], batch["joint_pos"]))
        states.append(batch["object_state"])
    return torch.cat(features).double().numpy(), torch.cat(states).double().numpy()


def ridge_probe(encoder_path: Path, train: VTAODataset, valid: VTAODataset) -> dict:
    """Ridge regression of O on standardised h_fs, fitted on train, errors on valid."""
    x_train, y_train = encoder_features(encoder_path, train)
    x_valid, y_valid = encoder_features(encoder_path, valid)
    mu, sd = x_train.mean(0), x_train.std(0) + 1e-8
    a = np.hstack([(x_train - mu) / sd, np.ones((len(x_train), 1))])  # [N, D + 1]
    weights = np.linalg.solve(a.T @ a + RIDGE * len(a) * np.eye(a.shape[1]), a.T @ y_train)  # [D + 1, 9]
    b = np.hstack([(x_valid - mu) / sd, np.ones((len(x_valid), 1))])
    return {"features": int(x_train.shape[1]), "errors": mean_errors(b @ weights, y_valid)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", type=Path, required=True, help="a merged VTAO HDF5 file")
    parser.add_argument("--encoder", type=Path, default=None, help="an encoder.pt (or its folder) to probe")
    parser.add_argument("--epochs", type=int, default=20, help="CNN epochs over the train split; 0: no CNN")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    started = time.perf_counter()
    need = ("rgb", "tactile", "joint_pos", "object_state")
    train = VTAODataset(args.dataset, horizon=0, split="train", require=need)
    valid = VTAODataset(args.dataset, horizon=0, split="valid", require=need)
    shift = train.statistics()["object_state"]["mean"].astype(np.float64)
    true_valid = np.concatenate([valid[i]["object_state"][None].numpy() for i in range(len(valid))])
    mean = mean_errors(np.tile(shift, (len(valid), 1)), true_valid.astype(np.float64))
    result = {
        "config": None,
        "dataset": str(args.dataset),
        "frames": {"train": len(train), "valid": len(valid)},
        "training_mean": mean,
    }
    if args.encoder is not None:
        probe = ridge_probe(args.encoder, train, valid)
        result["probe"] = {"encoder": str(args.encoder), "features": probe["features"]} | with_ratio(
            probe["errors"], mean
        )
    if args.epochs > 0:
        cnn = train_cnn(train, valid, args.epochs, args.seed)
        result["cnn"] = {"epochs": args.epochs, **with_ratio(cnn["final"], mean), "curve": cnn["curve"]}
    result["wall_s"] = round(time.perf_counter() - started, 1)
    emit_json(result, args.out)


if __name__ == "__main__":
    main()
