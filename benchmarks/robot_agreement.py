"""Do the floating gripper and the UR5e arm agree on grasp outcomes?

    python -m benchmarks.robot_agreement --json [--grasps 100]
    python -m benchmarks.robot_agreement --json --cases seen unseen   # on the test arrangements
    python -m benchmarks.robot_agreement --json --cases seen --episodes 3   # whole episodes, each robot

Scenes alternate between stage-I scatters (8 objects) and stage-II piles (15), or (``--cases``) are the
shipped test arrangements, each placed as the env places it; in each, candidates from the default proposer
(the best one and random others among the top 20) are executed once with each robot. Each robot has a
world of its own, holding the same scene built the same way (objects first, then the robot, as the env
builds it), and every grasp starts from that world's saved state (``pybullet.saveState`` /
``restoreState``): one world holding both robots changes how PyBullet resolves the grasps
(``benchmarks.arm_isolation``), so it would compare two robots that the env never builds. An outcome is
the body lifted (or none); the robots agree when they lift the same body or both lift nothing. With
``--cases`` the grasps on a target are counted apart, since they decide the task. ``--episodes N``
instead plays N whole episodes of CLIP Grounding per arrangement with each robot (the same seeds) and
reports its success and how often the first attempt and the later ones lift something, over every
arrangement and per split (``by_split``).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from tqdm import tqdm

from benchmarks.common import publish
from vlgrasp_env import camera as cam
from vlgrasp_env.grasping import AntipodalGraspProposer
from vlgrasp_env.grasping.base import GraspSet
from vlgrasp_env.objects import ObjectCatalog
from vlgrasp_env.rollout import Transition, rollout
from vlgrasp_env.scene import Pose, Scene
from vlgrasp_env.task import STAGES
from vlgrasp_env.workspace import DEFAULT_WORKSPACE
from vlgrasp_env.world import World

GRASPS_PER_SCENE = 5
TARGET_AGREEMENT = 0.90
ROBOTS = ("floating", "ur5e")


def build_scene(world: World, spec: tuple[Any, ...]) -> tuple[Scene, set[int]]:
    """A fresh world holding one scene and then its robot, as the env builds it (the robot after the
    objects): each robot gets a world of its own, since what else a world holds changes how PyBullet
    resolves a grasp (``benchmarks.arm_isolation``). Returns the scene and its target bodies."""
    scene = world.build_scene()
    targets: set[int] = set()
    if spec[0] == "case":
        case = spec[1]
        placed = scene.place_sequentially([(o.reference, o.pose) for o in case.objects])
        targets = {placed[i].body for i in case.targets}
    else:
        _, chosen, clutter, drop_seed = spec
        drop_rng = np.random.default_rng(drop_seed)
        (scene.drop_cluttered if clutter else scene.drop_scattered)(chosen, drop_rng)
    scene.remove_fallen()
    world.add_robot()
    return scene, targets


def proposed_picks(
    world: World, scene: Scene, proposer: AntipodalGraspProposer, rng: np.random.Generator
) -> tuple[GraspSet, list[int]]:
    """The scene's proposals from the world's cloud cameras, and which to execute: the best one and
    random others among the top 20 (``GRASPS_PER_SCENE`` in all; none when nothing is proposed)."""
    images = [cam.render(c, world.sim, rgb=False) for c in world.cloud_cameras]
    cloud = cam.point_cloud_from_images(images, DEFAULT_WORKSPACE, only_bodies=scene.bodies)
    grasps = proposer.propose(cloud, DEFAULT_WORKSPACE, rng)
    if len(grasps) == 0:
        return grasps, []
    pool = min(20, len(grasps))
    others = rng.choice(np.arange(1, pool), size=min(GRASPS_PER_SCENE - 1, pool - 1), replace=False)
    return grasps, [0, *(int(k) for k in others)]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--grasps", type=int, default=100, help="grasps to compare (default 100)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--cases",
        nargs="*",
        default=None,
        choices=("seen", "unseen", "heavy"),
        help="compare on these test arrangements (GRASPS_PER_SCENE grasps each) instead of random scenes",
    )
    parser.add_argument("--out", default=None, help="results file name (default by mode)")
    parser.add_argument(
        "--episodes", type=int, default=0, help="with --cases: whole CLIP Grounding episodes per arrangement"
    )
    args = parser.parse_args(argv)
    if args.grasps < 1:
        parser.error("--grasps must be >= 1")
    arrangements: list[Any] = []
    if args.cases is not None:
        from vlgrasp_env.testcases import list_test_cases, load_test_case

        arrangements = [load_test_case(path) for split in args.cases for path in list_test_cases(split)]
        if not arrangements:
            parser.error("--cases: give at least one of seen, unseen, heavy")
        args.grasps = GRASPS_PER_SCENE * len(arrangements)

    if args.episodes > 0:
        if args.cases is None:
            parser.error("--episodes plays the test arrangements: give --cases too")
        result = episode_lifts(args.cases, args.episodes)
        publish(args.out or "robot_agreement_episodes", result, args.json)
        return 0
    catalog = ObjectCatalog.default()
    names = catalog.names("seen")
    worlds = {kind: World(catalog, DEFAULT_WORKSPACE, robot=kind) for kind in ROBOTS}
    proposer = AntipodalGraspProposer(seed=args.seed)
    rng = np.random.default_rng(args.seed)
    records: list[dict] = []
    start = time.perf_counter()
    bar = tqdm(total=args.grasps, desc="grasps", unit="grasp", disable=args.json and not sys.stderr.isatty())
    scene_index = 0
    scenes_differing = 0
    while len(records) < args.grasps and (not arrangements or scene_index < len(arrangements)):
        if arrangements:
            case = arrangements[scene_index]
            clutter = True
            spec: tuple[Any, ...] = ("case", case)
        else:
            clutter = scene_index % 2 == 1
            chosen = list(rng.choice(names, size=STAGES[2 if clutter else 1].objects, replace=False))
            spec = ("drop", chosen, clutter, int(rng.integers(2**31)))
        scene_index += 1
        built = {kind: build_scene(world, spec) for kind, world in worlds.items()}
        scene, targets = built["floating"]
        poses = {kind: [p.position for _, p in b[0].poses()] for kind, b in built.items()}
        if not np.array_equal(poses["floating"], poses["ur5e"]):
            scenes_differing += 1  # the same drop settled differently: compare anyway, but say so
        grasps, picks = proposed_picks(worlds["floating"], scene, proposer, rng)
        if not picks:
            continue
        states = {kind: world.sim.save() for kind, world in worlds.items()}
        for k in picks:
            if len(records) >= args.grasps:
                break
            outcome = {}
            moved: dict[str, float] = {}
            for kind, world in worlds.items():
                world.sim.restore(states[kind])
                bodies = built[kind][0].bodies
                before = {b: np.array(Pose.from_body(b, world.sim).position) for b in bodies}
                robot = world.robot
                assert robot is not None
                t0 = time.perf_counter()
                attempt = robot.execute_grasp(
                    grasps.positions[k], grasps.quaternions[k], float(grasps.widths[k]), bodies
                )
                robot.reset()
                outcome[kind] = (attempt, time.perf_counter() - t0)
                moved[kind] = max(
                    (
                        float(np.linalg.norm(np.array(Pose.from_body(b, world.sim).position) - p))
                        for b, p in before.items()
                        if b != attempt.grasped_body
                    ),
                    default=0.0,
                )
            (fa, ft), (ua, ut) = outcome["floating"], outcome["ur5e"]
            records.append(
                {
                    "clutter": clutter,
                    "case": arrangements[scene_index - 1].name if arrangements else None,
                    "floating_target": fa.grasped_body in targets,
                    "ur5e_target": ua.grasped_body in built["ur5e"][1],
                    "floating": fa.grasped_body,
                    "ur5e": ua.grasped_body,
                    "floating_reason": fa.reason,
                    "ur5e_reason": ua.reason,
                    "floating_s": ft,
                    "ur5e_s": ut,
                    "floating_moved_m": moved["floating"],
                    "ur5e_moved_m": moved["ur5e"],
                    "floating_steps": fa.physics_steps,
                    "ur5e_steps": ua.physics_steps,
                }
            )
            bar.update(1)
        for kind, world in worlds.items():
            world.sim.discard(states[kind])
    bar.close()
    agree = [r["floating"] == r["ur5e"] for r in records]
    disagreements: dict[str, int] = {}
    for r, same in zip(records, agree, strict=True):
        if not same:
            key = f"floating:{r['floating_reason']} / ur5e:{r['ur5e_reason']}"
            disagreements[key] = disagreements.get(key, 0) + 1
    result = {
        "benchmark": "robot_agreement",
        "seed": args.seed,
        "grasps": len(records),
        "scenes": scene_index,
        "scenes_settled_differently": scenes_differing,
        "agreement": float(np.mean(agree)),
        "target_agreement": TARGET_AGREEMENT,
        "floating_success": float(np.mean([r["floating"] is not None for r in records])),
        "ur5e_success": float(np.mean([r["ur5e"] is not None for r in records])),
        "disagreements": disagreements,
        "median_grasp_s": {
            "floating": float(np.median([r["floating_s"] for r in records])),
            "ur5e": float(np.median([r["ur5e_s"] for r in records])),
        },
        "max_grasp_s": {
            "floating": float(np.max([r["floating_s"] for r in records])),
            "ur5e": float(np.max([r["ur5e_s"] for r in records])),
        },
        "median_physics_steps": {
            "floating": float(np.median([r["floating_steps"] for r in records])),
            "ur5e": float(np.median([r["ur5e_steps"] for r in records])),
        },
        "wall_s": round(time.perf_counter() - start, 1),
    }
    result["others_moved_m"] = others_moved(records)
    if arrangements:
        result["cases"] = args.cases
        result["per_case"] = per_case_agreement(records)
        on_target = [r for r in records if r["floating_target"] or r["ur5e_target"]]
        result["target_lifts"] = {
            "grasps_lifting_a_target": len(on_target),
            "floating": sum(r["floating_target"] for r in records),
            "ur5e": sum(r["ur5e_target"] for r in records),
        }
    publish(args.out or ("robot_agreement_cases" if arrangements else "robot_agreement"), result, args.json)
    return 0


def episode_lifts(splits: Sequence[str], episodes: int) -> dict[str, Any]:
    """Per robot: CLIP Grounding's success and the share of first and of later attempts that lifted
    something, over ``episodes`` seeded episodes of every arrangement of ``splits``; and the first attempts
    of both robots side by side (``first_attempt_pairs``): the same arrangement and seed give both the same
    observation and choice, so where the pads touch the same bodies after closing and only one robot
    lifts, the difference lies in its lift."""
    import gymnasium as gym

    import vlgrasp_env  # noqa: F401  (registers the env)

    # CLIP Grounding reads the default weights here: the question is the grasp's physics, not grounding,
    # so the episodes stay those the results hold (played when it read the default encoder)
    from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS
    from vlgrasp_agents.registry import make_policy
    from vlgrasp_env.testcases import list_test_cases

    start = time.perf_counter()
    out: dict[str, Any] = {
        "benchmark": "robot_agreement_episodes",
        "cases": list(splits),
        "episodes": episodes,
    }
    firsts: dict[str, dict[tuple[str, int], tuple[int, bool, tuple[Any, ...]]]] = {}
    for robot in ("floating", "ur5e"):
        first: dict[str, list[bool]] = {}
        later: dict[str, list[bool]] = {}
        successes: dict[str, list[bool]] = {}
        firsts[robot] = {}
        for split in splits:
            first[split], later[split], successes[split] = [], [], []
            env = gym.make("VLGraspClutter-v0", split="unseen" if split == "unseen" else "seen", robot=robot)
            for case in list_test_cases(split):
                for seed in range(episodes):
                    policy = make_policy("clip-grounding", seed=seed, encoder=str(DEFAULT_WEIGHTS))
                    key = (f"{split}/{case.stem}", seed)

                    def attempted(step: Transition, key: Any = key, seen: Any = firsts[robot], env: Any = env,
                                  lifts: Any = (first[split], later[split])) -> None:  # fmt: skip
                        lifted = step.info["grasped"] is not None
                        lifts[key in seen].append(lifted)  # the first attempt of an episode, or a later one
                        seen.setdefault(
                            key, (step.action, lifted, env.unwrapped.last_grasp_outcome.touching_after_close)
                        )

                    played = rollout(
                        env, policy.act, seed=seed, options={"test_case": case}, on_step=attempted
                    )
                    successes[split].append(played.success)
            env.close()
        pooled = [list(itertools.chain.from_iterable(d.values())) for d in (successes, first, later)]
        out[robot] = {
            **_lift_rates(*pooled),
            "by_split": {s: _lift_rates(successes[s], first[s], later[s]) for s in splits},
        }
    out["first_attempt_pairs"] = first_attempt_pairs(firsts["floating"], firsts["ur5e"])
    out["wall_s"] = round(time.perf_counter() - start, 1)
    return out


def _lift_rates(successes: list[bool], first: list[bool], later: list[bool]) -> dict[str, Any]:
    """Success, and the share of first and of later attempts that lifted something."""
    return {
        "success_rate": float(np.mean(successes)) if successes else None,
        "first_attempt_lifts": float(np.mean(first)) if first else None,
        "later_attempt_lifts": float(np.mean(later)) if later else None,
        "first_attempts": len(first),
        "later_attempts": len(later),
    }


def first_attempt_pairs(
    floating: dict[Any, tuple[int, bool, tuple[Any, ...]]], arm: dict[Any, tuple[int, bool, tuple[Any, ...]]]
) -> dict[str, Any]:
    """The two robots' first attempts of the same episodes compared: same choice, same contacts after
    closing, and, among those, which robot alone lifted."""
    keys = sorted(set(floating) & set(arm))
    same_choice = [k for k in keys if floating[k][0] == arm[k][0]]
    same_contacts = [k for k in same_choice if floating[k][2] == arm[k][2]]
    counts = {"both": 0, "floating only": 0, "ur5e only": 0, "neither": 0}
    for k in same_contacts:
        f, a = floating[k][1], arm[k][1]
        counts["both" if f and a else "floating only" if f else "ur5e only" if a else "neither"] += 1
    return {
        "episodes": len(keys),
        "same_choice": len(same_choice),
        "same_contacts_after_close": len(same_contacts),
        "lifted_with_same_contacts": counts,
        "floating_only_cases": [
            f"{k[0]} seed {k[1]}" for k in same_contacts if floating[k][1] and not arm[k][1]
        ],
    }


def others_moved(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, float | None]]:
    """Per robot, the median and mean of the largest displacement of an object it did not lift, over the
    attempts that lifted nothing and over those that lifted something: how much a grasp stirs the pile."""
    out: dict[str, dict[str, float | None]] = {}
    for robot in ("floating", "ur5e"):
        for kind, lifted in (("failed", False), ("lifted", True)):
            values = [r[f"{robot}_moved_m"] for r in records if (r[robot] is not None) == lifted]
            out.setdefault(robot, {})[f"{kind}_median"] = float(np.median(values)) if values else None
            out[robot][f"{kind}_mean"] = float(np.mean(values)) if values else None
    return out


def per_case_agreement(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per arrangement: grasps compared, agreement, and how often each robot lifted something."""
    out: dict[str, dict[str, Any]] = {}
    for name in dict.fromkeys(r["case"] for r in records):
        mine = [r for r in records if r["case"] == name]
        out[str(name)] = {
            "grasps": len(mine),
            "agreement": float(np.mean([r["floating"] == r["ur5e"] for r in mine])),
            "floating_lifts": sum(r["floating"] is not None for r in mine),
            "ur5e_lifts": sum(r["ur5e"] is not None for r in mine),
        }
    return out


if __name__ == "__main__":
    raise SystemExit(main())
