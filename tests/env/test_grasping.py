"""Grasp candidates: frame properties, workspace bounds, empty/NaN clouds, determinism, box assignment."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from vlgrasp_env import camera as cam
from vlgrasp_env.grasping import (
    AntipodalGraspProposer,
    GraspProposer,
    GraspSet,
    PointCloud,
    assign_grasps_by_owner,
    assign_grasps_to_boxes,
    grasp_owners,
)
from vlgrasp_env.robots import FloatingGripper
from vlgrasp_env.sim import Sim
from vlgrasp_env.workspace import DEFAULT_WORKSPACE


@dataclass
class World:
    sim: Sim
    client: int
    bodies: list[int]
    cloud: PointCloud


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    """A table with a box, a cylinder and a sphere, seen by the env's cameras."""
    sim = Sim()
    c = sim.client
    table = p.createCollisionShape(p.GEOM_BOX, halfExtents=(0.35, 0.36, 0.025), physicsClientId=c)
    p.createMultiBody(0, table, -1, (0.5, 0.0, -0.025), physicsClientId=c)
    shapes = [
        (p.GEOM_BOX, {"halfExtents": (0.02, 0.035, 0.025)}, (0.42, -0.1, 0.025)),
        (p.GEOM_CYLINDER, {"radius": 0.025, "height": 0.08}, (0.55, 0.05, 0.04)),
        (p.GEOM_SPHERE, {"radius": 0.03}, (0.62, -0.12, 0.03)),
    ]
    bodies = []
    for geom, kwargs, pos in shapes:
        col = p.createCollisionShape(geom, physicsClientId=c, **kwargs)
        vis = p.createVisualShape(
            geom, physicsClientId=c, **{k.replace("height", "length"): v for k, v in kwargs.items()}
        )
        body = p.createMultiBody(0.15, col, vis, pos, physicsClientId=c)
        p.changeDynamics(body, -1, lateralFriction=0.7, physicsClientId=c)
        bodies.append(body)
    for _ in range(40):
        p.stepSimulation(physicsClientId=c)
    cameras = [cam.top_down_camera(DEFAULT_WORKSPACE), *cam.oblique_cameras(DEFAULT_WORKSPACE)]
    images = [cam.render(camera, sim, rgb=False) for camera in cameras]
    cloud = cam.point_cloud_from_images(images, DEFAULT_WORKSPACE, only_bodies=bodies)
    yield World(sim, c, bodies, cloud)
    p.disconnect(c)


@pytest.fixture(scope="module")
def proposer() -> AntipodalGraspProposer:
    return AntipodalGraspProposer(max_grasps=60, seed=0)


@pytest.fixture(scope="module")
def grasps(world: World, proposer: AntipodalGraspProposer) -> GraspSet:
    return proposer.propose(world.cloud)


def test_the_proposer_implements_the_protocol(proposer: AntipodalGraspProposer) -> None:
    assert isinstance(proposer, GraspProposer)


def test_frames_are_right_handed_and_orthonormal(grasps: GraspSet) -> None:
    assert len(grasps) > 0
    np.testing.assert_allclose(np.linalg.norm(grasps.quaternions, axis=1), 1.0, atol=1e-9)
    rot = Rotation.from_quat(grasps.quaternions).as_matrix()
    eye = np.broadcast_to(np.eye(3), rot.shape)
    np.testing.assert_allclose(np.einsum("kji,kjl->kil", rot, rot), eye, atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-9)
    x, y, z = rot[:, :, 0], rot[:, :, 1], rot[:, :, 2]
    np.testing.assert_allclose(np.cross(z, x), y, atol=1e-9)


def test_approaches_come_from_above(grasps: GraspSet) -> None:
    approach = Rotation.from_quat(grasps.quaternions).as_matrix()[:, :, 2]
    assert np.all(approach[:, 2] < 0.0)  # every approach points downwards
    assert np.median(approach[:, 2]) < -0.95  # and most come straight down


def test_candidates_lie_in_the_workspace_and_fit_the_stroke(grasps: GraspSet) -> None:
    assert DEFAULT_WORKSPACE.contains(grasps.positions).all()
    assert np.all((grasps.widths > 0.0) & (grasps.widths <= 0.085))
    assert np.all(np.isfinite(grasps.poses))
    assert np.all(np.diff(grasps.scores[: len(grasps)]) <= 1.0)  # scores are numbers in (0, 1]
    assert np.all((grasps.scores > 0.0) & (grasps.scores <= 1.0))


def test_every_object_gets_candidates(world: World, grasps: GraspSet) -> None:
    from scipy.spatial import cKDTree

    _, nearest = cKDTree(world.cloud.points).query(grasps.positions)
    assert world.cloud.object_ids is not None
    owners = set(world.cloud.object_ids[nearest].tolist())
    assert owners == set(world.bodies)


def test_at_most_max_grasps_and_deterministic(world: World) -> None:
    few = AntipodalGraspProposer(max_grasps=5, seed=3)
    first, second = few.propose(world.cloud), few.propose(world.cloud)
    assert len(first) == 5
    np.testing.assert_array_equal(first.poses, second.poses)
    rng_a, rng_b = np.random.default_rng(11), np.random.default_rng(11)
    np.testing.assert_array_equal(
        few.propose(world.cloud, rng=rng_a).poses, few.propose(world.cloud, rng=rng_b).poses
    )


def test_an_empty_cloud_gives_zero_grasps(proposer: AntipodalGraspProposer) -> None:
    empty = proposer.propose(PointCloud(np.zeros((0, 3))))
    assert len(empty) == 0 and empty.poses.shape == (0, 7)
    outside = proposer.propose(PointCloud(np.full((50, 3), 5.0)))
    assert len(outside) == 0


def test_nan_points_are_removed_not_propagated(world: World, proposer: AntipodalGraspProposer) -> None:
    pts = world.cloud.points.copy()
    rng = np.random.default_rng(0)
    noisy = np.concatenate([pts, np.full((40, 3), np.nan), np.array([[np.inf, 0.0, 0.1]])])
    ids = np.concatenate([world.cloud.object_ids, np.zeros(41, dtype=np.int64)])
    perm = rng.permutation(len(noisy))
    cloud = PointCloud(noisy[perm], None, ids[perm], world.cloud.viewpoints)
    result = proposer.propose(cloud)
    assert len(result) > 0
    assert np.all(np.isfinite(result.poses)) and np.all(np.isfinite(result.widths))
    all_nan = proposer.propose(PointCloud(np.full((30, 3), np.nan)))
    assert len(all_nan) == 0


def test_the_best_candidate_lifts_an_object(world: World, grasps: GraspSet) -> None:
    robot = FloatingGripper(world.sim)
    state = p.saveState(physicsClientId=world.client)
    try:
        lifted = 0
        for k in range(3):
            p.restoreState(stateId=state, physicsClientId=world.client)
            outcome = robot.execute_grasp(
                grasps.positions[k], grasps.quaternions[k], float(grasps.widths[k]), world.bodies
            )
            lifted += outcome.grasped_body is not None
            robot.reset()
        assert lifted >= 2
    finally:
        p.restoreState(stateId=state, physicsClientId=world.client)
        robot.remove()


def test_assignment_picks_the_nearest_box_within_the_radius() -> None:
    boxes = np.array([[0.5, 0.0, 0.0], [0.5, 0.0625, 0.0]])  # binary-exact, so the tie is exact
    grasps = np.array(
        [
            [0.5, 0.01, 0.0],  # box 0
            [0.5, 0.05, 0.0],  # box 1 (nearer than box 0)
            [0.5, 0.03125, 0.0],  # equidistant: the lower index
            [0.5, 0.2, 0.0],  # too far from both
            [0.5, -0.0499, 0.0],  # just inside the radius of box 0
        ]
    )
    m = assign_grasps_to_boxes(boxes, grasps, radius=0.05)
    assert m.dtype == np.int8 and m.shape == (2, 5)
    np.testing.assert_array_equal(m, [[1, 0, 1, 0, 1], [0, 1, 0, 0, 0]])
    assert np.all(m.sum(axis=0) <= 1)


def test_assignment_handles_empty_inputs_and_rejects_nans() -> None:
    assert assign_grasps_to_boxes(np.zeros((0, 3)), np.zeros((4, 3))).shape == (0, 4)
    assert assign_grasps_to_boxes(np.zeros((3, 3)), np.zeros((0, 3))).shape == (3, 0)
    with pytest.raises(ValueError, match="grasp_positions"):
        assign_grasps_to_boxes(np.zeros((1, 3)), np.array([[np.nan, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="radius"):
        assign_grasps_to_boxes(np.zeros((1, 3)), np.zeros((1, 3)), radius=-1.0)


def test_owner_is_the_object_of_the_nearest_cloud_point_within_the_radius() -> None:
    points = np.array([[0.5, 0.0, 0.03], [0.56, 0.0, 0.03]])
    ids = np.array([7, 9])
    grasps = np.array([[0.5, 0.0, 0.015], [0.545, 0.0, 0.02], [0.7, 0.0, 0.02]])
    np.testing.assert_array_equal(grasp_owners(points, ids, grasps, radius=0.02), [7, 9, -1])
    assert grasp_owners(np.zeros((0, 3)), np.zeros(0), grasps).tolist() == [-1, -1, -1]
    with pytest.raises(ValueError, match="object_ids"):
        grasp_owners(points, ids[:1], grasps)


def test_a_grasp_belongs_to_the_box_of_its_object_not_the_nearest_centre() -> None:
    centres = np.array([[0.5, 0.0, 0.0], [0.56, 0.0, 0.0]])
    bodies = np.array([7, 9])
    # grasp 0 lies nearer box 0's centre but on body 9 (the end of a long object); grasp 1 lies on a
    # hidden body (no box): neither box owns it; grasp 2 lies on no known object: the distance rule
    grasps = np.array([[0.51, 0.0, 0.0], [0.55, 0.0, 0.0], [0.57, 0.0, 0.0]])
    m = assign_grasps_by_owner(bodies, [9, 4, -1], centres, grasps)
    np.testing.assert_array_equal(m, [[0, 0, 0], [1, 0, 1]])
    with pytest.raises(ValueError, match="owners"):
        assign_grasps_by_owner(bodies, [9], centres, grasps)


def _vertical_frames(n: int, rng: np.random.Generator) -> np.ndarray:
    """Random frames with a straight-down approach and a horizontal closing axis."""
    yaw = rng.uniform(0.0, np.pi, n)
    x = np.c_[np.cos(yaw), np.sin(yaw), np.zeros(n)]
    z = np.tile([0.0, 0.0, -1.0], (n, 1))
    return np.stack([x, np.cross(z, x), z], axis=2)


def test_the_disc_lane_search_finds_the_same_points_as_the_full_transform(world: World) -> None:
    from scipy.spatial import cKDTree

    from vlgrasp_env.grasping import antipodal

    pts = world.cloud.points.astype(np.float32)
    nrm = np.tile(np.float32([0.0, 0.0, 1.0]), (len(pts), 1))
    rng = np.random.default_rng(3)
    origins = pts[rng.choice(len(pts), 12, replace=False)]
    rot = _vertical_frames(12, rng).astype(np.float32)
    dense = antipodal._lane_points(pts, nrm, origins, rot, 0.08)
    discs = antipodal._lane_points_vertical(cKDTree(pts[:, :2]), pts, nrm, origins, rot, 0.08)
    assert dense[2].sum() > 12  # the lanes are not empty
    np.testing.assert_array_equal(dense[2].sum(axis=1), discs[2].sum(axis=1))
    for k in range(12):
        a = np.sort(dense[0][k][dense[2][k]], axis=0)
        b = np.sort(discs[0][k][discs[2][k]], axis=0)
        np.testing.assert_allclose(a, b, atol=1e-5)


def test_the_collision_check_on_pairs_matches_the_check_on_every_point(world: World) -> None:
    from scipy.spatial import cKDTree

    from vlgrasp_env.grasping import antipodal

    proposer = AntipodalGraspProposer()
    geo = proposer.geometry
    pts = world.cloud.points.astype(np.float32)
    rng = np.random.default_rng(5)
    n = 40
    base = pts[rng.choice(len(pts), n)].astype(np.float64) + rng.uniform(-0.02, 0.08, (n, 3))
    frames = _vertical_frames(n, rng)
    index = rng.integers(0, len(geo.gaps), n)
    radius = float(np.hypot(*(antipodal.GRID_UPPER[:2] - antipodal.GRID_LOWER[:2]))) / 2 + 1e-3
    pairs = antipodal._ball_pairs(cKDTree(pts[:, :2]), base[:, :2], radius)
    every = geo.cloud_hits(index, pts, base, frames)
    assert every.any() and not every.all()  # the case tests both outcomes
    np.testing.assert_array_equal(every, geo.cloud_hits(index, pts, base, frames, pairs))


def _owners(cloud: PointCloud, grasps: GraspSet) -> set[int]:
    from scipy.spatial import cKDTree

    _, idx = cKDTree(cloud.points).query(grasps.positions)
    return set(np.asarray(cloud.object_ids)[idx].tolist())


def _without_segments(cloud: PointCloud) -> PointCloud:
    return PointCloud(cloud.points, cloud.normals, None, cloud.viewpoints)


def test_the_second_round_covers_places_the_first_left_bare(world: World) -> None:
    """With too few first-round samples some objects get nothing; the second round samples only there
    (on a cloud without segments, so the third round cannot step in)."""
    blind = _without_segments(world.cloud)
    first = AntipodalGraspProposer(num_samples=2, extra_samples=0, seed=1).propose(blind)
    both = AntipodalGraspProposer(num_samples=2, extra_samples=60, seed=1).propose(blind)
    assert len(_owners(world.cloud, first)) < len(world.bodies)
    assert _owners(world.cloud, both) == set(world.bodies)


def test_with_segments_an_object_still_bare_gets_contacts_of_its_own(world: World) -> None:
    """The third round: a cloud that carries segments leaves no object without a grasp the first two
    rounds missed; without segments it cannot know which object is bare."""
    few = {"num_samples": 2, "extra_samples": 0, "seed": 1}
    without = AntipodalGraspProposer(**few).propose(_without_segments(world.cloud))
    with_segments = AntipodalGraspProposer(**few).propose(world.cloud)
    assert len(_owners(world.cloud, without)) < len(world.bodies)
    assert _owners(world.cloud, with_segments) == set(world.bodies)


def test_with_segments_every_object_comes_before_any_second_grasp(world: World) -> None:
    grasps = AntipodalGraspProposer(max_grasps=len(world.bodies), seed=0).propose(world.cloud)
    assert _owners(world.cloud, grasps) == set(world.bodies)


def _tilted_frames(n: int, rng: np.random.Generator) -> np.ndarray:
    """Random proper rotations (any approach): the compiled checks must not assume a vertical one."""
    return Rotation.random(n, random_state=int(rng.integers(1 << 30))).as_matrix()


def _lane_sets(lanes: tuple[np.ndarray, np.ndarray, np.ndarray]) -> list[np.ndarray]:
    """Per candidate, its lane rows (local point and normal) in a canonical order."""
    local, nrm, mask = lanes
    rows = [np.c_[local[k][mask[k]], nrm[k][mask[k]]] for k in range(len(mask))]
    return [r[np.lexsort(r.T[::-1])] for r in rows]


def test_the_compiled_lane_searches_find_exactly_the_numpy_points(world: World) -> None:
    from scipy.spatial import cKDTree

    from vlgrasp_env.grasping import antipodal

    pts = world.cloud.points.astype(np.float32)
    rng = np.random.default_rng(11)
    nrm = rng.normal(size=pts.shape).astype(np.float32)
    origins = pts[rng.choice(len(pts), 20, replace=False)]
    vertical = _vertical_frames(20, rng).astype(np.float32)
    reference = antipodal._lane_points_vertical(cKDTree(pts[:, :2]), pts, nrm, origins, vertical, 0.081)
    grid = antipodal._Grid.build(pts, nrm)
    compiled = antipodal._lane_points_vertical_compiled(grid, origins, vertical, 0.081)
    assert reference[2].sum() > 20
    for a, b in zip(_lane_sets(reference), _lane_sets(compiled), strict=True):
        np.testing.assert_array_equal(a, b)  # bit for bit: the same float32 arithmetic
    tilted = _tilted_frames(20, rng).astype(np.float32)
    reference = antipodal._lane_points(pts, nrm, origins, tilted, 0.081)
    compiled = antipodal._lane_points_compiled(pts, nrm, origins, tilted, 0.081)
    assert reference[2].sum() > 20
    for a, b in zip(_lane_sets(reference), _lane_sets(compiled), strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("vertical", [True, False])
def test_the_compiled_collision_check_matches_the_numpy_check(world: World, vertical: bool) -> None:
    from vlgrasp_env.grasping import antipodal, kernels

    geo = AntipodalGraspProposer().geometry
    pts = world.cloud.points.astype(np.float32)
    rng = np.random.default_rng(7)
    n = 60
    base = pts[rng.choice(len(pts), n)].astype(np.float64) + rng.uniform(-0.02, 0.08, (n, 3))
    frames = _vertical_frames(n, rng) if vertical else _tilted_frames(n, rng)
    index = rng.integers(0, len(geo.gaps), n)
    radius = float(np.hypot(*(antipodal.GRID_UPPER[:2] - antipodal.GRID_LOWER[:2]))) / 2 + 1e-3
    expected = geo.cloud_hits(index, pts, base, frames)
    assert expected.any() and not expected.all()  # the case tests both outcomes
    got = kernels.swept_hits(
        index,
        pts,
        base.astype(np.float32),
        frames.astype(np.float32),
        geo.swept,
        antipodal.GRID_LOWER.astype(np.float32),
        antipodal.GRID_UPPER.astype(np.float32),
        np.float32(antipodal.GRID_RESOLUTION),
        not vertical,
        radius * radius if vertical else -1.0,
    )
    np.testing.assert_array_equal(expected, got)


@pytest.mark.parametrize("vertical", [True, False])
def test_the_compiled_fit_matches_the_numpy_fit(world: World, vertical: bool) -> None:
    from vlgrasp_env.grasping import antipodal

    proposer = AntipodalGraspProposer()
    prepared = proposer._prepare(world.cloud, DEFAULT_WORKSPACE)
    assert prepared is not None
    points, normals, _, _, table_z, _ = prepared
    pts, nrm = points.astype(np.float32), normals.astype(np.float32)
    rng = np.random.default_rng(5)
    at = points[rng.choice(len(points), 48, replace=False)]
    at[-8:, 0] += 0.3  # in the air beside the objects: nothing to fit
    frames = _vertical_frames(48, rng) if vertical else _tilted_frames(48, rng)
    rot = frames.astype(np.float32)
    for below_top in (0.016, 0.008):
        lanes = antipodal._lane_points(pts, nrm, at.astype(np.float32), rot, proposer.max_width)
        grid = antipodal._Grid.build(pts, nrm)
        buffers = antipodal._lane_buffers(grid, at.astype(np.float32), rot, proposer.max_width)
        expected = proposer._fit(at, frames, *lanes, table_z, below_top)
        got = proposer._fit_compiled(at, frames, *buffers, table_z, below_top)
        ok = expected[3]
        assert ok.sum() >= 5 and not ok.all()  # both outcomes are tested
        np.testing.assert_array_equal(got[3], ok)
        for a, b in zip(expected[:3], got[:3], strict=True):
            np.testing.assert_array_equal(a[ok], b[ok])  # bit for bit where the fit holds


def test_the_compiled_duplicate_check_keeps_what_the_numpy_check_keeps() -> None:
    from vlgrasp_env.fixed_order import half_turn_bins
    from vlgrasp_env.grasping import antipodal, kernels

    rng = np.random.default_rng(3)
    centre = rng.integers(0, 3, (64, 3)) * 0.01 + 0.005 + rng.uniform(-0.004, 0.004, (64, 3))
    yaw = rng.choice([0.1, 0.15, 1.2], 64)
    axis = np.c_[np.cos(yaw), np.sin(yaw), np.zeros(64)]
    quality = rng.choice([0.5, 0.85, 0.9, 1.0], 64)  # ties too
    ok = rng.random(64) < 0.8
    expected = antipodal._first_of_duplicates(centre, axis, quality, ok)
    bins = half_turn_bins(axis[:, 0], axis[:, 1], antipodal.DUPLICATE_AXIS_BIN_DEG)
    got = kernels.first_of_duplicates(centre, bins, quality, ok, antipodal.DUPLICATE_CELL)
    assert 5 < expected.sum() < ok.sum()  # some are dropped, some kept
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("vertical", [True, False])
def test_the_compiled_collision_path_frees_what_the_numpy_path_frees(world: World, vertical: bool) -> None:
    from vlgrasp_env.grasping import antipodal

    compiled, reference = AntipodalGraspProposer(), AntipodalGraspProposer(compiled=False)
    pts = world.cloud.points.astype(np.float32)
    rng = np.random.default_rng(8)
    n = 80
    centre = pts[rng.choice(len(pts), n)].astype(np.float64) + rng.uniform(-0.03, 0.03, (n, 3))
    frames = _vertical_frames(n, rng) if vertical else _tilted_frames(n, rng)
    width = rng.uniform(0.01, 0.08, n)
    table_z = float(DEFAULT_WORKSPACE.z[0])
    reach = (
        float(np.hypot(*(antipodal.GRID_UPPER[:2] - antipodal.GRID_LOWER[:2]))) / 2 + 1e-3
        if vertical
        else None
    )
    cells = antipodal._Grid.build(pts, cell=0.02) if vertical else None
    expected = reference._collision_free(pts, reach, centre, centre, frames, width, table_z)
    got = compiled._collision_free(pts, reach, centre, centre, frames, width, table_z, cells)
    assert expected.any() and not expected.all()
    np.testing.assert_array_equal(got, expected)


def test_the_compiled_proposer_gives_the_numpy_reference_candidates(world: World) -> None:
    compiled = AntipodalGraspProposer(seed=4).propose(world.cloud)
    reference = AntipodalGraspProposer(seed=4, compiled=False).propose(world.cloud)
    assert len(compiled) > 5
    np.testing.assert_array_equal(compiled.positions, reference.positions)
    np.testing.assert_array_equal(compiled.quaternions, reference.quaternions)
    np.testing.assert_array_equal(compiled.widths, reference.widths)
    np.testing.assert_array_equal(compiled.scores, reference.scores)


def test_diagnose_names_the_stage_at_which_an_object_has_no_grasp(world: World) -> None:
    proposer = AntipodalGraspProposer(seed=0)
    for body in world.bodies:  # every object here has grasps: none is missing for a reason
        assert proposer.diagnose(world.cloud, body) == "missed by sampling"
    assert proposer.diagnose(world.cloud, 999) == "not in the cloud"
    ids = np.asarray(world.cloud.object_ids)
    sliver = np.flatnonzero(ids == world.bodies[0])[:3]
    keep = np.r_[np.flatnonzero(ids != world.bodies[0]), sliver]
    cut = PointCloud(world.cloud.points[keep], None, ids[keep], world.cloud.viewpoints)
    assert proposer.diagnose(cut, world.bodies[0]) == "too few points"
    with pytest.raises(ValueError, match="segmented"):
        proposer.diagnose(_without_segments(world.cloud), world.bodies[0])


def test_packed_rows_give_the_unique_rows_of_numpy_in_its_order() -> None:
    from vlgrasp_env.grasping.antipodal import _packed_rows

    rng = np.random.default_rng(0)
    for keys in (
        rng.integers(-40, 40, (3000, 3)),
        rng.integers(0, 5, (50, 4)),
        np.array([[2**40, -(2**40)]] * 3),
    ):
        expected = np.unique(keys, axis=0, return_index=True, return_inverse=True, return_counts=True)[1:]
        packed = np.unique(_packed_rows(keys), return_index=True, return_inverse=True, return_counts=True)[1:]
        assert all(np.array_equal(np.ravel(a), np.ravel(b)) for a, b in zip(expected, packed, strict=True))
    wide = np.array([[0, 0], [2**40, 2**40], [-(2**40), 5]])  # spans that would overflow one int64
    assert np.array_equal(np.unique(_packed_rows(wide), return_inverse=True)[1].ravel(), [1, 2, 0])


def _box_top(size_x: float, size_y: float, z: float = 0.03, step: float = 0.006) -> np.ndarray:
    """The top face of a box centred on the origin, sampled like the proposer's downsampled cloud."""
    xs = np.arange(-size_x / 2, size_x / 2 + 1e-9, step)
    ys = np.arange(-size_y / 2, size_y / 2 + 1e-9, step)
    return np.array([[x, y, z] for x in xs for y in ys])


def _down_frame(degrees: float) -> np.ndarray:
    x = np.array([np.cos(np.radians(degrees)), np.sin(np.radians(degrees)), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return np.stack([x, np.cross(z, x), z], axis=1)


def test_the_outline_meets_a_grasp_across_a_box_square_and_one_across_a_corner_askew() -> None:
    from scipy.spatial import cKDTree

    from vlgrasp_env.grasping.antipodal import outline_angles

    points = _box_top(0.06, 0.042)
    tree = cKDTree(points)
    centres = np.array([[0.0, 0.0, 0.014], [0.02, 0.011, 0.014]])
    frames = np.stack([_down_frame(90.0), _down_frame(135.0)])
    angles = outline_angles(points, tree, None, centres, frames, np.array([0.045, 0.03]))
    np.testing.assert_allclose(angles[0], 0.0, atol=1.0)  # across the short side: both pads square
    assert angles[1].max() > 30.0  # across the corner: a pad meets a wall far outside the friction cone


def test_the_outline_gives_no_verdict_on_a_tilted_approach_or_without_points() -> None:
    from scipy.spatial import cKDTree

    from vlgrasp_env.grasping.antipodal import outline_angles

    points = _box_top(0.06, 0.042)
    tilted = _down_frame(90.0) @ Rotation.from_euler("x", 30, degrees=True).as_matrix()
    angles = outline_angles(
        points, cKDTree(points), None, np.array([[0.0, 0.0, 0.014]]), tilted[None], np.array([0.045])
    )
    assert np.isnan(angles).all()
    far = outline_angles(
        points, cKDTree(points), None, np.array([[1.0, 1.0, 0.014]]), _down_frame(0.0)[None], np.array([0.04])
    )
    assert np.isnan(far).all()


def test_a_corner_grasp_is_ranked_with_those_outside_the_friction_cone(world: World) -> None:
    cloud = world.cloud
    checked = AntipodalGraspProposer(seed=0).propose(cloud)
    unchecked = AntipodalGraspProposer(seed=0, outline_check=False).propose(cloud)
    # the check only ever lowers a score, to at most the out-of-cone score
    by_pose = {tuple(np.round(p, 6)): s for p, s in zip(unchecked.positions, unchecked.scores, strict=True)}
    for position, score in zip(checked.positions, checked.scores, strict=True):
        before = by_pose.get(tuple(np.round(position, 6)))
        if before is not None:
            assert score == before or score <= 0.25 + 1e-9
