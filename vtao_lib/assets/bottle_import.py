"""A user's bottle from one mesh: the cap cut from the body at the neck, both parts repaired and checked.

A user's bottle (ShapeNet's, a scan) is usually one surface, open in places, in metres or millimetres, lying
along any axis. :func:`import_mesh` reads it in metres (millimetres when it is over ``MM_LENGTH`` long read
as metres, or as told), stands it upright (its longest extent, or the axis told, as z; the base at the end
farther from the neck), finds the neck line from the radius profile along z (or takes it), cuts there,
repairs each part (``mesh_repair``) and checks them: closed, sizes two hands can hold, the cap narrower than
the body and clear of it (``bottles._check_cap_clear``, as the env's loader checks). What cannot be repaired
raises :class:`BottleImportError` naming the check, the measured value and what was expected.
:func:`write_bottle` writes the parts as a bottle folder (``bottles.load_bottle_folder``).
"""

from __future__ import annotations

import hashlib
import json
import pathlib
from dataclasses import dataclass

import numpy as np
import trimesh

from vtao_lib.assets.bottles import (
    BODY_HEIGHT_RANGE,
    BODY_RADIUS_RANGE,
    CAP_HEIGHT_RANGE,
    CAP_RADIUS_RANGE,
    PLAUSIBLE_BODY_HEIGHT,
    PLAUSIBLE_BODY_RADIUS,
    PLAUSIBLE_CAP_RADIUS,
    Bottle,
    BottleMeshError,
    _check_cap_clear,
    load_bottle_from_files,
)
from vtao_lib.assets.mesh_repair import clean, close_part

UNITS = {"m": 1.0, "mm": 1e-3}
AXES = {"x": 0, "y": 1, "z": 2}
MM_LENGTH = 2.0  # m: a mesh longer than this, read as metres, is in millimetres
PLAUSIBLE_CAP_HEIGHT = (0.005, 0.05)  # m, a cap two fingers can grip (bottles.py has no bound on it)
PROFILE_LEVELS = 400  # heights at which the radius profile is read
NECK_FRACTION = 0.8  # the neck is at most this share of the body's radius
NECK_STEP = 5e-4  # m, how much wider than the neck the cap above it must be
NECK_BISECTIONS = 30  # halvings of the profile's level spacing that place the neck line
SNAP = 1e-6  # m: a neck line this close to a vertex's height moves onto it (a cap's edge is a ring)
BODY_FILE, CAP_FILE, RECORD_FILE = "body.stl", "cap.stl", "import.json"


class BottleImportError(BottleMeshError):
    """A user's mesh cannot be made a bottle: the check that failed, what it measured, what it expected."""


@dataclass(frozen=True)
class ImportedBottle:
    """The repaired, checked parts (``bottle``, in the bottle frame), the neck line's height (m), the
    radius profile of the upright mesh ((n, 2): z, radius), how units, axis and neck were decided, and
    every repair made."""

    bottle: Bottle
    neck_height: float
    profile: np.ndarray
    settings: dict
    notes: tuple[str, ...]


def import_mesh(
    path: str | pathlib.Path,
    name: str,
    units: str | None = None,
    up: str | None = None,
    neck_height: float | None = None,
) -> ImportedBottle:
    """The bottle ``name`` from the single mesh at ``path``; ``units`` ("m" or "mm"), ``up`` ("x", "y" or "z")
    and ``neck_height`` (m above the base) are detected when None. Every refusal names ``path``."""
    path = pathlib.Path(path)
    try:
        return _import(path, name, units, up, neck_height)
    except BottleImportError as error:
        raise BottleImportError(f"{path}: {error}") from error


def _import(
    path: pathlib.Path, name: str, units: str | None, up: str | None, neck_height: float | None
) -> ImportedBottle:
    mesh, notes = clean(read_mesh(path), "mesh")
    mesh, units_used = to_metres(mesh, units)
    mesh, profile, up_used = upright(mesh, up)
    if neck_height is None:
        neck, neck_used = find_neck(mesh, profile), "found from the radius profile"
    else:
        neck, neck_used = _check_neck_within(neck_height, mesh), "given"
    parts = []
    for role, part in zip(("body", "cap"), split_at(mesh, neck), strict=True):
        part, part_notes = close_part(part, role, neck)
        _check_closed(part, role)
        parts.append(part)
        notes += part_notes
    body, cap = _centred(*parts)
    bottle = Bottle(
        name=name,
        body=body,
        cap=cap,
        body_radius=0.5 * float(max(body.extents[:2])),
        body_height=float(body.bounds[1, 2]),
        cap_radius=0.5 * float(max(cap.extents[:2])),
        cap_height=float(cap.extents[2]),
    )
    _check_sizes(bottle)
    _check_cap_narrower(bottle)
    _check_cap_clear(bottle, path)
    settings = {
        "source": str(path),
        "source_sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
        "units": units_used,
        "up": up_used,
        "neck_height_m": round(neck, 9),
        "neck": neck_used,
    }
    notes += _outside_procedural_ranges(bottle)
    return ImportedBottle(bottle, neck, profile, settings, tuple(notes))


def read_mesh(path: pathlib.Path) -> trimesh.Trimesh:
    """Every triangle of the file at ``path`` as one mesh, as stored (no merging or repair)."""
    if not path.is_file():
        raise FileNotFoundError(f"bottle mesh not found: {path}")
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as error:  # trimesh raises what its format readers raise
        raise BottleImportError(
            f"cannot read it as a mesh ({error}); expected e.g. OBJ, STL or PLY"
        ) from error
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise BottleImportError("it holds no triangles; expected one triangle mesh of the bottle")
    return mesh


def to_metres(mesh: trimesh.Trimesh, units: str | None) -> tuple[trimesh.Trimesh, str]:
    """``mesh`` scaled to metres from ``units``, or from the units its length implies; and how they were
    decided."""
    length = float(mesh.extents.max())
    if units is None:
        units = "mm" if length > MM_LENGTH else "m"
        how = (
            f"{units} (detected: {length:.4g} long, {'over' if units == 'mm' else 'at most'} {MM_LENGTH:g} m)"
        )
    elif units in UNITS:
        how = f"{units} (given)"
    else:
        raise ValueError(f"units {units!r}: expected one of {sorted(UNITS)}")
    return mesh.copy().apply_scale(UNITS[units]), how


def upright(mesh: trimesh.Trimesh, up: str | None) -> tuple[trimesh.Trimesh, np.ndarray, str]:
    """``mesh`` turned so that its axis (``up``, or its longest extent) is z, the base (the end farther from
    the neck) at z = 0 and the axis through the xy centre of its bounds; its :func:`radius_profile`; and how
    the axis and its ends were decided."""
    if up is None:
        axis, how = int(np.argmax(mesh.extents)), "detected: the longest extent"
    elif up in AXES:
        axis, how = AXES[up], "given"
    else:
        raise ValueError(f"up {up!r}: expected one of {sorted(AXES)}")
    mesh = _on_axis(mesh.copy().apply_transform(trimesh.geometry.align_vectors(np.eye(3)[axis], [0, 0, 1])))
    profile = radius_profile(mesh)
    z, r = profile.T
    neck = _waist(r)
    if neck is None:
        return mesh, profile, f"{'xyz'[axis]} ({how}), its + end up (no neck to tell the ends by)"
    cap_end = "+"
    if z[neck] < 0.5 * mesh.bounds[1, 2]:
        mesh = _on_axis(mesh.apply_transform(trimesh.transformations.rotation_matrix(np.pi, [1, 0, 0])))
        profile, cap_end = np.column_stack([z, r[::-1]]), "-"  # the same levels, top to bottom
    return mesh, profile, f"{'xyz'[axis]} ({how}), the cap at its {cap_end} end (the end nearer the neck)"


def _on_axis(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` moved so that its lowest point is at z = 0 and the xy centre of its bounds at the origin."""
    lo, hi = mesh.bounds
    return mesh.apply_translation([-0.5 * (lo[0] + hi[0]), -0.5 * (lo[1] + hi[1]), -lo[2]])


def radius_profile(mesh: trimesh.Trimesh, levels: int = PROFILE_LEVELS) -> np.ndarray:
    """(levels, 2) z and the widest distance from the z axis of the mesh's cross-section at z, at the
    centres of ``levels`` equal slices of its height (0 where a level cuts nothing)."""
    z = (np.arange(levels) + 0.5) * (mesh.bounds[1, 2] / levels)  # (levels,)
    return np.column_stack([z, section_radius(mesh, z)])


def section_radius(mesh: trimesh.Trimesh, heights: np.ndarray) -> np.ndarray:
    """(n,) the widest distance from the z axis of the cross-sections at ``heights`` (n,); 0 where empty."""
    lines, _, _ = trimesh.intersections.mesh_multiplane(mesh, [0, 0, 0], [0, 0, 1], heights)
    # each level's segments in its plane's frame: origin on the z axis, so a point's norm is its radius
    return np.array([float(np.linalg.norm(s, axis=-1).max()) if len(s) else 0.0 for s in lines])


def _waist(r: np.ndarray) -> int | None:
    """The index of the narrowest level of the profile's radii ``r`` (n,) with parts wider by
    ``NECK_STEP`` both below it (the body) and above it (the cap); None when no level has them."""
    wider_below = np.concatenate([[0.0], np.maximum.accumulate(r)[:-1]])  # (n,)
    wider_above = np.concatenate([np.maximum.accumulate(r[::-1])[::-1][1:], [0.0]])  # (n,)
    candidates = (r > 0.0) & (wider_below >= r + NECK_STEP) & (wider_above >= r + NECK_STEP)
    if not candidates.any():
        return None
    return int(np.flatnonzero(candidates)[np.argmin(r[candidates])])


def find_neck(mesh: trimesh.Trimesh, profile: np.ndarray) -> float:
    """The neck line of an upright mesh: where the radius rises most above the profile's waist (the neck),
    placed by bisection between two levels (and onto a vertex ring within ``SNAP``)."""
    z, r = profile.T
    neck = _waist(r)
    hint = "(give the neck's height: --neck-height)"
    if neck is None:
        raise BottleImportError(
            f"no neck found: expected a level of the radius profile with wider parts (by {1e3 * NECK_STEP:g} "
            f"mm or more) below it, the body, and above it, the cap; its radius spans "
            f"{1e3 * r.min():.1f}-{1e3 * r.max():.1f} mm with none {hint}"
        )
    body_radius = float(r[:neck].max())
    if r[neck] > NECK_FRACTION * body_radius:
        raise BottleImportError(
            f"no neck found: the narrowest level below a wider cap is {1e3 * r[neck]:.1f} mm in radius at "
            f"{1e3 * z[neck]:.1f} mm, over {NECK_FRACTION:.0%} of the body's {1e3 * body_radius:.1f} mm; "
            f"expected a neck narrower than that {hint}"
        )
    step = neck + 1 + int(np.argmax(np.diff(r[neck:])))  # the cap's lowest level
    below, above, threshold = z[step - 1], z[step], 0.5 * (r[step - 1] + r[step])
    for _ in range(NECK_BISECTIONS):
        middle = 0.5 * (below + above)
        if section_radius(mesh, np.array([middle]))[0] > threshold:
            above = middle
        else:
            below = middle
    heights = mesh.vertices[:, 2]
    nearest = heights[np.argmin(np.abs(heights - above))]
    return float(nearest if abs(nearest - above) <= SNAP else above)


def split_at(mesh: trimesh.Trimesh, z: float) -> tuple[trimesh.Trimesh, trimesh.Trimesh]:
    """The part of ``mesh`` below the plane at height ``z`` and the part above, each open at the cut (a
    face in the plane goes with the part it faces away from)."""
    parts = []
    for normal in ([0, 0, -1], [0, 0, 1]):
        vertices, faces = trimesh.intersections.slice_faces_plane(
            mesh.vertices, mesh.faces, normal, [0, 0, z]
        )[:2]
        parts.append(trimesh.Trimesh(vertices, faces, process=False))
    return parts[0], parts[1]


def _centred(body: trimesh.Trimesh, cap: trimesh.Trimesh) -> tuple[trimesh.Trimesh, trimesh.Trimesh]:
    """Both parts moved so that the body's xy bounds centre on the z axis (the bottle frame's origin)."""
    lo, hi = body.bounds
    shift = [-0.5 * (lo[0] + hi[0]), -0.5 * (lo[1] + hi[1]), 0.0]
    return body.apply_translation(shift), cap.apply_translation(shift)


def _check_neck_within(neck_height: float, mesh: trimesh.Trimesh) -> float:
    top = float(mesh.bounds[1, 2])
    if not 0.0 < neck_height < top:
        raise BottleImportError(
            f"neck height {neck_height:.4g} m: expected a height above the base within the bottle, "
            f"between 0 and its top at {top:.4g} m"
        )
    return float(neck_height)


def _check_closed(part: trimesh.Trimesh, role: str) -> None:
    if len(part.faces) == 0 or not part.is_watertight:
        raise BottleImportError(
            f"the {role} is not a closed surface after the repair (its convex hull included; "
            f"{len(part.faces)} faces): expected a watertight {role}"
        )


def _check_sizes(bottle: Bottle) -> None:
    """Every dimension within what two hands hold (``bottles.PLAUSIBLE_*``; the cap's height:
    ``PLAUSIBLE_CAP_HEIGHT``)."""
    for what, value, (lo, hi) in _dimensions(bottle, plausible=True):
        if not lo <= value <= hi:
            raise BottleImportError(
                f"a {what} of {1e3 * value:.1f} mm is outside {1e3 * lo:g}-{1e3 * hi:g} mm, what two hands "
                f"hold (in other units? give --units; the wrong neck? give --neck-height)"
            )


def _check_cap_narrower(bottle: Bottle) -> None:
    if bottle.cap_radius >= bottle.body_radius:
        raise BottleImportError(
            f"a cap radius of {1e3 * bottle.cap_radius:.1f} mm is not narrower than the body radius of "
            f"{1e3 * bottle.body_radius:.1f} mm: expected a cap narrower than its body (the wrong neck? "
            f"give --neck-height)"
        )


def _outside_procedural_ranges(bottle: Bottle) -> list[str]:
    """A note for each dimension outside the procedural bottles' range (pre-grasps were tuned on those)."""
    return [
        f"the {what} of {1e3 * value:.1f} mm is outside the procedural bottles' {1e3 * lo:g}-{1e3 * hi:g} mm"
        for what, value, (lo, hi) in _dimensions(bottle, plausible=False)
        if not lo <= value <= hi
    ]


def _dimensions(bottle: Bottle, plausible: bool) -> list[tuple[str, float, tuple[float, float]]]:
    """(name, value in m, (low, high)) of each dimension: the plausible bounds or the procedural ranges."""
    bounds = (
        (PLAUSIBLE_BODY_RADIUS, PLAUSIBLE_BODY_HEIGHT, PLAUSIBLE_CAP_RADIUS, PLAUSIBLE_CAP_HEIGHT)
        if plausible
        else (BODY_RADIUS_RANGE, BODY_HEIGHT_RANGE, CAP_RADIUS_RANGE, CAP_HEIGHT_RANGE)
    )
    values = (bottle.body_radius, bottle.body_height, bottle.cap_radius, bottle.cap_height)
    names = ("body radius", "body height", "cap radius", "cap height")
    return list(zip(names, values, bounds, strict=True))


def write_bottle(imported: ImportedBottle, folder: pathlib.Path, provenance: dict) -> None:
    """The parts as ``folder``/body.stl and cap.stl and ``provenance`` (commit, config: the import's
    settings, created_by) with the notes and dimensions as import.json; then read back by the env's loader,
    which must take them."""
    bottle = imported.bottle
    bottle.body.export(folder / BODY_FILE)
    bottle.cap.export(folder / CAP_FILE)
    dimensions = {what: round(value, 6) for what, value, _ in _dimensions(bottle, plausible=False)}
    record = {**provenance, "notes": list(imported.notes), "dimensions_m": dimensions}
    (folder / RECORD_FILE).write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    load_bottle_from_files(folder / BODY_FILE, folder / CAP_FILE, bottle.name)


def check_replaceable(out: pathlib.Path) -> None:
    """Refuse to write over a folder that is neither empty nor an earlier import (it holds import.json)."""
    if out.exists() and not (out.is_dir() and (not any(out.iterdir()) or (out / RECORD_FILE).is_file())):
        raise BottleImportError(
            f"{out}: exists and is not an earlier import (no {RECORD_FILE}); expected a new or empty folder, "
            f"or one this command wrote"
        )
