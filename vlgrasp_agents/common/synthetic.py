"""A synthetic grounding task with exactly the encoded, padded observation layout of the real env.

It checks the learning machinery without a simulator: N "objects" with feature vectors drawn around
category prototypes, an instruction feature that matches the category of one or two of them, K grasps
placed near object centres (the only link from a grasp to its object is position, and grasp order is
shuffled), a few stray grasps that touch nothing. Reward +2 for grasping a matching object (the episode
ends, a success), -1 otherwise (the object is removed); at most ``max_picks`` picks.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from vlgrasp_env.workspace import DEFAULT_WORKSPACE

Obs = dict[str, NDArray[Any]]

#: Object centres are placed by rejection sampling, which can jam (a full table with no gap left) even
#: when the objects would fit in a tidier layout. A placement that draws this many candidates in a row
#: without placing one starts again; after this many draws in all, reset gives up with an error.
MAX_FAILED_DRAWS_IN_A_ROW = 2000
MAX_DRAWS_PER_SCENE = 50_000


def _unit(x: NDArray[np.float64]) -> NDArray[np.float64]:
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


class SyntheticGroundingEnv(gym.Env[Obs, np.int64]):
    """Padded grounding task (see module docstring); ``action_masks()`` follows sb3-contrib.

    :param max_boxes, max_grasps: N_max, K_max of the padded layout.
    :param n_objects: inclusive range of objects per scene (targets included).
    :param grasps_per_object: inclusive range of grasps proposed per object.
    :param stray_grasps: inclusive range of grasps that touch no object.
    :param feature_dim: D of box and text features.
    :param n_categories: number of category prototypes (fixed per ``task_seed``).
    :param feature_noise: spread of object and instruction features around their prototype.
    :param two_target_prob: probability that two objects match the instruction.
    :param invalid_action: ``"raise"`` (like the real env) or ``"fail"`` (a padded index is a failed pick,
        reward -1; for agents that cannot use masks).
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012

    def __init__(
        self,
        max_boxes: int = 12,
        max_grasps: int = 48,
        n_objects: tuple[int, int] = (5, 10),
        grasps_per_object: tuple[int, int] = (1, 3),
        stray_grasps: tuple[int, int] = (0, 6),
        feature_dim: int = 64,
        n_categories: int = 16,
        feature_noise: float = 0.3,
        two_target_prob: float = 0.3,
        max_picks: int = 5,
        min_separation: float = 0.08,
        grasp_offset: float = 0.03,
        invalid_action: str = "raise",
        task_seed: int = 0,
    ) -> None:
        super().__init__()
        if not 1 <= n_objects[0] <= n_objects[1] <= max_boxes:
            raise ValueError(f"n_objects {n_objects} must satisfy 1 <= lo <= hi <= max_boxes={max_boxes}")
        worst = n_objects[1] * grasps_per_object[1] + stray_grasps[1]
        if worst > max_grasps:
            raise ValueError(f"up to {worst} grasps per scene do not fit max_grasps={max_grasps}")
        if invalid_action not in ("raise", "fail"):
            raise ValueError(f"invalid_action must be 'raise' or 'fail', got {invalid_action!r}")
        lo, hi = DEFAULT_WORKSPACE.bounds[:2].T
        self._xy_lo, self._xy_hi = lo + 0.03, hi - 0.03
        width, depth = (float(x) for x in self._xy_hi - self._xy_lo)
        if min_separation > 0 and n_objects[1] > (fit := max_separated_points(width, depth, min_separation)):
            raise ValueError(
                f"n_objects up to {n_objects[1]} cannot be placed {min_separation} m apart on the "
                f"{width:.3f} x {depth:.3f} m table: at most {fit} centres fit; lower n_objects or "
                "min_separation"
            )
        self.max_boxes, self.max_grasps, self.feature_dim = max_boxes, max_grasps, feature_dim
        self.n_objects, self.grasps_per_object, self.stray_grasps = n_objects, grasps_per_object, stray_grasps
        self.feature_noise, self.two_target_prob, self.max_picks = feature_noise, two_target_prob, max_picks
        self.min_separation, self.grasp_offset = min_separation, grasp_offset
        self.invalid_action = invalid_action
        self.prototypes = _unit(np.random.default_rng(task_seed).standard_normal((n_categories, feature_dim)))
        self.observation_space = spaces.Dict(  # type: ignore[assignment]
            {
                "box_features": spaces.Box(-np.inf, np.inf, (max_boxes, feature_dim), np.float32),
                "text_feature": spaces.Box(-np.inf, np.inf, (feature_dim,), np.float32),
                "box_positions": spaces.Box(-np.inf, np.inf, (max_boxes, 3), np.float32),
                "box_mask": spaces.MultiBinary(max_boxes),
                "grasps": spaces.Box(-np.inf, np.inf, (max_grasps, 7), np.float32),
                "grasp_mask": spaces.MultiBinary(max_grasps),
                "box_grasp_map": spaces.MultiBinary((max_boxes, max_grasps)),
            }
        )
        self.action_space = spaces.Discrete(max_grasps)

    # -- scene ----------------------------------------------------------------------------------------

    def _centres(self, n: int) -> NDArray[np.float64]:
        """``n`` table positions at least ``min_separation`` apart (bounded: raises rather than hang)."""
        pts: list[NDArray[np.float64]] = []
        failed_in_a_row = 0
        for _draw in range(MAX_DRAWS_PER_SCENE):
            if len(pts) == n:
                break
            p = self.np_random.uniform(self._xy_lo, self._xy_hi)
            if all(np.linalg.norm(p - q) >= self.min_separation for q in pts):
                pts.append(p)
                failed_in_a_row = 0
            else:
                failed_in_a_row += 1
                if failed_in_a_row >= MAX_FAILED_DRAWS_IN_A_ROW:  # jammed: no gap left, start again
                    pts, failed_in_a_row = [], 0
        if len(pts) < n:
            raise ValueError(
                f"could not place {n} objects {self.min_separation} m apart on the table in "
                f"{MAX_DRAWS_PER_SCENE} random draws (the best layout may fit them, random placement does "
                "not); lower n_objects or min_separation"
            )
        z = self.np_random.uniform(0.02, 0.08, size=(n, 1))
        return np.hstack([np.asarray(pts), z])

    def _sample_scene(self) -> None:
        rng = self.np_random
        n = int(rng.integers(self.n_objects[0], self.n_objects[1] + 1))
        n_targets = 2 if (n >= 2 and rng.random() < self.two_target_prob) else 1
        target_cat = int(rng.integers(len(self.prototypes)))
        others = np.setdiff1d(np.arange(len(self.prototypes)), [target_cat])
        cats = np.concatenate([np.full(n_targets, target_cat), rng.choice(others, n - n_targets)])
        rng.shuffle(cats)
        # noise of norm ~feature_noise against unit prototypes
        scale = self.feature_noise / np.sqrt(self.feature_dim)
        self._features = _unit(self.prototypes[cats] + scale * rng.standard_normal((n, self.feature_dim)))
        self._text = _unit(self.prototypes[target_cat] + scale * rng.standard_normal(self.feature_dim))
        self._is_target = cats == target_cat
        self._centre = self._centres(n)
        self._alive = np.ones(n, dtype=bool)
        owners: list[int] = []
        positions: list[NDArray[np.float64]] = []
        for i in range(n):
            for _ in range(int(rng.integers(self.grasps_per_object[0], self.grasps_per_object[1] + 1))):
                off = rng.uniform(-self.grasp_offset, self.grasp_offset, size=3) * (1.0, 1.0, 0.5)
                positions.append(self._centre[i] + off)
                owners.append(i)
        for _ in range(int(rng.integers(self.stray_grasps[0], self.stray_grasps[1] + 1))):
            for _attempt in range(100):
                p = np.append(rng.uniform(self._xy_lo, self._xy_hi), 0.01)
                if np.min(np.linalg.norm(self._centre[:, :2] - p[:2], axis=1)) > 2 * self.grasp_offset:
                    positions.append(p)
                    owners.append(-1)
                    break
        order = rng.permutation(len(owners))
        self._grasp_owner = np.asarray(owners, dtype=np.int64)[order]
        yaw = rng.uniform(-np.pi, np.pi, size=len(owners))
        quats = np.stack([np.cos(yaw / 2), np.sin(yaw / 2), np.zeros_like(yaw), np.zeros_like(yaw)], axis=1)
        self._grasps = np.hstack([np.asarray(positions)[order], quats])
        self._box_order = rng.permutation(n)

    # -- gym API --------------------------------------------------------------------------------------

    def _valid_grasps(self) -> NDArray[np.bool_]:
        owner = self._grasp_owner
        return (owner < 0) | self._alive[np.maximum(owner, 0)]

    def action_masks(self) -> NDArray[np.bool_]:
        """(K_max,) True for grasps that can be executed now."""
        mask = np.zeros(self.max_grasps, dtype=bool)
        valid = self._valid_grasps()
        mask[: valid.size] = valid
        return mask

    def _obs(self) -> Obs:
        n_max, k_max, d = self.max_boxes, self.max_grasps, self.feature_dim
        boxes = [i for i in self._box_order if self._alive[i]]
        grasp_idx = np.flatnonzero(self._valid_grasps())
        obs: Obs = {
            "box_features": np.zeros((n_max, d), np.float32),
            "text_feature": self._text.astype(np.float32),
            "box_positions": np.zeros((n_max, 3), np.float32),
            "box_mask": np.zeros(n_max, np.int8),
            "grasps": np.zeros((k_max, 7), np.float32),
            "grasp_mask": np.zeros(k_max, np.int8),
            "box_grasp_map": np.zeros((n_max, k_max), np.int8),
        }
        # grasps keep their slot (index = action) while the scene shrinks, as padded indices of a real env
        obs["grasps"][grasp_idx] = self._grasps[grasp_idx]
        obs["grasp_mask"][grasp_idx] = 1
        for row, i in enumerate(boxes):
            obs["box_features"][row] = self._features[i]
            obs["box_positions"][row] = self._centre[i]
            obs["box_mask"][row] = 1
            obs["box_grasp_map"][row, grasp_idx[self._grasp_owner[grasp_idx] == i]] = 1
        return obs

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        super().reset(seed=seed)
        self._sample_scene()
        self._picks = 0
        return self._obs(), {"action_mask": self.action_masks()}

    def step(self, action: int | np.integer[Any]) -> tuple[Obs, float, bool, bool, dict[str, Any]]:
        a = int(action)
        mask = self.action_masks()
        valid = 0 <= a < self.max_grasps and bool(mask[a])
        if not valid and self.invalid_action == "raise":
            raise ValueError(
                f"action {a} is not a valid grasp: valid indices are {np.flatnonzero(mask).tolist()} "
                f"of Discrete({self.max_grasps})"
            )
        self._picks += 1
        success = False
        if valid:
            owner = int(self._grasp_owner[a])
            if owner >= 0 and self._is_target[owner]:
                success = True
            elif owner >= 0:
                self._alive[owner] = False
        reward = 2.0 if success else -1.0
        truncated = not success and self._picks >= self.max_picks
        info = {"is_success": success, "action_mask": self.action_masks(), "picks": self._picks}
        return self._obs(), reward, success, truncated, info


def max_separated_points(width: float, depth: float, separation: float) -> int:
    """An upper bound on how many points at least ``separation`` apart fit in a width x depth rectangle.

    Oler's inequality (for any convex region of area A and perimeter P, in units of the separation):
    n <= 2 / sqrt(3) * A + P / 2 + 1. Settings above it can never be sampled, so they are refused up front.
    """
    if separation <= 0:
        raise ValueError(f"separation must be > 0, got {separation}")
    w, d = width / separation, depth / separation
    return math.floor(2 / math.sqrt(3) * w * d + (w + d) + 1 + 1e-9)
