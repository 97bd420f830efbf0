"""Box crops for encoder pretraining and evaluation, rendered the way the env's box extraction makes them.

Scenes are built with the env's own parts (``Scene`` drops, the top-down ``Camera``, ``perception.detect``),
so a crop here is exactly a crop in an observation: what is visible of the object, occluders and all,
square-padded and resized. Going through the parts rather than ``env.reset`` skips the grasp proposal,
which the encoder does not need and which costs more than the rest of a reset.

Each crop keeps the catalog name of the object it was cut for, which is what pairs it with the texts the
object satisfies. A dataset is cached as one ``.npz`` next to a JSON description of how it was made.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from vlgrasp_env.atomic import atomic_path

LAYOUTS = ("scattered", "cluttered")


@dataclass(frozen=True)
class SceneCrops:
    """The boxes of one rendered scene: crops (N, S, S, 3), object names (N,), 3D box centres (N, 3)."""

    seed: int
    layout: str
    crops: NDArray[np.uint8]
    names: tuple[str, ...]
    positions: NDArray[np.float32]


@dataclass(frozen=True)
class CropDataset:
    """Many scenes' crops, flattened: ``crops[i]`` shows object ``names[i]`` in scene ``scene_ids[i]``."""

    crops: NDArray[np.uint8]
    names: NDArray[np.str_]
    scene_ids: NDArray[np.int64]
    layouts: NDArray[np.str_]
    info: dict[str, Any]

    def __len__(self) -> int:
        return int(self.crops.shape[0])

    @staticmethod
    def from_scenes(scenes: Sequence[SceneCrops], info: dict[str, Any]) -> CropDataset:
        size = int(info.get("crop_size", 64))
        crops = [s.crops for s in scenes if len(s.names)]
        return CropDataset(
            crops=np.concatenate(crops) if crops else np.zeros((0, size, size, 3), np.uint8),
            names=np.array([n for s in scenes for n in s.names], dtype=np.str_),
            scene_ids=np.array([s.seed for s in scenes for _ in s.names], dtype=np.int64),
            layouts=np.array([s.layout for s in scenes for _ in s.names], dtype=np.str_),
            info=dict(info),
        )

    @staticmethod
    def concat(parts: Sequence[CropDataset]) -> CropDataset:
        """One dataset of several (scene ids stay as they were: the seed ranges never overlap)."""
        info = dict(parts[0].info)
        info["parts"] = [p.info for p in parts]
        info["num_scenes"] = sum(int(p.info.get("num_scenes", 0)) for p in parts)
        return CropDataset(
            crops=np.concatenate([p.crops for p in parts]),
            names=np.concatenate([p.names for p in parts]),
            scene_ids=np.concatenate([p.scene_ids for p in parts]),
            layouts=np.concatenate([p.layouts for p in parts]),
            info=info,
        )

    def save(self, path: str | Path) -> Path:
        """Write atomically (temp file, then ``os.replace``)."""
        target = Path(path)
        with atomic_path(target, suffix=".npz") as temp:
            np.savez_compressed(
                temp,
                crops=self.crops,
                names=self.names,
                scene_ids=self.scene_ids,
                layouts=self.layouts,
                info=np.array(json.dumps(self.info, sort_keys=True)),
            )
        return target

    @staticmethod
    def load(path: str | Path) -> CropDataset:
        source = Path(path)
        if not source.is_file():
            raise FileNotFoundError(f"crop dataset not found: {source}")
        try:
            with np.load(source, allow_pickle=False) as data:
                dataset = CropDataset(
                    crops=data["crops"],
                    names=data["names"],
                    scene_ids=data["scene_ids"],
                    layouts=data["layouts"],
                    info=json.loads(str(data["info"])),
                )
        except (OSError, KeyError, ValueError) as error:
            raise ValueError(f"{source}: not a readable crop dataset ({error})") from error
        n = len(dataset.crops)
        if not (len(dataset.names) == len(dataset.scene_ids) == len(dataset.layouts) == n):
            raise ValueError(f"{source}: crops, names, scene_ids and layouts differ in length")
        return dataset


class SceneRenderer:
    """Drops objects, renders the top-down view and cuts the boxes, reusing one PyBullet client."""

    def __init__(self, catalog: Any = None, crop_size: int = 64, image_size: int = 224) -> None:
        from vlgrasp_env.objects import ObjectCatalog
        from vlgrasp_env.world import World

        self.catalog: Any = catalog if catalog is not None else ObjectCatalog.default()
        self.crop_size = crop_size
        self.world = World(self.catalog, top_view_size=image_size)
        self.sim = self.world.sim
        self.scene = self.world.build_scene(fresh=False)
        self.camera = self.world.top_camera

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> SceneRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def render(self, seed: int, names: Sequence[str], layout: str) -> SceneCrops:
        """Drop ``names`` (scattered or cluttered, poses from ``seed``), render, and cut one crop per box."""
        from vlgrasp_env.camera import render
        from vlgrasp_env.perception import detect

        if layout not in LAYOUTS:
            raise ValueError(f"layout {layout!r} is not one of {LAYOUTS}")
        rng = np.random.default_rng(seed)
        self.scene.clear()
        self.world.drop(names, rng, cast(Any, layout))  # as the env drops them
        image = render(self.camera, self.sim)
        detections = detect(image, self.scene.bodies, crop_size=self.crop_size)
        by_body = {obj.body: obj.name for obj in self.scene.objects}
        box_names = tuple(by_body[int(b)] for b in detections.body_ids)
        return SceneCrops(seed, layout, detections.crops, box_names, detections.positions)


def choose_objects(
    rng: np.random.Generator, pool: Sequence[str], n: int, required: Sequence[str] = ()
) -> list[str]:
    """``n`` names: ``required`` first, the rest from ``pool`` without repeats while the pool lasts."""
    chosen = list(required)
    rest = [name for name in pool if name not in chosen]
    k = max(0, n - len(chosen))
    if k <= len(rest):
        chosen += [rest[int(i)] for i in rng.choice(len(rest), size=k, replace=False)]
    else:
        chosen += rest + [pool[int(i)] for i in rng.integers(len(pool), size=k - len(rest))]
    order = rng.permutation(len(chosen))
    return [chosen[int(i)] for i in order]


def scene_plan(
    seeds: Sequence[int], pool: Sequence[str], layouts: Sequence[str] = LAYOUTS
) -> Iterator[tuple[int, list[str], str]]:
    """(seed, object names, layout) per scene; the layout alternates, the objects come from the seed.

    A scene holds as many objects as the env's stage with that layout (:data:`vlgrasp_env.task.STAGES`).
    """
    from vlgrasp_env.task import objects_per_layout

    per_layout = objects_per_layout()
    for i, seed in enumerate(seeds):
        layout = layouts[i % len(layouts)]
        rng = np.random.default_rng([seed, 7])
        yield seed, choose_objects(rng, pool, per_layout[layout]), layout


def _scene_kind(catalog: Any, split: str) -> str:
    source = getattr(catalog, "source", "procedural")
    return split if source == "procedural" else str(source)


def generate(
    seeds: Sequence[int],
    split: str = "seen",
    crop_size: int = 64,
    catalog: Any = None,
    progress: bool = True,
) -> CropDataset:
    """Render one scene per seed with objects of ``split`` (alternating scattered / cluttered)."""
    from tqdm import tqdm

    from vlgrasp_env.objects import ObjectCatalog

    catalog = catalog if catalog is not None else ObjectCatalog.default()
    pool = catalog.names(split)
    if not pool:
        raise ValueError(f"the catalog has no objects in split {split!r}")
    scenes: list[SceneCrops] = []
    start = time.monotonic()
    with SceneRenderer(catalog, crop_size=crop_size) as renderer:
        plan = list(scene_plan(seeds, pool))
        for seed, names, layout in tqdm(
            plan, desc=f"rendering {_scene_kind(catalog, split)} scenes", unit="scene", disable=not progress
        ):
            scenes.append(renderer.render(seed, names, layout))
    info = {
        "split": split,
        "crop_size": crop_size,
        "seeds": [int(seeds[0]), int(seeds[-1]) + 1] if len(seeds) else [],
        "num_scenes": len(seeds),
        "catalog": getattr(catalog, "source", "custom"),
        "objects": sorted(pool),
        "render_minutes": (time.monotonic() - start) / 60,
    }
    return CropDataset.from_scenes(scenes, info)
