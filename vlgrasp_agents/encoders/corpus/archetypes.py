"""Parametric shapes for the corpus's further categories: a few archetypes, each with sizes and colour slots.

A category of everyday things (a candle, a bagel, a toothbrush) is one archetype with its own size ranges
and colours: the corpus needs many kinds of thing seen from the top-down camera, not faithful models, so
ten archetypes built from the catalog's own primitives (:mod:`vlgrasp_env.objects.shapes`) cover over a
hundred categories. Every builder takes lengths in metres and palette colour names, and returns parts in
the rest pose (standing or lying on z = 0), as the catalog's models do.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from vlgrasp_env.objects import shapes as sh
from vlgrasp_env.objects.shapes import Part, color

PI = np.pi


def _decor(part: Part) -> Part:
    """A part that only shows (no collision pieces), for builders without a ``collide`` flag."""
    part.hulls.clear()
    return part


def stick(length: float, radius: float, body: str, tip: str, tip_frac: float = 0.2) -> list[Part]:
    """A cylinder lying along x with a tip of another colour: crayons, candles, batteries, chopsticks."""
    tip_len = length * tip_frac
    along_x = sh.rotation((0, 1, 0), PI / 2)
    return [
        sh.cylinder(
            "body", radius, length - tip_len, color(body),
            sh.compose(sh.translation(-length / 2, 0, radius), along_x), 16,
        ),
        sh.cylinder(
            "tip", radius * 0.9, tip_len, color(tip),
            sh.compose(sh.translation(length / 2 - tip_len, 0, radius), along_x), 16,
        ),
    ]  # fmt: skip


def standing(radius: float, height: float, body: str, top: str, top_frac: float = 0.15) -> list[Part]:
    """A standing cylinder with a top of another colour: salt shakers, soup tins, candles, thermoses."""
    top_h = height * top_frac
    return [
        sh.cylinder("body", radius, height - top_h, color(body)),
        sh.cylinder("top", radius * 0.97, top_h, color(top), sh.translation(0, 0, height - top_h)),
    ]


def slab(x: float, y: float, z: float, body: str, stripe: str, corner: float = 0.0) -> list[Part]:
    """A box (rounded vertical edges when ``corner`` > 0) with a band of another colour across its top."""
    if corner > 0:
        main = sh.rounded_box("body", (x, y, z), corner, color(body), at=(0, 0, z / 2))
    else:
        main = sh.box("body", (x, y, z), color(body), at=(0, 0, z / 2))
    band = sh.box("band", (x * 0.3, y * 1.002, z * 1.002), color(stripe), at=(0, 0, z / 2), collide=False)
    return [main, band]


def blob(rx: float, ry: float, rz: float, body: str, spot: str) -> list[Part]:
    """An ellipsoid resting on the table with a small spot on top: eggs, potatoes, onions, pebbles."""
    return [
        sh.ellipsoid("body", (rx, ry, rz), color(body), at=(0, 0, rz)),
        sh.ellipsoid(
            "spot", (rx * 0.25, ry * 0.25, rz * 0.12), color(spot), at=(0, 0, 2 * rz - rz * 0.05),
            collide=False, subdivisions=2,
        ),
    ]  # fmt: skip


def annulus(r_out: float, thickness: float, height: float, body: str, inner: str) -> list[Part]:
    """A flat ring (collision cut into sectors, so the hole stays open): bagels, bracelets, washers."""
    r_in = max(0.002, r_out - thickness)
    return [
        sh.ring("ring", r_in, r_out, height, color(body)),
        _decor(sh.ring("inner", r_in, r_in + 0.25 * thickness, height * 1.01, color(inner))),
    ]


def disk(radius: float, height: float, body: str, top: str) -> list[Part]:
    """A flat cylinder with a printed disc on top: coasters, pucks, cookies, lids, frisbees."""
    return [
        sh.cylinder("body", radius, height, color(body)),
        sh.cylinder("top", radius * 0.6, 0.0008, color(top), sh.translation(0, 0, height), 32, False),
    ]


def handled(
    handle_len: float, handle_r: float, head_len: float, head_w: float, head_h: float,
    handle: str, head: str, head_kind: str = "box",
) -> list[Part]:  # fmt: skip
    """A handle lying along x with a head at its end: brushes, mallets, paddles, keys, lollipops.

    ``head_kind`` is ``box``, ``ellipsoid``, ``disk`` (a flat round head) or ``cross`` (a cylinder
    across the handle, as on a mallet).
    """
    along_x = sh.rotation((0, 1, 0), PI / 2)
    z = max(handle_r, head_h / 2)
    parts = [
        sh.cylinder(
            "handle", handle_r, handle_len, color(handle),
            sh.compose(sh.translation(-handle_len, 0, z), along_x), 12,
        )
    ]  # fmt: skip
    centre = (head_len / 2, 0, z)
    if head_kind == "box":
        parts.append(sh.box("head", (head_len, head_w, head_h), color(head), at=centre))
    elif head_kind == "ellipsoid":
        parts.append(sh.ellipsoid("head", (head_len / 2, head_w / 2, head_h / 2), color(head), at=centre))
    elif head_kind == "disk":
        parts.append(
            sh.cylinder(
                "head", head_w / 2, head_h, color(head), sh.translation(head_w / 2, 0, z - head_h / 2)
            )
        )
    elif head_kind == "cross":
        across_y = sh.rotation((1, 0, 0), PI / 2)
        parts.append(
            sh.cylinder(
                "head", head_h / 2, head_w, color(head),
                sh.compose(sh.translation(head_len / 2, head_w / 2, z), across_y), 16,
            )
        )  # fmt: skip
    else:
        raise ValueError(f"head_kind {head_kind!r} is not one of box, ellipsoid, disk, cross")
    return parts


def vessel(top_r: float, bottom_r: float, height: float, body: str, rim: str) -> list[Part]:
    """An open tapered container (concave shell): buckets, flower pots, yoghurt pots, measuring jugs."""
    wall = [[bottom_r + (top_r - bottom_r) * s, height * s] for s in np.linspace(0, 1, 4)]
    return [
        sh.shell("wall", wall, 0.003, 0.004, color(body)),
        _decor(
            sh.ring(
                "rim", top_r - 0.001, top_r + 0.003, 0.006, color(rim),
                transform=sh.translation(0, 0, height - 0.005),
            )
        ),
    ]  # fmt: skip


def cone(radius: float, height: float, body: str, base: str) -> list[Part]:
    """A standing cone on a thin square base: toy traffic cones, party hats, funnels turned over."""
    base_h = max(0.003, height * 0.06)
    return [
        sh.box("base", (2.2 * radius, 2.2 * radius, base_h), color(base), at=(0, 0, base_h / 2)),
        sh.cone("cone", radius, height - base_h, color(body), sh.translation(0, 0, base_h)),
    ]


def wedge(length: float, width: float, height: float, body: str, rind: str) -> list[Part]:
    """A triangular prism lying on one face: cheese wedges, door stops, sandwich halves, pie slices."""
    polygon = [[-length / 2, 0.0], [length / 2, 0.0], [-length / 2, height]]
    return [
        sh.prism("wedge", polygon, width, color(body)),
        sh.box(
            "rind", (0.004, width * 1.01, height), color(rind), at=(-length / 2 - 0.001, 0, height / 2),
            collide=False,
        ),
    ]  # fmt: skip


def cluster(radius: float, count: float, spread: float, body: str, stem: str) -> list[Part]:
    """A bunch of small spheres on a short stem: grapes, cherries, berries, beads."""
    n = max(2, round(count))
    angles = np.linspace(0, 2 * PI, n, endpoint=False)
    parts = [
        sh.ellipsoid(
            f"ball{k}", (radius, radius, radius), color(body),
            at=(spread * radius * np.cos(a), spread * radius * np.sin(a), radius), subdivisions=2,
        )
        for k, a in enumerate(angles)
    ]  # fmt: skip
    parts.append(
        sh.cylinder("stem", 0.002, 0.02, color(stem), sh.translation(0, 0, 2 * radius - 0.004), 8, False)
    )
    return parts


#: Archetype name -> builder; a category row names one of these.
ARCHETYPES: dict[str, Callable[..., list[Part]]] = {
    "stick": stick,
    "standing": standing,
    "slab": slab,
    "blob": blob,
    "annulus": annulus,
    "disk": disk,
    "handled": handled,
    "vessel": vessel,
    "cone": cone,
    "wedge": wedge,
    "cluster": cluster,
}
