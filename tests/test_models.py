"""The VTAO transformer: masking counts, hidden inputs stay hidden, token layouts, loss, RL features."""

import dataclasses

import pytest
import torch

from vtao_lib.config import load_config
from vtao_lib.experiments import VARIANTS
from vtao_lib.models import build_model, model_summary, random_masking
from vtao_lib.models.losses import euclidean_rmse, normalised_patches
from vtao_lib.models.tokenizers import PatchEmbed

torch.set_num_threads(1)
SIZE, PATCH = 32, 8  # 16 patches
PRETRAINED = [name for name, v in VARIANTS.items() if v.pretrained]


def tiny_config(patch_size: int = PATCH):
    """The smoke profile's pre-training (d 32, depth 1, decoder 32/1) with a small patch."""
    pretrain = load_config("config/smoke.yaml").pretrain
    return dataclasses.replace(pretrain, model=dataclasses.replace(pretrain.model, patch_size=patch_size))


def make_batch(n: int = 4, size: int = SIZE, seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    return {
        "rgb": torch.rand(n, 3, size, size, generator=g),
        "tactile": (torch.rand(n, 40, generator=g) > 0.5).float(),
        "joint_pos": torch.randn(n, 48, generator=g) * 0.3 + 0.2,
        "future_actions": torch.randn(n, 7, 48, generator=g) * 0.3 + 0.2,
        "future_valid": torch.rand(n, 7, generator=g) > 0.3,
        "object_state": torch.randn(n, 9, generator=g) * 0.05,
    }


STATISTICS = {  # mean, std
    "joint_pos": (torch.full((48,), 0.2), torch.full((48,), 0.3)),
    "object_state": (torch.zeros(9), torch.full((9,), 0.05)),
}


def seeded(seed: int = 1) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


MASK_COUNTS = [
    (196, 0.75, 49),
    (40, 0.5, 20),
    (48, 0.5, 24),
    (49, 0.5, 24),
    (9, 0.3, 6),
    (2, 0.5, 1),
    (7, 0.0, 7),
]


@pytest.mark.parametrize(("length", "ratio", "kept"), MASK_COUNTS)
def test_random_masking_keeps_int_of_length_times_one_minus_ratio(length, ratio, kept):
    x = torch.randn(3, length, 5)
    x_kept, mask, ids_restore = random_masking(x, ratio, seeded())
    assert x_kept.shape == (3, kept, 5)
    assert mask.shape == (3, length) and (mask.sum(1) == length - kept).all()
    restored = torch.cat([x_kept, torch.zeros(3, length - kept, 5)], dim=1)
    restored = torch.gather(restored, 1, ids_restore[:, :, None].expand(-1, -1, 5))
    assert torch.equal(restored, x * (1 - mask)[:, :, None])  # kept tokens return to their places


def test_encoder_keeps_the_configured_count_per_modality():
    model = build_model("VTAO", tiny_config(16), 224)
    latent, masks = model.forward_encoder(make_batch(2, 224), model.mask_ratios, seeded())
    assert {m: k.num_kept for m, k in masks.items()} == {"img": 49, "tac": 20, "act": 24, "obj": 9}
    assert latent.shape == (2, 1 + 49 + 20 + 24 + 9, 32)


def test_masked_inputs_do_not_reach_the_encoder():
    model = build_model("VTAO", tiny_config(), SIZE, STATISTICS)
    batch = make_batch()
    latent, masks = model.forward_encoder(batch, model.mask_ratios, seeded())
    changed = {k: v.clone() for k, v in batch.items()}
    patches = model.patchify(changed["rgb"])  # [N, 16, p*p*3]
    assert torch.equal(model.unpatchify(patches), batch["rgb"])
    patches[masks["img"].mask.bool()] = 0.5  # every pixel of each masked patch
    changed["rgb"] = model.unpatchify(patches)
    changed["tactile"][masks["tac"].mask.bool()] = 1 - changed["tactile"][masks["tac"].mask.bool()]
    changed["joint_pos"][masks["act"].mask.bool()] += 1.0
    assert not torch.equal(changed["rgb"], batch["rgb"])
    again, _ = model.forward_encoder(changed, model.mask_ratios, seeded())
    assert torch.equal(again, latent)
    visible = {k: v.clone() for k, v in batch.items()}
    visible["joint_pos"][~masks["act"].mask.bool()] += 1.0
    assert not torch.allclose(model.forward_encoder(visible, model.mask_ratios, seeded())[0], latent)


EXPECTED_TOKENS = {  # tokens per modality at 32 px / 8 (16 patches)
    "V": {"img": 16}, "T": {"tac": 40}, "A": {"act": 48}, "VT": {"img": 16, "tac": 40},
    "VTA": {"img": 16, "tac": 40, "act": 48}, "VTO": {"img": 16, "tac": 40, "obj": 9},
    "VTAO": {"img": 16, "tac": 40, "act": 48, "obj": 9}, "v1": {"img": 16, "tac": 40, "act": 48},
    "v2": {"img": 16, "tac": 40, "act": 24}, "v3": {"img": 16, "tac": 40}, "v4": {"img": 16, "tac": 20},
    "v5": {"img": 16, "tac": 40, "act": 48}, "v6": {"img": 16, "tac": 40, "act": 48},
    "v7": {"img": 16, "tac": 40, "act": 2}, "v8": {"img": 16, "tac": 40, "act": 10},
}  # fmt: skip


@pytest.mark.parametrize("name", PRETRAINED)
def test_every_pretrained_variant_trains_with_its_token_layout(name):
    model = build_model(name, tiny_config(), SIZE, STATISTICS)
    summary = model_summary(model)
    assert summary["tokens"] == {"fusion": 1, **EXPECTED_TOKENS[name]}
    loss, terms, preds, masks = model(make_batch(), seeded())
    assert set(terms) == set(preds) == set(masks) == set(EXPECTED_TOKENS[name])
    loss.backward()
    assert torch.isfinite(loss)
    assert all(p.grad is not None for p in model.parameters())
    if "act" in preds:
        horizon = VARIANTS[name].horizon
        assert preds["act"].shape[:3] == (4, EXPECTED_TOKENS[name]["act"], 1 + horizon)
    assert model_summary(model)["parameters"] == sum(p.numel() for p in model.parameters())


def test_paper_size_token_count_and_unused_modalities_have_no_parameters():
    assert model_summary(build_model("VTAO", tiny_config(16), 224))["total_tokens"] == 1 + 196 + 40 + 48 + 9
    names = {n.split(".")[0] for n, _ in build_model("V", tiny_config(), SIZE).named_parameters()}
    assert not names & {"tactile_tokenizer", "action_tokenizer", "object_tokens"}
    assert "act" not in build_model("VTO", tiny_config(), SIZE).decoder_heads
    for name in ("Base", "Base+Obj", "VTA-Scr"):
        with pytest.raises(ValueError, match="no pre-trained encoder"):
            build_model(name, tiny_config(), SIZE)


def test_patch_size_must_divide_the_image():
    with pytest.raises(ValueError, match="image size 30 px is not a multiple of patch size 8 px"):
        PatchEmbed(30, 8, 16)


def correlated_frames(n: int = 16) -> dict:
    """Frames whose modalities all follow one latent phase, so hidden tokens are predictable."""
    phase = torch.linspace(0, 3, n)[:, None]  # [N, 1]
    ramp = torch.linspace(0, 1, SIZE)
    colour = (
        torch.stack([phase.sin(), phase.cos(), (2 * phase).sin()], 1)[..., None] * 0.4 + 0.5
    )  # [N, 3, 1, 1]
    offsets, steps = torch.arange(48) * 0.37, torch.arange(7)[None, :, None] * 0.1
    return {
        "rgb": colour * (ramp[:, None] + ramp[None]) / 2,  # [N, 3, S, S] colour gradients
        "tactile": ((3 * phase + torch.arange(40)).sin() > 0).float(),
        "joint_pos": 0.2 + 0.3 * (phase + offsets).sin(),
        "future_actions": 0.2 + 0.3 * (phase[:, None] + steps + offsets).sin(),
        "future_valid": torch.ones(n, 7, dtype=torch.bool),
        "object_state": 0.05 * (phase + torch.arange(9)).cos(),
    }


def test_loss_falls_when_overfitting_16_frames():
    torch.manual_seed(0)
    model = build_model("VTAO", tiny_config(), SIZE, STATISTICS)
    batch = correlated_frames()
    optimiser = torch.optim.AdamW(model.parameters(), lr=3e-3, betas=(0.9, 0.95), weight_decay=0.05)

    def evaluation_loss() -> float:
        with torch.no_grad():
            return float(model(batch, seeded(123))[0])

    initial = evaluation_loss()
    generator = seeded(0)
    for _ in range(150):
        loss = model(batch, generator)[0]
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    assert evaluation_loss() < 0.5 * initial  # about 0.15-0.27 x over seeds


def test_loss_reduction_by_hand():
    pred = torch.zeros(2, 3)
    target = torch.tensor([[3.0, 4.0, 100.0], [1.0, 1.0, 1.0]])
    weight = torch.tensor([[1.0, 1.0, 0.0], [1.0, 1.0, 1.0]])  # the 100 is not compared
    expected = (5.0 / 2**0.5 + 3**0.5 / 3**0.5) / 2  # distance / sqrt(count), batch mean
    assert euclidean_rmse(pred, target, weight).item() == pytest.approx(expected)


def test_forward_loss_compares_what_the_paper_says():
    """Predictions off by a known amount on the compared elements, garbage elsewhere."""
    model = build_model("VTAO", tiny_config(), SIZE, STATISTICS)
    batch = make_batch()
    latent, masks = model.forward_encoder(batch, model.mask_ratios, seeded())
    hidden = {m: masks[m].mask.bool() for m in masks}
    garbage = 1e3
    img = normalised_patches(model.patchify(batch["rgb"]))
    img = torch.where(hidden["img"][:, :, None], img + 2.0, garbage)
    tac = torch.where(hidden["tac"], batch["tactile"] + 0.5, garbage)
    joints = torch.cat([batch["joint_pos"][:, None], batch["future_actions"][:, :5]], dim=1)  # [N, 6, 48]
    act = ((joints - 0.2) / 0.3).transpose(1, 2)[..., None] + 1.0  # [N, 48, 6, 1], off by 1
    compared = torch.cat(
        [hidden["act"][:, :, None], batch["future_valid"][:, None, :5].expand(-1, 48, -1)], 2
    )
    act = torch.where(compared[..., None], act, garbage)
    obj = batch["object_state"] / 0.05 - 0.25
    total, terms = model.forward_loss(batch, {"img": img, "tac": tac, "act": act, "obj": obj}, masks)
    expected = {"img": 2.0, "tac": 0.5, "act": 1.0, "obj": 0.25}
    assert {k: round(v.item(), 4) for k, v in terms.items()} == expected
    assert total.item() == pytest.approx(1 * 2.0 + 2 * 0.5 + 2 * 1.0 + 5 * 0.25, rel=1e-5)


def test_fusion_features_for_rl():
    model = build_model("VTAO", tiny_config(), SIZE, STATISTICS).eval()
    batch = make_batch(3)
    with torch.inference_mode():
        h = model.fusion_features(batch["rgb"], batch["tactile"], batch["joint_pos"])
        again = model.fusion_features(batch["rgb"], batch["tactile"], batch["joint_pos"])
    assert h.shape == (3, 32)
    assert torch.equal(h, again)
    # The last block attends from the fusion token only; the full encoder gives the same h_fs.
    two_blocks = dataclasses.replace(tiny_config(), model=dataclasses.replace(tiny_config().model, depth=2))
    deep = build_model("VTAO", two_blocks, SIZE).eval()
    with torch.inference_mode():
        full, _ = deep.forward_encoder(batch, None)
        assert torch.allclose(deep.fusion_features(batch["rgb"], batch["tactile"], batch["joint_pos"]),
                              full[:, 0], atol=1e-5)  # fmt: skip
    with pytest.raises(ValueError, match="needs 'tactile'"):
        model.fusion_features(batch["rgb"], None, batch["joint_pos"])
    with pytest.raises(ValueError, match="rgb is 64 px, the model was built for 32 px"):
        model.fusion_features(make_batch(3, 64)["rgb"], batch["tactile"], batch["joint_pos"])
    with pytest.raises(ValueError, match=r"'joint_pos': expected shape \[B, 48\]"):
        model.fusion_features(batch["rgb"], batch["tactile"], batch["joint_pos"][:, :24])
    vision_only = build_model("V", tiny_config(), SIZE).eval()
    assert vision_only.fusion_features(batch["rgb"], None, None).shape == (3, 32)
