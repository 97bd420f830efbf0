"""Grasp-candidate quality: each object alone, and cluttered scenes, executed in simulation.

    python -m benchmarks.grasp_quality --json [--quick]

Singles: every seen and unseen catalog object alone in ``--poses`` random drop poses; the cloud comes from
the env's cameras (``vlgrasp_env.camera``), the candidates from the default proposer, and each of the top
10 is executed from the same saved state with the floating grasp primitive. Clutter: ``--scenes`` scenes of
15 objects dropped into the stage-II pile; coverage is the fraction of visible objects (at least 15 x 15
pixels in the top view, the env's box rule) with at least one candidate, a candidate belonging to the object
whose cloud points are nearest its centre; the top 10 of each scene are executed and their lift rate is
reported per score bucket. Margin (skipped with ``--no-margin``): every executed clutter grasp is played
again moved by 1 mm and turned by 1 degree (random directions), and once more in two rebuilt copies of the
pile, one of which also holds an idle UR5e far from the table; ``margin`` gives the fraction of grasps
whose outcome (the object lifted, or none) stays the same each way. Per object, ``per_object`` gives the
top-1 and top-10 success alone (the table in docs/grasping.md).
Every proposal is timed (wall clock and process CPU time, with the load).
Each pile's candidates are compared with those of the numpy reference path (``compiled=False``, untimed),
and a fresh process's cost of readying the compiled kernels is measured with an empty and a filled cache.

Size: one benchmark script together with the two figures drawn from its runs.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from benchmarks.common import publish
from vlgrasp_env import camera as cam
from vlgrasp_env.grasping import AntipodalGraspProposer, GraspSet, PointCloud
from vlgrasp_env.objects import ObjectCatalog
from vlgrasp_env.scene import Pose
from vlgrasp_env.sim import Sim
from vlgrasp_env.task import STAGES
from vlgrasp_env.workspace import DEFAULT_WORKSPACE
from vlgrasp_env.world import World

TOP_K = 10
MIN_VISIBLE_PIXELS = 15 * 15
CLUTTER_OBJECTS = STAGES[2].objects
TARGETS = {
    "top1_success": 0.95,
    "top10_mean_success": 0.90,
    "clutter_coverage": 0.95,
    "median_proposal_ms": 150,
    "margin.same_when_nudged": 0.90,
}
#: Every object's own top-1 success over its poses must reach this (``objects_below_top1_bar``).
PER_OBJECT_TOP1 = 0.8


@dataclass
class Tally:
    top1: list[bool] = field(default_factory=list)
    top10: list[float] = field(default_factory=list)
    proposal_ms: list[float] = field(default_factory=list)
    proposal_cpu_ms: list[float] = field(default_factory=list)
    no_candidates: list[str] = field(default_factory=list)
    per_object: dict[str, list[bool]] = field(default_factory=dict)
    #: per object, the lift rate of the top TOP_K of each pose
    per_object_top10: dict[str, list[float]] = field(default_factory=dict)
    missed: list[str] = field(default_factory=list)
    clutter_by_score: list[tuple[float, bool]] = field(default_factory=list)
    #: per executed clutter grasp: same outcome when nudged, and same outcome with an idle robot standing by
    same_when_nudged: list[bool] = field(default_factory=list)
    same_with_idle_robot: list[bool] = field(default_factory=list)
    identical_to_numpy: list[bool] = field(default_factory=list)


class Bench:
    """One simulator with a scene, the env's cameras, the proposer and the floating gripper."""

    def __init__(
        self,
        catalog: ObjectCatalog,
        seed: int,
        extra_samples: int | None = None,
        outline_check: bool = True,
    ) -> None:
        self.world = World(catalog, DEFAULT_WORKSPACE, robot="floating")
        self.sim = self.world.sim
        self.scene = self.world.build_scene(fresh=False)
        self.robot = self.world.add_robot()
        self.cameras = self.world.cloud_cameras
        options: dict[str, Any] = {"outline_check": outline_check}
        if extra_samples is not None:
            options["extra_samples"] = extra_samples
        self.proposer = AntipodalGraspProposer(seed=seed, **options)
        #: the numpy reference of the compiled loops, run (untimed) on every pile to check equality
        self.reference = AntipodalGraspProposer(seed=seed, compiled=False, **options)
        self.rng = np.random.default_rng(seed)

    def observe(self) -> tuple[PointCloud, cam.CameraImage]:
        images = [cam.render(c, self.sim, rgb=False) for c in self.cameras]
        cloud = cam.point_cloud_from_images(images, DEFAULT_WORKSPACE, only_bodies=self.scene.bodies)
        return cloud, images[0]

    def propose(self, cloud: PointCloud, tally: Tally) -> GraspSet:
        start, cpu = time.perf_counter(), time.process_time()
        grasps = self.proposer.propose(cloud, DEFAULT_WORKSPACE, self.rng)
        tally.proposal_ms.append(1000.0 * (time.perf_counter() - start))
        tally.proposal_cpu_ms.append(1000.0 * (time.process_time() - cpu))
        return grasps

    def attempt(
        self, grasps: GraspSet, k: int, state: int, pose: tuple[np.ndarray, np.ndarray] | None = None
    ) -> int | None:
        """Execute grasp k from the saved state (at ``pose`` instead of its own, if given); the body it
        lifted (or None)."""
        self.sim.restore(state)
        position, quaternion = pose or (grasps.positions[k], grasps.quaternions[k])
        outcome = self.robot.execute_grasp(position, quaternion, float(grasps.widths[k]), self.scene.bodies)
        self.robot.reset()
        return outcome.grasped_body


#: The margin test moves every executed top grasp of a clutter scene by this much (m) in a random direction
#: and turns it by MARGIN_TURN_DEG about a random axis, then plays it again from the same state.
MARGIN_SHIFT = 0.001
MARGIN_TURN_DEG = 1.0
#: The nudges are drawn from their own generator, so the scenes are those of a run without the margin test.
MARGIN_SEED = 7
#: Where the margin test's idle second robot (a UR5e with its gripper) stands: far from the table, every
#: camera and the parked floating gripper, so it touches nothing.
IDLE_ROBOT_BASE = (5.0, 5.0, 0.0)


def nudged(
    position: np.ndarray, quaternion: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The grasp pose moved by MARGIN_SHIFT along a random direction and turned by MARGIN_TURN_DEG about a
    random axis (applied in the world frame)."""
    direction, axis = rng.normal(size=3), rng.normal(size=3)
    shift = MARGIN_SHIFT * direction / np.linalg.norm(direction)
    turn = Rotation.from_rotvec(np.radians(MARGIN_TURN_DEG) * axis / np.linalg.norm(axis))
    return position + shift, (turn * Rotation.from_quat(quaternion)).as_quat()


class Replicas:
    """Two more worlds that rebuild a scene from its poses: one like the bench's, one with an idle UR5e
    loaded before the floating gripper. The same grasp played in both asks whether a robot that touches
    nothing changes its outcome (both are built the same way, so only the idle robot differs)."""

    def __init__(self, catalog: ObjectCatalog) -> None:
        from vlgrasp_env.robots.ur5e import UR5eGripper

        self.worlds = [World(catalog, DEFAULT_WORKSPACE, robot="floating") for _ in range(2)]
        self.scenes = [world.build_scene(fresh=False) for world in self.worlds]
        UR5eGripper(self.worlds[1].sim, base_position=IDLE_ROBOT_BASE).reset()
        self.robots = [world.add_robot() for world in self.worlds]

    def rebuild(self, bench: Bench) -> list[int]:
        """Place the bench scene's objects at their exact poses in both worlds; one saved state each."""
        poses = [bench.sim.body_pose(o.body) for o in bench.scene.objects]
        states = []
        for world, scene in zip(self.worlds, self.scenes, strict=True):
            scene.clear()
            for obj, (pos, orn) in zip(bench.scene.objects, poses, strict=True):
                placed = scene.add_object(obj.name, Pose(*pos))
                world.sim.set_body_pose(placed.body, pos, orn)
            states.append(world.sim.save())
        return states

    def outcomes(self, grasps: GraspSet, k: int, states: list[int]) -> list[int | None]:
        """The index (in scene order) of the object grasp k lifts in each world, or None."""
        out: list[int | None] = []
        for world, scene, robot, state in zip(self.worlds, self.scenes, self.robots, states, strict=True):
            world.sim.restore(state)
            result = robot.execute_grasp(
                grasps.positions[k], grasps.quaternions[k], float(grasps.widths[k]), scene.bodies
            )
            robot.reset()
            out.append(None if result.grasped_body is None else scene.bodies.index(result.grasped_body))
        return out

    def discard(self, states: list[int]) -> None:
        for world, state in zip(self.worlds, states, strict=True):
            world.sim.discard(state)

    def close(self) -> None:
        for world in self.worlds:
            world.close()


def run_singles(bench: Bench, names: Sequence[str], poses: int, tally: Tally, progress: bool) -> None:
    jobs = [(name, i) for name in names for i in range(poses)]
    for name, _ in tqdm(jobs, desc="single objects", unit="pose", disable=not progress):
        bench.scene.clear()
        (obj,) = bench.scene.drop_scattered([name], bench.rng)
        bench.scene.remove_fallen()
        if not bench.scene.objects:
            continue
        cloud, _ = bench.observe()
        grasps = bench.propose(cloud, tally)
        if len(grasps) == 0:
            tally.top1.append(False)
            tally.top10.append(0.0)
            tally.no_candidates.append(name)
            tally.per_object.setdefault(name, []).append(False)
            tally.per_object_top10.setdefault(name, []).append(0.0)
            continue
        state = bench.sim.save()
        hits = [bench.attempt(grasps, k, state) == obj.body for k in range(min(TOP_K, len(grasps)))]
        bench.sim.restore(state)
        bench.sim.discard(state)
        tally.top1.append(hits[0])
        tally.top10.append(float(np.mean(hits + [False] * (TOP_K - len(hits)))))
        tally.per_object.setdefault(name, []).append(hits[0])
        tally.per_object_top10.setdefault(name, []).append(tally.top10[-1])


#: How many of the objects whose top-10 grasps lift least the results list.
WEAKEST = 10


def per_object_table(tally: Tally, splits: dict[str, str]) -> dict[str, dict[str, object]]:
    """Per object (by name): its split, how many poses were tried, and its top-1 and top-10 success."""
    return {
        name: {
            "split": splits[name],
            "poses": len(hits),
            "top1": round(float(np.mean(hits)), 3),
            "top10": round(float(np.mean(tally.per_object_top10[name])), 3),
        }
        for name, hits in sorted(tally.per_object.items())
    }


def weakest_objects(rates: dict[str, list[float]]) -> dict[str, float]:
    """The WEAKEST objects by mean top-10 lift rate over their poses, lowest first (ties by name)."""
    means = sorted((float(np.mean(r)), name) for name, r in rates.items() if r)
    return {name: round(mean, 3) for mean, name in means[:WEAKEST]}


SCORE_BUCKETS = (0.0, 0.3, 0.5, 0.7, 0.9, 1.0001)


def success_by_score(records: list[tuple[float, bool]]) -> dict[str, dict[str, float]]:
    """Lift rate of executed candidates per score bucket ("lo-hi": attempts, success)."""
    out: dict[str, dict[str, float]] = {}
    for lo, hi in itertools.pairwise(SCORE_BUCKETS):
        hits = [ok for score, ok in records if lo <= score < hi]
        if hits:
            out[f"{lo:.1f}-{min(hi, 1.0):.1f}"] = {"attempts": len(hits), "success": float(np.mean(hits))}
    return out


def grasp_owners(cloud: PointCloud, grasps: GraspSet) -> np.ndarray:
    """The object id of the cloud point nearest each grasp centre."""
    if len(grasps) == 0 or cloud.object_ids is None or len(cloud) == 0:
        return np.zeros(0, dtype=np.int64)
    from scipy.spatial import cKDTree

    _, idx = cKDTree(cloud.points).query(grasps.positions)
    return np.asarray(cloud.object_ids)[idx]


def same_grasps(a: GraspSet, b: GraspSet) -> bool:
    """Bit-for-bit equal grasp sets (positions, quaternions, widths, scores, in the same order)."""
    return all(
        np.array_equal(x, y)
        for x, y in (
            (a.positions, b.positions),
            (a.quaternions, b.quaternions),
            (a.widths, b.widths),
            (a.scores, b.scores),
        )
    )


def run_clutter(
    bench: Bench,
    names: Sequence[str],
    scenes: int,
    tally: Tally,
    progress: bool,
    figure: Path | None = None,
    replicas: Replicas | None = None,
) -> tuple[list[float], list[bool]]:
    """Coverage and top-1 lifts of ``scenes`` piles; with ``replicas``, also the margin of every executed
    grasp (``Tally.same_when_nudged``, ``Tally.same_with_idle_robot``)."""
    coverage: list[float] = []
    nudge_rng = np.random.default_rng(MARGIN_SEED)
    top1: list[bool] = []
    for _ in tqdm(range(scenes), desc="clutter scenes", unit="scene", disable=not progress):
        bench.scene.clear()
        chosen = list(bench.rng.choice(names, size=CLUTTER_OBJECTS, replace=len(names) < CLUTTER_OBJECTS))
        bench.scene.drop_cluttered(chosen, bench.rng)
        bench.scene.remove_fallen()
        cloud, top = bench.observe()
        rng_before = copy.deepcopy(bench.rng)  # the reference draws the same samples
        grasps = bench.propose(cloud, tally)
        reference = bench.reference.propose(cloud, DEFAULT_WORKSPACE, rng_before)
        tally.identical_to_numpy.append(same_grasps(grasps, reference))
        if figure is not None and not coverage:
            draw_candidates(bench, grasps, figure)
        ids, counts = np.unique(top.segmentation, return_counts=True)
        visible = {
            int(i)
            for i, n in zip(ids, counts, strict=True)
            if i in bench.scene.bodies and n >= MIN_VISIBLE_PIXELS
        }
        owners = set(grasp_owners(cloud, grasps).tolist())
        if visible:
            coverage.append(len(visible & owners) / len(visible))
        for body in visible - owners:
            obj = bench.scene.by_body(body)
            if obj is not None:
                tally.missed.append(obj.name)
        if len(grasps):
            state = bench.sim.save()
            twins = None if replicas is None else replicas.rebuild(bench)
            for k in range(min(TOP_K, len(grasps))):
                body = bench.attempt(grasps, k, state)
                lifted = body is not None
                if k == 0:
                    top1.append(lifted)
                tally.clutter_by_score.append((float(grasps.scores[k]), lifted))
                if replicas is not None and twins is not None:
                    pose = nudged(grasps.positions[k], grasps.quaternions[k], nudge_rng)
                    tally.same_when_nudged.append(bench.attempt(grasps, k, state, pose) == body)
                    alone, beside = replicas.outcomes(grasps, k, twins)
                    tally.same_with_idle_robot.append(alone == beside)
            if replicas is not None and twins is not None:
                replicas.discard(twins)
            bench.sim.restore(state)
            bench.sim.discard(state)
        else:
            top1.append(False)
    return coverage, top1


_KERNEL_TIMER = """
import json, time
from vlgrasp_env.grasping import antipodal
from vlgrasp_env.grasping.gripper_geometry import robotiq_geometry
from vlgrasp_env.robots.primitive import PREGRASP_DISTANCE
robotiq_geometry(sweep=PREGRASP_DISTANCE)
start = time.perf_counter()
antipodal.compile_kernels()
print(json.dumps({"seconds": time.perf_counter() - start}))
"""


def kernel_first_call_s() -> dict[str, float]:
    """Seconds a fresh process spends readying the proposer's compiled kernels: with an empty numba cache
    (the compile, once per install) and then with that cache filled (every later process)."""
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for key in ("compile_empty_cache", "load_from_cache"):
            run = subprocess.run(
                [sys.executable, "-c", _KERNEL_TIMER], env=env, capture_output=True, text=True, check=True
            )
            out[key] = round(float(json.loads(run.stdout.strip().splitlines()[-1])["seconds"]), 3)
    return out


def _score_colour(score: float) -> tuple[int, int, int]:
    """Red (low) to green (high), RGB."""
    t = float(np.clip(score, 0.0, 1.0))
    return (int(255 * (1 - t)), int(200 * t + 55 * (1 - t) * 0), 40)


def draw_candidates(bench: Bench, grasps: GraspSet, path: Path, size: int = 672) -> None:
    """The scene from above with every candidate: a bar across the closing axis as wide as the opening,
    ticks for the pads, coloured by score; the best one is drawn thick and white-rimmed."""
    import cv2
    from scipy.spatial.transform import Rotation

    camera = cam.top_down_camera(DEFAULT_WORKSPACE, size=size)
    image = np.ascontiguousarray(cam.render(camera, bench.sim).rgb.copy())
    rot = Rotation.from_quat(grasps.quaternions).as_matrix() if len(grasps) else np.zeros((0, 3, 3))
    for k in range(len(grasps) - 1, -1, -1):  # best last, so it is on top
        x, y = rot[k][:, 0], rot[k][:, 1]
        half = 0.5 * float(grasps.widths[k]) + 0.006
        c = grasps.positions[k]
        ends = camera.project(np.array([c - x * half, c + x * half])).round().astype(int)
        ticks = (
            camera.project(
                np.array(
                    [
                        c - x * half - y * 0.011,
                        c - x * half + y * 0.011,
                        c + x * half - y * 0.011,
                        c + x * half + y * 0.011,
                    ]
                )
            )
            .round()
            .astype(int)
        )
        colour = _score_colour(float(grasps.scores[k]))
        thick = 4 if k == 0 else 2
        if k == 0:
            cv2.line(image, tuple(ends[0]), tuple(ends[1]), (255, 255, 255), thick + 3)
        cv2.line(image, tuple(ends[0]), tuple(ends[1]), colour, thick)
        cv2.line(image, tuple(ticks[0]), tuple(ticks[1]), colour, thick)
        cv2.line(image, tuple(ticks[2]), tuple(ticks[3]), colour, thick)
    label = f"{len(grasps)} candidates (red = low score, green = high; thick = best)"
    cv2.putText(image, label, (10, size - 14), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 2)
    import imageio.v3 as iio

    iio.imwrite(path, image)


def draw_grasp_frame(path: Path, size: int = 520) -> None:
    """The grasp frame on the gripper holding a box: origin between the pads, x closing, z approach."""
    import cv2
    import imageio.v3 as iio

    from vlgrasp_env.robots.robotiq import Robotiq2F85

    sim = Sim()
    try:
        bullet = sim.bullet
        gripper = Robotiq2F85(sim, (0.0, 0.0, 0.0))
        width = 0.04
        angle = gripper.angle_for_gap(width)
        depth = gripper.pad_depth(angle)
        # grasp frame at the origin with a top-down approach (z down); the base sits depth above it
        quat = bullet.getQuaternionFromEuler((np.pi, 0.0, 0.0))
        bullet.resetBasePositionAndOrientation(gripper.body, (0.0, 0.0, depth), quat)
        gripper.set_opening_angle(angle)
        box = bullet.createVisualShape(
            bullet.GEOM_BOX, halfExtents=(width / 2, 0.015, 0.03), rgbaColor=(0.9, 0.7, 0.2, 1)
        )
        bullet.createMultiBody(0, -1, box, (0.0, 0.0, 0.0))
        camera = cam.Camera(
            size, size, 40.0, eye=(0.1, -0.3, 0.16), target=(0.0, 0.0, 0.06), near=0.05, far=2.0
        )
        image = np.ascontiguousarray(cam.render(camera, sim).rgb.copy())
        origin = np.zeros(3)
        axes = {
            "x: closing": (np.array([1.0, 0.0, 0.0]), (230, 40, 40)),
            "y = z cross x": (np.array([0.0, -1.0, 0.0]), (40, 170, 40)),
            "z: approach": (np.array([0.0, 0.0, -1.0]), (40, 80, 230)),
        }
        o = camera.project(origin[None])[0].round().astype(int)
        for row, (name, (_, colour)) in enumerate(axes.items()):
            cv2.putText(image, name, (10, 84 + 26 * row), cv2.FONT_HERSHEY_SIMPLEX, 0.6, colour, 2)
        for _name, (axis, colour) in axes.items():
            tip = camera.project((origin + 0.06 * axis)[None])[0].round().astype(int)
            cv2.arrowedLine(image, tuple(o), tuple(tip), colour, 3, tipLength=0.15)
        cv2.circle(image, tuple(o), 6, (0, 0, 0), -1)
        cv2.putText(
            image,
            "origin: midway between the pad centres",
            (10, 24),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.6,
            (0, 0, 0),
            2,
        )
        cv2.putText(
            image, "top-down grasp: z = (0, 0, -1)", (10, 50), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 2
        )
        iio.imwrite(path, image)
    finally:
        sim.close()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="a subset that runs in under a minute")
    parser.add_argument("--poses", type=int, default=5, help="random poses per object (default 5)")
    parser.add_argument("--scenes", type=int, default=20, help="cluttered scenes (default 20)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--extra-samples",
        type=int,
        default=None,
        help="the proposer's second-round contacts (default: the proposer's default; 0 = first round only)",
    )
    parser.add_argument(
        "--objects",
        default=None,
        help="comma-separated catalog names to try alone instead of every object (development runs)",
    )
    parser.add_argument(
        "--no-outline-check",
        action="store_true",
        help="propose without the outline check (to measure what it does; not the env's proposer)",
    )
    parser.add_argument(
        "--no-margin",
        action="store_true",
        help="skip the margin test (each clutter grasp nudged, and played beside an idle robot)",
    )
    parser.add_argument("--name", default=None, help="result file name (default grasp_quality[_quick])")
    parser.add_argument(
        "--figures",
        type=Path,
        default=None,
        help="also draw grasp_frame.png and grasp_candidates.png (first clutter scene) into this folder",
    )
    args = parser.parse_args(argv)
    if args.poses < 1 or args.scenes < 0:
        parser.error("--poses must be >= 1 and --scenes >= 0")
    if args.extra_samples is not None and args.extra_samples < 0:
        parser.error(f"--extra-samples must be >= 0, got {args.extra_samples}")

    catalog = ObjectCatalog.default()
    splits = {name: split for split in ("seen", "unseen") for name in catalog.names(split)}
    names = list(splits)
    if args.objects is not None:
        names = [n.strip() for n in args.objects.split(",") if n.strip()]
        unknown = sorted(set(names) - set(splits))
        if unknown or not names:
            parser.error(
                f"--objects: not catalog objects: {unknown or args.objects!r}; see ObjectCatalog.names()"
            )
    poses, scenes = args.poses, args.scenes
    if args.quick:
        names = list(np.random.default_rng(args.seed).choice(names, size=min(12, len(names)), replace=False))
        poses, scenes = 1, min(scenes, 3)
    progress = not args.json or sys.stderr.isatty()
    bench = Bench(catalog, args.seed, args.extra_samples, outline_check=not args.no_outline_check)
    tally = Tally()
    start = time.perf_counter()
    run_singles(bench, names, poses, tally, progress)
    single_ms, single_cpu = list(tally.proposal_ms), list(tally.proposal_cpu_ms)
    if args.figures is not None:
        args.figures.mkdir(parents=True, exist_ok=True)
        draw_grasp_frame(args.figures / "grasp_frame.png")
    figure = None if args.figures is None else args.figures / "grasp_candidates.png"
    replicas = None if args.no_margin else Replicas(catalog)
    coverage, clutter_top1 = run_clutter(
        bench, catalog.names("seen"), scenes, tally, progress, figure, replicas
    )
    if replicas is not None:
        replicas.close()
    first_call = kernel_first_call_s()
    clutter_ms = tally.proposal_ms[len(single_ms) :]
    clutter_cpu = tally.proposal_cpu_ms[len(single_cpu) :]
    result = {
        "benchmark": "grasp_quality",
        "quick": bool(args.quick),
        "seed": args.seed,
        "objects": len(names),
        "poses_per_object": poses,
        "single_trials": len(tally.top1),
        "top1_success": float(np.mean(tally.top1)) if tally.top1 else None,
        "top10_mean_success": float(np.mean(tally.top10)) if tally.top10 else None,
        "clutter_scenes": scenes,
        "clutter_coverage": float(np.mean(coverage)) if coverage else None,
        "clutter_top1_success": float(np.mean(clutter_top1)) if clutter_top1 else None,
        "clutter_top10_success_by_score": success_by_score(tally.clutter_by_score),
        "margin": {
            "grasps": len(tally.same_when_nudged),
            "shift_m": MARGIN_SHIFT,
            "turn_deg": MARGIN_TURN_DEG,
            "same_when_nudged": float(np.mean(tally.same_when_nudged)) if tally.same_when_nudged else None,
            "same_with_idle_robot": (
                float(np.mean(tally.same_with_idle_robot)) if tally.same_with_idle_robot else None
            ),
        },
        "median_proposal_ms": float(np.median(tally.proposal_ms)) if tally.proposal_ms else None,
        "median_proposal_ms_single": float(np.median(single_ms)) if single_ms else None,
        "median_proposal_ms_clutter": float(np.median(clutter_ms)) if clutter_ms else None,
        "median_proposal_cpu_ms_single": float(np.median(single_cpu)) if single_cpu else None,
        "median_proposal_cpu_ms_clutter": float(np.median(clutter_cpu)) if clutter_cpu else None,
        "kernel_first_call_s": first_call,
        "clutter_identical_to_numpy": (
            float(np.mean(tally.identical_to_numpy)) if tally.identical_to_numpy else None
        ),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "no_candidate_objects": sorted(set(tally.no_candidates)),
        "clutter_missed_objects": dict(sorted(Counter(tally.missed).items())),
        "failed_top1_objects": sorted(n for n, hits in tally.per_object.items() if not all(hits)),
        "weakest_top10_objects": weakest_objects(tally.per_object_top10),
        "per_object_top1_bar": PER_OBJECT_TOP1,
        "objects_below_top1_bar": sorted(
            n for n, hits in tally.per_object.items() if float(np.mean(hits)) < PER_OBJECT_TOP1
        ),
        "per_object": per_object_table(tally, splits),
        "max_grasps": bench.proposer.max_grasps,
        "extra_samples": bench.proposer.extra_samples,
        "outline_check": bench.proposer.outline_check,
        "targets": TARGETS,
        "wall_s": round(time.perf_counter() - start, 1),
    }
    publish(args.name or ("grasp_quality_quick" if args.quick else "grasp_quality"), result, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
