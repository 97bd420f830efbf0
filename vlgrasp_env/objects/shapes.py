"""Procedural geometry for the object catalog: coloured parts with their own convex collision pieces.

Every builder returns a :class:`Part`: a visual mesh with one colour, plus the point sets whose convex hulls
make up its collision shape. Concave parts (shells, curved tubes, rings) are cut into pieces along their own
construction parameters (profile segment x angular sector, path segment), which is exact, deterministic and
far cheaper than a general convex decomposition. Decorative parts (stems, seams, labels) carry no collision.
All lengths are metres; the z axis points up and objects are built standing on z = 0 in their rest pose.

Size: one builder per primitive, all sharing :class:`Part` and the cutting helpers.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

Color = tuple[float, float, float, float]
FloatArray = NDArray[np.float64]

#: Named colours (RGBA, linear 0-1) shared by the catalog so that "red" means one red everywhere.
PALETTE: dict[str, Color] = {
    "red": (0.82, 0.08, 0.08, 1.0),
    "dark_red": (0.55, 0.05, 0.07, 1.0),
    "orange": (0.98, 0.50, 0.05, 1.0),
    "yellow": (0.98, 0.86, 0.10, 1.0),
    "lime": (0.60, 0.85, 0.15, 1.0),
    "green": (0.10, 0.62, 0.18, 1.0),
    "dark_green": (0.10, 0.38, 0.12, 1.0),
    "teal": (0.05, 0.60, 0.60, 1.0),
    "blue": (0.10, 0.30, 0.85, 1.0),
    "light_blue": (0.45, 0.70, 0.95, 1.0),
    "navy": (0.07, 0.12, 0.40, 1.0),
    "purple": (0.45, 0.15, 0.60, 1.0),
    "pink": (0.97, 0.50, 0.70, 1.0),
    "peach": (0.98, 0.68, 0.45, 1.0),
    "brown": (0.45, 0.27, 0.12, 1.0),
    "tan": (0.80, 0.65, 0.42, 1.0),
    "white": (0.95, 0.95, 0.93, 1.0),
    "light_grey": (0.75, 0.75, 0.77, 1.0),
    "grey": (0.50, 0.50, 0.52, 1.0),
    "dark_grey": (0.25, 0.25, 0.27, 1.0),
    "black": (0.06, 0.06, 0.07, 1.0),
    "silver": (0.80, 0.82, 0.85, 1.0),
    "gold": (0.85, 0.68, 0.20, 1.0),
    "cream": (0.96, 0.92, 0.78, 1.0),
}


def color(name: str) -> Color:
    """Palette lookup with an error that lists the valid names."""
    try:
        return PALETTE[name]
    except KeyError:
        raise KeyError(f"unknown colour {name!r}; valid: {sorted(PALETTE)}") from None


@dataclass
class Part:
    """One visual mesh of one colour and the convex pieces (as point sets) it adds to the collision shape."""

    name: str
    mesh: trimesh.Trimesh
    rgba: Color
    hulls: list[FloatArray] = field(default_factory=list)

    def transformed(self, matrix: FloatArray) -> Part:
        """A copy moved by a 4x4 homogeneous transform."""
        mesh = self.mesh.copy()
        mesh.apply_transform(matrix)
        hulls = [trimesh.transform_points(h, matrix) for h in self.hulls]
        return Part(self.name, mesh, self.rgba, hulls)


# ---------------------------------------------------------------------------------------------- transforms


def translation(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> FloatArray:
    return trimesh.transformations.translation_matrix([x, y, z])


def rotation(axis: Sequence[float], angle: float) -> FloatArray:
    return trimesh.transformations.rotation_matrix(angle, axis)


def compose(*matrices: FloatArray) -> FloatArray:
    """Product of transforms, applied right to left (the last one first)."""
    out = np.eye(4)
    for m in matrices:
        out = out @ m
    return out


def move(parts: Sequence[Part], matrix: FloatArray) -> list[Part]:
    return [p.transformed(matrix) for p in parts]


# ---------------------------------------------------------------------------------------------- solids


def _solid(name: str, mesh: trimesh.Trimesh, rgba: Color, collide: bool) -> Part:
    hulls = [np.asarray(mesh.vertices, dtype=np.float64)] if collide else []
    return Part(name, mesh, rgba, hulls)


def box(name: str, extents: ArrayLike, rgba: Color, at: ArrayLike = (0, 0, 0), collide: bool = True) -> Part:
    """Axis-aligned box centred at ``at``."""
    mesh = trimesh.creation.box(
        extents=np.asarray(extents, dtype=np.float64),
        transform=translation(*np.asarray(at, dtype=np.float64)),
    )
    return _solid(name, mesh, rgba, collide)


def rounded_box(
    name: str,
    extents: ArrayLike,
    radius: float,
    rgba: Color,
    at: ArrayLike = (0, 0, 0),
    collide: bool = True,
) -> Part:
    """Box with rounded vertical edges (a convex hull of four vertical cylinders): phones, remotes, soap."""
    ex, ey, ez = (float(v) for v in np.asarray(extents, dtype=np.float64))
    r = min(radius, ex / 2 - 1e-4, ey / 2 - 1e-4)
    pts = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            c = trimesh.creation.cylinder(radius=r, height=ez, sections=12)
            c.apply_translation([sx * (ex / 2 - r), sy * (ey / 2 - r), 0])
            pts.append(c.vertices)
    mesh = trimesh.convex.convex_hull(np.vstack(pts))
    mesh.apply_translation(at)
    return _solid(name, mesh, rgba, collide)


def cylinder(
    name: str,
    radius: float,
    height: float,
    rgba: Color,
    transform: FloatArray | None = None,
    sections: int = 32,
    collide: bool = True,
) -> Part:
    """Cylinder along z, base at z = 0 (before ``transform``)."""
    mesh = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    mesh.apply_translation([0, 0, height / 2])
    if transform is not None:
        mesh.apply_transform(transform)
    return _solid(name, mesh, rgba, collide)


def ellipsoid(
    name: str,
    radii: ArrayLike,
    rgba: Color,
    at: ArrayLike = (0, 0, 0),
    transform: FloatArray | None = None,
    collide: bool = True,
    subdivisions: int = 3,
) -> Part:
    """Ellipsoid with semi-axes ``radii`` centred at ``at``."""
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    mesh.vertices = mesh.vertices * np.asarray(radii, dtype=np.float64)
    mesh.apply_translation(at)
    if transform is not None:
        mesh.apply_transform(transform)
    return _solid(name, mesh, rgba, collide)


def cone(
    name: str,
    radius: float,
    height: float,
    rgba: Color,
    transform: FloatArray | None = None,
    collide: bool = True,
) -> Part:
    """Cone along z with its base on z = 0."""
    mesh = trimesh.creation.cone(radius=radius, height=height, sections=32)
    if transform is not None:
        mesh.apply_transform(transform)
    return _solid(name, mesh, rgba, collide)


def prism(
    name: str,
    polygon: ArrayLike,
    depth: float,
    rgba: Color,
    transform: FloatArray | None = None,
    collide: bool = True,
) -> Part:
    """Extrusion of a *convex* polygon given in the xz plane, along y, centred on y = 0."""
    poly = np.asarray(polygon, dtype=np.float64)
    pts = np.vstack(
        [
            np.column_stack([poly[:, 0], np.full(len(poly), -depth / 2), poly[:, 1]]),
            np.column_stack([poly[:, 0], np.full(len(poly), depth / 2), poly[:, 1]]),
        ]
    )
    mesh = trimesh.convex.convex_hull(pts)
    if transform is not None:
        mesh.apply_transform(transform)
    return _solid(name, mesh, rgba, collide)


# ---------------------------------------------------------------------------------------------- revolved


def revolved(
    name: str,
    profile: ArrayLike,
    rgba: Color,
    transform: FloatArray | None = None,
    sections: int = 32,
    collide: bool = True,
    convex: bool = True,
) -> Part:
    """Solid of revolution about z of a (radius, height) profile that starts and ends on the axis.

    With ``convex=False`` the collision is cut into profile slabs (one hull per consecutive profile pair),
    for waisted shapes such as a pear or a bottle neck.
    """
    prof = np.asarray(profile, dtype=np.float64)
    mesh = trimesh.creation.revolve(prof, sections=sections)
    hulls: list[FloatArray] = []
    if collide:
        if convex:
            hulls = [np.asarray(mesh.vertices, dtype=np.float64)]
        else:
            ang = np.linspace(0, 2 * np.pi, 16, endpoint=False)
            for (r0, z0), (r1, z1) in itertools.pairwise(prof):
                if abs(z1 - z0) < 1e-9 and max(r0, r1) < 1e-9:
                    continue
                ring = [
                    np.column_stack([r * np.cos(ang), r * np.sin(ang), np.full(ang.shape, z)])
                    for r, z in ((r0, z0), (r1, z1))
                ]
                slab = np.vstack(ring)
                if np.ptp(slab[:, 2]) > 1e-6:
                    hulls.append(slab)
    part = Part(name, mesh, rgba, hulls)
    return part.transformed(transform) if transform is not None else part


def _offset_curve(curve: FloatArray, distance: float) -> FloatArray:
    """Offset a (r, z) polyline along its left normal (outward for a curve going up and out)."""
    d = np.gradient(curve, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    normal = np.column_stack([d[:, 1], -d[:, 0]])
    return curve + distance * normal


def shell(
    name: str,
    wall: ArrayLike,
    thickness: float,
    bottom: float,
    rgba: Color,
    sectors: int = 10,
    sections: int = 40,
    transform: FloatArray | None = None,
    wall_pieces: int = 1,
) -> Part:
    """Open concave vessel (bowl, mug, cup): a flat bottom disc plus a revolved wall.

    ``wall`` is the wall's mid-line as (radius, height) points from the bottom edge to the rim. Collision is
    the bottom disc plus one hull per (wall piece, angular sector), so the inside stays empty and the
    vessel can hold things; ``wall_pieces`` groups the profile segments (1 for a straight wall, more for a
    curved one). Every hull is one more shape for the broad phase, so the counts stay small.
    """
    mid = np.asarray(wall, dtype=np.float64)
    outer = _offset_curve(mid, thickness / 2)
    inner = _offset_curve(mid, -thickness / 2)
    outer[0, 1] = 0.0
    inner[0, 1] = max(inner[0, 1], bottom)
    r_out0 = outer[0, 0]
    r_in0 = inner[0, 0]
    profile = np.vstack([[[0.0, 0.0]], outer, inner[::-1], [[0.0, bottom]]])
    # The rim cap is the segment outer[-1] -> inner[-1]; revolve closes the loop through the axis.
    mesh = trimesh.creation.revolve(profile, sections=sections)
    hulls: list[FloatArray] = []
    ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    disc_r = max(r_out0, r_in0)
    hulls.append(
        np.vstack(
            [
                np.column_stack([disc_r * np.cos(ang), disc_r * np.sin(ang), np.full(ang.shape, z)])
                for z in (0.0, bottom)
            ]
        )
    )
    edges = np.linspace(0, 2 * np.pi, sectors + 1)
    cuts = np.unique(np.linspace(0, len(mid) - 1, min(wall_pieces, len(mid) - 1) + 1).round().astype(int))
    for i, j in itertools.pairwise(cuts):
        band = np.vstack([outer[i : j + 1], inner[i : j + 1]])
        for a0, a1 in itertools.pairwise(edges):
            sub = np.linspace(a0, a1, 3)
            pts = [[r * np.cos(a), r * np.sin(a), z] for a in sub for r, z in band]
            hulls.append(np.asarray(pts, dtype=np.float64))
    part = Part(name, mesh, rgba, hulls)
    return part.transformed(transform) if transform is not None else part


def ring(
    name: str,
    r_in: float,
    r_out: float,
    height: float,
    rgba: Color,
    sectors: int = 12,
    transform: FloatArray | None = None,
) -> Part:
    """Flat annulus standing on z = 0 (a roll of tape); collision pieces per angular sector."""
    profile = [[r_in, 0.0], [r_out, 0.0], [r_out, height], [r_in, height], [r_in, 0.0]]
    mesh = trimesh.creation.revolve(np.asarray(profile, dtype=np.float64), sections=48)
    mesh.merge_vertices()
    mesh.fix_normals()
    edges = np.linspace(0, 2 * np.pi, sectors + 1)
    hulls = []
    for a0, a1 in itertools.pairwise(edges):
        sub = np.linspace(a0, a1, 3)
        hulls.append(
            np.asarray(
                [[r * np.cos(a), r * np.sin(a), z] for a in sub for r in (r_in, r_out) for z in (0.0, height)]
            )
        )
    part = Part(name, mesh, rgba, hulls)
    return part.transformed(transform) if transform is not None else part


# ---------------------------------------------------------------------------------------------- swept


def _frames(path: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Rotation-minimising normal/binormal along a polyline (parallel transport), so tubes do not twist."""
    t = np.gradient(path, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    ref = np.array([0.0, 0.0, 1.0]) if abs(t[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    n = np.cross(t[0], ref)
    n /= np.linalg.norm(n)
    normals = [n]
    for i in range(1, len(path)):
        n = normals[-1] - np.dot(normals[-1], t[i]) * t[i]
        n /= np.linalg.norm(n)
        normals.append(n)
    normals_arr = np.asarray(normals)
    binormals = np.cross(t, normals_arr)
    return normals_arr, binormals


def tube(
    name: str,
    path: ArrayLike,
    radii: ArrayLike,
    rgba: Color,
    sides: int = 16,
    squash: float = 1.0,
    pieces: int = 6,
    collide: bool = True,
) -> Part:
    """Closed tube swept along a 3D polyline with a per-point radius (banana, handles, hoses).

    ``squash`` scales the cross-section along the binormal (an elliptical tube). The collision is the tube
    cut into ``pieces`` consecutive convex segments, so a curved tube stays curved.
    """
    p = np.asarray(path, dtype=np.float64)
    r = np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(p),))
    normals, binormals = _frames(p)
    ang = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    rings = [
        p[i] + r[i] * (np.cos(ang)[:, None] * normals[i] + squash * np.sin(ang)[:, None] * binormals[i])
        for i in range(len(p))
    ]
    verts = np.vstack([*rings, p[0], p[-1]])
    faces = []
    m = len(p)
    for i in range(m - 1):
        for j in range(sides):
            a = i * sides + j
            b = i * sides + (j + 1) % sides
            c = (i + 1) * sides + (j + 1) % sides
            d = (i + 1) * sides + j
            faces += [[a, b, c], [a, c, d]]
    start, end = m * sides, m * sides + 1
    for j in range(sides):
        faces.append([start, (j + 1) % sides, j])
        faces.append([end, (m - 1) * sides + j, (m - 1) * sides + (j + 1) % sides])
    mesh = trimesh.Trimesh(vertices=verts, faces=np.asarray(faces), process=True)
    mesh.fix_normals()
    hulls: list[FloatArray] = []
    if collide:
        cuts = np.unique(np.linspace(0, m - 1, min(pieces, m - 1) + 1).round().astype(int))
        for a, b in itertools.pairwise(cuts):
            hulls.append(np.vstack(rings[a : b + 1]))
    return Part(name, mesh, rgba, hulls)


def arc(
    radius: float,
    start: float,
    stop: float,
    count: int = 16,
    plane: str = "xz",
    center: ArrayLike = (0.0, 0.0, 0.0),
) -> FloatArray:
    """Points on a circular arc (angles in radians) in the xz, xy or yz plane."""
    t = np.linspace(start, stop, count)
    u, v = radius * np.cos(t), radius * np.sin(t)
    zeros = np.zeros_like(t)
    cols = {"xz": (u, zeros, v), "xy": (u, v, zeros), "yz": (zeros, u, v)}[plane]
    return np.column_stack(cols) + np.asarray(center, dtype=np.float64)
