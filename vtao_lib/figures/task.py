"""Figures of the task notebook (``notebooks/00_task.ipynb``): bottles, scene, ego views, scripted rewards;
and the preview of a user's imported bottle (``figures/import_bottle.py``).

Every figure is drawn on a fresh Agg :class:`~matplotlib.figure.Figure` (no pyplot state), has a fixed
pixel size (the ``*_PX`` constants) and is saved without the "Software" PNG text chunk through a
temporary file and ``os.replace``, so a rerun on the same machine writes byte-identical files and an
interrupted one leaves no half-written PNG. Images come from PyBullet's TinyRenderer (CPU,
deterministic); the env is reset with the profile's master seed.
"""

from __future__ import annotations

import dataclasses
import os
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pybullet as p
from matplotlib.collections import PolyCollection
from matplotlib.colors import ListedColormap

from vtao_lib.assets.bottle_import import ImportedBottle
from vtao_lib.assets.bottle_urdf import CAP_RGBA
from vtao_lib.assets.bottles import SEEN_IDS, Bottle
from vtao_lib.assets.hand_model import TACTILE_SENSORS
from vtao_lib.config import Config
from vtao_lib.figures import new_figure, save_png
from vtao_lib.sim.camera import EYE
from vtao_lib.sim.pinch_gait import scripted_actions
from vtao_lib.sim.pybullet.render import render_rgb

GALLERY_PX = (1000, 900)  # width, height of bottles.png
EGO_PANEL_PX = (420, 600)  # width, height of one image size's column of ego_views.png
SCENE_PX = (1100, 480)  # scene.png
REWARD_PX = (900, 900)  # task_rewards.png
PREVIEW_PX = (900, 640)  # an imported bottle's preview.png
PREVIEW_GAP = 0.012  # m, how far the preview lifts the cap off its body
PREVIEW_NOTES = 6  # lines of settings and notes under the preview
SCENE_EGO_SIZE = 224  # px, the ego view of scene.png
THIRD_PERSON_PX = (400, 300)  # px, the third-person render of scene.png
# Third-person camera of scene.png: on the person's right (-y), a little forward, looking across the table
# so that the head camera (a red sphere) and both hands are in view.
THIRD_PERSON_TARGET = (-0.08, 0.02, 0.13)  # m, world
THIRD_PERSON_DISTANCE = 0.75  # m
THIRD_PERSON_YAW = 15.0  # deg, PyBullet's yaw about world z
THIRD_PERSON_PITCH = -35.0  # deg
THIRD_PERSON_FOV = 50.0  # deg

STAGE1_TERMS = ("left_distance", "left_contact", "right_angle", "right_speed", "right_approach")
MEASURED_COLUMNS = ("cap_angle", "cap_angle_explained", "max_penetration", "max_contact_force")


# ----- env helpers ------------------------------------------------------------------------------------
def _make_env(cfg: Config, image_size: int, obs_keys=("rgb", "tactile"), stage: int = 1, episode_length=None):
    from vtao_lib.sim.env import BimanualBottleCapEnv

    return BimanualBottleCapEnv(
        stage=stage, obs_keys=obs_keys, image_size=image_size, episode_length=episode_length, config=cfg
    )


def _reset(env, cfg: Config, bottle: int | None):
    bottle = cfg.bottles.seen[0] if bottle is None else bottle
    return env.reset(seed=cfg.seed, options={"bottle": bottle})


def _caption(cfg: Config, bottle: int | None) -> str:
    bottle = cfg.bottles.seen[0] if bottle is None else bottle
    return f"profile {cfg.name}, bottle_{bottle:02d}, after reset (seed {cfg.seed})"


# ----- bottles ----------------------------------------------------------------------------------------
_LIGHT = np.array([-0.45, -1.0, 0.65]) / np.linalg.norm([-0.45, -1.0, 0.65])
_CAP_RGB = np.asarray(CAP_RGBA[:3])  # the cap colour of the scene


def _side_polygons(bottle: Bottle) -> tuple[np.ndarray, np.ndarray]:
    """Front-facing triangles of body and cap seen from -y, far first: [n, 3, 2] (x, z) and [n, 3] RGB."""
    polys, colours, depth = [], [], []
    for mesh, rgb in ((bottle.body, np.asarray(bottle.body_rgba[:3])), (bottle.cap, _CAP_RGB)):
        normals = mesh.face_normals  # [F, 3]
        front = normals[:, 1] < 0.0
        tri = mesh.vertices[mesh.faces[front]]  # [f, 3, 3]
        shade = 0.35 + 0.65 * np.clip(normals[front] @ _LIGHT, 0.0, 1.0)  # [f]
        polys.append(tri[:, :, [0, 2]])
        colours.append(np.clip(rgb[None, :] * shade[:, None], 0.0, 1.0))
        depth.append(tri[:, :, 1].mean(axis=1))
    order = np.argsort(-np.concatenate(depth), kind="stable")
    return np.concatenate(polys)[order], np.concatenate(colours)[order]


def bottle_gallery(
    bottles: Sequence[Bottle],
    path: str | os.PathLike,
    provenance: Mapping,
    seen: Sequence[int] = SEEN_IDS,
    columns: int = 5,
) -> Path:
    """Side views of the bottles (shaded body and cap meshes, one scale), name, seen/unseen, size in mm."""
    rows = -(-len(bottles) // columns)
    fig = new_figure(GALLERY_PX)
    axes = fig.subplots(rows, columns, sharex=True, sharey=True, squeeze=False)
    x_max = max(float(np.abs(b.body.vertices[:, 0]).max()) for b in bottles) + 0.006
    z_max = max(float(b.cap.bounds[1, 2]) for b in bottles) + 0.006
    for i, ax in enumerate(axes.flat):
        ax.set_xlim(-x_max, x_max)
        ax.set_ylim(-0.004, z_max)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([0.0, 0.05, 0.10, 0.15, 0.20], labels=["0", "50", "100", "150", "200"], fontsize=7)
        if i >= len(bottles):
            ax.set_axis_off()
            continue
        bottle = bottles[i]
        polys, colours = _side_polygons(bottle)
        ax.add_collection(PolyCollection(polys, facecolors=colours, edgecolors=colours, linewidths=0.3))
        ax.axhline(0.0, color="0.4", linewidth=0.8)
        w, h, d = 1e3 * bottle.size
        tag = "seen" if i in seen else "unseen"
        ax.set_title(
            f"{bottle.name} ({tag})\n{w:.0f} x {h:.0f} x {d:.0f} mm\n"
            f"cap {2e3 * bottle.cap_radius:.0f} x {1e3 * bottle.cap_height:.0f} mm",
            fontsize=8,
            color="tab:green" if tag == "seen" else "tab:red",
        )
    for ax in axes[:, 0]:
        ax.set_ylabel("height, mm", fontsize=7)
    fig.suptitle(
        "Procedural bottles, side view (size: width x height x depth; cap: diameter x height)", fontsize=10
    )
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.02, top=0.88, wspace=0.05, hspace=0.45)
    return save_png(fig, path, provenance)


def bottle_preview(imported: ImportedBottle, path: str | os.PathLike, provenance: Mapping) -> Path:
    """An imported bottle's two parts seen from the side (the cap lifted off the body by ``PREVIEW_GAP``)
    with the neck line, beside the radius profile the neck was read from; the settings and notes below (the
    first ``PREVIEW_NOTES``; all of them are in import.json)."""
    bottle, neck = imported.bottle, imported.neck_height
    lifted = dataclasses.replace(bottle, cap=bottle.cap.copy().apply_translation([0.0, 0.0, PREVIEW_GAP]))
    fig = new_figure(PREVIEW_PX)
    side, profile = fig.subplots(1, 2, width_ratios=[1.0, 1.3])
    polys, colours = _side_polygons(lifted)
    side.add_collection(PolyCollection(1e3 * polys, facecolors=colours, edgecolors=colours, linewidths=0.3))
    reach = 1e3 * float(np.abs(polys[..., 0]).max()) + 6.0
    side.set_xlim(-reach, reach)
    side.set_ylim(-4.0, 1e3 * float(lifted.cap.bounds[1, 2]) + 6.0)
    side.set_aspect("equal")
    side.set_title(f"side view, the cap lifted {1e3 * PREVIEW_GAP:g} mm", fontsize=9)
    side.set_xlabel("across the axis, mm", fontsize=8)
    z, r = 1e3 * imported.profile.T
    profile.plot(r, z, color="0.2", linewidth=1.2, label="widest radius of the cross-section")
    profile.set_xlim(0.0, 1.1 * float(r.max()))
    profile.set_title("radius profile along the axis", fontsize=9)
    profile.set_xlabel("radius, mm", fontsize=8)
    for ax in (side, profile):
        ax.axhline(
            1e3 * neck,
            color="tab:red",
            linestyle="--",
            linewidth=1.0,
            label=f"neck line, {1e3 * neck:.1f} mm",
        )
        ax.set_ylabel("height above the base, mm", fontsize=8)
        ax.tick_params(labelsize=7)
    profile.legend(fontsize=7, loc="lower left")
    fig.suptitle(
        f"{bottle.name}: body {2e3 * bottle.body_radius:.1f} mm wide, {1e3 * bottle.body_height:.1f} mm "
        f"high; cap {2e3 * bottle.cap_radius:.1f} x {1e3 * bottle.cap_height:.1f} mm (diameter x height); "
        f"neck {imported.settings['neck']}",
        fontsize=10,
    )
    lines = [f"units: {imported.settings['units']}; axis: {imported.settings['up']}", *imported.notes]
    if len(lines) > PREVIEW_NOTES:
        lines = [*lines[: PREVIEW_NOTES - 1], f"and {len(lines) - PREVIEW_NOTES + 1} more notes: import.json"]
    text = "\n".join(textwrap.shorten(line, 150, placeholder=" ...") for line in lines)
    fig.text(0.01, 0.01, text, fontsize=7, va="bottom", family="monospace")
    fig.subplots_adjust(left=0.08, right=0.98, top=0.9, bottom=0.1 + 0.022 * len(lines), wspace=0.25)
    return save_png(fig, path, provenance, f"imported bottle {bottle.name}: parts and neck line")


# ----- ego views --------------------------------------------------------------------------------------
def _tactile_rows(ax, tactile: np.ndarray, threshold: float) -> None:
    """Two rows of 20 cells (right hand, then left), filled where the sensor reads 1."""
    n = len(TACTILE_SENSORS)
    cells = tactile.reshape(2, n)
    on_off = ListedColormap(["0.9", "tab:red"])
    ax.imshow(cells, cmap=on_off, vmin=0.0, vmax=1.0, aspect="auto", interpolation="nearest")
    ax.set_xticks(np.arange(n), labels=[name for name, _ in TACTILE_SENSORS], rotation=90, fontsize=6.5)
    ax.set_yticks([0, 1], labels=["right", "left"], fontsize=8)
    ax.set_xticks(np.arange(n + 1) - 0.5, minor=True)
    ax.set_yticks([0.5], minor=True)
    ax.grid(which="minor", color="white", linewidth=1.0)
    ax.tick_params(which="minor", length=0)
    on = int(tactile.sum())
    ax.set_title(f"tactile: {on} of {2 * n} read 1 (red; force > {threshold:g} N)", fontsize=8)


def ego_views(
    cfg: Config, sizes: Sequence[int], path: str | os.PathLike, provenance: Mapping, bottle: int | None = None
) -> Path:
    """The ego-centric camera after reset at each size, side by side, each over its 40 tactile readouts."""
    sizes = [int(s) for s in sizes]
    env = _make_env(cfg, sizes[0])
    try:
        obs, _ = _reset(env, cfg, bottle)
        images = [env.scene.render(env.camera, s) for s in sizes]
    finally:
        env.close()
    fig = new_figure((EGO_PANEL_PX[0] * len(sizes), EGO_PANEL_PX[1]))
    grid = fig.add_gridspec(2, len(sizes), height_ratios=[4.0, 0.55], hspace=0.28, wspace=0.35)
    for k, (size, image) in enumerate(zip(sizes, images, strict=True)):
        ax = fig.add_subplot(grid[0, k])
        ax.imshow(image, interpolation="nearest")
        ax.set_title(f"ego view, {size} x {size} px", fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
        _tactile_rows(fig.add_subplot(grid[1, k]), obs["tactile"], cfg.env.tactile_threshold)
    fig.suptitle(_caption(cfg, bottle), fontsize=9)
    fig.subplots_adjust(left=0.11 / len(sizes), right=1 - 0.02 / len(sizes), top=0.91, bottom=0.17)
    return save_png(fig, path, provenance)


# ----- scene ------------------------------------------------------------------------------------------
def third_person_view(client: int, width: int = THIRD_PERSON_PX[0], height: int = THIRD_PERSON_PX[1]):
    """[height, width, 3] uint8 RGB of the scene from the third-person camera (TinyRenderer)."""
    view = p.computeViewMatrixFromYawPitchRoll(
        cameraTargetPosition=list(THIRD_PERSON_TARGET),
        distance=THIRD_PERSON_DISTANCE,
        yaw=THIRD_PERSON_YAW,
        pitch=THIRD_PERSON_PITCH,
        roll=0.0,
        upAxisIndex=2,
        physicsClientId=client,
    )
    proj = p.computeProjectionMatrixFOV(THIRD_PERSON_FOV, width / height, 0.05, 3.0, physicsClientId=client)
    return render_rgb(width, height, view, proj, client)


def _add_marker(client: int, position, rgba, radius: float = 0.012) -> None:
    shape = p.createVisualShape(p.GEOM_SPHERE, radius=radius, rgbaColor=list(rgba), physicsClientId=client)
    p.createMultiBody(0, -1, shape, basePosition=list(position), physicsClientId=client)


def scene_figure(
    cfg: Config, path: str | os.PathLike, provenance: Mapping, bottle: int | None = None
) -> Path:
    """A 224 px ego view beside a wider third-person view in which a red sphere marks the ego camera."""
    env = _make_env(cfg, SCENE_EGO_SIZE, obs_keys=("rgb",))
    try:
        obs, _ = _reset(env, cfg, bottle)
        ego = obs["rgb"]
        # A visual-only marker, added after the ego render (the env is closed right after).
        client = env.scene.drawing_client()  # the scene's own on PyBullet, a posed copy on MuJoCo
        _add_marker(client, EYE, (0.9, 0.1, 0.1, 1.0))
        third = third_person_view(client)
    finally:
        env.close()
    fig = new_figure(SCENE_PX)
    grid = fig.add_gridspec(1, 2, width_ratios=[1.0, THIRD_PERSON_PX[0] / THIRD_PERSON_PX[1]], wspace=0.04)
    for k, (image, title) in enumerate(
        (
            (ego, f"ego-centric head camera ({SCENE_EGO_SIZE} px)"),
            (third, "third-person view (red sphere: the head camera)"),
        )
    ):
        ax = fig.add_subplot(grid[0, k])
        ax.imshow(image, interpolation="nearest")
        ax.set_title(title, fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(_caption(cfg, bottle), fontsize=9)
    fig.subplots_adjust(left=0.01, right=0.99, top=0.87, bottom=0.02)
    return save_png(fig, path, provenance)


# ----- scripted motion --------------------------------------------------------------------------------
def scripted_motion(cfg: Config, steps: int, bottle: int | None = None, stage: int = 1) -> pd.DataFrame:
    """One row per control step of the profile's scripted twist (``sim.pinch_gait.scripted_actions``: the
    pinch twist from the pinch pre-grasp, else the fingertip gait; from the wrap, its hold): every reward
    term, the reward, the cap angle (and its part explained by a touching hand point), the step's deepest
    penetration (m) and largest contact force (N), and how many tactile sensors read 1."""
    env = _make_env(cfg, 16, obs_keys=("tactile",), stage=stage, episode_length=steps)
    rows = []
    try:
        _reset(env, cfg, bottle)
        for k, action in enumerate(scripted_actions(env)):
            obs, reward, terminated, truncated, info = env.step(action)
            rows.append(
                {
                    "step": k + 1,
                    "time_s": (k + 1) * env.control_dt,
                    **info["reward_terms"],
                    "reward": reward,
                    **{c: float(info[c]) for c in MEASURED_COLUMNS},
                    "tactile_on": int(obs["tactile"].sum()),
                }
            )
            if terminated or truncated:
                break
    finally:
        env.close()
    df = pd.DataFrame(rows)
    df.attrs["honesty"] = {
        "max_penetration": cfg.env.honesty.max_penetration,
        "max_contact_force": cfg.env.honesty.max_contact_force,
    }
    df.attrs["caption"] = f"{_caption(cfg, bottle).replace('after reset', 'scripted motion')}, stage {stage}"
    return df


def gait_table(cfg: Config, steps: int, bottles: Sequence[int]) -> pd.DataFrame:
    """The profile's scripted twist (``scripted_motion``'s) on each bottle: its episode summary (cap angle,
    gate v2's quantities and failed checks, success and honest success), one row per bottle."""
    env = _make_env(cfg, 16, obs_keys=("tactile",), episode_length=steps)
    rows = []
    try:
        for bottle in bottles:
            env.reset(seed=cfg.seed, options={"bottle": int(bottle)})
            for action in scripted_actions(env):
                _, _, terminated, truncated, info = env.step(action)
                if terminated or truncated:
                    break
            rows.append(info["episode_summary"])
    finally:
        env.close()
    return pd.DataFrame(rows).set_index("bottle")


def reward_plot(df: pd.DataFrame, path: str | os.PathLike, provenance: Mapping) -> Path:
    """Reward terms and total; cap angle and its explained part; penetration and contact force per step."""
    terms = [c for c in df.columns if c not in ("step", "time_s", "reward", "tactile_on", *MEASURED_COLUMNS)]
    t = df["time_s"].to_numpy()
    fig = new_figure(REWARD_PX)
    ax_r, ax_a, ax_c = fig.subplots(3, 1, sharex=True)
    for name in terms:
        ax_r.plot(t, df[name], label=name, linewidth=1.3)
    ax_r.plot(t, df["reward"], label="reward (sum)", color="black", linestyle="--", linewidth=1.3)
    ax_r.set_ylabel("reward per step")
    ax_r.legend(fontsize=7, ncol=3, loc="best")
    ax_a.plot(t, df["cap_angle"], label="cap angle", color="tab:blue")
    ax_a.plot(t, df["cap_angle_explained"], label="explained by a touching hand point", color="tab:orange")
    ax_a.set_ylabel("rad")
    ax_a.legend(fontsize=7, loc="best")
    ax_c.plot(t, 1e3 * df["max_penetration"], color="tab:purple", label="max penetration")
    ax_c.set_ylabel("penetration, mm", color="tab:purple")
    ax_f = ax_c.twinx()
    ax_f.plot(t, df["max_contact_force"], color="tab:green", label="max contact force")
    ax_f.set_ylabel("contact force, N", color="tab:green")
    limits = df.attrs.get("honesty")
    if limits:
        ax_c.axhline(1e3 * limits["max_penetration"], color="tab:purple", linestyle=":", linewidth=1)
        ax_f.axhline(limits["max_contact_force"], color="tab:green", linestyle=":", linewidth=1)
        # Different headroom on the two axes keeps the two limit lines apart.
        pen_top = max(2.0 * 1e3 * limits["max_penetration"], 1.1e3 * float(df["max_penetration"].max()))
        force_top = max(1.25 * limits["max_contact_force"], 1.1 * float(df["max_contact_force"].max()))
        ax_c.set_ylim(0.0, pen_top)
        ax_f.set_ylim(0.0, force_top)
        ax_c.set_title("dotted: honesty limits", fontsize=8)
    ax_c.set_xlabel("time, s")
    for ax in (ax_r, ax_a, ax_c):
        ax.grid(alpha=0.3)
    fig.suptitle(df.attrs.get("caption", "scripted motion"), fontsize=9)
    fig.subplots_adjust(left=0.09, right=0.91, top=0.94, bottom=0.07, hspace=0.25)
    return save_png(fig, path, provenance)
