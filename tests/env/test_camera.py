"""Camera geometry: renders deproject onto the surfaces that were rendered."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pybullet as pb
import pytest

from vlgrasp_env import camera as cam
from vlgrasp_env.sim import Sim

HALF = (0.02, 0.03, 0.025)


@pytest.fixture()
def scene() -> Iterator[tuple[Sim, int, list[int], list[tuple[float, float, float]]]]:
    sim = Sim()
    client = sim.client
    plane = pb.createMultiBody(
        0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client), physicsClientId=client
    )
    centres = [(0.40, -0.10, HALF[2]), (0.60, 0.12, HALF[2]), (0.50, 0.0, HALF[2])]
    bodies = []
    for centre in centres:
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=HALF, physicsClientId=client)
        vis = pb.createVisualShape(
            pb.GEOM_BOX, halfExtents=HALF, rgbaColor=[0.8, 0.2, 0.2, 1], physicsClientId=client
        )
        bodies.append(pb.createMultiBody(0.1, col, vis, centre, physicsClientId=client))
    yield sim, plane, bodies, centres
    sim.close()


def test_depth_buffer_conversion_hits_near_and_far() -> None:
    depth = cam.depth_buffer_to_metric(np.array([0.0, 1.0]), near=0.1, far=2.0)
    np.testing.assert_allclose(depth, [0.1, 2.0], rtol=1e-6)


def test_intrinsics_and_extrinsics_are_consistent() -> None:
    camera = cam.top_down_camera()
    k = camera.intrinsics
    assert k[0, 0] == pytest.approx(k[1, 1]) and k[0, 2] == camera.width / 2
    pose = camera.extrinsics
    np.testing.assert_allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(pose[:3, 2], [0, 0, -1], atol=1e-12)  # looks straight down
    # the workspace centre lands in the image centre
    uv = camera.project(np.array([[0.5, 0.0, 0.0]]))
    np.testing.assert_allclose(uv[0], [camera.width / 2 - 0.5, camera.height / 2 - 0.5], atol=1e-6)


@pytest.mark.parametrize("which", ["top", "oblique"])
def test_deprojected_points_lie_on_the_rendered_box(scene, which: str) -> None:
    sim, _, bodies, centres = scene
    cameras = [cam.top_down_camera()] if which == "top" else cam.oblique_cameras()
    for camera in cameras:
        image = cam.render(camera, sim)
        assert image.rgb.shape == (camera.height, camera.width, 3) and image.rgb.dtype == np.uint8
        for body, centre in zip(bodies, centres, strict=True):
            points, _ = cam.deproject(image.depth, camera, image.segmentation == body)
            assert len(points) > 20, f"{camera.name} sees too little of body {body}"
            offset = np.abs(points - np.array(centre))
            # within the box (plus one pixel-ish of slack), i.e. on its surface
            assert np.all(offset <= np.array(HALF) + 0.004), f"{camera.name}: {offset.max(axis=0)}"


def test_project_inverts_deproject(scene) -> None:
    sim, _, bodies, _ = scene
    camera = cam.oblique_cameras()[0]
    image = cam.render(camera, sim)
    points, flat = cam.deproject(image.depth, camera, image.segmentation == bodies[0])
    rows, cols = np.divmod(flat, camera.width)
    np.testing.assert_allclose(camera.project(points), np.stack([cols, rows], axis=1), atol=1e-6)


def test_fused_cloud_removes_table_and_labels_points(scene) -> None:
    sim, plane, bodies, _ = scene
    cameras = [cam.top_down_camera(), *cam.oblique_cameras()]
    cloud = cam.fused_point_cloud(cameras, sim, exclude_bodies=[plane])
    assert cloud.object_ids is not None and cloud.viewpoints is not None
    assert set(np.unique(cloud.object_ids)) == set(bodies)
    assert cloud.points[:, 2].min() > 0.0
    assert cloud.viewpoints.shape == (3, 3)


def test_bad_camera_is_rejected() -> None:
    with pytest.raises(ValueError, match="near < far"):
        cam.Camera(10, 10, 40.0, (0, 0, 1), (0, 0, 0), up=(1, 0, 0), near=1.0, far=0.5)
    with pytest.raises(ValueError, match="collinear"):
        cam.Camera(10, 10, 40.0, (0, 0, 1), (0, 0, 0), up=(0, 0, 1))
