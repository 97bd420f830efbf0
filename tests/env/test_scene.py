"""Scene building: static world, scattered and cluttered drops, bounded settling, fallen objects."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from vlgrasp_env.scene import Pose, Scene
from vlgrasp_env.sim import Sim

COLOURS = [(0.9, 0.1, 0.1), (0.1, 0.7, 0.2), (0.1, 0.3, 0.9), (0.9, 0.8, 0.1), (0.6, 0.2, 0.7)]


@dataclass(frozen=True)
class BoxSpec:
    name: str
    extents: tuple[float, float, float]


class BoxCatalog:
    """A stand-in catalog of coloured boxes, written as URDF files into a folder."""

    def __init__(self, folder: Path, count: int = 10) -> None:
        self.folder = folder
        self.specs: dict[str, BoxSpec] = {}
        for i in range(count):
            ex = (0.04 + 0.01 * (i % 3), 0.05 + 0.01 * (i % 4), 0.04 + 0.015 * (i % 2))
            name = f"box{i}"
            self.specs[name] = BoxSpec(name, ex)
            r, g, b = COLOURS[i % len(COLOURS)]
            size = " ".join(f"{e:.4f}" for e in ex)
            (folder / f"{name}.urdf").write_text(
                f'<robot name="{name}"><link name="base"><inertial><mass value="0.1"/>'
                '<inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>'
                f'<visual><geometry><box size="{size}"/></geometry><material name="c">'
                f'<color rgba="{r} {g} {b} 1"/></material></visual>'
                f'<collision><geometry><box size="{size}"/></geometry></collision>'
                "</link></robot>"
            )

    def __getitem__(self, name: str) -> BoxSpec:
        return self.specs[name]

    def __contains__(self, name: object) -> bool:
        return name in self.specs

    def names(self, split: str | None = None) -> list[str]:
        return list(self.specs)

    def urdf_path(self, name: str) -> Path:
        return self.folder / f"{name}.urdf"


@pytest.fixture()
def box_catalog(tmp_path: Path) -> BoxCatalog:
    return BoxCatalog(tmp_path)


@pytest.fixture()
def scene(box_catalog: BoxCatalog) -> Iterator[Scene]:
    sim = Sim()
    yield Scene(sim, box_catalog)
    sim.close()


def test_static_world_has_table_top_at_zero(scene: Scene) -> None:
    lo, hi = pb.getAABB(scene.table, physicsClientId=scene.sim.client)
    assert hi[2] == pytest.approx(0.0, abs=1e-3)
    ws = scene.workspace
    assert lo[0] < ws.x[0] and hi[0] > ws.x[1] and lo[1] < ws.y[0] and hi[1] > ws.y[1]


def test_scattered_drop_settles_on_the_table(scene: Scene, box_catalog: BoxCatalog) -> None:
    names = box_catalog.names()[:8]
    scene.drop_scattered(names, np.random.default_rng(0))
    assert len(scene.objects) == 8
    assert scene.settle(max_steps=16).settled
    for _, pose in scene.poses():
        assert 0.0 < pose.z < 0.1


def test_cluttered_drop_piles_objects_close_together(scene: Scene, box_catalog: BoxCatalog) -> None:
    names = (box_catalog.names() * 2)[:15]
    scene.drop_cluttered(names, np.random.default_rng(1))
    scene.remove_fallen()
    pos = np.array([p.position for _, p in scene.poses()])
    assert len(pos) >= 12
    dist = np.linalg.norm(pos[:, :2] - np.median(pos[:, :2], axis=0), axis=1)
    assert np.mean(dist < 0.15) >= 0.7, dist  # most of them stay in one pile
    # piled: touching pairs exist
    client = scene.sim.client
    touching = sum(
        bool(pb.getContactPoints(a, b, physicsClientId=client))
        for i, a in enumerate(scene.bodies)
        for b in scene.bodies[i + 1 :]
    )
    assert touching >= 5


def test_settle_is_bounded(scene: Scene, box_catalog: BoxCatalog) -> None:
    scene.add_object("box0", Pose(0.5, 0.0, 0.3))
    result = scene.settle(max_steps=20)
    assert result.steps == 20 and not result.settled


def test_objects_off_the_table_are_removed(scene: Scene) -> None:
    inside = scene.add_object("box0", Pose(0.5, 0.0, 0.03))
    scene.add_object("box1", Pose(1.2, 0.0, 0.3))  # beyond the table: falls to the floor
    scene.settle(max_steps=240)
    gone = scene.remove_fallen()
    assert [g.name for g in gone] == ["box1"]
    assert scene.objects == [inside]


def test_sequential_placement_reproduces_a_pile(scene: Scene, box_catalog: BoxCatalog) -> None:
    scene.drop_cluttered(box_catalog.names()[:6], np.random.default_rng(3))
    scene.remove_fallen()
    before = sorted(scene.poses(), key=lambda item: item[1].z)
    scene.clear()
    scene.place_sequentially(before)
    after = {name: pose for name, pose in scene.poses()}
    for name, pose in before:
        assert np.linalg.norm(np.subtract(after[name].position, pose.position)) < 0.03


def test_settled_objects_sleep_and_wake_when_touched(scene: Scene, box_catalog: BoxCatalog) -> None:
    scene.add_object("box0", Pose(0.5, 0.0, 0.03))
    assert scene.settle().settled
    resting = scene.poses()[0][1].position
    scene.sim.step(60)  # asleep: nothing drifts
    assert scene.poses()[0][1].position == resting
    # a box dropped onto it wakes it: it is pushed into the table and moves a little
    scene.add_object("box3", Pose(0.515, 0.0, 0.12, 0.3, 0.2, 0.0))
    scene.settle(max_steps=240)
    assert scene.poses()[0][1].position != resting
