"""Figures of the pre-training notebook (``notebooks/02_pretrain.ipynb``): what a VTAO model learnt.

* :func:`loss_curves`: each loss term, train and valid, against the epoch (from ``losses.csv``);
* :func:`image_figure`, :func:`tactile_figure`, :func:`action_figure`: for a few validation frames the
  masked input against the decoder's reconstruction (:func:`reconstruct`, pre-training masks);
* :func:`object_errors` / :func:`object_error_table` / :func:`object_figure`: the decoded object state on
  every validation frame, in physical units, against predicting the training mean.

Every figure has a fixed pixel size and is saved by :func:`vtao_lib.figures.save_png`. A figure exists
only for the modalities the variant has (``Variant.figure_kinds``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from matplotlib.colors import ListedColormap
from matplotlib.ticker import MaxNLocator
from scipy.spatial.transform import Rotation
from torch import Tensor
from torch.utils.data import DataLoader, default_collate

from vtao_lib.assets.hand_model import JOINT_NAMES
from vtao_lib.data.dataset import VTAODataset
from vtao_lib.experiments import HANDS, JOINTS_PER_HAND, SENSORS_PER_HAND
from vtao_lib.figures import new_figure, save_png
from vtao_lib.models import VTAOModel

LOSSES_PX = (1200, 360)
IMAGE_ROW_PX = (900, 240)  # one frame's row of image.png
TACTILE_ROW_PX = (1000, 170)
ACTION_CELL_PX = (330, 220)  # one (joint, frame) panel of actions.png
OBJECT_PX = (1050, 380)
TERM_TITLES = {
    "total": "total (weighted)", "img": "image V", "tac": "tactile T", "act": "actions A..A+p",
    "obj": "object O",
}  # fmt: skip
MASKED_GREY = 0.5  # the value masked image patches are shown with
PIXEL_EPS = 1e-6  # = the eps of normalised_patches
OBJECT_PREDICTORS = ("training mean", "model, masked input", "model, full input")


# ----- losses -------------------------------------------------------------------------------------------
def loss_curves(losses_csv: str | os.PathLike, path: str | os.PathLike, provenance: Mapping) -> Path:
    """Total and per-term losses (train and valid) against the epoch; terms the variant lacks are left out."""
    df = pd.read_csv(losses_csv)
    terms = [name for name in TERM_TITLES if df[name].notna().any()]
    fig = new_figure(LOSSES_PX)
    axes = fig.subplots(1, len(terms), squeeze=False)[0]
    for ax, term in zip(axes, terms, strict=True):
        for split, style in (("train", "-o"), ("valid", "--s")):
            rows = df[df["split"] == split]
            ax.plot(rows["epoch"], rows[term], style, markersize=3, label=split)
        ax.set_title(TERM_TITLES[term], fontsize=10)
        ax.set_xlabel("epoch")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("loss (RMSE, normalised units)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return save_png(fig, path, provenance)


# ----- reconstructions of a few validation frames ----------------------------------------------------
def validation_dataset(model: VTAOModel, dataset_path: str | os.PathLike) -> VTAODataset:
    """The valid split with what the model reads."""
    vision = "img" in model.modalities
    size = model.image_size if vision else None
    return VTAODataset(dataset_path, model.horizon, "valid", ("rgb",) if vision else (), size)


def validation_batch(model: VTAOModel, dataset_path: str | os.PathLike, count: int = 3) -> dict:
    """``count`` validation frames spread evenly over the valid split, as one batch."""
    dataset = validation_dataset(model, dataset_path)
    index = np.unique(np.linspace(0, len(dataset) - 1, count).round().astype(int))
    return default_collate([dataset[int(i)] for i in index])


@dataclass(frozen=True)
class Reconstruction:
    """A batch, the decoder's predictions and the masks they were made under."""

    batch: dict
    preds: dict[str, Tensor]
    masks: dict


def reconstruct(model: VTAOModel, batch: dict, seed: int = 0) -> Reconstruction:
    """The model's pre-training pass (its mask ratios, masks drawn from ``seed``) on ``batch``."""
    with torch.inference_mode():
        _, _, preds, masks = model.eval()(batch, torch.Generator().manual_seed(seed))
    return Reconstruction(batch, preds, masks)


def frame_title(batch: dict, i: int) -> str:
    return f"trajectory {int(batch['demo'][i])}, frame {int(batch['frame'][i])}"


def _show(ax, image: Tensor, title: str) -> None:
    ax.imshow(image.permute(1, 2, 0).clamp(0, 1).numpy(), interpolation="nearest")
    ax.set_title(title, fontsize=9)
    ax.set_axis_off()


def image_figure(model: VTAOModel, rec: Reconstruction, path: str | os.PathLike, provenance: Mapping) -> Path:
    """Per frame: original, masked input, reconstruction, reconstruction with the visible patches pasted.

    The decoder predicts per-patch standardised pixels (MAE's norm_pix_loss); as in MAE's visualisation
    they are shown with each target patch's own mean and std put back.
    """
    rgb = rec.batch["rgb"]  # [N, 3, S, S]
    target = model.patchify(rgb)  # [N, L, P]
    mean = target.mean(-1, keepdim=True)  # [N, L, 1]
    std = (target.var(-1, keepdim=True) + PIXEL_EPS) ** 0.5  # [N, L, 1]
    predicted = rec.preds["img"] * std + mean  # [N, L, P]
    hidden = rec.masks["img"].mask.bool()[:, :, None].expand_as(target)  # [N, L, P]
    panels = {
        "original": rgb,
        f"masked input ({rec.masks['img'].num_kept} of {target.shape[1]} patches seen)": model.unpatchify(
            target.masked_fill(hidden, MASKED_GREY)
        ),
        "reconstruction": model.unpatchify(predicted),
        "reconstruction + visible": model.unpatchify(torch.where(hidden, predicted, target)),
    }
    fig = new_figure((IMAGE_ROW_PX[0], IMAGE_ROW_PX[1] * len(rgb)))
    axes = fig.subplots(len(rgb), len(panels), squeeze=False)
    for i, row in enumerate(axes):
        for ax, (title, images) in zip(row, panels.items(), strict=True):
            _show(ax, images[i], f"{title}\n{frame_title(rec.batch, i)}" if ax is row[0] else title)
    fig.tight_layout()
    return save_png(fig, path, provenance)


def tactile_figure(
    model: VTAOModel, rec: Reconstruction, path: str | os.PathLike, provenance: Mapping
) -> Path:
    """Per frame: the binary target, the encoder's input (masked sensors in red) and the predicted values."""
    sensors = model.tactile_index.tolist()  # the variant's sensors of the 40
    target = rec.batch["tactile"][:, sensors].numpy()  # [N, L_c]
    hidden = rec.masks["tac"].mask.bool().numpy()  # [N, L_c]
    predicted = rec.preds["tac"].clamp(0, 1).numpy()  # [N, L_c]
    cmap = ListedColormap(np.linspace(0.95, 0.1, 256)[:, None].repeat(3, 1)).with_extremes(bad="tab:red")
    fig = new_figure((TACTILE_ROW_PX[0], TACTILE_ROW_PX[1] * len(target) + 60))
    fig.set_layout_engine("constrained")
    axes = fig.subplots(len(target), 1, squeeze=False)[:, 0]
    for i, ax in enumerate(axes):
        cells = np.stack([target[i], np.where(hidden[i], np.nan, target[i]), predicted[i]])  # [3, L_c]
        image = ax.imshow(cells, cmap=cmap, vmin=0, vmax=1, aspect="auto", interpolation="nearest")
        ax.set_yticks(range(3), ["target", "input (red: masked)", "predicted"], fontsize=8)
        ticks = [k for k, s in enumerate(sensors) if s % 5 == 0]
        labels = [
            f"{HANDS[sensors[k] // SENSORS_PER_HAND][0].upper()}{sensors[k] % SENSORS_PER_HAND}"
            for k in ticks
        ]
        ax.set_xticks(ticks, labels, fontsize=8)
        for k, s in enumerate(sensors[1:], 1):
            if s % SENSORS_PER_HAND == 0:
                ax.axvline(k - 0.5, color="tab:blue", linewidth=2)  # between the hands
        ax.set_title(frame_title(rec.batch, i), fontsize=9)
    axes[-1].set_xlabel("sensor (R: right hand, L: left hand; numbering of hand_model.TACTILE_SENSORS)")
    fig.colorbar(image, ax=list(axes), fraction=0.02, pad=0.01, label="contact")
    return save_png(fig, path, provenance)


def _joint_slots(model: VTAOModel) -> dict[int, tuple[int, int]]:
    """Each joint of the variant (0-47) -> its first (token, slot) in the action predictions."""
    per_group = model.action_tokenizer.per_group
    slots = {}
    for g, w in per_group.valid.nonzero().tolist():
        slots.setdefault(int(per_group.index[g, w]), (g, w))
    return slots


def joint_label(joint: int) -> str:
    return f"{HANDS[joint // JOINTS_PER_HAND]} {JOINT_NAMES[joint % JOINTS_PER_HAND]}"


def action_figure(
    model: VTAOModel, rec: Reconstruction, path: str | os.PathLike, provenance: Mapping, joints: int = 4
) -> Path:
    """Current and future joint angles: targets against predictions, for the ``joints`` joints of the
    variant that move most in the training data (rows) and each frame (columns)."""
    slots = _joint_slots(model)
    std, mean = model.joint_pos_std, model.joint_pos_mean  # [48]
    chosen = sorted(slots, key=lambda j: -float(std[j]))[:joints]
    target, predicted = model.action_targets(rec.batch), rec.preds["act"]  # [N, L_a, 1 + p, W]
    valid = torch.cat([torch.ones_like(rec.batch["future_valid"][:, :1]), rec.batch["future_valid"]], 1)
    steps = np.arange(1 + model.horizon)
    frames = len(target)
    fig = new_figure((ACTION_CELL_PX[0] * frames, ACTION_CELL_PX[1] * len(chosen)))
    axes = fig.subplots(len(chosen), frames, squeeze=False)
    for row, joint in zip(axes, chosen, strict=True):
        g, w = slots[joint]
        for i, ax in enumerate(row):
            seen = valid[i, : len(steps)].numpy()  # [1 + p] future steps inside the trajectory
            true = (target[i, g, :, w] * std[joint] + mean[joint]).numpy()  # [1 + p] rad
            pred = (predicted[i, g, :, w] * std[joint] + mean[joint]).numpy()
            ax.plot(steps[seen], true[seen], "-o", markersize=3, label="target")
            ax.plot(steps, pred, "--x", markersize=4, label="predicted")
            state = "masked" if rec.masks["act"].mask[i, g] else "visible"
            ax.set_title(f"{joint_label(joint)}, A_t {state}\n{frame_title(rec.batch, i)}", fontsize=8)
            ax.set_xticks(steps, ["t", *(f"+{k}" for k in steps[1:])], fontsize=7)
            ax.grid(alpha=0.3)
        row[0].set_ylabel("joint angle, rad", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    return save_png(fig, path, provenance)


# ----- object state over the validation split ----------------------------------------------------------
def object_state_errors(predicted: np.ndarray, true: np.ndarray) -> pd.DataFrame:
    """Per frame of [N, 9] object states (position m, rotation vector rad, size m): the position error
    (cm), the angle of R_pred^T R_true (deg) and the Euclidean size error (cm)."""
    relative = Rotation.from_rotvec(predicted[:, 3:6]).inv() * Rotation.from_rotvec(true[:, 3:6])
    return pd.DataFrame(
        {
            "position_cm": 100 * np.linalg.norm(predicted[:, :3] - true[:, :3], axis=1),
            "rotation_deg": np.degrees(relative.magnitude()),
            "size_cm": 100 * np.linalg.norm(predicted[:, 6:] - true[:, 6:], axis=1),
        }
    )


def object_errors(
    model: VTAOModel, dataset_path: str | os.PathLike, seed: int = 0, batch_size: int = 64
) -> pd.DataFrame:
    """Per-frame object-state errors of every validation frame for each of OBJECT_PREDICTORS.

    "model, masked input" decodes O under the pre-training masks (drawn from ``seed``), "model, full
    input" with every token visible (as the RL encoder sees a frame); "training mean" always predicts
    the train split's mean object state.
    """
    loader = DataLoader(validation_dataset(model, dataset_path), batch_size)
    generator = torch.Generator().manual_seed(seed)
    scale, shift = model.object_state_std, model.object_state_mean  # [9]
    outputs = {name: [] for name in ("true", *OBJECT_PREDICTORS[1:])}
    model.eval()
    with torch.inference_mode():
        for batch in loader:
            outputs["true"].append(batch["object_state"])
            outputs["model, masked input"].append(model(batch, generator)[2]["obj"] * scale + shift)
            latent, masks = model.forward_encoder(batch, None)
            outputs["model, full input"].append(model.forward_decoder(latent, masks)["obj"] * scale + shift)
    arrays = {name: torch.cat(parts).double().numpy() for name, parts in outputs.items()}  # [N, 9] each
    arrays["training mean"] = np.tile(shift.double().numpy(), (len(arrays["true"]), 1))  # [N, 9]
    frames = [
        object_state_errors(arrays[name], arrays["true"]).assign(predictor=name) for name in OBJECT_PREDICTORS
    ]
    return pd.concat(frames, ignore_index=True)


def object_error_table(errors: pd.DataFrame) -> pd.DataFrame:
    """Mean and median of each error per predictor (rows in OBJECT_PREDICTORS order)."""
    table = errors.groupby("predictor", sort=False).agg(["mean", "median"])
    table.columns = [f"{error} {stat}" for error, stat in table.columns]
    return table.reindex(OBJECT_PREDICTORS)


def object_figure(errors: pd.DataFrame, path: str | os.PathLike, provenance: Mapping) -> Path:
    """Box plots of the position, rotation and size errors of each predictor on the validation frames."""
    fig = new_figure(OBJECT_PX)
    axes = fig.subplots(1, 3)
    titles = {
        "position_cm": "position error, cm",
        "rotation_deg": "rotation error, deg",
        "size_cm": "size error, cm",
    }
    for ax, (column, title) in zip(axes, titles.items(), strict=True):
        groups = [errors.loc[errors["predictor"] == name, column].to_numpy() for name in OBJECT_PREDICTORS]
        ax.boxplot(groups, showfliers=False)
        ax.set_xticks(
            range(1, len(groups) + 1), [n.replace(", ", ",\n") for n in OBJECT_PREDICTORS], fontsize=8
        )
        ax.set_title(title, fontsize=10)
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return save_png(fig, path, provenance)
