"""Repairing a user's bottle mesh, and each part cut from it, into closed, outward-facing surfaces.

:func:`clean` merges duplicate vertices and drops degenerate and repeated faces; :func:`close_part` closes
every open boundary of a part (the cut at the neck, a hole) with a fan about its centre and orients the
faces outward (trimesh's repair); a part still not a closed volume becomes its convex hull, a last resort
its notes say.
"""

from __future__ import annotations

import numpy as np
import trimesh
from trimesh.grouping import group_rows

CUT_TOLERANCE = 1e-7  # m, how far from the cut plane a boundary's vertices may lie to be the cut's


def clean(mesh: trimesh.Trimesh, role: str) -> tuple[trimesh.Trimesh, list[str]]:
    """A copy of ``mesh`` with duplicate vertices merged and degenerate or repeated faces dropped, and one
    note per change (naming ``role``)."""
    mesh = mesh.copy()
    notes = []
    vertices = len(mesh.vertices)
    mesh.merge_vertices()
    if len(mesh.vertices) < vertices:
        notes.append(f"{role}: merged {vertices - len(mesh.vertices)} duplicate vertices")
    faces = len(mesh.faces)
    mesh.update_faces(mesh.nondegenerate_faces() & mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) < faces:
        notes.append(f"{role}: dropped {faces - len(mesh.faces)} degenerate or repeated faces")
    return mesh, notes


def close_part(part: trimesh.Trimesh, role: str, cut_z: float) -> tuple[trimesh.Trimesh, list[str]]:
    """``part`` (cut at the plane z = ``cut_z``) closed and facing outward, and one note per repair beyond
    closing the cut; its convex hull, said so, when it cannot be closed."""
    part = part.copy()
    part.merge_vertices()  # the cut's new vertices, one per face it crossed
    notes = []
    loops = boundary_loops(part)
    if loops:
        _fill(part, loops)
        holes = sum(np.abs(part.vertices[loop, 2] - cut_z).max() > CUT_TOLERANCE for loop in loops)
        if holes:
            notes.append(f"{role}: filled {holes} hole{'s' if holes > 1 else ''}")
    faces = part.faces.copy()
    trimesh.repair.fix_normals(part)
    turned = int(np.any(part.faces != faces, axis=1).sum())
    if turned:
        notes.append(f"{role}: turned {turned} faces to face outward")
    if part.is_volume:
        return part, notes
    notes.append(
        f"{role}: {_why_not_closed(part, loops)} after the repair; replaced by its convex hull, a last "
        f"resort: the part's shape is its hull's now"
    )
    return part.convex_hull, notes


def boundary_loops(mesh: trimesh.Trimesh) -> list[np.ndarray] | None:
    """The mesh's open boundaries as closed loops of vertex indices, each running the way its faces' edges
    run; [] for a closed mesh; None when a boundary is pinched (a vertex starts two boundary edges) or
    does not close."""
    once = group_rows(mesh.edges_sorted, require_count=1)  # (b,) indices of edges used by one face
    following: dict[int, int] = {}
    for start, end in mesh.edges[once].tolist():
        if start in following:
            return None
        following[start] = end
    loops = []
    while following:
        start, vertex = following.popitem()
        loop = [start]
        while vertex != start:
            if vertex not in following:
                return None
            loop.append(vertex)
            vertex = following.pop(vertex)
        loops.append(np.array(loop))
    return loops


def _fill(mesh: trimesh.Trimesh, loops: list[np.ndarray]) -> None:
    """Close each loop with a fan of triangles about a new vertex at its centroid, wound against the loop's
    edges so the fan's edges pair with the faces beside it."""
    vertices, faces = [mesh.vertices], [mesh.faces]
    centre = len(mesh.vertices)
    for loop in loops:
        vertices.append(mesh.vertices[loop].mean(axis=0, keepdims=True))
        faces.append(np.column_stack([np.roll(loop, -1), loop, np.full(len(loop), centre)]))
        centre += 1
    mesh.vertices = np.vstack(vertices)
    mesh.faces = np.vstack(faces)


def _why_not_closed(mesh: trimesh.Trimesh, loops: list[np.ndarray] | None) -> str:
    """Why a mesh is not a closed volume: a pinched boundary, its open edges and those more than two faces
    share."""
    if loops is None:
        return "a pinched or unclosed boundary that no fan closes"
    _, uses = np.unique(mesh.edges_sorted, axis=0, return_counts=True)  # (e,) faces per edge
    open_edges, shared = int((uses == 1).sum()), int((uses > 2).sum())
    if open_edges or shared:
        return f"{open_edges} open edges and {shared} edges shared by more than two faces"
    return "its faces bound no volume"
