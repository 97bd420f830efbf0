"""Writes a list of coloured parts as a one-link URDF with OBJ meshes, byte-identically every time.

Layout of one object folder: ``<name>.urdf``, ``visual_<i>_<part>.obj`` (one per part, each with its own URDF
material so an object can have several colours) and ``collision.obj`` (one ``o`` group per convex piece,
which PyBullet loads as a compound of convex hulls). The link frame is the centre of the axis-aligned
bounding box of the visual meshes, so a drop pose means the same for every object. The inertial frame sits
there too: PyBullet reports a body's pose as its inertial frame's, so this keeps the poses of
``getBasePositionAndOrientation`` and ``loadURDF`` interchangeable (an arrangement saved from a settled scene
reloads in place), at the price of placing the centre of mass at the box centre, not the true centroid.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from vlgrasp_env.objects.shapes import FloatArray, Part, move, translation


@dataclass(frozen=True)
class Dynamics:
    """Contact and mass parameters written into the URDF."""

    mass: float
    friction: float
    rolling_friction: float
    spinning_friction: float
    restitution: float = 0.0


def centred(parts: Sequence[Part]) -> tuple[list[Part], FloatArray]:
    """Parts moved so that their joint bounding box is centred on the origin; also the box extents."""
    lo = np.min([p.mesh.bounds[0] for p in parts], axis=0)
    hi = np.max([p.mesh.bounds[1] for p in parts], axis=0)
    centre = (lo + hi) / 2
    return move(parts, translation(*(-centre))), hi - lo


def _num(x: float) -> str:
    s = f"{x:.6f}"
    return "0.000000" if s == "-0.000000" else s


def _obj_text(meshes: Sequence[tuple[str, trimesh.Trimesh]], normals: bool) -> str:
    lines = ["# vlgrasp procedural object"]
    offset = 1
    for group, mesh in meshes:
        lines.append(f"o {group}")
        verts = np.asarray(mesh.vertices)
        lines += [f"v {_num(a)} {_num(b)} {_num(c)}" for a, b, c in verts]
        if normals:
            lines += [f"vn {_num(a)} {_num(b)} {_num(c)}" for a, b, c in np.asarray(mesh.vertex_normals)]
            lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in np.asarray(mesh.faces) + offset]
        else:
            lines += [f"f {a} {b} {c}" for a, b, c in np.asarray(mesh.faces) + offset]
        offset += len(verts)
    return "\n".join(lines) + "\n"


def collision_hulls(parts: Sequence[Part]) -> list[trimesh.Trimesh]:
    """Convex hull meshes of every collision piece, in part order."""
    hulls = []
    for part in parts:
        for pts in part.hulls:
            hulls.append(trimesh.convex.convex_hull(np.round(pts, 7)))
    if not hulls:
        raise ValueError("an object needs at least one collision piece")
    return hulls


def mass_properties(hulls: Sequence[trimesh.Trimesh], mass: float) -> tuple[FloatArray, FloatArray]:
    """Centre of mass and inertia tensor about it, for uniform density over the (disjoint) pieces."""
    volumes = np.array([h.volume for h in hulls])
    density = mass / volumes.sum()
    centres = np.array([h.center_mass for h in hulls])
    com = (centres * volumes[:, None]).sum(axis=0) / volumes.sum()
    inertia = np.zeros((3, 3))
    for h, v, c in zip(hulls, volumes, centres, strict=True):
        m = v * density
        d = c - com
        inertia += h.moment_inertia * density + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return com, inertia


def _rgba(values: Sequence[float]) -> str:
    return " ".join(f"{v:.4f}" for v in values)


def urdf_text(
    name: str, visuals: Sequence[tuple[str, Part]], dyn: Dynamics, com: FloatArray, inertia: FloatArray
) -> str:
    """The URDF document for one object (file names relative to the URDF)."""
    i = inertia
    out = [
        '<?xml version="1.0"?>',
        f'<robot name="{name}">',
        '  <link name="base_link">',
        "    <contact>",
        f'      <lateral_friction value="{dyn.friction:.4f}"/>',
        f'      <rolling_friction value="{dyn.rolling_friction:.5f}"/>',
        f'      <spinning_friction value="{dyn.spinning_friction:.5f}"/>',
        f'      <restitution value="{dyn.restitution:.3f}"/>',
        "    </contact>",
        "    <inertial>",
        f'      <origin xyz="{_num(com[0])} {_num(com[1])} {_num(com[2])}" rpy="0 0 0"/>',
        f'      <mass value="{dyn.mass:.5f}"/>',
        f'      <inertia ixx="{i[0, 0]:.4e}" ixy="{i[0, 1]:.4e}" ixz="{i[0, 2]:.4e}" '
        f'iyy="{i[1, 1]:.4e}" iyz="{i[1, 2]:.4e}" izz="{i[2, 2]:.4e}"/>',
        "    </inertial>",
    ]
    for filename, part in visuals:
        out += [
            f'    <visual name="{part.name}">',
            '      <origin xyz="0 0 0" rpy="0 0 0"/>',
            f'      <geometry><mesh filename="{filename}" scale="1 1 1"/></geometry>',
            f'      <material name="{name}_{part.name}"><color rgba="{_rgba(part.rgba)}"/></material>',
            "    </visual>",
        ]
    out += [
        "    <collision>",
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        '      <geometry><mesh filename="collision.obj" scale="1 1 1"/></geometry>',
        "    </collision>",
        "  </link>",
        "</robot>",
    ]
    return "\n".join(out) + "\n"


def write_object(directory: Path, name: str, parts: Sequence[Part], dyn: Dynamics) -> Path:
    """Write the object into ``directory/name/`` atomically and return the URDF path.

    The files go to a temporary sibling folder first and are renamed into place, so concurrent builders
    (vectorised envs) never see a half-written object; whoever renames first wins, the others discard.
    """
    final = directory / name
    urdf = final / f"{name}.urdf"
    if urdf.exists():
        return urdf
    parts_c, _ = centred(parts)
    hulls = collision_hulls(parts_c)
    _, inertia = mass_properties(hulls, dyn.mass)
    com = np.zeros(3)
    directory.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=directory))
    try:
        visuals = []
        for k, part in enumerate(parts_c):
            filename = f"visual_{k:02d}_{part.name}.obj"
            (tmp / filename).write_text(_obj_text([(part.name, part.mesh)], normals=True))
            visuals.append((filename, part))
        groups = [(f"hull_{k:03d}", h) for k, h in enumerate(hulls)]
        (tmp / "collision.obj").write_text(_obj_text(groups, normals=False))
        (tmp / f"{name}.urdf").write_text(urdf_text(name, visuals, dyn, com, inertia))
        try:
            os.replace(tmp, final)
        except OSError:
            if not urdf.exists():
                raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return urdf
