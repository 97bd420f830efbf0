"""Geometry of each kind of object, built from the primitives of :mod:`vlgrasp_env.objects.shapes`.

Each function returns the parts of one object in its rest pose (standing or lying on z = 0). Sizes follow
the real objects closely enough to look right and to fit the 85 mm gripper stroke across some width.
"""

from __future__ import annotations

import numpy as np

from vlgrasp_env.objects import shapes as sh
from vlgrasp_env.objects.shapes import Part, color

PI = np.pi


# ---------------------------------------------------------------------------------------------- fruit


def banana() -> list[Part]:
    """A curved, tapering yellow sweep lying flat, with a brown stalk and a dark tip."""
    t = np.linspace(-0.95, 0.95, 21)
    r_arc = 0.11
    path = np.column_stack([r_arc * np.sin(t), r_arc * (1 - np.cos(t)), np.full_like(t, 0.018)])
    radius = 0.0045 + 0.0135 * np.cos(t * PI / 2 / 0.95) ** 0.6
    body = sh.tube("peel", path, radius, color("yellow"), squash=0.9, pieces=6)
    d0 = path[0] - path[1]
    d0 /= np.linalg.norm(d0)
    stalk = sh.tube("stalk", [path[0] + 0.002 * d0, path[0] + 0.016 * d0], 0.0035, color("brown"), pieces=1)
    d1 = path[-1] - path[-2]
    d1 /= np.linalg.norm(d1)
    tip = sh.tube("tip", [path[-1], path[-1] + 0.004 * d1], 0.0035, color("dark_grey"), collide=False)
    return [body, stalk, tip]


def _fruit_stem(top: float, length: float = 0.012, leaf: bool = True) -> list[Part]:
    parts = [sh.cylinder("stem", 0.002, length, color("brown"), sh.translation(0, 0, top - 0.004), 8, False)]
    if leaf:
        parts.append(
            sh.ellipsoid(
                "leaf",
                (0.012, 0.006, 0.0015),
                color("green"),
                transform=sh.compose(sh.translation(0.009, 0, top + 0.003), sh.rotation((0, 1, 0), -0.4)),
                collide=False,
                subdivisions=2,
            )
        )
    return parts


def apple(skin: str) -> list[Part]:
    """A revolved apple (wide shoulders, narrower base, dimple at the stem) with a stem and a leaf."""
    profile = [
        [0.0, 0.004],
        [0.018, 0.0],
        [0.030, 0.010],
        [0.037, 0.028],
        [0.037, 0.045],
        [0.030, 0.062],
        [0.012, 0.068],
        [0.0, 0.063],
    ]
    body = sh.revolved("skin", profile, color(skin), sections=32)
    return [body, *_fruit_stem(0.063)]


# ---------------------------------------------------------------------------------------------- drinks


def can(body: str, band: str) -> list[Part]:
    """A standing drink can: coloured body, a label band of a second colour, silver lid and base."""
    r, h = 0.033, 0.122
    parts = [
        sh.cylinder("body", r, h - 0.016, color(body), sh.translation(0, 0, 0.008)),
        sh.cylinder("band", r + 0.0005, 0.03, color(band), sh.translation(0, 0, 0.05), collide=False),
        sh.revolved(
            "base", [[0.0, 0.0], [r - 0.006, 0.0], [r, 0.008], [0.0, 0.008]], color("silver"), sections=32
        ),
        sh.revolved(
            "lid", [[0.0, h - 0.008], [r, h - 0.008], [r - 0.005, h], [0.0, h]], color("silver"), sections=32
        ),
    ]
    return parts


# ---------------------------------------------------------------------------------------------- cups


def mug(body: str, inside: str | None = None) -> list[Part]:
    """A revolved open mug with a round handle: concave, so its collision is a shell decomposition."""
    r, h, t = 0.037, 0.092, 0.005
    wall = [[r - t / 2, z] for z in np.linspace(0.0, h, 4)]
    cup = sh.shell("body", wall, t, 0.008, color(body), sectors=14)
    path = sh.arc(0.028, -PI / 2 + 0.15, PI / 2 - 0.15, 12, plane="xz", center=(r - 0.004, 0, h / 2))
    handle = sh.tube("handle", path, 0.0055, color(inside or body), squash=1.4, pieces=4)
    return [cup, handle]


# ---------------------------------------------------------------------------------------------- toys


def block(col: str, size: float = 0.045) -> list[Part]:
    """A toy cube with slightly bevelled edges."""
    return [sh.rounded_box("block", (size, size, size), 0.004, color(col), at=(0, 0, size / 2))]
