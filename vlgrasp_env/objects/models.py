"""Geometry of each kind of object, built from the primitives of :mod:`vlgrasp_env.objects.shapes`.

Each function returns the parts of one object in its rest pose (standing or lying on z = 0). Sizes follow
the real objects closely enough to look right and to fit the 85 mm gripper stroke across some width.

Size: one short function per kind of object, a catalogue rather than logic; splitting it by category
would only scatter the helpers the kinds share.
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
    """A standing drink can: coloured body and printed top (so cans differ seen from above), a band of a
    second colour, a silver rim, pull tab and base."""
    r, h = 0.033, 0.122
    parts = [
        sh.cylinder("body", r, h - 0.016, color(body), sh.translation(0, 0, 0.008)),
        sh.cylinder("band", r + 0.001, 0.03, color(band), sh.translation(0, 0, 0.05), collide=False),
        sh.revolved(
            "base", [[0.0, 0.0], [r - 0.006, 0.0], [r, 0.008], [0.0, 0.008]], color("silver"), sections=32
        ),
        sh.revolved(
            "shoulder", [[0.0, h - 0.008], [r, h - 0.008], [r - 0.005, h], [0.0, h]], color(body), sections=32
        ),
        sh.ring(
            "rim", r - 0.0065, r - 0.0035, 0.0025, color("silver"), transform=sh.translation(0, 0, h - 0.001)
        ),
        sh.box("tab", (0.018, 0.01, 0.0015), color("silver"), at=(0.008, 0, h + 0.0004), collide=False),
    ]
    parts[4].hulls.clear()
    return parts


# ---------------------------------------------------------------------------------------------- cups


def mug(body: str, inside: str | None = None) -> list[Part]:
    """A revolved open mug with a round handle: concave, so its collision is a shell decomposition."""
    r, h, t = 0.037, 0.092, 0.005
    wall = [[r - t / 2, z] for z in np.linspace(0.0, h, 4)]
    cup = sh.shell("body", wall, t, 0.008, color(body))
    path = sh.arc(0.028, -PI / 2 + 0.15, PI / 2 - 0.15, 12, plane="xz", center=(r - 0.004, 0, h / 2))
    handle = sh.tube("handle", path, 0.0055, color(inside or body), squash=1.4, pieces=4)
    return [cup, handle]


# ---------------------------------------------------------------------------------------------- toys


def block(col: str, size: float = 0.045) -> list[Part]:
    """A toy cube with slightly bevelled edges."""
    return [sh.rounded_box("block", (size, size, size), 0.004, color(col), at=(0, 0, size / 2))]


def round_fruit(
    skin: str, radii: tuple[float, float, float], stem: bool = True, leaf: bool = False
) -> list[Part]:
    """An ellipsoidal fruit resting on the table (orange, peach, plum, lime, kiwi, tomato)."""
    body = sh.ellipsoid("skin", radii, color(skin), at=(0, 0, radii[2]))
    parts = [body]
    if stem:
        parts += _fruit_stem(2 * radii[2], length=0.006, leaf=leaf)
    return parts


def lemon() -> list[Part]:
    """A yellow ellipsoid lying on its side with a small point at each end."""
    rx, ry = 0.036, 0.027
    parts = [sh.ellipsoid("skin", (rx, ry, ry), color("yellow"), at=(0, 0, ry))]
    for side in (-1, 1):
        tip = sh.cone(
            f"tip{'ab'[side > 0]}",
            0.008,
            0.008,
            color("yellow"),
            sh.compose(sh.translation(side * (rx - 0.002), 0, ry), sh.rotation((0, 1, 0), side * PI / 2)),
        )
        parts.append(tip)
    return parts


def pear() -> list[Part]:
    """A revolved pear: a round bottom, a waist and a narrow top with a stem."""
    profile = [
        [0.0, 0.0],
        [0.020, 0.002],
        [0.033, 0.018],
        [0.034, 0.034],
        [0.026, 0.052],
        [0.018, 0.068],
        [0.015, 0.084],
        [0.008, 0.094],
        [0.0, 0.096],
    ]
    body = sh.revolved("skin", profile, color("lime"), convex=False)
    return [body, *_fruit_stem(0.096, length=0.014, leaf=False)]


def strawberry() -> list[Part]:
    """A red revolved berry lying on its side with a green leafy cap."""
    profile = [[0.0, 0.0], [0.010, 0.006], [0.020, 0.020], [0.024, 0.034], [0.020, 0.042], [0.0, 0.044]]
    lay = sh.compose(
        sh.translation(0, 0, 0.023), sh.rotation((0, 1, 0), PI / 2), sh.translation(0, 0, -0.022)
    )
    body = sh.revolved("berry", profile, color("red"), transform=lay)
    cap = []
    for k in range(5):
        a = 2 * PI * k / 5
        leaf = sh.ellipsoid(
            f"leaf{k}",
            (0.011, 0.004, 0.0015),
            color("green"),
            transform=sh.compose(
                sh.translation(0.021, 0, 0.023),
                sh.rotation((1, 0, 0), a),
                sh.translation(0, 0, 0.012),
                sh.rotation((0, 1, 0), PI / 2 + 0.5),
            ),
            collide=False,
            subdivisions=2,
        )
        cap.append(leaf)
    return [body, *cap]


def carrot() -> list[Part]:
    """An orange tapering root lying on the table with a green top."""
    x = np.linspace(-0.07, 0.075, 12)
    radius = 0.004 + 0.012 * (x - x[0]) / (x[-1] - x[0])
    path = np.column_stack([x, np.zeros_like(x), np.full_like(x, 0.016)])
    root = sh.tube("root", path, radius, color("orange"), pieces=3)
    top = sh.tube(
        "greens", [[0.075, 0, 0.016], [0.098, 0, 0.018]], 0.007, color("green"), squash=0.5, pieces=1
    )
    return [root, top]


def eggplant() -> list[Part]:
    """A purple, slightly curved, bulbous body with a green cap and stalk."""
    t = np.linspace(0, 1, 12)
    path = np.column_stack([-0.065 + 0.12 * t, 0.015 * np.sin(PI * t), np.full_like(t, 0.03)])
    radius = 0.016 + 0.014 * np.sin(PI * (1 - t) * 0.75) ** 1.5
    body = sh.tube("body", path, radius, color("purple"), pieces=4)
    cap = sh.tube("cap", [path[-1], path[-1] + [0.014, 0, 0]], 0.012, color("green"), pieces=1)
    stalk = sh.tube("stalk", [path[-1] + [0.012, 0, 0], path[-1] + [0.026, 0, 0]], 0.004, color("green"))
    return [body, cap, stalk]


def bell_pepper(skin: str) -> list[Part]:
    """A boxy, lobed revolved pepper with a green stalk."""
    profile = [
        [0.0, 0.004],
        [0.020, 0.0],
        [0.036, 0.010],
        [0.040, 0.040],
        [0.036, 0.070],
        [0.012, 0.076],
        [0.0, 0.072],
    ]
    body = sh.revolved("skin", profile, color(skin), sections=12)
    stalk = sh.cylinder("stalk", 0.005, 0.016, color("dark_green"), sh.translation(0, 0, 0.07), 10)
    return [body, stalk]


# ---------------------------------------------------------------------------------------------- containers


def bottle(
    body: str, cap: str, label: str | None = None, height: float = 0.19, radius: float = 0.032
) -> list[Part]:
    """A standing revolved bottle with shoulders, a neck and a cap; the label is a band of colour."""
    h = height
    neck = 0.012
    profile = [
        [0.0, 0.0],
        [radius - 0.004, 0.0],
        [radius, 0.006],
        [radius, 0.62 * h],
        [radius * 0.75, 0.76 * h],
        [neck, 0.86 * h],
        [neck, 0.92 * h],
        [0.0, 0.92 * h],
    ]
    parts = [
        sh.revolved("body", profile, color(body), convex=False),
        sh.cylinder("cap", neck + 0.002, 0.08 * h, color(cap), sh.translation(0, 0, 0.92 * h), 24),
    ]
    if label:
        parts.append(
            sh.cylinder(
                "label", radius + 0.001, 0.3 * h, color(label), sh.translation(0, 0, 0.2 * h), 32, False
            )
        )
    return parts


def squeeze_bottle(body: str, cap: str, height: float = 0.17) -> list[Part]:
    """A condiment bottle (ketchup, mustard): an oval body with a pointed nozzle cap."""
    profile = [
        [0.0, 0.0],
        [0.026, 0.0],
        [0.030, 0.02],
        [0.030, 0.7 * height],
        [0.018, 0.8 * height],
        [0.0, 0.8 * height],
    ]
    squash = np.diag([1.0, 0.7, 1.0, 1.0])
    parts = [
        sh.revolved("body", profile, color(body), transform=squash),
        sh.cylinder("cap", 0.016, 0.12 * height, color(cap), sh.translation(0, 0, 0.8 * height), 20),
        sh.cone("nozzle", 0.008, 0.08 * height, color(cap), sh.translation(0, 0, 0.92 * height)),
    ]
    return parts


def printed_box(
    extents: tuple[float, float, float], body: str, stripe: str, top: str | None = None
) -> list[Part]:
    """A cardboard box standing upright, with a front stripe and optionally a coloured top."""
    ex, ey, ez = extents
    parts = [
        sh.box("box", extents, color(body), at=(0, 0, ez / 2)),
        sh.box(
            "stripe", (ex * 0.8, ey + 0.003, ez * 0.25), color(stripe), at=(0, 0, ez * 0.55), collide=False
        ),
    ]
    if top:
        parts.append(
            sh.box(
                "top",
                (ex + 0.003, ey + 0.003, ez * 0.12 + 0.003),
                color(top),
                at=(0, 0, ez * 0.94 + 0.0015),
                collide=False,
            )
        )
    return parts


def carton(body: str, accent: str) -> list[Part]:
    """A gable-top milk carton: a tall box with a ridged roof."""
    w, h = 0.065, 0.12
    roof = sh.prism(
        "roof",
        [[-w / 2, h], [w / 2, h], [0.0, h + 0.025]],
        w,
        color(body),
        transform=sh.rotation((0, 0, 1), PI / 2),
    )
    ridge = sh.box("ridge", (0.006, w, 0.012), color(body), at=(0, 0, h + 0.028))
    return [
        sh.box("box", (w, w, h), color(body), at=(0, 0, h / 2)),
        sh.box("band", (w + 0.003, w + 0.003, 0.04), color(accent), at=(0, 0, 0.06), collide=False),
        roof,
        ridge,
    ]


def juice_box(body: str, accent: str) -> list[Part]:
    """A small drink box with a straw on top."""
    ex, ey, ez = 0.064, 0.04, 0.105
    return [
        sh.box("box", (ex, ey, ez), color(body), at=(0, 0, ez / 2)),
        sh.box(
            "panel", (ex * 0.7, ey + 0.003, ez * 0.45), color(accent), at=(0, 0, ez * 0.45), collide=False
        ),
        sh.cylinder("straw", 0.003, 0.04, color("white"), sh.translation(0.018, 0, ez), 8, False),
    ]


def tube_pack(body: str, cap: str) -> list[Part]:
    """A toothpaste tube: a flattened sweep from a round capped end to a crimped flat end."""
    x = np.linspace(-0.075, 0.06, 8)
    path = np.column_stack([x, np.zeros_like(x), np.full_like(x, 0.015)])
    radius = np.linspace(0.016, 0.014, 8)
    # A flattened tube; the crimped flat end is a thin box.
    body_part = sh.tube("tube", path, radius, color(body), squash=0.625, pieces=2)
    crimp = sh.box("crimp", (0.012, 0.034, 0.004), color(body), at=(0.066, 0, 0.012))
    capp = sh.cylinder(
        "cap",
        0.009,
        0.016,
        color(cap),
        sh.compose(sh.translation(-0.075, 0, 0.015), sh.rotation((0, 1, 0), -PI / 2)),
    )
    return [body_part, crimp, capp]


# ---------------------------------------------------------------------------------------------- vessels


def cup(
    body: str, rim: str | None = None, top_r: float = 0.042, bottom_r: float = 0.03, h: float = 0.095
) -> list[Part]:
    """A tapered open cup without a handle (paper or plastic cup)."""
    wall = [[bottom_r + (top_r - bottom_r) * s, h * s] for s in np.linspace(0, 1, 4)]
    parts = [sh.shell("cup", wall, 0.003, 0.004, color(body))]
    if rim:
        parts.append(
            sh.ring(
                "rim",
                top_r - 0.001,
                top_r + 0.0025,
                0.005,
                color(rim),
                transform=sh.translation(0, 0, h - 0.004),
            )
        )
        parts[-1].hulls.clear()
    return parts


def bowl(body: str, inside: str | None = None) -> list[Part]:
    """A concave revolved bowl: its collision is a shell decomposition so it can hold a ball."""
    t = np.linspace(0, 1, 6)
    r0, r1, h = 0.035, 0.075, 0.058
    wall = np.column_stack([r0 + (r1 - r0) * np.sin(t * PI / 2), h * (1 - np.cos(t * PI / 2)) ** 0.8])
    wall[0, 1] = 0.0
    parts = [sh.shell("bowl", wall, 0.005, 0.006, color(body), sectors=12, wall_pieces=3)]
    if inside:
        parts.append(
            sh.cylinder("inside", r0 - 0.002, 0.0008, color(inside), sh.translation(0, 0, 0.006), 32, False)
        )
    return parts


def dish(body: str) -> list[Part]:
    """A shallow soap dish: a flat tray with a low rim and ribs."""
    t = np.linspace(0, 1, 4)
    r0, r1, h = 0.045, 0.058, 0.024
    wall = np.column_stack([r0 + (r1 - r0) * t, h * t])
    squash = np.diag([1.0, 0.72, 1.0, 1.0])
    tray = sh.shell("tray", wall, 0.005, 0.005, color(body), transform=squash)
    ribs = [
        sh.box(f"rib{k}", (0.06, 0.004, 0.004), color(body), at=(0, y, 0.007), collide=False)
        for k, y in enumerate((-0.016, 0.0, 0.016))
    ]
    return [tray, *ribs]


def jar(glass: str, lid: str) -> list[Part]:
    """A closed jar: a short revolved body with a wide coloured lid."""
    r, h = 0.036, 0.085
    profile = [
        [0.0, 0.0],
        [r - 0.004, 0.0],
        [r, 0.006],
        [r, h - 0.012],
        [r - 0.004, h - 0.008],
        [0.0, h - 0.008],
    ]
    return [
        sh.revolved("body", profile, color(glass)),
        sh.cylinder("lid", r - 0.001, 0.016, color(lid), sh.translation(0, 0, h - 0.012)),
        sh.cylinder("label", r + 0.001, 0.035, color("white"), sh.translation(0, 0, 0.02), collide=False),
    ]


def lunch_box(body: str, lid: str) -> list[Part]:
    """A closed rectangular food container with a lid of another colour and clips."""
    ex, ey = 0.15, 0.10
    return [
        sh.rounded_box("box", (ex, ey, 0.045), 0.012, color(body), at=(0, 0, 0.0225)),
        sh.rounded_box("lid", (ex + 0.004, ey + 0.004, 0.014), 0.014, color(lid), at=(0, 0, 0.052)),
        sh.box("clip_a", (0.03, 0.006, 0.02), color(lid), at=(0, ey / 2 + 0.002, 0.044), collide=False),
        sh.box("clip_b", (0.03, 0.006, 0.02), color(lid), at=(0, -ey / 2 - 0.002, 0.044), collide=False),
    ]


def pen_holder(body: str) -> list[Part]:
    """An open cylindrical pen cup (concave) with two pencils standing in it."""
    r, h = 0.034, 0.1
    wall = [[r, z] for z in np.linspace(0.0, h, 3)]
    parts = [sh.shell("holder", wall, 0.004, 0.005, color(body))]
    for k, (x, c) in enumerate(((0.012, "yellow"), (-0.01, "blue"))):
        parts.append(
            sh.cylinder(
                f"pencil{k}",
                0.004,
                0.05,
                color(c),
                sh.compose(sh.translation(x, 0.008 * (1 - 2 * k), 0.075)),
                6,
                False,
            )
        )
    return parts


# ---------------------------------------------------------------------------------------------- toys


def block_shape(col: str, kind: str) -> list[Part]:
    """Toy building blocks other than cubes: a cylinder, a triangular prism, a long bar."""
    if kind == "cylinder":
        return [sh.cylinder("block", 0.024, 0.05, color(col), sections=28)]
    if kind == "triangle":
        return [sh.prism("block", [[-0.03, 0.0], [0.03, 0.0], [0.0, 0.045]], 0.04, color(col))]
    if kind == "bar":
        return [sh.rounded_box("block", (0.10, 0.03, 0.03), 0.003, color(col), at=(0, 0, 0.015))]
    raise ValueError(f"unknown block kind {kind!r}")


def ball(col: str, radius: float, seam: str | None = None, stripes: bool = False) -> list[Part]:
    """A ball, optionally with a seam ring (tennis ball, baseball) of a second colour."""
    parts = [sh.ellipsoid("ball", (radius, radius, radius), color(col), at=(0, 0, radius))]
    if seam:
        for k, tilt in enumerate((0.5, -0.5) if stripes else (0.0,)):
            ring = sh.ring(
                f"seam{k}",
                radius - 0.0005,
                radius + 0.0008,
                0.0025,
                color(seam),
                transform=sh.compose(
                    sh.translation(0, 0, radius),
                    sh.rotation((1, 0, 0), PI / 2 + tilt),
                    sh.translation(0, 0, -0.00125),
                ),
            )
            ring.hulls.clear()
            parts.append(ring)
    return parts


def _wheel(name: str, x: float, y: float, r: float, width: float) -> Part:
    return sh.cylinder(
        name,
        r,
        width,
        color("black"),
        sh.compose(sh.translation(x, y - width / 2, r), sh.rotation((1, 0, 0), -PI / 2)),
        20,
    )


def toy_car(body: str, cabin: str) -> list[Part]:
    """A small car: body, a cabin with windows of another colour, four black wheels."""
    parts = [
        sh.rounded_box("body", (0.11, 0.05, 0.024), 0.008, color(body), at=(0, 0, 0.024)),
        sh.rounded_box("cabin", (0.055, 0.044, 0.022), 0.006, color(cabin), at=(-0.008, 0, 0.046)),
    ]
    for k, (x, y) in enumerate(((0.035, 0.027), (0.035, -0.027), (-0.035, 0.027), (-0.035, -0.027))):
        parts.append(_wheel(f"wheel{k}", x, y, 0.013, 0.01))
    return parts


def toy_truck(body: str, cargo: str) -> list[Part]:
    """A toy truck: a cab in front of a large cargo box, six wheels."""
    parts = [
        sh.box("chassis", (0.13, 0.05, 0.012), color("dark_grey"), at=(0, 0, 0.018)),
        sh.rounded_box("cab", (0.035, 0.05, 0.04), 0.006, color(body), at=(0.045, 0, 0.044)),
        sh.box("cargo", (0.085, 0.054, 0.05), color(cargo), at=(-0.02, 0, 0.049)),
    ]
    for k, (x, y) in enumerate(((0.045, 0.028), (0.045, -0.028), (-0.03, 0.028), (-0.03, -0.028))):
        parts.append(_wheel(f"wheel{k}", x, y, 0.012, 0.01))
    return parts


def toy_airplane(body: str, wings: str) -> list[Part]:
    """A toy airplane lying on its belly: a fuselage, swept wings, a tail fin and tail planes."""
    x = np.linspace(-0.085, 0.085, 9)
    radius = 0.013 * np.sqrt(np.clip(1 - (x / 0.09) ** 4, 0.05, 1))
    path = np.column_stack([x, np.zeros_like(x), np.full_like(x, 0.014)])
    fuselage = sh.tube("fuselage", path, radius, color(body), pieces=3)
    wing = sh.prism(
        "wings",
        [[0.01, 0.0], [0.035, 0.0], [0.0, 0.085], [-0.015, 0.085]],
        0.006,
        color(wings),
        transform=sh.compose(sh.translation(0, 0, 0.012), sh.rotation((1, 0, 0), PI / 2)),
    )
    wing_r = sh.prism(
        "wings_r",
        [[0.01, 0.0], [0.035, 0.0], [0.0, 0.085], [-0.015, 0.085]],
        0.006,
        color(wings),
        transform=sh.compose(sh.translation(0, 0, 0.012), sh.rotation((1, 0, 0), -PI / 2)),
    )
    fin = sh.prism("fin", [[-0.085, 0.014], [-0.06, 0.014], [-0.085, 0.05]], 0.004, color(wings))
    tail = sh.box("tailplane", (0.02, 0.06, 0.004), color(wings), at=(-0.075, 0, 0.016))
    return [fuselage, wing, wing_r, fin, tail]


def toy_boat(hull: str, cabin: str) -> list[Part]:
    """A toy boat: a pointed hull, a cabin and a funnel."""
    hull_part = sh.prism(
        "hull",
        [[-0.07, 0.012], [0.05, 0.012], [0.09, 0.035], [-0.075, 0.035], [-0.07, 0.012]],
        0.05,
        color(hull),
    )
    # The plan shape narrows towards the bow: squeeze the bow vertices inward.
    v = hull_part.mesh.vertices.copy()
    bow = v[:, 0] > 0.04
    v[bow, 1] *= 0.25
    hull_part.mesh.vertices = v
    hull_part.hulls = [v.copy()]
    keel = sh.box("keel", (0.1, 0.03, 0.012), color(hull), at=(-0.01, 0, 0.006))
    cab = sh.box("cabin", (0.05, 0.034, 0.03), color(cabin), at=(-0.02, 0, 0.05))
    funnel = sh.cylinder("funnel", 0.007, 0.02, color("red"), sh.translation(-0.02, 0, 0.065), 16)
    return [hull_part, keel, cab, funnel]


def rubber_duck() -> list[Part]:
    """A yellow duck: an oval body, a round head, an orange beak and black eyes."""
    parts = [
        sh.ellipsoid("body", (0.04, 0.03, 0.025), color("yellow"), at=(0, 0, 0.025)),
        sh.rounded_box("base", (0.055, 0.04, 0.006), 0.012, color("yellow"), at=(0, 0, 0.003), collide=True),
        sh.ellipsoid("head", (0.02, 0.02, 0.02), color("yellow"), at=(0.022, 0, 0.055)),
        sh.ellipsoid("tail", (0.012, 0.012, 0.01), color("yellow"), at=(-0.037, 0, 0.038)),
        sh.ellipsoid("beak", (0.012, 0.009, 0.004), color("orange"), at=(0.045, 0, 0.052)),
    ]
    for k, y in enumerate((0.011, -0.011)):
        parts.append(
            sh.ellipsoid(
                f"eye{k}",
                (0.003, 0.003, 0.003),
                color("black"),
                at=(0.036, y, 0.062),
                collide=False,
                subdivisions=1,
            )
        )
    return parts


def rubik_cube() -> list[Part]:
    """A puzzle cube: a black core with a 3x3 grid of coloured stickers on every face."""
    s = 0.056
    parts = [sh.box("core", (s, s, s), color("black"), at=(0, 0, s / 2))]
    faces = (
        ("white", (0, 0, 1)),
        ("yellow", (0, 0, -1)),
        ("red", (1, 0, 0)),
        ("orange", (-1, 0, 0)),
        ("blue", (0, 1, 0)),
        ("green", (0, -1, 0)),
    )
    cell = s / 3
    for col, normal in faces:
        n = np.asarray(normal, dtype=np.float64)
        axes = [i for i in range(3) if n[i] == 0]
        for i in (-1, 0, 1):
            for j in (-1, 0, 1):
                c = np.array([0.0, 0.0, s / 2]) + n * (s / 2 + 0.0006)
                c[axes[0]] += i * cell
                c[axes[1]] += j * cell
                ext = np.full(3, cell * 0.86)
                ext[np.nonzero(n)[0][0]] = 0.0012
                parts.append(sh.box(f"{col}{i + 1}{j + 1}", ext, color(col), at=c, collide=False))
    return parts


def dice(body: str, pips: str) -> list[Part]:
    """A die with pips on the faces that a camera above can see (1 on top, 2 and 3 around)."""
    s = 0.04
    parts = [sh.rounded_box("die", (s, s, s), 0.006, color(body), at=(0, 0, s / 2))]
    spots: dict[tuple[int, int, int], list[tuple[float, float]]] = {
        (0, 0, 1): [(0, 0)],
        (1, 0, 0): [(-0.01, -0.01), (0.01, 0.01)],
        (0, -1, 0): [(-0.011, -0.011), (0, 0), (0.011, 0.011)],
        (-1, 0, 0): [(-0.011, -0.011), (-0.011, 0.011), (0.011, -0.011), (0.011, 0.011)],
        (0, 1, 0): [(-0.011, -0.011), (-0.011, 0.011), (0, 0), (0.011, -0.011), (0.011, 0.011)],
    }
    k = 0
    for normal, uv in spots.items():
        n = np.asarray(normal, dtype=np.float64)
        axes = [i for i in range(3) if n[i] == 0]
        for u, v in uv:
            c = np.array([0.0, 0.0, s / 2]) + n * (s / 2 - 0.0002)
            c[axes[0]] += u
            c[axes[1]] += v
            parts.append(
                sh.ellipsoid(
                    f"pip{k}", (0.0035, 0.0035, 0.0035), color(pips), at=c, collide=False, subdivisions=1
                )
            )
            k += 1
    return parts


def spinning_top(body: str, stripe: str) -> list[Part]:
    """A spinning top resting on its side-free base: a cone point, a wide disc body, a handle."""
    profile = [[0.0, 0.0], [0.006, 0.004], [0.036, 0.026], [0.036, 0.034], [0.008, 0.042], [0.0, 0.042]]
    return [
        sh.revolved("body", profile, color(body)),
        sh.cylinder("stripe", 0.0365, 0.004, color(stripe), sh.translation(0, 0, 0.028), 32, False),
        sh.cylinder("handle", 0.005, 0.022, color(stripe), sh.translation(0, 0, 0.041), 12),
    ]


def yo_yo(col: str) -> list[Part]:
    """A yo-yo lying flat: two discs joined by an axle, with a string loop."""
    return [
        sh.cylinder("disc_a", 0.028, 0.012, color(col), sections=28),
        sh.cylinder("axle", 0.008, 0.008, color("white"), sh.translation(0, 0, 0.012), 12),
        sh.cylinder("disc_b", 0.028, 0.012, color(col), sh.translation(0, 0, 0.02), 28),
        sh.cylinder("cap", 0.012, 0.001, color("white"), sh.translation(0, 0, 0.032), 16, False),
    ]


# ---------------------------------------------------------------------------------------------- tools


def _along_x(
    name: str, r: float, x0: float, x1: float, col: str, z: float, sections: int = 20, collide: bool = True
) -> Part:
    """A cylinder lying along x from x0 to x1 with its axis at height z."""
    return sh.cylinder(
        name,
        r,
        x1 - x0,
        color(col),
        sh.compose(sh.translation(x0, 0, z), sh.rotation((0, 1, 0), PI / 2)),
        sections,
        collide,
    )


def screwdriver(handle: str, tip: str) -> list[Part]:
    """A screwdriver lying down: a ribbed handle, a steel shaft, a flat or cross tip."""
    r = 0.014
    parts = [
        _along_x("handle", r, -0.09, -0.01, handle, r, sections=8),
        _along_x("grip", r * 0.8, -0.01, 0.0, "black", r),
        _along_x("shaft", 0.0035, 0.0, 0.085, "silver", r, sections=10),
    ]
    if tip == "flat":
        parts.append(sh.box("tip", (0.012, 0.007, 0.0015), color("silver"), at=(0.09, 0, r)))
    else:
        parts.append(sh.box("tip_a", (0.012, 0.006, 0.0018), color("silver"), at=(0.09, 0, r)))
        parts.append(sh.box("tip_b", (0.012, 0.0018, 0.006), color("silver"), at=(0.09, 0, r), collide=False))
    return parts


def hammer(handle: str, head: str) -> list[Part]:
    """A claw hammer lying on its side: a handle with a grip, a steel head across its end."""
    t = 0.012
    return [
        sh.rounded_box("handle", (0.185, 0.026, 0.02), 0.006, color(handle), at=(0.0, 0, t)),
        sh.rounded_box("grip", (0.07, 0.03, 0.024), 0.008, color("black"), at=(-0.058, 0, t)),
        sh.box("head", (0.028, 0.11, 0.024), color(head), at=(0.08, 0.005, t)),
        sh.cylinder(
            "face",
            0.013,
            0.02,
            color(head),
            sh.compose(sh.translation(0.08, 0.06, t), sh.rotation((1, 0, 0), -PI / 2)),
            16,
        ),
    ]


def wrench(col: str) -> list[Part]:
    """An open-end wrench lying flat: a long bar with a ring end and an open jaw end."""
    z = 0.004
    parts = [sh.box("bar", (0.12, 0.016, 0.008), color(col), at=(0, 0, z))]
    ring = sh.ring("ring", 0.007, 0.015, 0.008, color(col), transform=sh.translation(-0.065, 0, 0))
    jaw_a = sh.box("jaw_a", (0.02, 0.008, 0.008), color(col), at=(0.07, 0.013, z))
    jaw_b = sh.box("jaw_b", (0.02, 0.008, 0.008), color(col), at=(0.07, -0.013, z))
    back = sh.box("jaw_back", (0.01, 0.034, 0.008), color(col), at=(0.058, 0, z))
    return [*parts, ring, jaw_a, jaw_b, back]


def pliers(handles: str) -> list[Part]:
    """Pliers lying flat: two coloured handles spreading from a steel pivot and jaws."""
    z = 0.006
    parts = [
        sh.prism(
            "jaws",
            [[0.0, -0.004], [0.05, -0.002], [0.05, 0.002], [0.0, 0.004]],
            0.018,
            color("grey"),
            transform=sh.compose(sh.translation(0.0, 0, z), sh.rotation((1, 0, 0), PI / 2)),
        ),
        sh.cylinder("pivot", 0.008, 0.012, color("silver"), sh.translation(0, 0, 0.0), 16),
    ]
    for k, side in enumerate((1, -1)):
        path = [[0.0, side * 0.004, z], [-0.05, side * 0.012, z], [-0.11, side * 0.024, z]]
        parts.append(sh.tube(f"handle{k}", path, 0.006, color(handles), squash=0.8, pieces=2))
    return parts


def knife(handle: str) -> list[Part]:
    """A kitchen knife lying flat: a handle and a thin pointed steel blade."""
    z = 0.01
    return [
        sh.rounded_box("handle", (0.07, 0.02, 0.016), 0.006, color(handle), at=(-0.045, 0, z)),
        sh.prism(
            "blade",
            [[-0.015, 0.0], [0.06, 0.0], [0.112, 0.022], [0.09, 0.026], [-0.015, 0.026]],
            0.002,
            color("silver"),
            transform=sh.compose(
                sh.translation(0, 0, z), sh.rotation((1, 0, 0), PI / 2), sh.translation(0, 0, -0.009)
            ),
        ),
    ]


def scissors(handles: str) -> list[Part]:
    """Scissors lying flat: two coloured finger loops and two steel blades."""
    z = 0.0
    parts = [
        sh.ring("loop_a", 0.009, 0.015, 0.008, color(handles), transform=sh.translation(-0.045, 0.017, z)),
        sh.ring("loop_b", 0.009, 0.015, 0.008, color(handles), transform=sh.translation(-0.045, -0.017, z)),
        sh.prism(
            "blade_a",
            [[-0.03, 0.0], [0.08, 0.001], [0.08, 0.003], [-0.03, 0.012]],
            0.003,
            color("silver"),
            transform=sh.compose(sh.translation(0, 0.001, 0.006), sh.rotation((1, 0, 0), PI / 2)),
        ),
        sh.prism(
            "blade_b",
            [[-0.03, 0.0], [0.08, 0.001], [0.08, 0.003], [-0.03, 0.012]],
            0.003,
            color("silver"),
            transform=sh.compose(sh.translation(0, -0.001, 0.002), sh.rotation((1, 0, 0), -PI / 2)),
        ),
        sh.cylinder("screw", 0.004, 0.01, color("grey"), sh.translation(-0.005, 0, 0.0), 10, False),
    ]
    return parts


def power_drill(body: str, accent: str) -> list[Part]:
    """A cordless drill standing on its battery: a barrel body with a chuck and bit on a pistol grip."""
    top = 0.148  # height of the barrel axis
    parts = [
        sh.rounded_box("battery", (0.08, 0.058, 0.032), 0.008, color(accent), at=(-0.02, 0, 0.016)),
        sh.rounded_box("grip", (0.036, 0.042, 0.095), 0.014, color(body), at=(-0.03, 0, 0.078)),
        _along_x("barrel", 0.027, -0.07, 0.05, body, top, sections=20),
        _along_x("motor_cap", 0.024, -0.078, -0.07, accent, top, sections=20),
        _along_x("chuck", 0.014, 0.05, 0.08, "dark_grey", top, sections=16),
        _along_x("bit", 0.003, 0.08, 0.11, "silver", top, sections=8),
        sh.box("trigger", (0.012, 0.012, 0.02), color(accent), at=(-0.008, 0, 0.112)),
    ]
    return parts


def tape_roll(col: str, core: str) -> list[Part]:
    """A roll of tape lying flat: a wide ring around a cardboard core (the hole stays open)."""
    return [
        sh.ring("tape", 0.031, 0.05, 0.048, color(col), sectors=12),
        sh.ring("core", 0.027, 0.0312, 0.048, color(core), sectors=12),
    ]


def tape_measure(case: str) -> list[Part]:
    """A tape measure: a rounded case, a silver tape end and a black grip band."""
    return [
        sh.rounded_box("case", (0.07, 0.035, 0.068), 0.016, color(case), at=(0, 0, 0.034)),
        sh.box("band", (0.071, 0.036, 0.02), color("black"), at=(0, 0, 0.012), collide=False),
        sh.box("hook", (0.008, 0.02, 0.006), color("silver"), at=(0.037, 0, 0.008)),
    ]


def clamp(col: str) -> list[Part]:
    """A small spring clamp lying flat: two handles meeting at a hinge, with grey jaw pads."""
    z = 0.008
    parts = []
    for k, side in enumerate((1, -1)):
        path = [[-0.06, side * 0.026, z], [-0.01, side * 0.012, z], [0.03, side * 0.006, z]]
        parts.append(sh.tube(f"arm{k}", path, 0.008, color(col), squash=0.9, pieces=2))
        parts.append(
            sh.box(f"pad{k}", (0.016, 0.008, 0.016), color("dark_grey"), at=(0.038, side * 0.006, z))
        )
    parts.append(sh.cylinder("spring", 0.01, 0.016, color("silver"), sh.translation(-0.008, 0, 0.0), 16))
    return parts


def spatula(handle: str, blade: str) -> list[Part]:
    """A kitchen turner lying flat: a long handle and a wide slotted blade."""
    z = 0.006
    return [
        sh.rounded_box("handle", (0.11, 0.018, 0.012), 0.006, color(handle), at=(-0.05, 0, z)),
        sh.rounded_box("blade", (0.075, 0.065, 0.004), 0.01, color(blade), at=(0.04, 0, 0.002)),
        sh.box("neck", (0.03, 0.012, 0.006), color(blade), at=(0.0, 0, 0.004)),
    ]


def spoon(col: str) -> list[Part]:
    """A spoon lying on its back: a long flat handle and an oval bowl."""
    return [
        sh.rounded_box("handle", (0.11, 0.012, 0.005), 0.005, color(col), at=(-0.035, 0, 0.012)),
        sh.ellipsoid("bowl", (0.028, 0.02, 0.008), color(col), at=(0.045, 0, 0.008)),
    ]


def fork(col: str) -> list[Part]:
    """A fork lying flat: a handle, a wider head and four tines."""
    parts = [
        sh.rounded_box("handle", (0.11, 0.013, 0.005), 0.005, color(col), at=(-0.04, 0, 0.006)),
        sh.box("head", (0.02, 0.024, 0.004), color(col), at=(0.025, 0, 0.004)),
    ]
    for k, y in enumerate(np.linspace(-0.0095, 0.0095, 4)):
        parts.append(sh.box(f"tine{k}", (0.04, 0.003, 0.003), color(col), at=(0.055, float(y), 0.004)))
    return parts


# ---------------------------------------------------------------------------------------------- stationery


def pen(body: str, cap: str, radius: float = 0.006, length: float = 0.14, sides: int = 16) -> list[Part]:
    """A pen, pencil or marker lying down: a barrel, a cap of another colour, a tip."""
    r = radius
    cap_len = 0.3 * length
    parts = [
        _along_x("barrel", r, -length / 2, length / 2 - cap_len, body, r, sections=sides),
        _along_x("cap", r * 1.08, length / 2 - cap_len, length / 2, cap, r, sections=sides),
    ]
    return parts


def pencil(wood: str) -> list[Part]:
    """A hexagonal pencil with a pink eraser, a metal ferrule and a sharpened point."""
    r = 0.0045
    point = sh.cone(
        "point",
        r,
        0.018,
        color("tan"),
        sh.compose(sh.translation(0.075, 0, r), sh.rotation((0, 1, 0), PI / 2)),
    )
    lead = sh.cone(
        "lead",
        0.0015,
        0.005,
        color("dark_grey"),
        sh.compose(sh.translation(0.088, 0, r), sh.rotation((0, 1, 0), PI / 2)),
        collide=False,
    )
    return [
        _along_x("wood", r, -0.085, 0.075, wood, r, sections=6),
        _along_x("ferrule", r * 1.05, -0.095, -0.085, "silver", r),
        _along_x("eraser", r * 1.02, -0.105, -0.095, "pink", r),
        point,
        lead,
    ]


def eraser(body: str, sleeve: str) -> list[Part]:
    """A block eraser with a paper sleeve."""
    return [
        sh.rounded_box("rubber", (0.06, 0.022, 0.012), 0.003, color(body), at=(0, 0, 0.006)),
        sh.box("sleeve", (0.035, 0.025, 0.015), color(sleeve), at=(-0.008, 0, 0.006), collide=False),
    ]


def glue_stick(body: str, cap: str) -> list[Part]:
    """A standing glue stick: a cylinder with a cap and a label band."""
    return [
        sh.cylinder("body", 0.012, 0.07, color(body), sections=24),
        sh.cylinder("cap", 0.0125, 0.025, color(cap), sh.translation(0, 0, 0.07), 24),
        sh.cylinder("label", 0.0135, 0.03, color("white"), sh.translation(0, 0, 0.02), 24, False),
    ]


def stapler(body: str, base: str) -> list[Part]:
    """A desk stapler: a base plate and a slightly raised top arm."""
    return [
        sh.rounded_box("base", (0.14, 0.036, 0.014), 0.01, color(base), at=(0, 0, 0.007)),
        sh.rounded_box("arm", (0.135, 0.032, 0.024), 0.012, color(body), at=(0.002, 0, 0.028)),
        sh.box("hinge", (0.02, 0.03, 0.02), color(base), at=(-0.06, 0, 0.02)),
    ]


# ---------------------------------------------------------------------------------------------- electronics


def phone(body: str, screen: str) -> list[Part]:
    """A smartphone lying face up: a rounded slab with a dark screen and a camera dot."""
    return [
        sh.rounded_box("case", (0.145, 0.07, 0.009), 0.01, color(body), at=(0, 0, 0.0045)),
        sh.rounded_box(
            "screen", (0.13, 0.062, 0.001), 0.006, color(screen), at=(0, 0, 0.0093), collide=False
        ),
    ]


def remote(body: str, buttons: str) -> list[Part]:
    """A TV remote control: a long rounded bar with a red power button and a grid of buttons."""
    parts = [sh.rounded_box("case", (0.17, 0.048, 0.02), 0.014, color(body), at=(0, 0, 0.01))]
    parts.append(sh.cylinder("power", 0.005, 0.003, color("red"), sh.translation(0.06, 0, 0.019), 12, False))
    k = 0
    for x in np.linspace(-0.05, 0.03, 5):
        for y in (-0.012, 0.0, 0.012):
            parts.append(
                sh.box(
                    f"button{k}",
                    (0.008, 0.007, 0.003),
                    color(buttons),
                    at=(float(x), y, 0.0205),
                    collide=False,
                )
            )
            k += 1
    return parts


def computer_mouse(body: str, buttons: str) -> list[Part]:
    """A computer mouse: a flat-bottomed dome with a button seam and a scroll wheel."""
    shell = sh.ellipsoid("shell", (0.058, 0.032, 0.032), color(body), at=(0, 0, 0.0))
    v = shell.mesh.vertices.copy()
    v[:, 2] = np.maximum(v[:, 2], 0.0)
    shell.mesh.vertices = v
    shell.hulls = [v.copy()]
    return [
        shell,
        sh.box("seam", (0.03, 0.0015, 0.03), color(buttons), at=(0.04, 0, 0.02), collide=False),
        sh.cylinder(
            "wheel",
            0.0065,
            0.005,
            color(buttons),
            sh.compose(sh.translation(0.028, -0.0025, 0.03), sh.rotation((1, 0, 0), -PI / 2)),
            12,
            False,
        ),
    ]


# ---------------------------------------------------------------------------------------------- cleaning


def spray_bottle(body: str, head: str) -> list[Part]:
    """A trigger spray bottle: a standing bottle, a trigger head with a nozzle and a trigger."""
    r = 0.033
    profile = [[0.0, 0.0], [r - 0.004, 0.0], [r, 0.006], [r, 0.13], [0.014, 0.15], [0.0, 0.15]]
    return [
        sh.revolved("bottle", profile, color(body)),
        sh.rounded_box("head", (0.06, 0.028, 0.03), 0.008, color(head), at=(0.012, 0, 0.165)),
        sh.box("trigger", (0.01, 0.012, 0.028), color(head), at=(0.03, 0, 0.14)),
        sh.cylinder(
            "nozzle",
            0.005,
            0.01,
            color("black"),
            sh.compose(sh.translation(0.042, 0, 0.172), sh.rotation((0, 1, 0), PI / 2)),
            10,
        ),
    ]


def bleach_bottle(body: str, cap: str) -> list[Part]:
    """A cleanser bottle with a moulded handle: a flattened body, a handle bar, a coloured cap."""
    squash = np.diag([1.0, 0.6, 1.0, 1.0])
    profile = [[0.0, 0.0], [0.04, 0.0], [0.045, 0.01], [0.045, 0.14], [0.02, 0.17], [0.0, 0.17]]
    return [
        sh.revolved("body", profile, color(body), transform=squash),
        sh.cylinder("cap", 0.015, 0.022, color(cap), sh.translation(0, 0, 0.168), 20),
        sh.box("label", (0.06, 0.058, 0.06), color("light_blue"), at=(0, 0, 0.07), collide=False),
    ]


def sponge(top: str, scourer: str) -> list[Part]:
    """A kitchen sponge: a soft block with a thinner scouring layer on top."""
    return [
        sh.rounded_box("foam", (0.11, 0.07, 0.03), 0.006, color(top), at=(0, 0, 0.015)),
        sh.rounded_box("scourer", (0.11, 0.07, 0.01), 0.006, color(scourer), at=(0, 0, 0.035)),
    ]


def scrub_brush(handle: str, bristles: str) -> list[Part]:
    """A hand scrub brush: a wooden back with a grip ridge and a bed of bristles underneath."""
    return [
        sh.rounded_box("bristles", (0.13, 0.05, 0.018), 0.01, color(bristles), at=(0, 0, 0.009)),
        sh.rounded_box("back", (0.14, 0.058, 0.016), 0.015, color(handle), at=(0, 0, 0.026)),
        sh.rounded_box("ridge", (0.09, 0.02, 0.016), 0.008, color(handle), at=(0, 0, 0.04)),
    ]


# ---------------------------------------------------------------------------------------------- heavy clutter
# Kinds of object that ThinkGrasp's heavy-clutter files add to the unseen split (docs/testcases.md).


def aerosol_can(body: str, cap: str, label: str, radius: float = 0.026, height: float = 0.15) -> list[Part]:
    """A standing spray can (insect repellent): a cylinder with a rounded shoulder, a cap and a label."""
    r, h = radius, height
    profile = [[0.0, 0.0], [r - 0.003, 0.0], [r, 0.004], [r, 0.8 * h], [0.72 * r, 0.88 * h], [0.0, 0.88 * h]]
    return [
        sh.revolved("can", profile, color(body)),
        sh.cylinder("cap", 0.74 * r, 0.12 * h, color(cap), sh.translation(0, 0, 0.88 * h), 24),
        sh.cylinder("label", r + 0.001, 0.35 * h, color(label), sh.translation(0, 0, 0.25 * h), 32, False),
    ]


def trigger_cleaner(
    body: str, head: str, width: float = 0.09, depth: float = 0.055, height: float = 0.16
) -> list[Part]:
    """A flat trigger spray of bathroom cleaner: a tall oval bottle under a wide trigger head."""
    r = width / 2
    profile = [[0.0, 0.0], [r - 0.004, 0.0], [r, 0.006], [r, 0.82 * height], [0.3 * r, height], [0.0, height]]
    squash = np.diag([1.0, depth / width, 1.0, 1.0])
    return [
        sh.revolved("bottle", profile, color(body), transform=squash),
        sh.rounded_box("head", (0.07, 0.03, 0.032), 0.008, color(head), at=(0.012, 0, height + 0.016)),
        sh.box("trigger", (0.01, 0.014, 0.03), color(head), at=(0.038, 0, height - 0.008)),
        sh.cylinder(
            "nozzle",
            0.005,
            0.01,
            color("black"),
            sh.compose(sh.translation(0.047, 0, height + 0.022), sh.rotation((0, 1, 0), PI / 2)),
            10,
        ),
    ]


def flip_cap_bottle(
    body: str, cap: str, width: float = 0.068, depth: float = 0.042, height: float = 0.17
) -> list[Part]:
    """A standing shampoo bottle: an oval body narrowing to a wide flip-top cap."""
    r = width / 2
    profile = [
        [0.0, 0.0],
        [r - 0.005, 0.0],
        [r, 0.008],
        [r, 0.78 * height],
        [0.62 * r, height],
        [0.0, height],
    ]
    squash = np.diag([1.0, depth / width, 1.0, 1.0])
    cap_part = sh.cylinder("cap", 0.6 * r, 0.022, color(cap), sh.translation(0, 0, height), 24)
    cap_part.mesh.apply_transform(squash)
    cap_part.hulls = [np.asarray(cap_part.mesh.vertices, dtype=np.float64)]
    return [sh.revolved("body", profile, color(body), transform=squash), cap_part]


def backpack(body: str, accent: str) -> list[Part]:
    """A small backpack lying on its back: a padded body, a front pocket with a zip, a top carry loop."""
    return [
        sh.rounded_box("body", (0.17, 0.13, 0.05), 0.02, color(body), at=(0, 0, 0.025)),
        sh.rounded_box("pocket", (0.07, 0.1, 0.028), 0.01, color(body), at=(-0.02, 0, 0.064)),
        sh.box("zip", (0.004, 0.09, 0.002), color(accent), at=(0.012, 0, 0.0785), collide=False),
        sh.rounded_box("loop", (0.024, 0.05, 0.012), 0.005, color(accent), at=(0.092, 0, 0.02)),
    ]


def battery(body: str, band: str, radius: float = 0.0072, length: float = 0.0505) -> list[Part]:
    """An AA cell lying down: a cylinder with a coloured band and the positive terminal's nub."""
    r, x1 = radius, length / 2 - 0.0015
    return [
        _along_x("cell", r, -length / 2, x1, body, r, sections=16),
        _along_x("band", r + 0.0004, x1 - 0.015, x1, band, r, sections=16, collide=False),
        _along_x("nub", 0.0026, x1, length / 2, "silver", r, sections=10),
    ]
