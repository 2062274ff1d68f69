"""A user's bottle from one mesh (``figures/import_bottle.py``): cut at the neck, repaired, checked, written
as a bottle folder the env takes; what cannot be repaired refused with the reason. The meshes are made here
with their flaws: one surface (body, neck and cap revolved together), a hole, millimetres, lying along x,
no neck, a cap wider than its body, a stray face."""

import dataclasses
import json

import numpy as np
import pytest
import trimesh

from vtao_lib.assets.bottle_import import BottleImportError, import_mesh
from vtao_lib.assets.bottles import cap_body_overlap, load_bottle_folder
from vtao_lib.config import load_config
from vtao_lib.figures import png_provenance
from vtao_lib.figures.import_bottle import COMMAND, main
from vtao_lib.figures.task import PREVIEW_PX
from vtao_lib.provenance import run_commit
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.study import BASE_PROFILE

BODY_R, BODY_H, NECK_R, NECK_H, CAP_R, CAP_H = 0.033, 0.12, 0.012, 0.01, 0.016, 0.02  # m
NECK_LINE = BODY_H + NECK_H  # where the cap begins
SECTIONS = 64  # a multiple of 4: the bounds touch each radius
POLYGON = SECTIONS / (2 * np.pi) * np.sin(2 * np.pi / SECTIONS)  # a 64-gon's area over its circle's


def fused_bottle(body_r: float = BODY_R, cap_r: float = CAP_R) -> trimesh.Trimesh:
    """Body, neck and cap as one closed revolved surface (a ring of vertices at half the body's height)."""
    top = NECK_LINE + CAP_H
    profile = [
        (0, 0), (body_r, 0), (body_r, BODY_H / 2), (body_r, BODY_H), (NECK_R, BODY_H), (NECK_R, NECK_LINE),
        (cap_r, NECK_LINE), (cap_r, top), (0, top),
    ]  # fmt: skip
    return trimesh.creation.revolve(np.array(profile, float), sections=SECTIONS)


def punched(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` with a hole in the body's wall: the faces round its vertex nearest (BODY_R, 0, BODY_H / 2)."""
    vertex = np.argmin(np.linalg.norm(mesh.vertices - [BODY_R, 0, BODY_H / 2], axis=1))
    keep = ~(mesh.faces == vertex).any(axis=1)
    return trimesh.Trimesh(mesh.vertices, mesh.faces[keep], process=False)


def _write(mesh: trimesh.Trimesh, path):
    mesh.export(path)
    return path


def _expected_volumes() -> tuple[float, float]:
    """The body's (body and neck cylinders) and the cap's volume as 64-gon prisms, m^3."""
    body = np.pi * POLYGON * (BODY_R**2 * BODY_H + NECK_R**2 * NECK_H)
    return body, np.pi * POLYGON * CAP_R**2 * CAP_H


def _assert_dimensions(bottle, body_height=NECK_LINE, cap_height=CAP_H):
    got = (bottle.body_radius, bottle.body_height, bottle.cap_radius, bottle.cap_height)
    assert got == pytest.approx((BODY_R, body_height, CAP_R, cap_height), abs=1e-6)


def test_one_surface_is_cut_where_the_cap_begins_and_written_as_a_bottle_folder(tmp_path, capsys):
    out = tmp_path / "bottles" / "mine"
    main([str(_write(fused_bottle(), tmp_path / "bottle.stl")), str(out)])
    (bottle,) = load_bottle_folder(out)  # the env's and the evaluation's loader
    assert bottle.name == "mine"
    _assert_dimensions(bottle)
    assert (bottle.body.volume, bottle.cap.volume) == pytest.approx(_expected_volumes(), rel=1e-4)
    assert cap_body_overlap(bottle) == 0.0
    assert sorted(p.name for p in out.parent.iterdir()) == ["mine"]  # no temporary folder left
    record = json.loads((out / "import.json").read_text())
    assert record["commit"] == run_commit()
    assert record["config"]["neck"] == "found from the radius profile"
    assert record["config"]["neck_height_m"] == pytest.approx(NECK_LINE, abs=1e-6)
    preview = png_provenance(out / "preview.png")
    assert preview["created_by"] == COMMAND and preview["config"] == record["config"]
    from PIL import Image

    with Image.open(out / "preview.png") as image:
        assert image.size == PREVIEW_PX
    assert "neck at 130.0 mm" in capsys.readouterr().out


def test_a_hole_is_filled_and_said(tmp_path):
    holed = punched(fused_bottle())
    assert not holed.is_watertight
    imported = import_mesh(_write(holed, tmp_path / "holed.obj"), "holed")
    assert "body: filled 1 hole" in imported.notes
    _assert_dimensions(imported.bottle)
    assert imported.bottle.body.is_watertight
    assert imported.bottle.body.volume == pytest.approx(_expected_volumes()[0], rel=1e-3)


def test_millimetres_are_detected_or_told(tmp_path):
    path = _write(fused_bottle().apply_scale(1000.0), tmp_path / "mm.stl")
    imported = import_mesh(path, "mm")
    assert imported.settings["units"].startswith("mm (detected: 150 long")
    _assert_dimensions(imported.bottle)
    assert import_mesh(path, "mm", units="mm").settings["units"] == "mm (given)"
    with pytest.raises(BottleImportError, match=r"mm.stl: a body radius of 33000.0 mm is outside 10-80 mm"):
        import_mesh(path, "mm", units="m")


@pytest.mark.parametrize("up", [None, "x"])
def test_a_bottle_lying_along_x_is_stood_up(tmp_path, up):
    lying = fused_bottle().apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [0, 1, 0]))
    lying.apply_translation([0.3, -0.2, 0.1])  # the cap toward -x, away from the origin
    assert lying.bounds[0, 0] == pytest.approx(0.3 - NECK_LINE - CAP_H)
    imported = import_mesh(_write(lying, tmp_path / "lying.stl"), "lying", up=up)
    how = "detected: the longest extent" if up is None else "given"
    assert imported.settings["up"] == f"x ({how}), the cap at its - end (the end nearer the neck)"
    assert imported.neck_height == pytest.approx(NECK_LINE, abs=1e-6)
    _assert_dimensions(imported.bottle)
    assert imported.bottle.body.bounds[0] == pytest.approx([-BODY_R, -BODY_R, 0.0], abs=1e-6)


def test_a_given_neck_height_moves_the_cut(tmp_path):
    path = _write(fused_bottle(), tmp_path / "bottle.stl")
    imported = import_mesh(path, "b", neck_height=0.125)  # 5 mm of neck go with the cap
    assert imported.settings["neck"] == "given"
    _assert_dimensions(imported.bottle, body_height=0.125, cap_height=0.025)
    with pytest.raises(BottleImportError, match=r"neck height 0.2 m: .* between 0 and its top at 0.15 m"):
        import_mesh(path, "b", neck_height=0.2)


def test_a_mesh_without_a_neck_is_refused(tmp_path):
    cylinder = trimesh.creation.cylinder(BODY_R, 0.15, sections=SECTIONS)
    path = _write(cylinder, tmp_path / "can.stl")
    with pytest.raises(BottleImportError, match=r"can.stl: no neck found: .* spans 33.0-33.0 mm with none"):
        import_mesh(path, "can")
    with pytest.raises(
        BottleImportError, match=r"cap radius of 33.0 mm is not narrower than the body radius"
    ):
        import_mesh(path, "can", neck_height=0.13)


def test_a_cap_wider_than_its_body_is_refused(tmp_path):
    path = _write(fused_bottle(body_r=0.030, cap_r=0.045), tmp_path / "wide_cap.stl")
    with pytest.raises(
        BottleImportError, match=r"a cap radius of 45.0 mm is not narrower than the body radius of 30.0 mm"
    ):
        import_mesh(path, "wide_cap")


def test_a_part_no_fan_closes_becomes_its_convex_hull_and_says_so(tmp_path):
    mesh = fused_bottle()
    a, b = mesh.edges_unique[
        np.argmin(np.abs(mesh.vertices[mesh.edges_unique].mean(axis=1)[:, 2] - BODY_H / 2))
    ]
    fin = np.vstack([mesh.faces, [[a, b, len(mesh.vertices)]]])  # a third face on a wall edge, inward
    vertices = np.vstack([mesh.vertices, 0.5 * (mesh.vertices[a] + mesh.vertices[b]) * [0.5, 0.5, 1.0]])
    imported = import_mesh(_write(trimesh.Trimesh(vertices, fin, process=False), tmp_path / "fin.obj"), "fin")
    (note,) = [n for n in imported.notes if "convex hull" in n]
    assert note.startswith("body: a pinched or unclosed boundary that no fan closes after the repair")
    _assert_dimensions(imported.bottle)  # the hull of a cylinder and its neck: the same bounds
    assert imported.bottle.body.volume > _expected_volumes()[0]  # the shoulder filled in


def test_the_command_replaces_its_own_folder_and_no_other(tmp_path):
    path, out = str(_write(fused_bottle(), tmp_path / "bottle.stl")), tmp_path / "mine"
    main([path, str(out)])
    main([path, str(out), "--neck-height", "0.125"])
    assert json.loads((out / "import.json").read_text())["config"]["neck_height_m"] == 0.125
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(SystemExit, match=r"refused: .*other: exists and is not an earlier import"):
        main([path, str(tmp_path / "other")])
    with pytest.raises(SystemExit, match=r"refused: .*no neck found"):
        main([str(_write(trimesh.creation.cylinder(BODY_R, 0.15), tmp_path / "can.stl")), str(out)])
    assert (tmp_path / "other" / "notes.txt").read_text() == "mine"
    assert load_bottle_folder(out)[0].body_height == pytest.approx(0.125, abs=1e-6)  # the refusal kept it


@pytest.fixture(scope="module")
def flawed_folder(tmp_path_factory):
    """Every flaw at once, imported: one surface with a hole, in millimetres, lying along x."""
    tmp = tmp_path_factory.mktemp("flawed")
    mesh = punched(fused_bottle()).apply_transform(
        trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0])
    )
    main([str(_write(mesh.apply_scale(1000.0), tmp / "flawed.obj")), str(tmp / "flawed")])
    return tmp / "flawed"


@pytest.mark.parametrize("backend", ["mujoco", "pybullet"])
def test_an_imported_bottle_joins_the_env_and_steps(flawed_folder, backend):
    cfg = load_config(BASE_PROFILE)
    cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, backend=backend))
    env = BimanualBottleCapEnv(bottles=flawed_folder, obs_keys=("object_state",), image_size=32, config=cfg)
    try:
        assert env.bottle_ids == [15]  # after the 15 procedural bottles
        obs, _ = env.reset(seed=0)
        assert obs["object_state"][6:] == pytest.approx([2 * BODY_R, NECK_LINE + CAP_H, 2 * BODY_R], abs=1e-5)
        obs, _, terminated, _, info = env.step(np.zeros(46))
        assert np.isfinite(obs["object_state"]).all() and not terminated and not info["physics_error"]
    finally:
        env.close()
