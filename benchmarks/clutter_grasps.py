"""Why grasps fail in dense clutter: every oracle attempt classified, on test arrangements and random scenes.

    python -m benchmarks.clutter_grasps --json            # 15 arrangements x 3 runs + 30 random scenes
    python -m benchmarks.clutter_grasps --scenes 30 --runs 0 --figure docs/clutter_failures.png
    python -m benchmarks.clutter_grasps --runs 0 --scenes 0 --dev runs/dev-cases --dev-runs 2

The oracle (:mod:`benchmarks.oracle`) knows the targets, so what it fails at is the grasping, not the
grounding. Each attempt that lifts nothing, or lifts another object although the grasp lay on a target, is
put in one class, read from the robot's own report (:class:`~vlgrasp_env.robots.base.GraspOutcome`: the
descent stopped early, which bodies touched the pads after closing) and the grasp's owner (the body of the
cloud point nearest the grasp centre):

- ``pre-grasp collision`` / ``unreachable``: refused before any motion;
- ``blocked descent``: the gripper met something on the way down and nothing was lifted;
- ``closed on a neighbour``: after closing, a body other than the grasp's owner touched the pads;
- ``not between the pads``: after closing, the owner did not touch both pads and no other body did;
- ``slip during lift``: the owner was held between both pads after closing, yet not lifted;
- ``lifted the wrong object``: a grasp on a target lifted another object.

Each attempt also notes how many bodies lay on the grasp's owner (``bodies_on_owner``), and the summary
splits a target's lifts and slips by score, by distance from its centre of mass and by that load.
Observations are counted too: a target hidden from the top camera, a visible target without any proposed
grasp on it, and a visible target whose box owns none of the grasps (the box-grasp map a policy sees),
with the cause (``NO_GRASP_CAUSES``: the proposer's ``diagnose`` tries every contact on the target and names
the stage at which all of them fail).
The random scenes (stage II, seeds from ``SCENE_SEED_BASE``, disjoint from training and validation) are
where the grasping is developed; the test arrangements only measure it. So are the *dev arrangements*,
adversarial piles made by the test-case generator with other seeds (``python -m
vlgrasp_env.testcases.generate --split seen --seed 11 --out runs/dev-cases/s11``, seeds 11 to 16 for the
60 the oracle's rules were chosen on), played with ``--dev FOLDER`` (every ``*.txt`` below it).
``--figure`` draws a few failures of each class (top-down view, the grasp's closing line and centre).

Two kinds of option ask what a failure class would take, without changing the env: ``--clear-resting``
has the oracle first clear a body lying on a target (a pinned target slips out of the pads), and the
what-if options (``--grip-force``, ``--lift-speed``, ``--lift-accel``, ``--pad-friction``,
``--pad-spinning-friction``, ``--no-outline-check``) set the grasp primitive's, the pads' or the proposer's
constant for the run. A what-if run measures other physics than the
env's, and its result says so (``what_if``).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import importlib
import math
import sys
import time
from collections import Counter
from collections.abc import Callable, Collection, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from benchmarks.common import max_clears_option, parse_max_clears, parse_splits, publish, write_result
from benchmarks.oracle import ScriptedPolicy
from vlgrasp_agents.baselines.oracle import CLEARING_SCORE, MAX_CLEARS, untried
from vlgrasp_agents.evaluation import run_episode
from vlgrasp_env.env import VLGraspClutterEnv
from vlgrasp_env.testcases import list_test_cases, load_test_case

#: Random scenes are seeded from here: above the training (seed * 1e6 + episode) and validation (2e9 + i)
#: seeds, so the grasping is never developed on a scene any other job uses.
SCENE_SEED_BASE = 3_000_000_000
FAILURE_CLASSES = (
    "pre-grasp collision",
    "unreachable",
    "blocked descent",
    "closed on a neighbour",
    "not between the pads",
    "slip during lift",
    "lifted the wrong object",
)
FIGURE_PER_CLASS = 3
#: Why a visible target's box owns no grasp, latest stage first (an observation with several visible
#: targets counts under the latest stage any of them reached): ``AntipodalGraspProposer.diagnose``'s
#: answers, and the proposer's grasps on the target that the box-grasp map gave to no box.
NO_GRASP_CAUSES = (
    "box owns none of its grasps",
    "missed by sampling",
    "every fit on it collides",
    "no antipodal fit on it",
    "too few points",
    "not in the cloud",
)
#: What-if options: the primitive's and the gripper's constants a run may set for itself (option, module,
#: constant). They change the physics the run measures, so its results are not the env's; the result
#: records them (``what_if``). They answer whether a failure class comes from the grasp primitive (the
#: grip force and the lift profile) or from the pads' friction, without touching the env.
WHAT_IF = (
    ("grip_force", "vlgrasp_env.robots.primitive", "GRIP_FORCE"),
    ("lift_speed", "vlgrasp_env.robots.primitive", "LIFT_SPEED"),
    ("lift_accel", "vlgrasp_env.robots.primitive", "LIFT_ACCEL"),
    ("pad_friction", "vlgrasp_env.robots.robotiq", "PAD_FRICTION"),
    ("pad_spinning_friction", "vlgrasp_env.robots.robotiq", "PAD_SPINNING_FRICTION"),
    ("outline_check", "vlgrasp_env.grasping.antipodal", "OUTLINE_CHECK"),
)
#: What-if options that switch something off (``--no-...``) rather than set a number.
SWITCHES = ("outline_check",)
#: A body lies on another when their nearest points come this close (m) with the contact normal within
#: about 45 degrees of vertical (each attempt's ``bodies_on_owner``, and ``--clear-resting``).
RESTING_GAP = 0.002
RESTING_NORMAL_Z = 0.7


def classify(attempt: dict[str, Any]) -> str | None:
    """The failure class of one attempt (None: it lifted what it aimed at, or cleared a neighbour)."""
    outcome, owner = attempt["outcome"], attempt["owner"]
    if outcome in ("target", "other") and not (outcome == "other" and attempt["on_target"]):
        return None
    if outcome == "other":
        return "lifted the wrong object"
    reason = attempt["reason"]
    if reason == "collision":
        return "pre-grasp collision"
    if reason == "unreachable":
        return "unreachable"
    touching = dict(attempt["touching_after_close"])
    if touching.get(owner, 0) == 2:
        return "slip during lift"
    if attempt["blocked"]:
        return "blocked descent"
    if any(body != owner for body in touching):
        return "closed on a neighbour"
    return "not between the pads"


class DiagnosedOracle(ScriptedPolicy):
    """The oracle, recording per attempt the grasp's owner and the robot's report (and a picture)."""

    def __init__(
        self,
        env: VLGraspClutterEnv,
        keep_pictures: bool = False,
        max_clears: int | None = MAX_CLEARS,
        clear_resting: bool = False,
    ) -> None:
        super().__init__(env, "oracle", max_clears)
        self.keep_pictures = keep_pictures
        #: First clear a body lying on a target (with a strong grasp), within the episode's clears.
        self.clear_resting = clear_resting
        self._extra: dict[str, Any] = {}

    def choose(self, observation: dict[str, Any]) -> tuple[int, str]:
        if self.clear_resting and (self.max_clears is None or self.cleared < self.max_clears):
            choice = resting_clear(self.env, self._failed)
            if choice is not None:
                return choice, "clear"
        return super().choose(observation)

    def act(self, observation: dict[str, Any], action_mask: np.ndarray) -> int:
        action = super().act(observation, action_mask)
        env = self.env
        owner = int(env.grasp_owners()[action])
        bodies = env.box_bodies.tolist()
        self._extra = {"owner": owner, "on_target": owner in env.target_bodies}
        self._extra.update(grasp_geometry(env, action, owner))
        in_scene = env.scene is not None and owner in env.scene.bodies
        self._extra["bodies_on_owner"] = len(resting_on(env, {owner})) if in_scene else None
        self._extra["no_grasp_cause"] = no_grasp_cause(env, observation)
        if self.keep_pictures:
            g = env.grasp_set
            self._extra["picture"] = (
                env.top_view.copy(),
                g.positions[action].copy(),
                g.quaternions[action].copy(),
                float(g.widths[action]),
                [b for b in bodies if b in env.target_bodies],
            )
        return action

    def on_step(self, action: int, info: dict[str, Any]) -> None:
        super().on_step(action, info)
        report = self.env.last_grasp_outcome
        assert report is not None
        self.attempts[-1].update(
            self._extra,
            reason=report.reason,
            blocked=report.blocked,
            touching_after_close=[list(pair) for pair in report.touching_after_close],
        )


def resting_on(env: VLGraspClutterEnv, below: Collection[int]) -> set[int]:
    """The other scene bodies lying on any body in ``below`` (ground truth: the closest points of each
    pair, the normal on the upper body pointing down into the lower one). A query: nothing is stepped."""
    bullet, bodies = env.sim.bullet, list(env.scene.bodies) if env.scene else []
    resting: set[int] = set()
    for lower in (b for b in bodies if b in below):
        for other in (b for b in bodies if b not in below):
            points = bullet.getClosestPoints(bodyA=lower, bodyB=other, distance=RESTING_GAP)
            if any(point[7][2] < -RESTING_NORMAL_Z for point in points):  # normal on B, towards A
                resting.add(other)
    return resting


def resting_clear(env: VLGraspClutterEnv, failed: Sequence[tuple[np.ndarray, np.ndarray]]) -> int | None:
    """The best untried grasp scoring at least ``CLEARING_SCORE`` on a body lying on a target, if any."""
    resting = resting_on(env, env.target_bodies)
    if not resting:
        return None
    g = env.grasp_set
    strong = np.isin(env.grasp_owners(), list(resting)) & untried(g, failed) & (g.scores >= CLEARING_SCORE)
    pool = np.flatnonzero(strong)
    return int(pool[np.argmax(g.scores[pool])]) if pool.size else None


@contextlib.contextmanager
def what_if(values: Mapping[str, float]) -> Iterator[None]:
    """Set the ``WHAT_IF`` constants named in ``values`` for the duration, then put them back."""
    saved = []
    try:
        for option, module_name, constant in WHAT_IF:
            if option in values:
                module = importlib.import_module(module_name)
                saved.append((module, constant, getattr(module, constant)))
                value = values[option]
                setattr(module, constant, bool(value) if option in SWITCHES else float(value))
        yield
    finally:
        for module, constant, value in reversed(saved):
            setattr(module, constant, value)


def grasp_geometry(env: VLGraspClutterEnv, action: int, owner: int) -> dict[str, Any]:
    """What a failure class alone does not say: the grasp's opening, its tilt from straight down, its
    proposer score, how far below the owner's top its centre lies, and the owner's catalog name."""
    g = env.grasp_set
    approach = Rotation.from_quat(g.quaternions[action]).as_matrix()[:, 2]  # the grasp frame's z axis
    tilt = float(np.degrees(np.arccos(np.clip(-approach[2], -1.0, 1.0))))
    obj = None if env.scene is None else env.scene.by_body(owner)
    depth = offset = None
    if obj is not None:
        top = env.sim.aabb(owner)[1][2]
        depth = round(float(top - g.positions[action][2]), 4)
        # a grasp far from the centre of mass has to hold the owner's weight as a torque too
        offset = round(float(np.linalg.norm(g.positions[action][:2] - env.body_position(owner)[:2])), 4)
    return {
        "width": round(float(g.widths[action]), 4),
        "tilt_deg": round(tilt, 1),
        "score": round(float(g.scores[action]), 4),
        "depth_below_top": depth,
        "com_offset": offset,
        "owner_name": None if obj is None else obj.name,
    }


def no_grasp_cause(env: VLGraspClutterEnv, observation: dict[str, Any]) -> str | None:
    """Why no visible target's box owns a grasp (None: one does, or no target is visible)."""
    bodies = env.box_bodies.tolist()
    rows = [i for i, b in enumerate(bodies) if b in env.target_bodies]
    if not rows or np.asarray(observation["box_grasp_map"])[rows].any():
        return None
    if np.isin(env.grasp_owners(), [bodies[i] for i in rows]).any():
        return NO_GRASP_CAUSES[0]
    diagnose = getattr(env.proposer, "diagnose", None)
    if diagnose is None:
        return None
    causes = [diagnose(env.point_cloud, bodies[i], env.workspace) for i in rows]
    return min(causes, key=NO_GRASP_CAUSES.index)


def run(
    env: VLGraspClutterEnv,
    seed: int,
    options: dict[str, Any],
    pictures: bool,
    max_clears: int | None = MAX_CLEARS,
    clear_resting: bool = False,
) -> dict[str, Any]:
    policy = DiagnosedOracle(env, keep_pictures=pictures, max_clears=max_clears, clear_resting=clear_resting)
    result = run_episode(env, policy, seed, options, on_step=policy.on_step)
    for attempt in policy.attempts:
        attempt["class"] = classify(attempt)
    case = options.get("test_case")
    return {
        "case": None if case is None else case.name,
        "seed": seed,
        "success": result.success,
        "attempts": policy.attempts,
    }


def summarise(episodes: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Success, motions and the failure breakdown of one set of episodes."""
    attempts = [a for e in episodes for a in e["attempts"]]
    wins = [e for e in episodes if e["success"]]
    on_target = [a for a in attempts if a["on_target"]]
    visible = [a for a in attempts if a["target_visible"]]
    classes = Counter(a["class"] for a in attempts if a["class"] is not None)
    failed = sum(a["outcome"] == "failed" for a in attempts)
    return {
        "episodes": len(episodes),
        "success_rate": len(wins) / len(episodes) if episodes else None,
        "motions": float(np.mean([len(e["attempts"]) for e in wins])) if wins else None,
        "attempts": len(attempts),
        "failed_attempts": failed,
        "failed_fraction": failed / len(attempts) if attempts else None,
        "target_attempts": len(on_target),
        "target_lift_rate": (
            sum(a["outcome"] == "target" for a in on_target) / len(on_target) if on_target else None
        ),
        "failures": {name: classes.get(name, 0) for name in FAILURE_CLASSES},
        # what each attempt lifted, against the object its grasp lay on (``failures`` says why for the rest)
        "outcomes": {
            "lifted the grasp's object": sum(
                a["grasped"] is not None and a["grasped"] == a.get("owner_name") for a in attempts
            ),
            "lifted another object": sum(
                a["grasped"] is not None and a["grasped"] != a.get("owner_name") for a in attempts
            ),
            "lifted nothing": sum(a["grasped"] is None for a in attempts),
        },
        "target_lift_by_score": lift_by_score(on_target),
        "target_lift_by_com_offset": lift_by_com_offset(on_target),
        "target_lift_by_load": lift_by_load(on_target),
        # where they happen: a few arrangements can hold most of the failures
        "failures_by_case": {
            case: dict(sorted(Counter(a["class"] for a in attempts_here).items()))
            for case, attempts_here in _failed_attempts_by_case(episodes).items()
        },
        "observations": len(attempts),
        "target_hidden": sum(not a["target_visible"] for a in attempts),
        "visible_target_without_grasp": sum(a["grasps_on_target"] == 0 for a in visible),
        "visible_target_box_without_grasp": sum(a["grasps_assigned_to_target"] == 0 for a in visible),
        "visible_target_box_without_grasp_causes": {
            name: sum(a.get("no_grasp_cause") == name for a in visible) for name in NO_GRASP_CAUSES
        },
        "visible_target_box_with_grasp_rate": (
            sum(a["grasps_assigned_to_target"] > 0 for a in visible) / len(visible) if visible else None
        ),
    }


#: Bands of the proposer's score (lower bound inclusive) for :func:`lift_by_score`.
SCORE_BANDS = ((0.0, 0.5), (0.5, 0.9), (0.9, 1.0))
#: Bands of the horizontal distance (m) from the grasp centre to the owner's centre of mass.
OFFSET_BANDS = ((0.0, 0.02), (0.02, 0.04), (0.04, 0.06), (0.06, math.inf))
#: Bodies lying on the grasp's owner: none, one or more.
LOAD_BANDS = ((0.0, 1.0), (1.0, math.inf))
#: The summary's ``target_lift_by_*`` breakdowns, printed in this order.
LIFT_BY = ("score", "com_offset", "load")


def lift_by_score(on_target: Sequence[dict[str, Any]]) -> dict[str, dict[str, int]]:
    """Attempts on a target, the lifts among them and the slips, per band of the grasp's score: whether
    the score the proposer ranks by predicts what lifts (attempts recorded before scores were, none)."""
    return _lift_by(on_target, "score", SCORE_BANDS, lambda low, high: f"{low:.1f}-{high:.1f}")


def lift_by_com_offset(on_target: Sequence[dict[str, Any]]) -> dict[str, dict[str, int]]:
    """:func:`lift_by_score` per band of the grasp's distance from its owner's centre of mass (cm): a
    grasp far out on a heavy object holds its weight as a torque the pads' friction may not."""

    def label(low: float, high: float) -> str:
        return f"{100 * low:.0f}+ cm" if math.isinf(high) else f"{100 * low:.0f}-{100 * high:.0f} cm"

    return _lift_by(on_target, "com_offset", OFFSET_BANDS, label)


def lift_by_load(on_target: Sequence[dict[str, Any]]) -> dict[str, dict[str, int]]:
    """:func:`lift_by_score` for targets with nothing on them and with a body lying on them: a pinned
    target has to lift what lies on it, or slide out from under it."""

    def label(low: float, high: float) -> str:
        return "nothing on it" if low == 0 else "a body on it"

    return _lift_by(on_target, "bodies_on_owner", LOAD_BANDS, label)


def _lift_by(
    on_target: Sequence[dict[str, Any]],
    key: str,
    bands: Sequence[tuple[float, float]],
    label: Callable[[float, float], str],
) -> dict[str, dict[str, int]]:
    """Attempts, lifts and slips per band of ``attempt[key]`` (the last band includes its upper bound)."""
    out: dict[str, dict[str, int]] = {}
    for n, (low, high) in enumerate(bands):
        last = n == len(bands) - 1
        band = [
            a
            for a in on_target
            if a.get(key) is not None and low <= a[key] and (a[key] < high or (last and a[key] <= high))
        ]
        out[label(low, high)] = {
            "attempts": len(band),
            "lifted_target": sum(a["outcome"] == "target" for a in band),
            "slips": sum(a["class"] == "slip during lift" for a in band),
        }
    return out


def _failed_attempts_by_case(episodes: Sequence[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """The classified attempts of each test arrangement (random scenes have no case and are left out)."""
    out: dict[str, list[dict[str, Any]]] = {}
    for episode in episodes:
        if episode.get("case") is not None:
            failed = [a for a in episode["attempts"] if a["class"] is not None]
            if failed:
                out.setdefault(episode["case"], []).extend(failed)
    return dict(sorted(out.items()))


def draw_attempt(picture: tuple[Any, ...], env: VLGraspClutterEnv, label: str) -> NDArray[np.uint8]:
    """The top-down view scaled up, with the grasp's closing line (red) and centre (yellow), labelled."""
    rgb, position, quaternion, width, _ = picture
    scale = 2
    image = cv2.resize(rgb, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    image = np.ascontiguousarray(image)
    closing = Rotation.from_quat(quaternion).as_matrix()[:, 0]
    half = 0.5 * width + 0.012
    ends = env.top_camera.project(np.stack([position - half * closing, position + half * closing]))
    centre = env.top_camera.project(position[None])[0]
    a, b = (tuple(round(v * scale) for v in end) for end in ends)
    cv2.line(image, a, b, (255, 40, 40), 2, cv2.LINE_AA)
    cv2.circle(image, tuple(round(v * scale) for v in centre), 4, (255, 230, 0), -1, cv2.LINE_AA)
    cv2.rectangle(image, (0, 0), (image.shape[1], 22), (0, 0, 0), -1)
    cv2.putText(image, label, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return image


def write_figure(path: Path, examples: dict[str, list[NDArray[np.uint8]]]) -> None:
    """One row per failure class, up to FIGURE_PER_CLASS pictures each (blank where fewer)."""
    rows = []
    tile = next(iter(next(iter(examples.values())))) if examples else None
    if tile is None:
        return
    for name in FAILURE_CLASSES:
        pics = examples.get(name, [])
        if not pics:
            continue
        pics = pics + [np.zeros_like(tile)] * (FIGURE_PER_CLASS - len(pics))
        rows.append(np.concatenate(pics, axis=1))
    figure = np.concatenate(rows, axis=0)
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = path.with_name(path.name + ".tmp.png")
    cv2.imwrite(str(temp), cv2.cvtColor(figure, cv2.COLOR_RGB2BGR))
    temp.replace(path)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default="seen,unseen", help="comma-separated splits of test arrangements")
    parser.add_argument("--runs", type=int, default=3, help="runs per arrangement (0: none)")
    parser.add_argument("--scenes", type=int, default=30, help="random stage-II scenes (seen split)")
    parser.add_argument("--robot", default="floating", choices=["floating", "ur5e"])
    parser.add_argument("--dev", type=Path, default=None, help="folder of dev arrangements (seen objects)")
    parser.add_argument("--dev-runs", type=int, default=2, help="runs per dev arrangement")
    max_clears_option(parser, MAX_CLEARS)
    parser.add_argument(
        "--clear-resting",
        action="store_true",
        help="the oracle first clears a body lying on a target (within --max-clears)",
    )
    for option, module_name, constant in WHAT_IF:
        where = f"{module_name.rsplit('.', 1)[-1]}.{constant}"
        if option in SWITCHES:
            parser.add_argument(
                "--no-" + option.replace("_", "-"),
                dest=option,
                action="store_const",
                const=0.0,
                default=None,
                help=f"what-if: {where} off for this run (not the env's proposer)",
            )
            continue
        parser.add_argument(
            "--" + option.replace("_", "-"),
            type=float,
            default=None,
            help=f"what-if: {where} for this run (not the env's physics)",
        )
    parser.add_argument("--figure", type=Path, default=None, help="PNG of typical failures")
    parser.add_argument("--name", default="clutter_grasps", help="results file name (benchmarks/results/)")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    args = parser.parse_args(argv)
    splits = parse_splits(parser, args.cases)
    if args.runs < 0 or args.scenes < 0 or args.dev_runs < 0:
        parser.error("--runs, --scenes and --dev-runs must be >= 0")
    max_clears = parse_max_clears(parser, args.max_clears)
    overrides = {
        option: getattr(args, option) for option, _, _ in WHAT_IF if getattr(args, option) is not None
    }
    for option, value in overrides.items():
        if option not in SWITCHES and (not math.isfinite(value) or value <= 0):
            parser.error(f"--{option.replace('_', '-')} must be a positive number, got {value}")
    dev_cases = [] if args.dev is None else sorted(args.dev.rglob("*.txt"))
    if args.dev is not None and not dev_cases:
        parser.error(f"--dev: no arrangement files (*.txt) under {args.dev}")
    pictures = args.figure is not None
    examples: dict[str, list[NDArray[np.uint8]]] = {}
    groups: dict[str, list[dict[str, Any]]] = {}
    start = time.perf_counter()

    def collect(env: VLGraspClutterEnv, group: str, episode: dict[str, Any]) -> None:
        groups.setdefault(group, []).append(episode)
        drawn: set[str] = set()  # one picture per class and episode: the figure shows different scenes
        for attempt in episode["attempts"]:
            picture = attempt.pop("picture", None)
            name = attempt["class"]
            if picture is None or name is None or name in drawn:
                continue
            if len(examples.setdefault(name, [])) < FIGURE_PER_CLASS:
                examples[name].append(draw_attempt(picture, env, f"{name} ({group})"))
                drawn.add(name)

    jobs: list[tuple[str, str, Any, int]] = []
    for split in splits if args.runs else []:
        for path in list_test_cases(split):
            jobs += [(split, split, path, seed) for seed in range(args.runs)]
    jobs += [("random", "seen", None, SCENE_SEED_BASE + i) for i in range(args.scenes)]
    jobs += [("dev", "seen", path, seed) for path in dev_cases for seed in range(args.dev_runs)]
    envs: dict[str, VLGraspClutterEnv] = {}
    with what_if(overrides):
        try:
            for group, split, path, seed in tqdm(jobs, desc="clutter grasps", file=sys.stderr):
                if split not in envs:
                    envs[split] = VLGraspClutterEnv(robot=args.robot, split=split)
                env = envs[split]
                options: dict[str, Any] = {"stage": 2}
                if path is not None:
                    case = load_test_case(path, env.catalog)
                    if group == "dev":  # dev files share the test cases' names: name them by their folder
                        name = path.relative_to(args.dev).with_suffix("").as_posix()
                        case = dataclasses.replace(case, name=name)
                    options = {"test_case": case}
                collect(env, group, run(env, seed, options, pictures, max_clears, args.clear_resting))
            proposer = type(next(iter(envs.values())).proposer).__name__ if envs else None
        finally:
            for env in envs.values():
                env.close()
    result: dict[str, Any] = {
        "benchmark": "clutter_grasps",
        "robot": args.robot,
        "runs": args.runs,
        "scenes": args.scenes,
        "scene_seed_base": SCENE_SEED_BASE,
        "dev_arrangements": len(dev_cases),
        "max_clears": max_clears,
        "clear_resting": args.clear_resting,
        "what_if": overrides,
        "proposer": proposer,
        "summary": {group: summarise(eps) for group, eps in groups.items()},
        "episodes": groups,
        "wall_s": round(time.perf_counter() - start, 1),
    }
    if pictures and examples:
        write_figure(args.figure, examples)
        result["figure"] = str(args.figure)
    if args.json:
        publish(args.name, result, as_json=True)
        return 0
    path = write_result(args.name, result)
    for group, summary in result["summary"].items():
        apart = ("failures", "failures_by_case", *(f"target_lift_by_{by}" for by in LIFT_BY))
        shown = {k: v for k, v in summary.items() if k not in apart}
        print(f"{group:7s} " + "  ".join(f"{k} {v}" for k, v in shown.items()))
        print("        failures: " + ", ".join(f"{k} {v}" for k, v in summary["failures"].items()))
        for by in LIFT_BY:
            bands = summary[f"target_lift_by_{by}"].items()
            print(
                f"        target grasps by {by.replace('_', ' ')}: "
                + ", ".join(
                    f"{b} lifted {n['lifted_target']} of {n['attempts']} ({n['slips']} slips)"
                    for b, n in bands
                )
            )
        for case, classes in summary["failures_by_case"].items():
            print(f"        {case}: " + ", ".join(f"{k} {v}" for k, v in classes.items()))
    print(f"written to {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
