"""Pre-training runs: checkpoints, resuming, clear refusals, the frozen encoder and the notebook's figures.

The loss falling when overfitting 16 frames is tested on the model itself in tests/test_models.py.
"""

import dataclasses
import shutil

import h5py
import numpy as np
import pandas as pd
import pytest
import torch

from vtao_lib.config import load_config
from vtao_lib.experiments import get_variant
from vtao_lib.figures import png_provenance
from vtao_lib.figures import pretrain as pf
from vtao_lib.models import build_model
from vtao_lib.models.encoder import ENCODER, load_encoder, pretrain_config
from vtao_lib.pretrain import CHECKPOINT, LOSSES, METADATA, TERMS, pretrain

torch.set_num_threads(1)
SIZE = 32  # px; patch 16: 4 patches
MADE_BY = {"commit": "0123abc", "config": "seed: 0\n", "created_by": "tests/test_pretrain.py"}
LENGTHS = {0: 12, 1: 10, 2: 8, 3: 9}  # trajectory -> frames
LOSS_COLUMNS = ["epoch", "split", "total", *TERMS]


def tiny_config(epochs: int = 2, image_size: int = SIZE):
    """The smoke profile's tiny model on 32 px images, 16 frames of batch 8 per epoch, on the CPU."""
    cfg = load_config("config/smoke.yaml")
    pretrain_cfg = dataclasses.replace(cfg.pretrain, epochs=epochs, frames_per_epoch=16, batch_size=8)
    processing = dataclasses.replace(cfg.dataset.processing, image_size=image_size)
    return dataclasses.replace(
        cfg,
        device="cpu",
        pretrain=pretrain_cfg,
        dataset=dataclasses.replace(cfg.dataset, processing=processing),
    )


@pytest.fixture(scope="module")
def dataset(tmp_path_factory, make_synthetic_dataset):
    """4 trajectories of 32 px frames, 2 held out."""
    return make_synthetic_dataset(tmp_path_factory.mktemp("data"), LENGTHS, SIZE)


@pytest.fixture(scope="module")
def straight(dataset, tmp_path_factory):
    """A VTAO run of 2 epochs without interruption."""
    out = tmp_path_factory.mktemp("straight")
    pretrain(tiny_config(epochs=2), "VTAO", dataset, out, log=lambda _: None)
    return out


def test_resume_ends_where_an_uninterrupted_run_does(dataset, straight, tmp_path):
    logs = []
    pretrain(tiny_config(epochs=1), "VTAO", dataset, tmp_path, log=logs.append)
    assert (tmp_path / METADATA).exists()
    pretrain(tiny_config(epochs=2), "VTAO", dataset, tmp_path, log=logs.append)  # continues to epoch 2
    assert any("resuming" in line and "after epoch 1 of 2" in line for line in logs)
    resumed, uninterrupted = (torch.load(d / CHECKPOINT, weights_only=True) for d in (tmp_path, straight))
    assert resumed["epoch"] == uninterrupted["epoch"] == 2
    for name, tensor in uninterrupted["model"].items():
        assert torch.equal(resumed["model"][name], tensor), name
    ours, theirs = (pd.read_csv(d / LOSSES) for d in (tmp_path, straight))
    pd.testing.assert_frame_equal(ours[LOSS_COLUMNS], theirs[LOSS_COLUMNS])  # timings differ
    pretrain(tiny_config(epochs=2), "VTAO", dataset, tmp_path, log=logs.append)
    assert "up to date, not retrained" in logs[-1] and "all 2 epochs" in logs[-1]
    encoder = (tmp_path / ENCODER).read_bytes()
    (tmp_path / ENCODER).unlink()  # a finished run's encoder deleted: written again from its checkpoint
    pretrain(tiny_config(epochs=2), "VTAO", dataset, tmp_path, log=logs.append)
    assert "its encoder written again" in logs[-1] and (tmp_path / ENCODER).read_bytes() == encoder


def test_losses_csv_has_a_finite_train_and_valid_row_per_epoch(straight):
    df = pd.read_csv(straight / LOSSES)
    assert list(zip(df.epoch, df.split, strict=True)) == [
        (1, "train"),
        (1, "valid"),
        (2, "train"),
        (2, "valid"),
    ]
    assert np.isfinite(df[["total", *TERMS, "seconds", "samples_per_s"]].to_numpy()).all()
    assert sorted((straight / "tensorboard").iterdir())  # event files


def test_encoder_gives_the_trained_model_fusion_features(dataset, straight):
    checkpoint = torch.load(straight / CHECKPOINT, weights_only=True)
    trained = build_model("VTAO", pretrain_config(checkpoint["config"]["pretrain"]), SIZE).eval()
    trained.load_state_dict(checkpoint["model"])
    encoder = load_encoder(straight, expected_variant="VTAO")
    assert (encoder.variant, encoder.embed_dim, encoder.image_size) == ("VTAO", 32, SIZE)
    encoder.train()
    assert not encoder.training and not any(p.requires_grad for p in encoder.parameters())
    g = torch.Generator().manual_seed(0)
    rgb, tactile, joints = torch.rand(5, 3, SIZE, SIZE, generator=g), torch.ones(5, 40), torch.zeros(5, 48)
    features = encoder.fusion_features(rgb, tactile, joints)
    assert features.shape == (5, 32)
    torch.nn.Linear(32, 1)(features).sum().backward()  # a policy can train on the features
    with torch.no_grad():
        assert torch.equal(features, trained.fusion_features(rgb, tactile, joints))


def test_load_encoder_refuses_another_variant_and_other_files(straight, tmp_path):
    with pytest.raises(ValueError, match="encoder of variant VTAO, not of VT"):
        load_encoder(straight / ENCODER, expected_variant="VT")
    for path in (straight / CHECKPOINT, tmp_path / "notes.txt"):
        if not path.exists():
            path.write_text("not a model")
        with pytest.raises(ValueError, match=f"{path.name} is not a VTAO encoder file"):
            load_encoder(path)


def test_datasets_and_variants_that_cannot_be_pretrained_are_refused(dataset, tmp_path):
    no_rgb = shutil.copy(dataset, tmp_path / "no_rgb.h5")
    with h5py.File(no_rgb, "a") as h5:
        del h5["data/demo_1/rgb"]
    with pytest.raises(ValueError, match=r"variant VTAO cannot be pre-trained on dataset .*no_rgb.h5.*rgb"):
        pretrain(tiny_config(), "VTAO", no_rgb, tmp_path / "a")
    with pytest.raises(ValueError, match=r"variant V .*image_size = 64 px.*images are 32 px"):
        pretrain(tiny_config(image_size=64), "V", dataset, tmp_path / "b")
    with pytest.raises(ValueError, match="variant Base has no pre-trained encoder"):
        pretrain(tiny_config(), "Base", dataset, tmp_path / "c")


def test_pretrain_figures_of_each_modality(dataset, straight, tmp_path):
    model = load_encoder(straight).model
    assert model.variant.figure_kinds == ("losses", "image", "tactile", "actions", "object")
    assert get_variant("VT").figure_kinds == ("losses", "image", "tactile")
    assert get_variant("Base").figure_kinds == ()
    rec = pf.reconstruct(model, pf.validation_batch(model, dataset, count=2))
    paths = [
        pf.loss_curves(straight / LOSSES, tmp_path / "losses.png", MADE_BY),
        pf.image_figure(model, rec, tmp_path / "image.png", MADE_BY),
        pf.tactile_figure(model, rec, tmp_path / "tactile.png", MADE_BY),
        pf.action_figure(model, rec, tmp_path / "actions.png", MADE_BY),
    ]
    errors = pf.object_errors(model, dataset)
    paths.append(pf.object_figure(errors, tmp_path / "object.png", MADE_BY))
    assert all(path.stat().st_size > 0 and png_provenance(path) == MADE_BY for path in paths)
    table = pf.object_error_table(errors)
    assert list(table.index) == list(pf.OBJECT_PREDICTORS) and np.isfinite(table.to_numpy()).all()


def test_object_state_errors_by_hand():
    true = np.array([[0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.06, 0.15, 0.06]])
    predicted = true + [[0.03, 0.04, 0, 0, 0, np.pi / 2, 0, 0.01, 0]]  # 5 cm, 90 deg about z, 1 cm
    errors = pf.object_state_errors(predicted, true).iloc[0]
    assert errors.to_dict() == pytest.approx({"position_cm": 5.0, "rotation_deg": 90.0, "size_cm": 1.0})


def test_a_non_finite_loss_stops_training_naming_the_batch_and_leaves_nothing(dataset, tmp_path, monkeypatch):
    import re

    from vtao_lib.data.dataset import VTAODataset
    from vtao_lib.models import VTAOModel
    from vtao_lib.pretrain import NonFiniteError

    forward = VTAOModel.forward

    def poisoned(self, batch, generator=None):
        loss, terms, preds, masks = forward(self, batch, generator)
        return loss * float("nan"), terms, preds, masks

    monkeypatch.setattr(VTAOModel, "forward", poisoned)
    out = tmp_path / "VTAO"
    with pytest.raises(
        NonFiniteError, match=r"VTAO training: non-finite loss nan on a batch of trajectories"
    ) as err:
        pretrain(tiny_config(epochs=1), "VTAO", dataset, out, log=lambda _: None)
    named = {int(t) for t in re.search(r"trajectories \[([\d, ]+)\]", str(err.value)).group(1).split(",")}
    assert named and named <= set(VTAODataset(dataset, split="train", require=()).trajectories)
    assert not out.exists()


def _stale_folders(out):
    return sorted(p for p in out.iterdir() if p.name.startswith("stale-"))


def test_a_changed_dataset_or_setting_starts_fresh_and_sets_the_old_run_aside(dataset, tmp_path):
    data = shutil.copy(dataset, tmp_path / "vtao.h5")
    out, logs = tmp_path / "VTAO", []
    pretrain(tiny_config(epochs=1), "VTAO", data, out, log=logs.append)
    first = torch.load(out / CHECKPOINT, weights_only=True)
    with h5py.File(data, "a") as h5:  # the same schema and shapes, other content: a rebuilt dataset
        h5["data/demo_1/object_state"][0, 0] += 0.01
    pretrain(tiny_config(epochs=2), "VTAO", data, out, log=logs.append)
    assert any("trained with another dataset; starting fresh" in line for line in logs)
    assert not any("resuming" in line for line in logs)
    (stale,) = _stale_folders(out)
    assert torch.load(stale / CHECKPOINT, weights_only=True)["inputs"] == first["inputs"]
    assert {p.name for p in stale.iterdir()} >= {CHECKPOINT, LOSSES, METADATA}
    assert list(pd.read_csv(out / LOSSES).epoch.unique()) == [1, 2]  # a new run of 2 epochs
    # A changed setting (frames_per_epoch) reruns the same way instead of failing.
    changed = tiny_config(epochs=2)
    changed = dataclasses.replace(changed, pretrain=dataclasses.replace(changed.pretrain, frames_per_epoch=8))
    pretrain(changed, "VTAO", data, out, log=logs.append)
    assert any("trained with another frames_per_epoch; starting fresh" in line for line in logs)
    assert len(_stale_folders(out)) == 2 and (out / METADATA).exists()
