"""Bottles: procedural set, user meshes and their validation, URDFs as PyBullet loads them."""

import dataclasses

import numpy as np
import pybullet as p
import pytest
import trimesh

from vtao_lib.assets.bottle_urdf import load_bottle_urdf, solid_cylinder_inertia, write_bottle_urdf
from vtao_lib.assets.bottles import (
    BODY_HEIGHT_RANGE,
    BODY_RADIUS_RANGE,
    CAP_HEIGHT_RANGE,
    CAP_RADIUS_RANGE,
    SEEN_IDS,
    UNSEEN_IDS,
    BottleMeshError,
    cap_body_overlap,
    load_bottle_folder,
    load_bottle_from_files,
    make_bottle_set,
    procedural_bottle,
    select_bottles,
)

BODY_R, BODY_H, CAP_R, CAP_H = 0.03, 0.10, 0.015, 0.02  # hand-made cylinder pair, metres


@pytest.fixture(scope="module")
def bottles():
    return make_bottle_set(seed=0)


@pytest.fixture
def sim():
    client = p.connect(p.DIRECT)
    yield client
    p.disconnect(client)


def _cylinder(radius, height, z_bottom, xy=(0.0, 0.0)):
    return trimesh.creation.cylinder(
        radius, height, transform=trimesh.transformations.translation_matrix([*xy, z_bottom + height / 2])
    )


def _write_pair(tmp_path, body, cap, ext="stl"):
    body_path, cap_path = tmp_path / f"body.{ext}", tmp_path / f"cap.{ext}"
    body.export(body_path)
    cap.export(cap_path)
    return body_path, cap_path


@pytest.fixture
def cylinder_pair(tmp_path):
    return _write_pair(tmp_path, _cylinder(BODY_R, BODY_H, 0.0), _cylinder(CAP_R, CAP_H, BODY_H))


def test_same_seed_same_bottle_and_seeds_differ():
    a, b, c = procedural_bottle(7, "a"), procedural_bottle(7, "b"), procedural_bottle(8, "c")
    assert np.array_equal(a.body.vertices, b.body.vertices)
    assert np.array_equal(a.cap.vertices, b.cap.vertices)
    assert np.array_equal(a.size, b.size)
    assert not np.array_equal(a.size, c.size)
    assert not np.allclose(a.body.vertices, c.body.vertices)  # same vertex count, other radii


def test_bottle_set_is_deterministic_and_prefix_stable(bottles):
    again = make_bottle_set(seed=0, n=3)
    for x, y in zip(bottles[:3], again, strict=True):
        assert x.name == y.name
        assert np.array_equal(x.body.vertices, y.body.vertices)
        assert np.array_equal(x.cap.vertices, y.cap.vertices)
    assert not np.array_equal(bottles[0].size, make_bottle_set(seed=1, n=1)[0].size)


def test_set_sizes_in_ranges(bottles):
    assert [b.name for b in bottles] == [f"bottle_{i:02d}" for i in range(15)]
    sizes = {b.name: np.round(b.size, 5) for b in bottles}
    assert len({tuple(s) for s in sizes.values()}) == 15
    for b in bottles:
        assert BODY_RADIUS_RANGE[0] <= b.body_radius <= BODY_RADIUS_RANGE[1]
        assert BODY_HEIGHT_RANGE[0] <= b.body_height <= BODY_HEIGHT_RANGE[1]
        assert CAP_RADIUS_RANGE[0] <= b.cap_radius <= CAP_RADIUS_RANGE[1]
        assert CAP_HEIGHT_RANGE[0] <= b.cap_height <= CAP_HEIGHT_RANGE[1]
        assert b.body.is_volume and b.cap.is_volume
        neck = b.body_collision[-1]
        assert b.cap_radius <= neck.radius < b.body_radius
        width, height, depth = b.size
        assert np.allclose([width, depth], 2 * b.body_radius, atol=1e-9)
        assert np.isclose(height, b.body_height + b.cap_height, atol=1e-9)
        assert np.allclose(b.cap_joint_xyz, [0, 0, b.body_height], atol=1e-9)


def test_split_is_ten_seen_five_unseen(bottles):
    seen, unseen = select_bottles("seen", bottles), select_bottles("unseen", bottles)
    assert (len(seen), len(unseen)) == (10, 5) and not set(seen) & set(unseen)
    assert tuple(seen) == SEEN_IDS and tuple(unseen) == UNSEEN_IDS
    assert select_bottles("all", bottles) == list(range(15))
    assert select_bottles([3, 12], bottles) == [3, 12]


@pytest.mark.parametrize(
    ("spec", "named"), [("train", "'train'"), ([2, 15], "15"), ([-1], "-1"), ([1.5], "1.5")]
)
def test_select_rejects_unknown(bottles, spec, named):
    with pytest.raises(ValueError, match=named) as err:
        select_bottles(spec, bottles)
    assert "seen" in str(err.value) or "0..14" in str(err.value)


def _check_loaded(bottle, urdf, client):
    """The URDF as PyBullet sees it: one continuous z joint at cap_joint_xyz, a cylinder cap."""
    body_id = load_bottle_urdf(urdf, fixed_base=True, client=client)
    assert p.getNumJoints(body_id, physicsClientId=client) == 1
    info = p.getJointInfo(body_id, 0, physicsClientId=client)
    assert info[1] == b"cap_joint" and info[2] == p.JOINT_REVOLUTE and info[12] == b"cap"
    assert np.allclose(info[13], [0, 0, 1])
    frame = p.getLinkState(body_id, 0, computeForwardKinematics=True, physicsClientId=client)[4]
    assert np.allclose(frame, bottle.cap_joint_xyz, atol=1e-6)
    (cap_shape,) = p.getCollisionShapeData(body_id, 0, physicsClientId=client)
    assert cap_shape[2] == p.GEOM_CYLINDER
    assert np.allclose(cap_shape[3][:2], [bottle.cap_height, bottle.cap_radius], atol=1e-7)
    return body_id


def test_procedural_urdfs_load(bottles, tmp_path, sim):
    for bottle in bottles:
        urdf = write_bottle_urdf(bottle, tmp_path / bottle.name)
        assert sorted(f.name for f in urdf.parent.iterdir()) == sorted(["body.obj", "cap.obj", urdf.name])
        body_id = _check_loaded(bottle, urdf, sim)
        body_shapes = p.getCollisionShapeData(body_id, -1, physicsClientId=sim)
        assert len(body_shapes) == 4 and all(s[2] == p.GEOM_CYLINDER for s in body_shapes)


def test_user_cylinder_pair(cylinder_pair, tmp_path, sim):
    bottle = load_bottle_from_files(*cylinder_pair, name="user")
    assert np.allclose(bottle.size, [2 * BODY_R, BODY_H + CAP_H, 2 * BODY_R], atol=1e-9)  # (0.06, 0.12, 0.06)
    assert np.allclose(bottle.cap_joint_xyz, [0, 0, BODY_H], atol=1e-9)
    assert np.allclose([bottle.body_radius, bottle.body_height], [BODY_R, BODY_H])
    assert np.allclose([bottle.cap_radius, bottle.cap_height], [CAP_R, CAP_H])
    urdf = write_bottle_urdf(bottle, tmp_path / "urdf", cap_mass=0.01)
    body_id = _check_loaded(bottle, urdf, sim)
    (hull,) = p.getCollisionShapeData(body_id, -1, physicsClientId=sim)
    assert hull[2] == p.GEOM_MESH
    izz = p.getDynamicsInfo(body_id, 0, physicsClientId=sim)[2][2]
    assert np.isclose(izz, 0.5 * 0.01 * CAP_R**2, rtol=1e-6)  # 1.125e-6 kg m^2


def test_inertia_of_solid_cylinder():
    ixx, iyy, izz = solid_cylinder_inertia(0.01, 0.015, 0.02)
    assert np.isclose(izz, 1.125e-6) and ixx == iyy and np.isclose(ixx, 0.01 * (3 * 0.015**2 + 0.02**2) / 12)


def test_cap_spins_freely(cylinder_pair, tmp_path, sim):
    urdf = write_bottle_urdf(load_bottle_from_files(*cylinder_pair, name="user"), tmp_path / "urdf")
    body_id = load_bottle_urdf(urdf, fixed_base=True, client=sim)
    for _ in range(24):
        p.applyExternalTorque(body_id, 0, [0, 0, 1e-5], p.WORLD_FRAME, physicsClientId=sim)
        p.stepSimulation(physicsClientId=sim)
    assert p.getJointState(body_id, 0, physicsClientId=sim)[1] > 0.5  # rad/s; a held cap stays at 0


def test_obj_files_load(tmp_path):
    pair = _write_pair(tmp_path, _cylinder(BODY_R, BODY_H, 0.0), _cylinder(CAP_R, CAP_H, BODY_H), ext="obj")
    assert np.allclose(load_bottle_from_files(*pair, name="user").size, [0.06, 0.12, 0.06])


def test_missing_file(cylinder_pair, tmp_path):
    missing = tmp_path / "nope.stl"
    with pytest.raises(FileNotFoundError, match="nope.stl"):
        load_bottle_from_files(cylinder_pair[0], missing, name="user")


def test_empty_file(cylinder_pair, tmp_path):
    empty = tmp_path / "empty.obj"
    empty.write_text("")
    with pytest.raises(BottleMeshError, match=r"empty\.obj.*empty"):
        load_bottle_from_files(empty, cylinder_pair[1], name="user")


def test_open_mesh(cylinder_pair, tmp_path):
    body = _cylinder(BODY_R, BODY_H, 0.0)
    body.update_faces(np.arange(len(body.faces)) > 3)  # punch a hole
    open_path = tmp_path / "open.stl"
    body.export(open_path)
    with pytest.raises(BottleMeshError, match=r"open\.stl.*not watertight"):
        load_bottle_from_files(open_path, cylinder_pair[1], name="user")


@pytest.mark.parametrize(("xy", "z_bottom"), [((0.0, 0.0), BODY_H + 0.01), ((0.01, 0.0), BODY_H)])
def test_cap_not_seated(tmp_path, xy, z_bottom):
    pair = _write_pair(tmp_path, _cylinder(BODY_R, BODY_H, 0.0), _cylinder(CAP_R, CAP_H, z_bottom, xy))
    with pytest.raises(BottleMeshError, match=r"cap\.stl.*expected the cap to sit on the body"):
        load_bottle_from_files(*pair, name="user")


def test_body_outside_bottle_frame(tmp_path):
    pair = _write_pair(tmp_path, _cylinder(BODY_R, BODY_H, 0.05), _cylinder(CAP_R, CAP_H, BODY_H + 0.05))
    with pytest.raises(BottleMeshError, match=r"body\.stl.*bottle frame"):
        load_bottle_from_files(*pair, name="user")


@pytest.mark.parametrize(
    ("scale", "message"),
    [
        (1000.0, r"body height of 100 is outside 0.03-0.4 m, .*in millimetres\? expected metres"),
        (10.0, r"body height of 1 is outside 0.03-0.4 m, what two hands hold$"),
        (0.1, r"body height of 0.01 is outside"),
    ],
    ids=["millimetres", "decimetres", "a toy"],
)
def test_implausible_sizes_are_refused_with_a_units_hint(tmp_path, scale, message):
    body = _cylinder(BODY_R * scale, BODY_H * scale, 0.0)
    pair = _write_pair(tmp_path, body, _cylinder(CAP_R * scale, CAP_H * scale, BODY_H * scale))
    with pytest.raises(BottleMeshError, match=message):
        load_bottle_from_files(*pair, name="user")


@pytest.mark.parametrize(
    ("cap_radius", "sink"),
    [(BODY_R, 0.001), (BODY_R + 0.002, 0.0015)],
    ids=["a lid as wide as the can, 1 mm in it", "a wider lid over the can's top"],
)
def test_a_cap_overlapping_its_body_is_refused_with_the_overlap(tmp_path, cap_radius, sink):
    """A watertight can and lid: the lid's lowest point ``sink`` below the can's top (within the seat
    tolerance), so its collision cylinder reaches ``sink`` into the can."""
    pair = _write_pair(tmp_path, _cylinder(BODY_R, BODY_H, 0.0), _cylinder(cap_radius, CAP_H, BODY_H - sink))
    overlap = rf"overlaps the body's convex hull by {sink * 1e3:.2f} mm: .*where the hinge should separate"
    with pytest.raises(BottleMeshError, match=rf"cap\.stl: the cap's collision cylinder .*{overlap}"):
        load_bottle_from_files(*pair, name="can")


def test_a_cap_beside_a_slanted_top_is_refused_by_its_rim(tmp_path):
    """The body's top rises along x, z = BODY_H + 0.02 x / BODY_R (its highest point BODY_H + 20 mm); a cap of
    29 mm radius from BODY_H + 18.5 mm: at its rim's x = 29 mm the slope stands at BODY_H + 19.333 mm, 0.833
    mm into the cap, though no vertex of the body lies under the cap."""
    body = trimesh.creation.cylinder(BODY_R, BODY_H, sections=64)
    body.apply_translation([0.0, 0.0, BODY_H / 2])
    top = np.isclose(body.vertices[:, 2], BODY_H)
    body.vertices[top, 2] = BODY_H + 0.02 * body.vertices[top, 0] / BODY_R
    pair = _write_pair(tmp_path, body, _cylinder(0.029, CAP_H, BODY_H + 0.0185))
    with pytest.raises(BottleMeshError, match=r"by 0\.83 mm"):
        load_bottle_from_files(*pair, name="slanted")


@pytest.mark.parametrize(
    ("cap_radius", "lift"), [(BODY_R, 0.0), (BODY_R + 0.002, 0.0), (CAP_R, 0.001)],
    ids=["a lid as wide as the can, on it", "a wider lid on it", "a cap 1 mm above"],
)  # fmt: skip
def test_a_cap_resting_on_or_above_its_body_is_accepted(tmp_path, cap_radius, lift):
    pair = _write_pair(tmp_path, _cylinder(BODY_R, BODY_H, 0.0), _cylinder(cap_radius, CAP_H, BODY_H + lift))
    assert cap_body_overlap(load_bottle_from_files(*pair, name="user")) == 0.0


@pytest.mark.parametrize("seed", [0, 2025])
def test_procedural_caps_rest_on_their_bodies(seed):
    """Each cap sits on its neck (z = body height), narrower than it: no overlap with the collision cylinders,
    nor with the body mesh's hull."""
    for bottle in make_bottle_set(seed):
        assert cap_body_overlap(bottle) == 0.0
        assert cap_body_overlap(dataclasses.replace(bottle, body_collision=None)) == 0.0


def test_a_folder_of_user_bottles_loads_by_subfolder(tmp_path):
    for name, radius in (("b_wide", 0.035), ("a_slim", 0.026)):
        (tmp_path / name).mkdir()
        _write_pair(tmp_path / name, _cylinder(radius, BODY_H, 0.0), _cylinder(CAP_R, CAP_H, BODY_H))
    loaded = load_bottle_folder(tmp_path)
    assert [b.name for b in loaded] == ["a_slim", "b_wide"]
    assert [b.body_radius for b in loaded] == pytest.approx([0.026, 0.035])
    (tmp_path / "c_broken").mkdir()
    with pytest.raises(
        BottleMeshError, match=r"c_broken: expected one body mesh \(body.obj or body.stl\), found 0"
    ):
        load_bottle_folder(tmp_path)
