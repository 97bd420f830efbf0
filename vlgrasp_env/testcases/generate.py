"""Build the shipped test arrangements: ``python -m vlgrasp_env.testcases.generate [--split NAME]``.

Like the paper's test cases: 15 objects (all of the split's objects when it has fewer) in adversarial
clutter, the target(s) dropped first at the middle of the pile so the others land on and around them.
A candidate arrangement is kept only when every object stayed in the workspace, every target is still
visible from the top camera (a box of at least 15 x 15 pixels) and each target is *packed* (touching at
least two other objects) or *occluded* (at most 85% of its unoccluded pixels visible). Nothing here runs a
grasp, so the cases are not chosen for being easy for any policy.

The instruction mix follows the paper: seen = round x2, eat, container, cup x2, fruit, drink, a named
object x2; unseen = clean, container, round, cup and a named object, with unseen objects only. Settled
poses are saved lowest first, so dropping them in file order rebuilds the pile.

``heavy`` (beyond the paper, ThinkGrasp's harder setting): 30 seen objects per arrangement in a wider pile,
the same rules for keeping a candidate, five instructions of the four keyword types; the env plays them
with a budget of 50 grasps (``HEAVY_MAX_GRASPS``).
"""

from __future__ import annotations

import argparse
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from vlgrasp_env import camera as cam
from vlgrasp_env.perception import MIN_BOX, boxes_from_segmentation
from vlgrasp_env.scene import Pose, Scene
from vlgrasp_env.task import STAGES, TEST_CASE_STAGE
from vlgrasp_env.testcases import HERE, TestCase, make_test_case, parse_keyword, save_test_case
from vlgrasp_env.workspace import DEFAULT_WORKSPACE
from vlgrasp_env.world import World

#: Objects per arrangement: the stage-II count (fewer when the split has fewer objects).
NUM_OBJECTS = STAGES[TEST_CASE_STAGE].objects
MAX_TRIES = 80
OCCLUDED_FRACTION = 0.85
PACKED_CONTACTS = 2


@dataclass(frozen=True)
class CaseSpec:
    """One planned case: a keyword (and its type) and the template to write it with."""

    keyword: str
    keyword_type: str
    template: str
    slug: str
    targets: int = 1


SEEN: tuple[CaseSpec, ...] = (
    CaseSpec("round", "color_shape", "grasp a {keyword} object", "round_a"),
    CaseSpec("round", "color_shape", "I want a {keyword} object", "round_b"),
    CaseSpec("eat", "function", "get something to {keyword}", "eat", 2),
    CaseSpec("container", "general_label", "give me the {keyword}", "container", 2),
    CaseSpec("cup", "label", "I need a {keyword}", "cup_a"),
    CaseSpec("cup", "label", "give me the {keyword}", "cup_b"),
    CaseSpec("fruit", "general_label", "I need a {keyword}", "fruit", 2),
    CaseSpec("drink", "function", "get something to {keyword}", "drink", 2),
    CaseSpec("banana", "label", "give me the {keyword}", "banana"),
    CaseSpec("power drill", "label", "I need a {keyword}", "power_drill"),
)
UNSEEN: tuple[CaseSpec, ...] = (
    CaseSpec("clean", "function", "get something to {keyword}", "clean", 2),
    CaseSpec("container", "general_label", "give me the {keyword}", "container", 2),
    CaseSpec("round", "color_shape", "grasp a {keyword} object", "round"),
    CaseSpec("cup", "label", "I need a {keyword}", "cup"),
    CaseSpec("hammer", "label", "give me the {keyword}", "hammer"),
)
HEAVY: tuple[CaseSpec, ...] = (
    CaseSpec("banana", "label", "give me the {keyword}", "banana"),
    CaseSpec("drink", "function", "get something to {keyword}", "drink", 2),
    CaseSpec("fruit", "general_label", "I need a {keyword}", "fruit", 2),
    CaseSpec("round", "color_shape", "grasp a {keyword} object", "round"),
    CaseSpec("cup", "label", "I need a {keyword}", "cup"),
)
PLANS = {"seen": SEEN, "unseen": UNSEEN, "heavy": HEAVY}


@dataclass(frozen=True)
class CaseSet:
    """Which objects a folder's cases draw from, how many, and how wide the pile may be (m)."""

    objects: str
    count: int
    half_size: float
    #: Drop objects that rolled off the table again (up to this many rounds) instead of rejecting the
    #: candidate: with 30 objects almost every drop loses one or two over the edge.
    refills: int = 0


CASE_SETS = {
    "seen": CaseSet("seen", NUM_OBJECTS, 0.06),
    "unseen": CaseSet("unseen", NUM_OBJECTS, 0.06),
    "heavy": CaseSet("seen", 30, 0.12, refills=4),
}


def _text(spec: CaseSpec) -> str:
    from vlgrasp_env.language import Template

    return Template(spec.template, (spec.keyword_type,)).format(spec.keyword)


def _visible_pixels(scene: Scene, camera: cam.Camera, body: int) -> int:
    return int((cam.render(camera, scene.sim, rgb=False).segmentation == body).sum())


def _alone_pixels(scene: Scene, camera: cam.Camera, body: int) -> int:
    """Pixels the body would cover with every other object hidden (moved far below the floor)."""
    state = scene.sim.save()
    for other in scene.bodies:
        if other != body:
            scene.sim.set_body_pose(other, (0, 0, -5 - other), (0, 0, 0, 1))
    pixels = _visible_pixels(scene, camera, body)
    scene.sim.restore(state)
    scene.sim.discard(state)
    return pixels


def adversarial(scene: Scene, targets: Sequence[int], camera: cam.Camera) -> tuple[bool, str]:
    """Whether every target is visible and packed or occluded (see the module docstring)."""
    seg = cam.render(camera, scene.sim, rgb=False).segmentation
    _, visible = boxes_from_segmentation(seg, targets, MIN_BOX)
    if len(visible) != len(targets):
        return False, "a target is hidden or too small"
    notes = []
    for body in targets:
        contacts = scene.sim.bodies_in_contact(body) & set(scene.bodies)
        fraction = int((seg == body).sum()) / max(1, _alone_pixels(scene, camera, body))
        packed, occluded = len(contacts) >= PACKED_CONTACTS, fraction <= OCCLUDED_FRACTION
        if not (packed or occluded):
            return False, "a target is neither packed nor occluded"
        notes.append(f"contacts={len(contacts)} visible={fraction:.2f}")
    return True, "; ".join(notes)


def _settled_items(scene: Scene, target_keys: set[str]) -> tuple[list[tuple[str, Pose]], list[bool]]:
    """The scene's poses lowest first, and which of them are targets."""
    ordered = sorted(scene.objects, key=lambda o: Pose.from_body(o.body, scene.sim).z)
    items = [(o.name, Pose.from_body(o.body, scene.sim)) for o in ordered]
    return items, [o.key in target_keys for o in ordered]


def build_case(spec: CaseSpec, split: str, catalog: Any, rng: np.random.Generator) -> tuple[TestCase, str]:
    """Drop candidates until one is adversarial; returns the case and a note on why it qualifies."""
    from vlgrasp_env.language import satisfies

    case_set = CASE_SETS[split]
    names = catalog.names(split=case_set.objects)
    matching = [n for n in names if satisfies(catalog[n], spec.keyword, spec.keyword_type)]
    pool = [n for n in names if n not in matching]
    if not matching:
        raise ValueError(f"no {case_set.objects} object satisfies {spec.keyword_type} {spec.keyword!r}")
    world = World(catalog, DEFAULT_WORKSPACE)
    sim, camera = world.sim, world.top_camera
    reasons: Counter[str] = Counter()
    try:
        for attempt in range(MAX_TRIES):
            scene = world.build_scene()
            k = min(spec.targets, len(matching))
            targets = [matching[int(i)] for i in rng.choice(len(matching), size=k, replace=False)]
            n_other = min(case_set.count, len(names)) - k
            others = [pool[int(i)] for i in rng.choice(len(pool), size=n_other, replace=n_other > len(pool))]
            half_size = case_set.half_size + 0.005 * (attempt % 4)
            objs = scene.drop_cluttered(targets + others, rng, half_size=half_size)
            target_keys = {o.key for o in objs[:k]}
            for _ in range(case_set.refills):
                fallen = scene.remove_fallen()
                if not fallen or target_keys & {o.key for o in fallen}:
                    break
                scene.drop_cluttered([o.name for o in fallen], rng, half_size=case_set.half_size / 2)
            if scene.remove_fallen() or not target_keys <= {o.key for o in scene.objects}:
                reasons["an object left the workspace in the drop"] += 1
                continue
            target_names = {o.key: o.name for o in objs[:k]}
            keys = set(target_names)
            items, flags = _settled_items(scene, keys)
            # Drop the saved poses again until they reproduce themselves (the env loads them that way).
            for _ in range(3):
                scene = world.build_scene()
                loaded = scene.place_sequentially(items)
                moved = max(
                    float(np.linalg.norm(np.subtract(Pose.from_body(o.body, sim).position, pose.position)))
                    for o, (_, pose) in zip(loaded, items, strict=True)
                )
                keys = {o.key for o, flag in zip(loaded, flags, strict=True) if flag}
                if moved < 0.01:
                    break  # ``items`` reload in place: keep them
                items, flags = _settled_items(scene, keys)
            if scene.remove_fallen() or moved >= 0.01:
                reasons["the saved poses do not reload in place"] += 1
                continue
            target_bodies = [o.body for o in scene.objects if o.key in keys]
            ok, note = adversarial(scene, target_bodies, camera)
            if not ok:
                reasons[note] += 1
                continue
            target_idx = [i for i, flag in enumerate(flags) if flag]
            all_targets = [
                i
                for i, (name, _) in enumerate(items)
                if satisfies(catalog[name], spec.keyword, spec.keyword_type)
            ]
            if sorted(target_idx) != all_targets:
                raise RuntimeError(f"{spec.slug}: a distractor satisfies {spec.keyword!r}")
            case = make_test_case(_text(spec), target_idx, items, name=spec.slug)
            return case, f"attempt {attempt + 1}: {note}"
        raise RuntimeError(
            f"no adversarial arrangement for {spec.slug} in {MAX_TRIES} tries: {dict(reasons)}"
        )
    finally:
        world.close()


def check_reload(case: TestCase, catalog: Any) -> float:
    """Drop the saved case again; returns the largest object displacement from the saved poses (m)."""
    world = World(catalog)
    sim = world.sim
    try:
        scene = world.build_scene(fresh=False)
        objs = scene.place_sequentially([(o.reference, o.pose) for o in case.objects])
        moved = [
            np.linalg.norm(np.subtract(Pose.from_body(obj.body, sim).position, o.pose.position))
            for obj, o in zip(objs, case.objects, strict=True)
        ]
        return float(max(moved))
    finally:
        world.close()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--split", choices=["seen", "unseen", "heavy", "all"], default="all")
    parser.add_argument("--seed", type=int, default=2023)
    parser.add_argument("--out", type=Path, default=HERE, help="folder holding seen/ and unseen/")
    args = parser.parse_args(argv)
    from vlgrasp_env.objects import ObjectCatalog

    catalog = ObjectCatalog.default()
    splits = list(PLANS) if args.split == "all" else [args.split]
    for split in splits:
        rng = np.random.default_rng([args.seed, list(PLANS).index(split)])
        plans = PLANS[split]
        for i, spec in enumerate(tqdm(plans, desc=f"{split} cases")):
            case, note = build_case(spec, split, catalog, rng)
            keyword = parse_keyword(case.instruction, catalog)
            if keyword != (spec.keyword, spec.keyword_type):
                raise RuntimeError(f"{spec.slug}: the instruction parses as {keyword}, planned {spec}")
            path = save_test_case(case, args.out / split / f"{i:02d}_{spec.slug}.txt")
            moved = check_reload(case, catalog)
            tqdm.write(
                f"{path.name}: {case.instruction!r}, {len(case.objects)} objects, {note}, "
                f"reload moves {moved:.3f} m"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
