"""Bottle geometry: 15 procedural bottles, user-supplied OBJ/STL pairs, and the Seen/Unseen split.

Bottle frame: metres, z up, origin at the centre of the body's bottom face. The cap turns about +z
through the centre of its bottom face (:attr:`Bottle.cap_joint_xyz`).
"""

from __future__ import annotations

import colorsys
import hashlib
import pathlib
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from numbers import Integral

import numpy as np
import trimesh

BODY_RADIUS_RANGE = (0.025, 0.040)  # m, widest radius of the body
BODY_HEIGHT_RANGE = (0.10, 0.18)  # m, base to neck top (where the cap joint sits)
CAP_RADIUS_RANGE = (0.012, 0.022)  # m
CAP_HEIGHT_RANGE = (0.012, 0.022)  # m
SEEN_IDS = tuple(range(10))
UNSEEN_IDS = tuple(range(10, 15))
SEAT_TOLERANCE = 0.002  # m, how far a user mesh may sit from where it is expected
# What two Shadow hands can hold and turn (m): wider than the procedural ranges, tight enough that a mesh in
# millimetres (1000x too large) or in decimetres is caught.
PLAUSIBLE_BODY_HEIGHT = (0.03, 0.40)
PLAUSIBLE_BODY_RADIUS = (0.01, 0.08)
PLAUSIBLE_CAP_RADIUS = (0.005, 0.05)
MESH_SUFFIXES = (".obj", ".stl")
# Above the cap's bottom face (the joint plane) the body may not reach into the cap's collision cylinder: a
# rounding allowance (a cap seated exactly on the body, stored as float32 in an STL, is off by ~1e-8 m).
CAP_OVERLAP_TOLERANCE = 1e-6  # m

_SECTIONS = 64  # revolve segments; a multiple of 4 so the bounding box touches the nominal radius
_BASE_FILLET = 0.003  # m, rounding of the bottom edge
_RIDGE_DEPTH = 0.0004  # m, depth of the cap's visual grip ridges
_MIN_SHOULDER_STEP = 0.007  # m, body radius minus the largest cap radius drawn for it
_RIM_SAMPLES = 256  # points of the cap's rim where the height of a hull body is read
_FLAT = 1e-9  # |normal z| below which a hull face is a vertical wall


class BottleMeshError(ValueError):
    """A user-supplied bottle mesh is empty, not watertight, not where the bottle frame needs it, or its cap
    overlaps its body."""


@dataclass(frozen=True)
class CollisionCylinder:
    """A collision cylinder on the bottle's z axis, spanning z_min..z_max in the bottle frame."""

    radius: float
    z_min: float
    z_max: float

    @property
    def length(self) -> float:
        return self.z_max - self.z_min

    @property
    def z_center(self) -> float:
        return 0.5 * (self.z_min + self.z_max)


@dataclass(frozen=True)
class Bottle:
    """A bottle body and its cap (visual meshes in the bottle frame) with their nominal dimensions.

    ``body_collision`` lists the body's collision cylinders; None means the body mesh's convex hull.
    The cap always collides as one cylinder of ``cap_radius`` x ``cap_height`` on the joint axis.
    """

    name: str
    body: trimesh.Trimesh
    cap: trimesh.Trimesh
    body_radius: float
    body_height: float
    cap_radius: float
    cap_height: float
    body_collision: tuple[CollisionCylinder, ...] | None = None
    body_rgba: tuple[float, float, float, float] = (0.35, 0.55, 0.90, 0.8)

    @cached_property
    def size(self) -> np.ndarray:
        """(3,) width (x), height (z, cap included), depth (y) of the assembled bounding box (read once:
        the meshes are not changed after the bottle is made)."""
        lo = np.minimum(self.body.bounds[0], self.cap.bounds[0])  # (3,)
        hi = np.maximum(self.body.bounds[1], self.cap.bounds[1])  # (3,)
        return _read_only((hi - lo)[[0, 2, 1]])

    @cached_property
    def fingerprint(self) -> str:
        """A digest of everything that defines the bottle's shape (dimensions, collision cylinders, both
        meshes): two bottles with the same fingerprint take the same pre-grasps."""
        digest = hashlib.sha1(
            repr(
                (self.body_radius, self.body_height, self.cap_radius, self.cap_height, self.body_collision)
            ).encode()
        )
        for mesh in (self.body, self.cap):
            digest.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
            digest.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
        return digest.hexdigest()

    @cached_property
    def cap_joint_xyz(self) -> np.ndarray:
        """(3,) centre of the cap's bottom face: xy centre of its bounding box, its lowest z (read once; the
        physics reads it every substep)."""
        lo, hi = self.cap.bounds  # (3,), (3,)
        return _read_only(np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), lo[2]]))


def _read_only(array: np.ndarray) -> np.ndarray:
    """``array``, made read-only: a cached value that no caller may change."""
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class _Shape:
    """Sampled parameters of a procedural bottle (metres)."""

    radius: float
    height: float
    wall_kind: int  # 0 straight, 1 barrel, 2 waisted
    bulge: float  # fractional radius change of a barrel or waisted wall
    shoulder_height: float
    neck_radius: float
    neck_height: float
    cap_radius: float
    cap_height: float
    n_ridges: int
    hue: float

    @property
    def shoulder_z(self) -> float:
        """z where the straight/curved wall ends and the shoulder begins."""
        return self.height - self.neck_height - self.shoulder_height


def _sample_shape(rng: np.random.Generator) -> _Shape:
    radius = rng.uniform(*BODY_RADIUS_RANGE)
    height = rng.uniform(*BODY_HEIGHT_RANGE)
    cap_radius = rng.uniform(CAP_RADIUS_RANGE[0], min(CAP_RADIUS_RANGE[1], radius - _MIN_SHOULDER_STEP))
    neck_radius = cap_radius + rng.uniform(0.0, 0.0015)
    wall_kind = int(rng.integers(3))
    bulge = rng.uniform(0.02, 0.06) if wall_kind else 0.0
    top_radius = float(_wall_radius(radius, wall_kind, bulge, 1.0))
    shoulder = min((top_radius - neck_radius) * rng.uniform(1.0, 2.0) + 0.004, 0.3 * height)
    return _Shape(
        radius=radius,
        height=height,
        wall_kind=wall_kind,
        bulge=bulge,
        shoulder_height=shoulder,
        neck_radius=neck_radius,
        neck_height=rng.uniform(0.006, 0.016),
        cap_radius=cap_radius,
        cap_height=rng.uniform(*CAP_HEIGHT_RANGE),
        n_ridges=int(rng.choice([16, 20, 24, 28])),
        hue=rng.uniform(0.50, 0.72),
    )


def _wall_radius(radius: float, kind: int, bulge: float, t: np.ndarray | float) -> np.ndarray:
    """(n,) wall radius at fractions t (n,) of the wall height (or a scalar); its maximum is ``radius``."""
    shape = [np.zeros_like(t), 1.0 - np.sin(np.pi * t), np.sin(np.pi * t)][kind]
    return radius * (1.0 - bulge * shape)


def _shoulder_radius(s: _Shape, frac: np.ndarray) -> np.ndarray:
    """(n,) radius of the rounded shoulder at fractions frac (n,) of its height (quarter ellipse)."""
    top = _wall_radius(s.radius, s.wall_kind, s.bulge, 1.0)
    return s.neck_radius + (top - s.neck_radius) * np.sqrt(1.0 - frac**2)


def _body_profile(s: _Shape) -> np.ndarray:
    """(n, 2) (radius, z) outline from the bottom centre to the top centre, for revolving."""
    r0 = _wall_radius(s.radius, s.wall_kind, s.bulge, 0.0)
    a = np.linspace(-0.5 * np.pi, 0.0, 5)  # (5,) bottom-edge fillet
    fillet = np.column_stack([r0 - _BASE_FILLET + _BASE_FILLET * np.cos(a), _BASE_FILLET * (1 + np.sin(a))])
    t = np.linspace(0.0, 1.0, 13)[1:]  # (12,) includes t = 0.5, a barrel's widest point
    wall = np.column_stack(
        [_wall_radius(s.radius, s.wall_kind, s.bulge, t), _BASE_FILLET + t * (s.shoulder_z - _BASE_FILLET)]
    )
    frac = np.sin(np.linspace(0.0, 0.5 * np.pi, 9)[1:])  # (8,)
    shoulder = np.column_stack([_shoulder_radius(s, frac), s.shoulder_z + frac * s.shoulder_height])
    top = [[s.neck_radius, s.height], [0.0, s.height]]  # neck wall, then the flat top
    return np.vstack([[[0.0, 0.0]], fillet, wall, shoulder, top])


def _body_collision(s: _Shape) -> tuple[CollisionCylinder, ...]:
    """Wall (mean radius), two shoulder steps (radius at their mid-heights) and the neck."""
    wall_r = float(_wall_radius(s.radius, s.wall_kind, s.bulge, np.linspace(0.0, 1.0, 65)).mean())
    step_r = _shoulder_radius(s, np.array([0.25, 0.75]))  # (2,)
    z = s.shoulder_z + s.shoulder_height * np.array([0.0, 0.5, 1.0])  # (3,)
    return (
        CollisionCylinder(wall_r, 0.0, s.shoulder_z),
        CollisionCylinder(float(step_r[0]), float(z[0]), float(z[1])),
        CollisionCylinder(float(step_r[1]), float(z[1]), float(z[2])),
        CollisionCylinder(s.neck_radius, float(z[2]), s.height),
    )


def _ridged_cap(radius: float, height: float, n_ridges: int, z0: float) -> trimesh.Trimesh:
    """Closed prism from z0 to z0 + height whose rim has n_ridges shallow grooves (peaks at +-x, +-y)."""
    n = 6 * n_ridges  # ring vertices; n_ridges is a multiple of 4, so n/4 is a vertex and a peak
    theta = np.arange(n) * (2.0 * np.pi / n)  # (n,)
    r = radius - 0.5 * _RIDGE_DEPTH * (1.0 - np.cos(n_ridges * theta))  # (n,)
    ring = np.column_stack([r * np.cos(theta), r * np.sin(theta)])  # (n, 2)
    verts = np.vstack(
        [
            [[0.0, 0.0, z0], [0.0, 0.0, z0 + height]],
            np.column_stack([ring, np.full(n, z0)]),
            np.column_stack([ring, np.full(n, z0 + height)]),
        ]
    )  # (2n + 2, 3): bottom centre, top centre, bottom ring, top ring
    i = np.arange(n)  # (n,)
    j = (i + 1) % n
    bi, bj, ti, tj = i + 2, j + 2, i + 2 + n, j + 2 + n
    faces = np.vstack(
        [
            np.column_stack([np.zeros(n, int), bj, bi]),
            np.column_stack([np.ones(n, int), ti, tj]),
            np.column_stack([bi, bj, tj]),
            np.column_stack([bi, tj, ti]),
        ]
    )  # (4n, 3), counter-clockwise seen from outside
    return trimesh.Trimesh(verts, faces)


def procedural_bottle(seed: int, name: str) -> Bottle:
    """A bottle drawn from ``np.random.default_rng(seed)``: revolved body, ridged cylindrical cap."""
    s = _sample_shape(np.random.default_rng(seed))
    return Bottle(
        name=name,
        body=trimesh.creation.revolve(_body_profile(s), sections=_SECTIONS),
        cap=_ridged_cap(s.cap_radius, s.cap_height, s.n_ridges, z0=s.height),
        body_radius=s.radius,
        body_height=s.height,
        cap_radius=s.cap_radius,
        cap_height=s.cap_height,
        body_collision=_body_collision(s),
        body_rgba=(*colorsys.hsv_to_rgb(s.hue, 0.55, 0.9), 0.8),
    )


def make_bottle_set(seed: int, n: int = 15) -> list[Bottle]:
    """n procedural bottles "bottle_00", ...; bottle i depends only on (seed, i), not on n."""
    seeds = [int(np.random.SeedSequence([seed, i]).generate_state(1)[0]) for i in range(n)]
    return [procedural_bottle(s, f"bottle_{i:02d}") for i, s in enumerate(seeds)]


def select_bottles(spec: str | Sequence[int], bottles: Sequence[Bottle]) -> list[int]:
    """Indices into bottles for "seen", "unseen", "all" or an explicit list of ids."""
    words = {"seen": list(SEEN_IDS), "unseen": list(UNSEEN_IDS), "all": list(range(len(bottles)))}
    if isinstance(spec, str):
        if spec not in words:
            raise ValueError(f"bottle selection {spec!r} is not one of {sorted(words)} or a list of ids")
        ids = words[spec]
    else:
        ids = list(spec)
    allowed = f"ids 0..{len(bottles) - 1}"
    for i in ids:
        if isinstance(i, bool) or not isinstance(i, Integral) or not 0 <= i < len(bottles):
            raise ValueError(f"bottle id {i!r} in selection {spec!r} is not one of the {allowed}")
    if len(set(ids)) != len(ids):
        raise ValueError(f"bottle selection {spec!r} repeats an id")
    return [int(i) for i in ids]


def _load_mesh(path: pathlib.Path, role: str) -> trimesh.Trimesh:
    """A watertight, outward-oriented mesh from an OBJ or STL file."""
    if not path.is_file():
        raise FileNotFoundError(f"bottle {role} mesh not found: {path}")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise BottleMeshError(f"{path}: the bottle {role} mesh must be one of {MESH_SUFFIXES}")
    mesh = trimesh.load(path, force="mesh")
    if mesh.is_empty:
        raise BottleMeshError(f"{path}: the bottle {role} mesh is empty; expected a closed triangle mesh")
    if not mesh.is_watertight:
        raise BottleMeshError(f"{path}: the bottle {role} mesh is not watertight; expected a closed surface")
    mesh.fix_normals()
    return mesh


def _xy_centre(mesh: trimesh.Trimesh) -> np.ndarray:
    """(2,) xy centre of the mesh's bounding box."""
    return mesh.bounds[:, :2].mean(axis=0)


def _check_body_frame(body: trimesh.Trimesh, path: pathlib.Path) -> None:
    lowest, centre = body.bounds[0, 2], _xy_centre(body)
    if abs(lowest) > SEAT_TOLERANCE or np.linalg.norm(centre) > SEAT_TOLERANCE:
        raise BottleMeshError(
            f"{path}: expected the body in the bottle frame (lowest z = 0 and xy centre at the origin, "
            f"within {SEAT_TOLERANCE * 1e3:g} mm, metres); got lowest z {lowest:.4g}, xy centre {centre}"
        )


def _check_plausible_size(body: trimesh.Trimesh, cap: trimesh.Trimesh, path: pathlib.Path) -> None:
    measured = {
        "body height": (float(body.extents[2]), PLAUSIBLE_BODY_HEIGHT),
        "body radius": (0.5 * float(max(body.extents[:2])), PLAUSIBLE_BODY_RADIUS),
        "cap radius": (0.5 * float(max(cap.extents[:2])), PLAUSIBLE_CAP_RADIUS),
    }
    for what, (value, (lo, hi)) in measured.items():
        if not lo <= value <= hi:
            hint = " (is the mesh in millimetres? expected metres)" if value > 100 * hi else ""
            raise BottleMeshError(
                f"{path}: a bottle {what} of {value:.4g} is outside {lo:g}-{hi:g} m, "
                f"what two hands hold{hint}"
            )


def cap_body_overlap(bottle: Bottle) -> float:
    """How far (m, at most the cap's height) the body's collision shape (its cylinders, or its mesh's convex
    hull) reaches above the joint plane into the cap's collision cylinder (``cap_radius`` about the joint
    axis, its wall included); 0 when the cap rests on the body's top or clears it."""
    x, y, z = bottle.cap_joint_xyz
    centre = np.array([x, y])  # (2,)
    if bottle.body_collision is None:
        top = _hull_top_within(bottle.body.convex_hull, centre, bottle.cap_radius)
    else:
        top = _cylinders_top_within(bottle.body_collision, centre, bottle.cap_radius)
    return float(np.clip(top - z, 0.0, bottle.cap_height))


def _cylinders_top_within(cylinders: Sequence[CollisionCylinder], centre: np.ndarray, radius: float) -> float:
    """Highest z of the z-axis cylinders that meet the vertical cylinder of ``radius`` about ``centre``
    (2,)."""
    offset = float(np.linalg.norm(centre))
    return max((c.z_max for c in cylinders if offset <= c.radius + radius), default=-np.inf)


def _hull_top_within(hull: trimesh.Trimesh, centre: np.ndarray, radius: float) -> float:
    """Highest z of a convex mesh within the vertical cylinder of ``radius`` about ``centre`` (2,): the hull's
    top surface is concave, so it peaks at a hull vertex inside the cylinder or on its wall (sampled)."""
    inside = np.linalg.norm(hull.vertices[:, :2] - centre, axis=1) <= radius  # (v,)
    angles = np.linspace(0.0, 2.0 * np.pi, _RIM_SAMPLES, endpoint=False)  # (s,)
    rim = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])  # (s, 2)
    return float(max(hull.vertices[inside, 2].max(initial=-np.inf), _hull_top_at(hull, rim).max()))


def _hull_top_at(hull: trimesh.Trimesh, xy: np.ndarray) -> np.ndarray:
    """(s,) z of a convex mesh's top surface above the points ``xy`` (s, 2); -inf where it is not above them.

    The hull is the points with n . p <= n . v for every face (normal n, vertex v): its top above (x, y) is
    the lowest bound the upward faces set, where the downward faces' and the walls' bounds leave room."""
    normals = hull.face_normals  # (f, 3)
    offsets = np.einsum("fk,fk->f", normals, hull.triangles[:, 0])  # (f,)
    room = offsets - xy @ normals[:, :2].T  # (s, f): normal_z * z <= room
    up, down = normals[:, 2] > _FLAT, normals[:, 2] < -_FLAT
    top = (room[:, up] / normals[up, 2]).min(axis=1)  # (s,)
    bottom = (room[:, down] / normals[down, 2]).max(axis=1)  # (s,)
    above = (bottom <= top) & (room[:, ~(up | down)] >= -CAP_OVERLAP_TOLERANCE).all(axis=1)  # (s,)
    return np.where(above, top, -np.inf)


def _check_cap_seated(body: trimesh.Trimesh, cap: trimesh.Trimesh, path: pathlib.Path) -> None:
    gap = cap.bounds[0, 2] - body.bounds[1, 2]
    offset = np.linalg.norm(_xy_centre(cap) - _xy_centre(body))
    if abs(gap) > SEAT_TOLERANCE or offset > SEAT_TOLERANCE:
        raise BottleMeshError(
            f"{path}: expected the cap to sit on the body (its lowest z within {SEAT_TOLERANCE * 1e3:g} mm "
            f"of the body's top and its axis within {SEAT_TOLERANCE * 1e3:g} mm of the body's); "
            f"got a gap of {gap * 1e3:.2f} mm and an axis offset of {offset * 1e3:.2f} mm"
        )


def _check_cap_clear(bottle: Bottle, path: pathlib.Path) -> None:
    overlap = cap_body_overlap(bottle)
    if overlap > CAP_OVERLAP_TOLERANCE:
        radius, height, joint_z = bottle.cap_radius, bottle.cap_height, bottle.cap_joint_xyz[2]
        raise BottleMeshError(
            f"{path}: the cap's collision cylinder ({radius * 1e3:.1f} mm radius, {height * 1e3:.1f} mm high "
            f"from the joint at z = {joint_z * 1e3:.1f} mm) overlaps the body's convex hull by "
            f"{overlap * 1e3:.2f} mm: the cap would turn inside its own body, where the hinge should "
            f"separate them; expected the body to end at or below the cap's lowest point under and beside it "
            f"(a lid over a can's rim: the rim belongs to the body's mesh)"
        )


def load_bottle_from_files(body_path: str | pathlib.Path, cap_path: str | pathlib.Path, name: str) -> Bottle:
    """A bottle from a user's body and cap meshes (OBJ or STL, bottle frame, metres).

    Radii are half the larger xy extent, heights the z extents (body: its top z) of the bounds.
    The body collides as its convex hull, which may not reach into the cap's collision cylinder
    (:func:`cap_body_overlap`).
    """
    body_path, cap_path = pathlib.Path(body_path), pathlib.Path(cap_path)
    body, cap = _load_mesh(body_path, "body"), _load_mesh(cap_path, "cap")
    _check_plausible_size(body, cap, body_path)
    _check_body_frame(body, body_path)
    _check_cap_seated(body, cap, cap_path)
    body_ext, cap_ext = body.extents, cap.extents  # (3,), (3,)
    bottle = Bottle(
        name=name,
        body=body,
        cap=cap,
        body_radius=0.5 * float(max(body_ext[:2])),
        body_height=float(body.bounds[1, 2]),
        cap_radius=0.5 * float(max(cap_ext[:2])),
        cap_height=float(cap_ext[2]),
    )
    _check_cap_clear(bottle, cap_path)
    return bottle


def _mesh_in(folder: pathlib.Path, stem: str) -> pathlib.Path:
    found = [folder / f"{stem}{suffix}" for suffix in MESH_SUFFIXES if (folder / f"{stem}{suffix}").is_file()]
    if len(found) != 1:
        raise BottleMeshError(
            f"{folder}: expected one {stem} mesh ({' or '.join(stem + s for s in MESH_SUFFIXES)}), "
            f"found {len(found)}"
        )
    return found[0]


def load_bottle_folder(folder: str | pathlib.Path) -> list[Bottle]:
    """User bottles from a folder: one bottle per subfolder holding ``body`` and ``cap`` meshes (OBJ or STL),
    named after the subfolder; or one bottle when the folder holds the pair itself."""
    folder = pathlib.Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"bottle folder not found: {folder}")
    own = [folder] if any((folder / f"body{s}").is_file() for s in MESH_SUFFIXES) else []
    folders = own or sorted(d for d in folder.iterdir() if d.is_dir())
    if not folders:
        raise BottleMeshError(
            f"{folder}: expected body and cap meshes in it or in its subfolders, found none"
        )
    return [load_bottle_from_files(_mesh_in(d, "body"), _mesh_in(d, "cap"), name=d.name) for d in folders]
