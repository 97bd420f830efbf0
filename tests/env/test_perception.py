"""Perception: visible boxes, the small-box cut, square crops, 3D centres and the box-grasp map."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp_env import camera as cam
from vlgrasp_env import perception as per


def synthetic_image() -> cam.CameraImage:
    """A 224 x 224 top-down image with three 'objects' painted into the segmentation."""
    camera = cam.top_down_camera()
    seg = np.full((224, 224), -1, dtype=np.int32)
    seg[:, :] = 0  # table
    seg[20:60, 30:50] = 5  # 40 x 20 px: kept
    seg[100:110, 100:160] = 6  # 10 px tall: dropped
    seg[150:200, 150:200] = 7  # 50 x 50, with its centre covered by another body (occluder)
    seg[170:180, 170:180] = 8
    rgb = np.zeros((224, 224, 3), dtype=np.uint8)
    rgb[seg == 5] = (255, 0, 0)
    rgb[seg == 7] = (0, 255, 0)
    depth = np.full((224, 224), 1.0, dtype=np.float32)  # the table top, 1 m below the camera
    depth[seg == 5] = 0.95
    return cam.CameraImage(camera, rgb, depth, seg)


def test_boxes_are_visible_extents_and_small_ones_are_dropped() -> None:
    image = synthetic_image()
    boxes, ids = per.boxes_from_segmentation(image.segmentation, [5, 6, 7, 9])
    assert ids.tolist() == [5, 7]
    assert boxes[0].tolist() == [30, 20, 50, 60]
    boxes, ids = per.boxes_from_segmentation(image.segmentation, [6], min_box=5)
    assert ids.tolist() == [6]


def test_square_crop_pads_and_resizes() -> None:
    image = synthetic_image()
    crop = per.square_crop(image.rgb, (30, 20, 50, 60), 64)
    assert crop.shape == (64, 64, 3) and crop.dtype == np.uint8
    assert crop[32, 32, 0] == 255  # the object in the middle
    assert crop[32, 2].sum() == 0 and crop[32, 61].sum() == 0  # zero padding left and right


def test_box_centre_uses_depth_and_falls_back_to_the_objects_own_pixel() -> None:
    image = synthetic_image()
    centre = per.box_centre(image, (30, 20, 50, 60), 5)
    assert centre[2] == pytest.approx(1.0 - 0.95, abs=1e-4)  # camera 1 m above the table
    uv = image.camera.project(centre[None])[0]
    assert 30 <= uv[0] < 50 and 20 <= uv[1] < 60
    occluded = per.box_centre(image, (150, 150, 200, 200), 7)
    col, row = np.round(image.camera.project(occluded[None])[0]).astype(int)
    assert image.segmentation[row, col] == 7


def test_detect_sources() -> None:
    image = synthetic_image()
    det = per.detect(image, [5, 6, 7], crop_size=32)
    assert len(det) == 2 and det.crops.shape == (2, 32, 32, 3) and det.positions.dtype == np.float32
    assert len(per.detect(image, [5], source="image")) == 1
    grid = per.detect(image, [5], source="grid", grid=4)
    assert len(grid) == 16 and (grid.body_ids == -1).all()
    with pytest.raises(ValueError, match="crop_source"):
        per.detect(image, [5], source="pixels")


def test_object_boxes_own_the_grasps_that_lie_on_their_object() -> None:
    image = synthetic_image()
    det = per.detect(image, [5, 6, 7])  # body 6 is too thin for a box
    grasps = np.array([[0.5, 0.0, 0.02], [0.52, 0.0, 0.02], [0.6, 0.0, 0.02]])
    # the owner decides, not the distance: grasp 0 lies on body 7, grasp 1 on body 6 (no box),
    # grasp 2 on no known object (the distance rule: nearest box centre within 5 cm, here none)
    owners = np.array([7, 6, -1])
    m = per.box_grasp_map(det, grasps, image, owners=owners)
    assert m.dtype == np.int8 and m.shape == (2, 3)
    assert m[:, 0].tolist() == [0, 1] and not m[:, 1].any()
    assert m[:, 2].tolist() == per.box_grasp_map(det, grasps[2:], image)[:, 0].tolist()


def test_grid_map_puts_each_grasp_in_the_tile_it_projects_into() -> None:
    image = synthetic_image()
    grid = per.detect(image, [], source="grid", grid=2)
    grasps = np.array([[0.65, 0.15, 0.02], [0.35, -0.15, 0.02]])
    m = per.box_grasp_map(grid, grasps, image)
    assert m.sum(axis=0).tolist() == [1, 1]
    for k, g in enumerate(grasps):
        col, row = image.camera.project(g[None])[0]
        x0, y0, x1, y1 = grid.boxes[int(np.argmax(m[:, k]))]
        assert x0 - 0.5 <= col < x1 and y0 - 0.5 <= row < y1
