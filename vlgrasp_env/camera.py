"""Cameras: intrinsics/extrinsics, RGB-D + segmentation renders, depth -> metric, deprojection to the world.

Everything renders with PyBullet's TinyRenderer (CPU, headless), whose cost grows with the pixel count and
the scene's triangle count, so view sizes are chosen for speed: one 224 x 224 near-orthographic top-down
view (:func:`top_down_camera`, about 2 mm per pixel, the reference heightmap's resolution) gives the boxes,
the crops and most of the cloud; two small 160 x 120 oblique views from the front-left and front-right at
the paper's 0.75 m height (:func:`oblique_cameras`) add the object sides the grasp proposer needs, at a
fraction of a full 640 x 480 view's cost. ``python -m benchmarks.env_speed`` prints each view's render time
on a 15-object scene. The fused cloud holds object points only: table points are removed.

Conventions. Image row 0 is the top of the image, column 0 its left. Camera frames follow OpenCV: x right,
y down, z forward (along the optical axis). ``depth`` is metric z in that frame (not the ray length).
Segmentation holds PyBullet body ids, -1 where nothing was hit.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from vlgrasp_env.fixed_order import rotate, vector_norm
from vlgrasp_env.grasping.base import PointCloud
from vlgrasp_env.sim.transforms import projection_matrix, view_matrix
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace

if TYPE_CHECKING:
    from vlgrasp_env.sim import Sim


@dataclass(frozen=True)
class Camera:
    """A pinhole camera looking from ``eye`` at ``target`` (world frame); ``fov_deg`` is the vertical FOV."""

    width: int
    height: int
    fov_deg: float
    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    near: float = 0.05
    far: float = 2.0
    name: str = "camera"
    _view: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _proj: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ValueError(
                f"Camera {self.name!r}: width and height must be >= 1, got {self.width}x{self.height}"
            )
        if not 0.0 < self.fov_deg < 180.0:
            raise ValueError(f"Camera {self.name!r}: fov_deg must be in (0, 180), got {self.fov_deg}")
        if not 0.0 < self.near < self.far:
            raise ValueError(
                f"Camera {self.name!r}: need 0 < near < far, got near={self.near}, far={self.far}"
            )
        forward = np.subtract(self.target, self.eye)
        if np.linalg.norm(forward) < 1e-9 or np.linalg.norm(np.cross(forward, self.up)) < 1e-9:
            raise ValueError(f"Camera {self.name!r}: eye, target and up must not be collinear")
        view = view_matrix(self.eye, self.target, self.up)
        proj = projection_matrix(self.fov_deg, self.width / self.height, self.near, self.far)
        object.__setattr__(self, "_view", view)
        object.__setattr__(self, "_proj", proj)

    @property
    def view_matrix(self) -> tuple[float, ...]:
        """PyBullet's column-major 4x4 view matrix (16 floats)."""
        return self._view

    @property
    def projection_matrix(self) -> tuple[float, ...]:
        """PyBullet's column-major 4x4 projection matrix (16 floats)."""
        return self._proj

    @property
    def intrinsics(self) -> NDArray[np.float64]:
        """3x3 K in pixels; square pixels, principal point at the image centre."""
        f = (self.height / 2.0) / math.tan(math.radians(self.fov_deg) / 2.0)
        return np.array([[f, 0.0, self.width / 2.0], [0.0, f, self.height / 2.0], [0.0, 0.0, 1.0]])

    @property
    def extrinsics(self) -> NDArray[np.float64]:
        """4x4 world_from_camera transform (OpenCV camera axes)."""
        forward = np.subtract(self.target, self.eye).astype(np.float64)
        forward /= vector_norm(forward)
        right = np.cross(forward, self.up)
        right /= vector_norm(right)
        down = np.cross(forward, right)
        pose = np.eye(4)
        pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, down, forward, self.eye
        return pose

    def project(self, points: NDArray[np.floating]) -> NDArray[np.float64]:
        """World points (M, 3) -> pixel coordinates (M, 2) as (column, row), continuous."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        world_from_camera = self.extrinsics  # a rotation: its inverse is its transpose
        p = rotate(pts - world_from_camera[:3, 3], world_from_camera[:3, :3].T)
        k = self.intrinsics
        uv = (p[:, :2] / p[:, 2:3]) * np.array([k[0, 0], k[1, 1]]) + k[:2, 2]
        return uv - 0.5  # pixel centres sit at integer coordinates


@dataclass(frozen=True)
class CameraImage:
    """One render: RGB (H, W, 3) uint8, metric depth (H, W) float32, segmentation (H, W) int32."""

    camera: Camera
    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]
    segmentation: NDArray[np.int32]


def depth_buffer_to_metric(buffer: NDArray[np.floating], near: float, far: float) -> NDArray[np.float32]:
    """Turn OpenGL's non-linear depth buffer in [0, 1] into metric z along the optical axis."""
    buf = np.asarray(buffer, dtype=np.float64)
    return (far * near / (far - (far - near) * buf)).astype(np.float32)


def render(camera: Camera, sim: Sim, rgb: bool = True) -> CameraImage:
    """Render ``camera`` in ``sim`` with TinyRenderer (no shadows, no GUI preview)."""
    bullet = sim.bullet
    _, _, colour, depth_buffer, seg = bullet.getCameraImage(
        camera.width,
        camera.height,
        viewMatrix=camera.view_matrix,
        projectionMatrix=camera.projection_matrix,
        renderer=bullet.ER_TINY_RENDERER,
        shadow=0,
    )
    shape = (camera.height, camera.width)
    colour_arr = np.asarray(colour, dtype=np.uint8).reshape(*shape, 4)[..., :3]
    depth = depth_buffer_to_metric(np.asarray(depth_buffer).reshape(shape), camera.near, camera.far)
    segmentation = np.asarray(seg, dtype=np.int32).reshape(shape)
    rgb_out = np.ascontiguousarray(colour_arr) if rgb else np.zeros((*shape, 3), dtype=np.uint8)
    return CameraImage(camera=camera, rgb=rgb_out, depth=depth, segmentation=segmentation)


def deproject(
    depth: NDArray[np.floating], camera: Camera, mask: NDArray[np.bool_] | None = None
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Lift depth pixels to world points.

    Returns the points (M, 3) and their flat pixel indices (M,) so callers can look up segmentation or
    colour. ``mask`` selects pixels; pixels at the far plane (nothing hit) are always dropped.
    """
    z = np.asarray(depth, dtype=np.float64)
    valid = z < camera.far * 0.999
    if mask is not None:
        valid &= mask
    flat = np.flatnonzero(valid)
    rows, cols = np.divmod(flat, camera.width)
    zs = z.reshape(-1)[flat]
    k = camera.intrinsics
    x = (cols + 0.5 - k[0, 2]) / k[0, 0] * zs
    y = (rows + 0.5 - k[1, 2]) / k[1, 1] * zs
    pose = camera.extrinsics
    cam_pts = np.stack([x, y, zs], axis=1)
    return rotate(cam_pts, pose[:3, :3]) + pose[:3, 3], flat


def point_cloud_from_images(
    images: Sequence[CameraImage],
    workspace: Workspace = DEFAULT_WORKSPACE,
    exclude_bodies: Collection[int] = (),
    table_clearance: float = 0.002,
    only_bodies: Collection[int] | None = None,
) -> PointCloud:
    """Fuse renders into one world cloud of the objects.

    Table points are removed: points whose segmentation id is in ``exclude_bodies`` (plane, table, robot) and
    points within ``table_clearance`` of the table top. The proposer then only sees objects and knows the
    table is the plane z = 0 of the workspace. Points outside the workspace are cropped. ``only_bodies``,
    when given, keeps just the points of those bodies (the env passes its objects, so no robot part leaks in).
    """
    chunks: list[NDArray[np.float64]] = []
    ids: list[NDArray[np.int64]] = []
    excluded = np.fromiter(exclude_bodies, dtype=np.int64) if exclude_bodies else np.zeros(0, np.int64)
    kept = None if only_bodies is None else np.fromiter(only_bodies, dtype=np.int64)
    for image in images:
        seg = image.segmentation
        mask = seg >= 0
        if excluded.size:
            mask &= ~np.isin(seg, excluded)
        if kept is not None:
            mask &= np.isin(seg, kept)
        points, flat = deproject(image.depth, image.camera, mask)
        keep = workspace.contains(points) & (points[:, 2] > workspace.z[0] + table_clearance)
        chunks.append(points[keep])
        ids.append(seg.reshape(-1)[flat[keep]].astype(np.int64))
    viewpoints = np.array([image.camera.eye for image in images], dtype=np.float64).reshape(-1, 3)
    if not chunks:
        return PointCloud(np.zeros((0, 3)), None, np.zeros(0, np.int64), viewpoints)
    return PointCloud(np.concatenate(chunks), None, np.concatenate(ids), viewpoints)


def fused_point_cloud(
    cameras: Sequence[Camera],
    sim: Sim,
    workspace: Workspace = DEFAULT_WORKSPACE,
    exclude_bodies: Collection[int] = (),
    only_bodies: Collection[int] | None = None,
) -> PointCloud:
    """Render ``cameras`` and fuse them (see :func:`point_cloud_from_images`; table points removed)."""
    images = [render(camera, sim, rgb=False) for camera in cameras]
    return point_cloud_from_images(images, workspace, exclude_bodies, only_bodies=only_bodies)


def top_down_camera(workspace: Workspace = DEFAULT_WORKSPACE, size: int = 224, height: float = 1.0) -> Camera:
    """Near-orthographic top-down view framing the workspace (boxes and crops come from it).

    A narrow FOV from ``height`` metres keeps the perspective small. The up vector is world +x, so the image
    top is the far side of the table (x max) and image columns run along world -y.
    """
    cx, cy = float(np.mean(workspace.x)), float(np.mean(workspace.y))
    half = 0.5 * max(workspace.x[1] - workspace.x[0], workspace.y[1] - workspace.y[0]) * 1.02
    fov = 2.0 * math.degrees(math.atan(half / height))
    return Camera(
        width=size,
        height=size,
        fov_deg=fov,
        eye=(cx, cy, height),
        target=(cx, cy, 0.0),
        up=(1.0, 0.0, 0.0),
        near=max(0.05, height - workspace.z[1] - 0.05),
        far=height + 0.1,
        name="top",
    )


def oblique_cameras(
    workspace: Workspace = DEFAULT_WORKSPACE,
    width: int = 160,
    height: int = 120,
    eye_height: float = 0.75,
    distance: float = 0.55,
    azimuths_deg: Sequence[float] = (150.0, 210.0),
) -> list[Camera]:
    """Small views from the table's sides at ``eye_height`` (the paper's cloud cameras are at 0.75 m).

    ``azimuths_deg`` are measured around the workspace centre from +x; 180 is the robot's front side.
    """
    cx, cy = float(np.mean(workspace.x)), float(np.mean(workspace.y))
    cams = []
    for az in azimuths_deg:
        a = math.radians(az)
        eye = (cx + distance * math.cos(a), cy + distance * math.sin(a), eye_height)
        cams.append(
            Camera(
                width=width,
                height=height,
                fov_deg=45.0,
                eye=eye,
                target=(cx, cy, 0.0),
                near=0.2,
                far=2.0,
                name=f"oblique{int(az)}",
            )
        )
    return cams


def third_person_camera(width: int = 320, height: int = 240) -> Camera:
    """The human-facing frame of ``render_mode="rgb_array"``: the table seen from the front, above."""
    return Camera(
        width=width,
        height=height,
        fov_deg=50.0,
        eye=(-0.15, 0.0, 0.75),
        target=(0.5, 0.0, 0.0),
        near=0.1,
        far=3.0,
        name="third_person",
    )
