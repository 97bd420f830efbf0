"""Contact sheet of the catalog: every object rendered on a table with its name, for people to check.

Each object is loaded in its rest pose on a grey table and rendered with PyBullet's TinyRenderer from an
oblique camera above the table, like the environment's views, framed to the object's size.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from vlgrasp_env.objects.catalog import ObjectCatalog
from vlgrasp_env.sim import Sim

TABLE_RGBA = (0.62, 0.6, 0.57, 1.0)


def _table(sim: Sim) -> int:
    bullet = sim.bullet
    shape = bullet.createCollisionShape(bullet.GEOM_BOX, halfExtents=[0.5, 0.5, 0.01])
    visual = bullet.createVisualShape(bullet.GEOM_BOX, halfExtents=[0.5, 0.5, 0.01], rgbaColor=TABLE_RGBA)
    return bullet.createMultiBody(0, shape, visual, basePosition=[0, 0, -0.01])


def render_object(
    catalog: ObjectCatalog,
    name: str,
    sim: Sim,
    size: int = 160,
    pitch_deg: float = -55.0,
    yaw_deg: float = 30.0,
) -> NDArray[np.uint8]:
    """RGB image (size, size, 3) of one object resting at the origin."""
    spec = catalog[name]
    bullet = sim.bullet
    body = bullet.loadURDF(str(catalog.urdf_path(name)), [0, 0, spec.extents[2] / 2 + 0.0005])
    try:
        radius = 0.5 * float(np.linalg.norm(spec.extents))
        fov = 40.0
        distance = 1.15 * radius / math.tan(math.radians(fov / 2))
        view = bullet.computeViewMatrixFromYawPitchRoll(
            [0, 0, spec.extents[2] / 2], distance, yaw_deg, pitch_deg, 0, 2
        )
        proj = bullet.computeProjectionMatrixFOV(fov, 1.0, 0.01, 5.0)
        _, _, rgba, _, _ = bullet.getCameraImage(
            size,
            size,
            view,
            proj,
            renderer=bullet.ER_TINY_RENDERER,
            lightDirection=[0.4, -0.6, 1.0],
            shadow=0,
        )
    finally:
        bullet.removeBody(body)
    return np.asarray(rgba, dtype=np.uint8).reshape(size, size, 4)[:, :, :3]


def contact_sheet(
    catalog: ObjectCatalog,
    names: Sequence[str] | None = None,
    tile: int = 160,
    columns: int = 10,
    progress: bool = False,
) -> NDArray[np.uint8]:
    """A grid of tiles, one per object, each with the object's name and split under it."""
    import cv2

    names = list(names) if names is not None else catalog.names()
    caption = 22
    rows = math.ceil(len(names) / columns)
    sheet = np.full((rows * (tile + caption), columns * tile, 3), 255, dtype=np.uint8)
    sim = Sim()
    try:
        _table(sim)
        iterator = names
        if progress:
            from tqdm import tqdm

            iterator = tqdm(names, desc="rendering", unit="obj")
        for k, name in enumerate(iterator):
            r, c = divmod(k, columns)
            y, x = r * (tile + caption), c * tile
            sheet[y : y + tile, x : x + tile] = render_object(catalog, name, sim, tile)
            label = name if catalog[name].split == "seen" else f"{name} (U)"
            scale = 0.42 if len(label) < 20 else 0.34
            (w, _), _ = cv2.getTextSize(label, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
            cv2.putText(
                sheet,
                label,
                (x + max(2, (tile - w) // 2), y + tile + 15),
                cv2.FONT_HERSHEY_SIMPLEX,
                scale,
                (0, 0, 0) if catalog[name].split == "seen" else (160, 0, 0),
                1,
                cv2.LINE_AA,
            )
    finally:
        sim.close()
    return sheet


def write_sheet(
    catalog: ObjectCatalog, out: Path, progress: bool = True, tile: int = 160, columns: int = 10
) -> Path:
    """Render the sheet and write it as PNG (temp file, then rename)."""
    import imageio.v3 as iio

    from vlgrasp_env.atomic import atomic_path

    image = contact_sheet(catalog, tile=tile, columns=columns, progress=progress)
    with atomic_path(out, suffix=".png") as tmp:
        iio.imwrite(tmp, image)
    return out
