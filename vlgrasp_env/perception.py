"""From a top-down render to what the policy sees: boxes, crops, 3D box centres and the box-grasp map.

A box is what is *visible* of an object in the segmentation image (not its ground-truth extent), and
boxes smaller than ``min_box`` pixels on either side are dropped, as a detector would miss them. Crops
are the image inside the box, zero-padded to a square and resized to ``crop_size``. The 3D centre comes
from the depth at the box's centre pixel and the camera extrinsics. A grasp belongs to the box of the
object it lies on (see :mod:`vlgrasp_env.grasping.assignment`).

``crop_source`` selects the inputs of the baselines: ``"boxes"`` (one crop per visible object),
``"image"`` (the whole image as one box, every grasp on it) and ``"grid"`` (a ``grid x grid`` tiling of
the image as boxes, each grasp on the tile it projects into).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from vlgrasp_env.camera import CameraImage, deproject
from vlgrasp_env.grasping.assignment import ASSIGNMENT_RADIUS, assign_grasps_by_owner, assign_grasps_to_boxes

CropSource = Literal["boxes", "image", "grid"]
CROP_SOURCES: tuple[str, ...] = ("boxes", "image", "grid")
MIN_BOX = 15


@dataclass(frozen=True)
class Detections:
    """N boxes: pixel boxes (N, 4) as x0, y0, x1, y1 (end exclusive), source body ids (N,) (-1: none),
    crops (N, S, S, 3) uint8 and 3D centres (N, 3) float32 in the world frame."""

    boxes: NDArray[np.int64]
    body_ids: NDArray[np.int64]
    crops: NDArray[np.uint8]
    positions: NDArray[np.float32]
    source: str = "boxes"

    def __len__(self) -> int:
        return int(self.boxes.shape[0])


def boxes_from_segmentation(
    segmentation: NDArray[np.integer], bodies: Sequence[int], min_box: int = MIN_BOX
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """One box around the visible pixels of each body, in ``bodies`` order; small boxes dropped."""
    boxes, ids = [], []
    for body in bodies:
        rows, cols = np.nonzero(segmentation == body)
        if rows.size == 0:
            continue
        x0, x1, y0, y1 = int(cols.min()), int(cols.max()) + 1, int(rows.min()), int(rows.max()) + 1
        if x1 - x0 < min_box or y1 - y0 < min_box:
            continue
        boxes.append((x0, y0, x1, y1))
        ids.append(int(body))
    return np.array(boxes, dtype=np.int64).reshape(-1, 4), np.array(ids, dtype=np.int64)


def square_crop(rgb: NDArray[np.uint8], box: Sequence[int], size: int) -> NDArray[np.uint8]:
    """The image inside ``box``, zero-padded (centred) to a square, resized to ``size`` x ``size``."""
    x0, y0, x1, y1 = (int(v) for v in box)
    patch = rgb[y0:y1, x0:x1]
    h, w = patch.shape[:2]
    side = max(h, w, 1)
    square = np.zeros((side, side, 3), dtype=np.uint8)
    oy, ox = (side - h) // 2, (side - w) // 2
    square[oy : oy + h, ox : ox + w] = patch
    interp = cv2.INTER_AREA if side > size else cv2.INTER_LINEAR
    return np.asarray(cv2.resize(square, (size, size), interpolation=interp), dtype=np.uint8)


def box_centre(image: CameraImage, box: Sequence[int], body: int | None) -> NDArray[np.float64]:
    """World point under the box's centre pixel.

    If that pixel does not show ``body`` (a ring-shaped or partly occluded object), the body's visible
    pixel nearest to the centre is used instead, so the centre lies on the object the box stands for.
    """
    x0, y0, x1, y1 = (int(v) for v in box)
    row, col = (y0 + y1 - 1) // 2, (x0 + x1 - 1) // 2
    if body is not None and image.segmentation[row, col] != body:
        rows, cols = np.nonzero(image.segmentation[y0:y1, x0:x1] == body)
        if rows.size:
            i = int(np.argmin((rows + y0 - row) ** 2 + (cols + x0 - col) ** 2))
            row, col = int(rows[i] + y0), int(cols[i] + x0)
    mask = np.zeros(image.depth.shape, dtype=bool)
    mask[row, col] = True
    depth = image.depth.copy()
    if depth[row, col] >= image.camera.far * 0.999:  # nothing hit: assume the table top
        depth[row, col] = image.camera.far * 0.998
    points, _ = deproject(depth, image.camera, mask)
    return points[0]


def detect(
    image: CameraImage,
    bodies: Sequence[int],
    crop_size: int = 64,
    source: str = "boxes",
    min_box: int = MIN_BOX,
    grid: int = 3,
) -> Detections:
    """Boxes, crops and 3D centres from one top-down render (see the module docstring for ``source``)."""
    if source not in CROP_SOURCES:
        raise ValueError(f"crop_source {source!r} is not one of {', '.join(CROP_SOURCES)}")
    if crop_size < 1:
        raise ValueError(f"crop_size must be >= 1, got {crop_size}")
    h, w = image.segmentation.shape
    if source == "boxes":
        boxes, ids = boxes_from_segmentation(image.segmentation, bodies, min_box)
    elif source == "image":
        boxes, ids = np.array([[0, 0, w, h]], dtype=np.int64), np.array([-1], dtype=np.int64)
    else:
        if grid < 1:
            raise ValueError(f"grid must be >= 1, got {grid}")
        xs, ys = np.linspace(0, w, grid + 1).astype(int), np.linspace(0, h, grid + 1).astype(int)
        boxes = np.array(
            [(xs[j], ys[i], xs[j + 1], ys[i + 1]) for i in range(grid) for j in range(grid)], dtype=np.int64
        )
        ids = np.full(len(boxes), -1, dtype=np.int64)
    crops = np.zeros((len(boxes), crop_size, crop_size, 3), dtype=np.uint8)
    positions = np.zeros((len(boxes), 3), dtype=np.float32)
    for i, (box, body) in enumerate(zip(boxes, ids, strict=True)):
        crops[i] = square_crop(image.rgb, box, crop_size)
        positions[i] = box_centre(image, box, int(body) if body >= 0 else None)
    return Detections(boxes, ids, crops, positions, source)


def box_grasp_map(
    detections: Detections,
    grasp_positions: NDArray[np.floating],
    image: CameraImage | None = None,
    radius: float = ASSIGNMENT_RADIUS,
    owners: NDArray[np.integer] | None = None,
) -> NDArray[np.int8]:
    """The (N, K) int8 box-grasp map for ``detections``.

    Object boxes: with ``owners`` (the body each grasp lies on, see
    :func:`~vlgrasp_env.grasping.assignment.grasp_owners`) a grasp belongs to its object's box; without,
    the distance rule (nearest box centre within ``radius``). The whole image owns every grasp; a grid tile
    owns the grasps that project into it (``image`` gives the camera for that).
    """
    grasps = np.asarray(grasp_positions, dtype=np.float64).reshape(-1, 3)
    n, k = len(detections), len(grasps)
    if detections.source == "boxes":
        if owners is None:
            return assign_grasps_to_boxes(detections.positions, grasps, radius).reshape(n, k)
        return assign_grasps_by_owner(detections.body_ids, owners, detections.positions, grasps, radius)
    if detections.source == "image":
        return np.ones((n, k), dtype=np.int8)
    if image is None:
        raise ValueError("a grid box-grasp map needs the image the tiles were cut from")
    out = np.zeros((n, k), dtype=np.int8)
    if k == 0:
        return out
    uv = image.camera.project(grasps)
    for i, (x0, y0, x1, y1) in enumerate(detections.boxes):
        inside = (
            (uv[:, 0] >= x0 - 0.5) & (uv[:, 0] < x1 - 0.5) & (uv[:, 1] >= y0 - 0.5) & (uv[:, 1] < y1 - 0.5)
        )
        out[i, inside & (out.sum(axis=0) == 0)] = 1
    return out
