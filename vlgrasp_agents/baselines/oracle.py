"""The scripted oracle: the grasp a policy that knew the targets would choose.

It reads the env's ground truth (which objects are targets, which object each grasp lies on), so it is a
yardstick, not a policy for the real task: ``benchmarks.oracle`` measures how solvable the arrangements
are with it, and behaviour cloning (:mod:`vlgrasp_agents.training.cloning`) imitates its successful
action sequences.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from vlgrasp_env.env import VLGraspClutterEnv
from vlgrasp_env.grasping.base import unlike_failed

#: A target grasp scored below this has a contact side whose observed normals leave the friction cone
#: (the proposer's quality 0.5, score <= 0.25): on 100 random dev piles (``benchmarks.clutter_grasps
#: --runs 0 --scenes 100``) such grasps lifted the target in 8 of 34 attempts, where grasps scored >= 0.9
#: lifted it in 71 of 75. Then the oracle first clears a touching neighbour it can grasp well.
WEAK_TARGET_SCORE = 0.5
#: A clearing grasp needs at least this score (a neighbour grasped badly is a wasted motion too).
CLEARING_SCORE = 0.9
#: Bodies whose cloud points come this close to a target's (m) are the neighbours in its way.
NEIGHBOUR_GAP = 0.015
#: Clearing grasps per episode: after this many, a weak target grasp is tried rather than another clear.
#: On 60 dev arrangements x 2 runs (made by the test-case generator with seeds 11-16; ``python -m
#: benchmarks.clutter_grasps --dev runs/dev-cases --max-clears N``, docs/grasping.md) clearing every time
#: took 2.03 motions per success (15.2% of attempts failed), never clearing 1.93 (32.8%), at most one clear
#: 1.83 (17.3%), at most two 1.97 (17.8%).
MAX_CLEARS = 1


def untried(grasps: Any, failed: Sequence[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """(K,) bool: True for candidates unlike every grasp that already failed in this episode."""
    return unlike_failed(grasps.positions, grasps.quaternions, failed)


def oracle_action(
    env: VLGraspClutterEnv,
    obs: dict[str, Any],
    failed: Sequence[tuple[np.ndarray, np.ndarray]] = (),
    limit: int | None = None,
    cleared: int = 0,
    max_clears: int | None = MAX_CLEARS,
) -> tuple[int, str]:
    """The scripted choice and which rule made it ("target", "owner", "clear", "nearest", "any").

    Rules, in order: the best grasp that lies on a target (its nearest cloud point belongs to one) and is
    assigned to a target box; the best grasp on a target that the box-grasp map leaves out (farther than d
    from the box centre: a policy may still choose it); the best grasp assigned to a target box (it may
    lie on a neighbour inside d); the best grasp of the box nearest a target
    (clearing the way); the best grasp overall. Within each rule, grasps like one that already failed in
    this episode are passed over while others remain. A target grasp weaker than ``WEAK_TARGET_SCORE``
    gives way to the best untried grasp of at least ``CLEARING_SCORE`` on a neighbour touching a target
    ("clear"), where there is one and fewer than ``max_clears`` clearing grasps (None: no limit) were made
    in this episode (``cleared``: how many the caller's episode made so far). ``limit`` keeps the choice
    among the first (best) ``limit`` grasps, the ones a policy with that many grasp queries sees.
    """
    bodies = env.box_bodies
    bgm = np.asarray(obs["box_grasp_map"], dtype=bool)
    k = bgm.shape[1] if limit is None else min(bgm.shape[1], limit)
    bgm = bgm[:, :k]
    scores = env.grasp_set.scores[:k]
    fresh = untried(env.grasp_set, failed)[:k]
    targets = env.target_bodies

    def best(candidates: np.ndarray) -> int | None:
        candidates = np.asarray(candidates, dtype=np.intp)
        if candidates.size == 0:
            return None
        pool = candidates[fresh[candidates]] if fresh[candidates].any() else candidates
        return int(pool[np.argmax(scores[pool])])

    rows = [i for i, b in enumerate(bodies) if b in targets]
    on_target = np.isin(env.grasp_owners(), list(targets))[:k]
    assigned = bgm[rows].any(axis=0) if rows else np.zeros(k, dtype=bool)
    choice, rule = best(np.flatnonzero(on_target & assigned)), "target"
    if choice is None:
        choice, rule = best(np.flatnonzero(on_target)), "owner"
    if choice is None:
        choice, rule = best(np.flatnonzero(assigned)), "target"
    if choice is not None:
        if scores[choice] >= WEAK_TARGET_SCORE or (max_clears is not None and cleared >= max_clears):
            return choice, rule
        strong = fresh & (scores >= CLEARING_SCORE)
        clearing = best(np.flatnonzero(_clearing_grasps(env, targets, k) & strong)) if strong.any() else None
        return (choice, rule) if clearing is None else (clearing, "clear")
    target_pos = np.array([env.body_position(b) for b in targets if env.scene and b in env.scene.bodies])
    with_grasps = [i for i in range(len(bodies)) if bgm[i].any()]
    if len(target_pos) and with_grasps:
        dist = [np.min(np.linalg.norm(target_pos - obs["box_positions"][i], axis=1)) for i in with_grasps]
        choice = best(np.flatnonzero(bgm[with_grasps[int(np.argmin(dist))]]))
        if choice is not None:
            return choice, "nearest"
    return (best(np.arange(k)) or 0) if k else 0, "any"


def _clearing_grasps(env: VLGraspClutterEnv, targets: set[int], k: int) -> np.ndarray:
    """(k,) bool: grasps lying on a non-target body whose cloud points come within NEIGHBOUR_GAP of a
    target's (the neighbours that press on it)."""
    cloud = env.point_cloud
    owners = env.grasp_owners()[:k]
    ids = cloud.object_ids
    if ids is None:
        return np.zeros(k, dtype=bool)
    on_targets = np.isin(ids, list(targets))
    if not on_targets.any():
        return np.zeros(k, dtype=bool)
    dist, _ = cKDTree(cloud.points[on_targets]).query(
        cloud.points[~on_targets], distance_upper_bound=NEIGHBOUR_GAP
    )
    neighbours = np.unique(ids[~on_targets][np.isfinite(dist)])
    return np.isin(owners, neighbours) & (owners >= 0)
