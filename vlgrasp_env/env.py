"""``VLGraspClutterEnv``: language-conditioned target grasping in clutter.

One episode: an instruction names a keyword; the targets are the scene's objects that satisfy it. Each
step the agent picks one of K proposed grasps; the robot executes it; the grasped object (if any) is
removed. Stage I: 8 scattered objects, at most 5 grasps, +2 target / -1 otherwise. Stage II (and the test
arrangements): 15 cluttered objects, at most 8 grasps, +2 target, -dist/dist_max for another object,
-1 for a failed grasp.

Observation spaces. The native observation has a variable number of boxes N and grasps K. It uses
``gymnasium.spaces.Sequence(..., stack=True)`` for every per-box and per-grasp array: a stacked Sequence is
a valid Gymnasium space whose members are numpy arrays with a free leading dimension, which is exactly
(N, S, S, 3), (N, 3) and (K, 7). The (N, K) box-grasp map is a stacked Sequence of stacked Sequences of
``Discrete(2)`` (rows of length K). ``instruction`` is a ``Text`` space whose charset holds letters,
digits, space and punctuation. Box spaces with maximum sizes were rejected: they would force padding into
the native observation, which is the wrapper's job (:class:`vlgrasp_env.wrappers.FixedSizeObservation`).

The action space is ``Discrete(K_max)`` (``K_max`` = the proposer's ``max_grasps``); indices >= K are
padding, masked by :meth:`VLGraspClutterEnv.action_masks`, and raise ``ValueError`` when stepped. Its
``sample()`` draws among the valid grasps of the current observation, as a masked sampler would.
Algorithms that cannot mask (DQN) use :class:`vlgrasp_env.wrappers.PaddedActionAsFailure`.

A reset that raises (bad options, an object that cannot be loaded) ends the current episode: stepping
then raises ``ResetNeeded`` and the next reset starts cleanly. A closed env raises
``ClosedEnvironmentError`` on every use: PyBullet gives a closed client's id to the next connection.

Size: one Gymnasium class and its public contract (reset options, spaces, step, reward, accessors); the
world set-up lives in :mod:`vlgrasp_env.world`, perception and grasping in their own modules.
"""

from __future__ import annotations

import numbers
import re
import string
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, SupportsFloat

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ClosedEnvironmentError, ResetNeeded
from numpy.typing import NDArray

from vlgrasp_env import camera as cam
from vlgrasp_env.fixed_order import vector_norm
from vlgrasp_env.grasping.assignment import grasp_owners
from vlgrasp_env.grasping.base import GraspProposer, GraspSet, PointCloud
from vlgrasp_env.perception import CROP_SOURCES, Detections, box_grasp_map, detect
from vlgrasp_env.robots.base import GraspOutcome
from vlgrasp_env.scene import ObjectLoadError, Pose, Scene, SceneObject
from vlgrasp_env.testcases import MAX_OBJECTS
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace
from vlgrasp_env.world import STAGES, TEST_CASE_STAGE, World

#: Characters an instruction may hold (the Text space's charset).
INSTRUCTION_CHARSET = string.ascii_letters + string.digits + " " + string.punctuation
INSTRUCTION_MAX_LENGTH = 128
#: Per stage, from :data:`vlgrasp_env.world.STAGES`: objects dropped, and the grasp budget of an episode.
STAGE_OBJECTS = {k: stage.objects for k, stage in STAGES.items()}
STAGE_MAX_GRASPS = {k: stage.max_grasps for k, stage in STAGES.items()}
#: Reward of a grasp that lifts nothing.
FAILURE_REWARD = -1.0
#: ``info["end_reason"]`` on an episode's last step: a target was lifted; every target left the table
#: (pushed off, or lifted with another object); the grasp budget is used up; no grasp is proposed any more.
END_REASONS = ("target grasped", "no target left on the table", "grasp budget spent", "no grasp proposed")
RESET_OPTIONS = ("stage", "num_objects", "test_case", "instruction", "assets", "max_grasps")
#: Trailing characters an instruction may end with that the templates do not hold ("... banana!!").
_TRAILING = re.compile(r"[\s.!?,;:]+$")
#: Reset redraws a random scene (bounded) when no target survived the drop or nothing can be grasped.
MAX_DROP_TRIES = 4
SETTLE_AFTER_GRASP = 240


class UnwinnableResetError(ValueError):
    """A reset whose episode could not be won (no target on the table, or no grasp at all)."""


class GraspIndexSpace(spaces.Discrete):
    """``Discrete(K_max)`` whose unmasked ``sample()`` stays among the current valid grasps."""

    def __init__(self, n: int, seed: int | np.random.Generator | None = None) -> None:
        super().__init__(n, seed=seed)
        self.valid_count: int | None = None

    def sample(self, mask: Any = None, probability: Any = None) -> np.int64:
        if mask is None and probability is None and self.valid_count:
            mask = np.zeros(int(self.n), dtype=np.int8)
            mask[: self.valid_count] = 1
        return super().sample(mask=mask, probability=probability)


@dataclass
class _Episode:
    stage: int
    max_grasps: int
    instruction: str
    keyword: str | None
    keyword_type: str | None
    target_bodies: set[int]
    num_grasps: int = 0
    done: bool = False


class VLGraspClutterEnv(gym.Env[dict[str, Any], np.int64]):
    """Gymnasium env: pick the instructed object from clutter with one of K proposed grasps."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 4}  # noqa: RUF012 (gymnasium API)

    def __init__(
        self,
        render_mode: str | None = None,
        robot: str = "floating",
        proposer: GraspProposer | None = None,
        catalog: Any = None,
        split: str = "seen",
        templates: str = "train",
        crop_size: int = 64,
        crop_source: str = "boxes",
        stage: int = 1,
        num_objects: int | None = None,
        workspace: Workspace = DEFAULT_WORKSPACE,
        top_view_size: int = 224,
        cloud_views: int = 2,
        grid: int = 3,
        sampler: Any = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']} or None"
            )
        if crop_source not in CROP_SOURCES:
            raise ValueError(f"crop_source {crop_source!r} is not one of {', '.join(CROP_SOURCES)}")
        if isinstance(stage, bool) or not isinstance(stage, int | np.integer) or stage not in STAGE_OBJECTS:
            raise ValueError(f"stage {stage!r} is not one of {sorted(STAGE_OBJECTS)} (an int)")
        if split not in ("seen", "unseen"):
            raise ValueError(f"split {split!r} is not one of 'seen', 'unseen'")
        if crop_size < 8:
            raise ValueError(f"crop_size must be >= 8 pixels, got {crop_size}")
        self.render_mode = render_mode
        self.robot_kind = robot
        self.split = split
        self.crop_size = int(crop_size)
        self.crop_source = crop_source
        self.default_stage = stage
        self.default_num_objects = num_objects
        self.workspace = workspace
        self.grid = grid
        if catalog is None:
            from vlgrasp_env.objects import ObjectCatalog

            catalog = ObjectCatalog.default()
        self.catalog = catalog
        if sampler is None:
            from vlgrasp_env.language import InstructionSampler

            sampler = InstructionSampler(catalog, split=split, templates=templates)
        self.sampler = sampler
        if proposer is None:
            from vlgrasp_env.grasping import AntipodalGraspProposer  # type: ignore[attr-defined,unused-ignore]

            proposer = AntipodalGraspProposer()
        self.proposer: GraspProposer = proposer
        self.max_grasp_candidates = int(proposer.max_grasps)

        self.world = World(
            catalog,
            workspace,
            robot,
            render_mode == "human",
            top_view_size=top_view_size,
            cloud_views=cloud_views,
        )
        self.sim = self.world.sim
        self.top_camera = self.world.top_camera
        self.cloud_cameras = self.world.cloud_cameras
        self.frame_camera = self.world.frame_camera

        s = self.crop_size
        self.observation_space = spaces.Dict(
            {
                "crops": spaces.Sequence(spaces.Box(0, 255, (s, s, 3), np.uint8), stack=True),
                "box_positions": spaces.Sequence(spaces.Box(-np.inf, np.inf, (3,), np.float32), stack=True),
                "instruction": spaces.Text(
                    max_length=INSTRUCTION_MAX_LENGTH, min_length=1, charset=INSTRUCTION_CHARSET
                ),
                "grasps": spaces.Sequence(spaces.Box(-np.inf, np.inf, (7,), np.float32), stack=True),
                "box_grasp_map": spaces.Sequence(spaces.Sequence(spaces.Discrete(2), stack=True), stack=True),
            }
        )
        self.action_space: GraspIndexSpace = GraspIndexSpace(self.max_grasp_candidates)

        self.scene: Scene | None = None
        self.robot: Any = None
        self._episode: _Episode | None = None
        self._grasps = GraspSet()
        self._owners = np.zeros(0, dtype=np.int64)
        self._cloud: PointCloud | None = None  # of the last observation; None before the first reset
        self.last_observe_timings: dict[str, float] = {}
        self._top_image: Any = None
        self._detections: Detections | None = None
        self.last_timings: dict[str, float] = {}
        self.last_grasp_outcome: GraspOutcome | None = None
        #: Called with each grasp phase's name while a grasp runs (videos; see ``vlgrasp demo``).
        self.phase_hook: Callable[[str], None] | None = None

    # -- world ----------------------------------------------------------------------------------------
    def _build_world(self) -> Scene:
        """A fresh PyBullet world each reset: same body ids and contact order for the same seed.

        The robot is added only after the objects (:meth:`_add_robot`; see :mod:`vlgrasp_env.world`).
        """
        self.scene = self.world.build_scene()
        return self.scene

    def _add_robot(self) -> None:
        self.robot = self.world.add_robot()

    # -- reset ----------------------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        self._require_open("reset()")
        # Whatever happens below, the previous episode is over: a failed reset must not leave it steppable.
        self._forget_episode()
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - set(RESET_OPTIONS)
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; valid: {', '.join(RESET_OPTIONS)}")
        rng = self.np_random
        test_case = options.get("test_case")
        budget = options.get("max_grasps")
        if budget is not None and (
            isinstance(budget, bool | np.bool_) or not isinstance(budget, numbers.Integral) or budget < 1
        ):
            raise ValueError(
                f"options['max_grasps'] = {budget!r}: the grasp budget of the episode must be an int >= 1 "
                "(leave it out for the stage's budget: 5 in stage I, 8 in stage II and test cases)"
            )
        budget = None if budget is None else int(budget)  # numpy ints become ints
        try:
            if test_case is not None:
                ignored = [key for key in ("stage", "num_objects") if key in options]
                if ignored:
                    raise ValueError(
                        f"reset options {ignored} cannot be combined with options['test_case']: a test case "
                        "fixes its objects and uses the stage II rules; leave them out"
                    )
                self._reset_test_case(test_case, options.get("instruction"), options.get("assets"))
                self._set_budget(budget)
                self._observe()
                return self._finish_reset()
            if "assets" in options:
                raise ValueError(
                    "options['assets'] (a folder of the public VLG object set) only applies with "
                    "options['test_case']"
                )
            stage = self._stage_option(options.get("stage", self.default_stage))
            n = options.get("num_objects", self.default_num_objects)
            n = STAGE_OBJECTS[stage] if n is None else self._num_objects_option(n)
            for _ in range(MAX_DROP_TRIES):
                self._reset_random(stage, n, rng, options.get("instruction"))
                self._set_budget(budget)
                self._observe()
                if self._targets_present() and len(self._grasps) > 0:
                    break
            else:
                assert self._episode is not None
                lacking = "no target stayed on the table" if not self._targets_present() else "no grasp"
                raise UnwinnableResetError(
                    f"random scene for {self._episode.instruction!r} (stage {stage}, {n} objects): {lacking} "
                    f"in {MAX_DROP_TRIES} drops; reset with another seed or more objects"
                )
            return self._finish_reset()
        except BaseException as exc:
            self._forget_episode()
            if isinstance(exc, ObjectLoadError):
                self.sim.reconnect()  # PyBullet keeps the broken file: a new client reads the repaired one
            raise

    def _set_budget(self, budget: int | None) -> None:
        """``options['max_grasps']``: another grasp budget than the stage's (heavy clutter allows 50)."""
        if budget is not None and self._episode is not None:
            self._episode.max_grasps = budget

    def _forget_episode(self) -> None:
        """No episode: step() raises ResetNeeded and render() draws an empty frame until a reset succeeds."""
        self._episode = None
        self.scene = None
        self._grasps = GraspSet()
        self._owners = np.zeros(0, dtype=np.int64)
        self._detections = None
        self.action_space.valid_count = None

    @staticmethod
    def _stage_option(stage: Any) -> int:
        valid = f"valid: {' or '.join(map(str, STAGE_OBJECTS))} (an int), or leave the option out"
        if isinstance(stage, bool) or not isinstance(stage, int | np.integer):
            raise ValueError(f"options['stage'] = {stage!r} is not an int; {valid}")
        if int(stage) not in STAGE_OBJECTS:
            raise ValueError(f"options['stage'] = {stage!r} is not a stage; {valid}")
        return int(stage)

    @staticmethod
    def _num_objects_option(n: Any) -> int:
        valid = f"valid: an int in [1, {MAX_OBJECTS}], or None for the stage's default"
        if isinstance(n, bool) or not isinstance(n, int | np.integer):
            raise ValueError(f"options['num_objects'] = {n!r} is not an int; {valid}")
        if not 1 <= int(n) <= MAX_OBJECTS:
            raise ValueError(f"options['num_objects'] = {n!r} is outside the valid range; {valid}")
        return int(n)

    @staticmethod
    def _check_text(text: str) -> str:
        """An instruction the Text observation space holds (1..128 characters of its charset)."""
        bad = sorted(set(text) - set(INSTRUCTION_CHARSET))
        if not text.strip() or len(text) > INSTRUCTION_MAX_LENGTH or bad:
            detail = f"characters {bad} are not allowed" if bad else f"{len(text)} characters"
            raise ValueError(
                f"options['instruction'] = {text!r}: {detail}; an instruction needs 1 to "
                f"{INSTRUCTION_MAX_LENGTH} ASCII letters, digits, spaces or punctuation"
            )
        return text

    def _finish_reset(self) -> tuple[dict[str, Any], dict[str, Any]]:
        obs = self._observation()
        info = self._info(grasped=None, reward_reason="reset")
        return obs, info

    def _reset_random(self, stage: int, n: int, rng: np.random.Generator, instruction: Any) -> None:
        from vlgrasp_env.language import Instruction, satisfies

        if instruction is None:
            inst = self.sampler.sample(rng)
        elif isinstance(instruction, Instruction):
            inst = instruction
        elif isinstance(instruction, str):
            inst = self._instruction_from_text(self._check_text(instruction), rng)
        else:
            raise ValueError(
                "options['instruction'] must be a str or a vlgrasp_env.language.Instruction, "
                f"got {instruction!r}"
            )
        targets = (
            list(inst.targets)[: max(1, n)] or self.sampler.matching(inst.keyword, inst.keyword_type)[:1]
        )
        pool = [
            name
            for name in self.catalog.names(split=self.split)
            if not satisfies(self.catalog[name], inst.keyword, inst.keyword_type)
        ]
        k = n - len(targets)
        if k > 0 and not pool:
            raise ValueError(f"the {self.split} split has no distractor for keyword {inst.keyword!r}")
        picks: Sequence[int] = rng.choice(len(pool), size=k, replace=k > len(pool)).tolist() if k > 0 else []
        names = targets + [pool[int(i)] for i in picks]
        order = rng.permutation(len(names))
        names = [names[int(i)] for i in order]
        scene = self._build_world()
        self.world.drop(names, rng, STAGES[stage].layout)
        self._add_robot()
        target_bodies = {obj.body for obj in scene.objects if self._is_target_name(obj.name, inst)}
        self._episode = _Episode(
            stage, STAGE_MAX_GRASPS[stage], inst.text, inst.keyword, inst.keyword_type, target_bodies
        )

    def _instruction_from_text(self, text: str, rng: np.random.Generator) -> Any:
        """An Instruction for free text written with one of the templates (its keyword picks the targets).

        The match ignores case and trailing punctuation ("GIVE ME THE BANANA!"): the keyword table is
        lower case, and people type instructions as they like.
        """
        from vlgrasp_env.language import TARGETS_PER_TYPE, Instruction
        from vlgrasp_env.testcases import parse_keyword

        keyword, keyword_type = parse_keyword(text, self.catalog)
        if keyword is None:
            keyword, keyword_type = parse_keyword(_TRAILING.sub("", text).lower(), self.catalog)
        matching = self.sampler.matching(keyword, keyword_type) if keyword and keyword_type else []
        if not matching:
            raise ValueError(
                f"options['instruction'] = {text!r}: no training or novel template with a keyword of the "
                f"{self.split} split fits it (e.g. 'give me the banana'); pass an Instruction to choose "
                "keyword and targets freely"
            )
        assert keyword is not None and keyword_type is not None
        k = min(TARGETS_PER_TYPE[keyword_type], len(matching))
        picked = sorted(int(i) for i in rng.choice(len(matching), size=k, replace=False))
        return Instruction(text, keyword, keyword_type, text, tuple(matching[i] for i in picked))

    def _is_target_name(self, name: str, inst: Any) -> bool:
        from vlgrasp_env.language import satisfies

        return name in self.catalog and satisfies(self.catalog[name], inst.keyword, inst.keyword_type)

    def _reset_test_case(self, test_case: Any, instruction: Any, assets: Any = None) -> None:
        from vlgrasp_env.testcases import TestCase, load_test_case

        if instruction is not None and not isinstance(instruction, str):
            raise ValueError(
                f"options['instruction'] = {instruction!r}: with a test case it must be a str (the text "
                "replaces the case's instruction; keyword and targets stay the case's)"
            )
        if instruction is not None:
            self._check_text(instruction)
        if isinstance(test_case, TestCase):
            case = test_case
            case.check_poses(self.workspace)  # a file's poses were checked when it was read
        else:
            case = load_test_case(test_case, self.catalog, assets=assets, workspace=self.workspace)
        scene = self._build_world()
        with self.sim.no_rendering():
            objs = scene.place_sequentially([(o.reference, o.pose) for o in case.objects])
        target_bodies = {objs[i].body for i in case.targets}
        scene.remove_fallen()
        if not target_bodies & set(scene.bodies):
            raise UnwinnableResetError(
                f"test case {case.name or case.path or ''!r}: no target is on the table after the drop "
                "(every target fell off); move the targets' poses inside the workspace"
            )
        self._add_robot()
        text = case.instruction if instruction is None else instruction
        keyword, keyword_type = case.keyword(self.catalog)
        self._episode = _Episode(
            TEST_CASE_STAGE, STAGE_MAX_GRASPS[TEST_CASE_STAGE], text, keyword, keyword_type, target_bodies
        )

    # -- observing ------------------------------------------------------------------------------------
    def _targets_present(self) -> bool:
        assert self.scene is not None and self._episode is not None
        return bool(self._episode.target_bodies & set(self.scene.bodies))

    def _observe(self) -> None:
        assert self.scene is not None
        bodies = self.scene.bodies
        t0 = time.perf_counter()
        views = self.world.render_views()
        top = views[0]
        t1 = time.perf_counter()
        cloud = cam.point_cloud_from_images(views, self.workspace, only_bodies=bodies)
        t2 = time.perf_counter()
        grasps = self.proposer.propose(cloud, self.workspace, self.np_random) if len(cloud) else GraspSet()
        t3 = time.perf_counter()
        # wall-clock parts of an observation, for the speed benchmark only (never in info)
        self.last_observe_timings = {"render_s": t1 - t0, "cloud_s": t2 - t1, "propose_s": t3 - t2}
        if len(grasps) > self.max_grasp_candidates:
            grasps = grasps.subset(slice(0, self.max_grasp_candidates))
        self._grasps = grasps
        self._cloud = cloud
        self._top_image = top
        self._detections = detect(top, bodies, self.crop_size, self.crop_source, grid=self.grid)
        ids = cloud.object_ids
        self._owners = (
            grasp_owners(cloud.points, ids, grasps.positions)
            if ids is not None
            else np.full(len(grasps), -1, dtype=np.int64)
        )
        self._map = box_grasp_map(self._detections, grasps.positions, top, owners=self._owners)
        self.action_space.valid_count = len(grasps)
        self.last_observe_timings["boxes_s"] = time.perf_counter() - t3

    def _observation(self) -> dict[str, Any]:
        assert self._detections is not None and self._episode is not None
        det = self._detections
        return {
            "crops": det.crops.copy(),
            "box_positions": det.positions.astype(np.float32, copy=True),
            "instruction": self._episode.instruction,
            "grasps": self._grasps.poses.astype(np.float32, copy=True),
            "box_grasp_map": self._map.astype(np.int8, copy=True),
        }

    def action_masks(self) -> NDArray[np.bool_]:
        """(K_max,) bool: True for the grasps of the current observation (sb3-contrib's convention)."""
        self._require_open("action_masks()")
        mask = np.zeros(self.max_grasp_candidates, dtype=bool)
        mask[: len(self._grasps)] = True
        return mask

    def _info(self, grasped: str | None, reward_reason: str, physics_steps: int = 0) -> dict[str, Any]:
        assert self._episode is not None and self.scene is not None
        ep = self._episode
        names = self.target_names
        info = {
            "is_success": bool(grasped is not None and reward_reason == "target"),
            "grasped": grasped,
            "targets": names,
            "num_grasps": ep.num_grasps,
            "max_grasps": ep.max_grasps,
            "stage": ep.stage,
            "keyword": ep.keyword,
            "keyword_type": ep.keyword_type,
            "instruction": ep.instruction,
            "action_mask": self.action_masks(),
            "num_objects": len(self.scene.objects),
            "num_boxes": len(self._detections) if self._detections is not None else 0,
            "num_candidates": len(self._grasps),
            "outcome": reward_reason,
            "physics_steps": physics_steps,
        }
        return info

    # -- stepping -------------------------------------------------------------------------------------
    def _check_action(self, action: Any) -> int:
        k = len(self._grasps)
        valid = (
            f"valid actions are the integers 0..{k - 1} (K = {k} grasps this step)"
            if k
            else "no grasp was proposed for this observation, so no action is valid; call reset()"
        )
        index = action_index(action)
        if index is None:
            raise ValueError(f"action {action!r} is not an integer; {valid}")
        if not 0 <= index < k:
            pad = (
                " (a padded index, masked out by action_masks())"
                if k <= index < self.max_grasp_candidates
                else ""
            )
            raise ValueError(f"action {index} is out of range{pad}; {valid}")
        return index

    def step(self, action: Any) -> tuple[dict[str, Any], SupportsFloat, bool, bool, dict[str, Any]]:
        self._require_open("step()")
        ep = self._episode
        if ep is None or self.scene is None:
            raise ResetNeeded("no episode: call reset() before step() (a reset that raised starts none)")
        if ep.done:
            raise ResetNeeded("the episode has ended (terminated or truncated); call reset() before step()")
        index = self._check_action(action)
        scene = self.scene
        g = self._grasps
        t0 = time.perf_counter()
        before = {obj.body: np.array(Pose.from_body(obj.body, self.sim).position) for obj in scene.objects}
        self.robot.on_phase = self.phase_hook
        outcome = self.robot.execute_grasp(
            g.positions[index], g.quaternions[index], float(g.widths[index]), scene.bodies
        )
        self.last_grasp_outcome = outcome  # diagnostics: blocked descent, pads touched after closing
        grasped_obj: SceneObject | None = None
        if outcome.grasped_body is not None:
            grasped_obj = scene.by_body(outcome.grasped_body)
        ep.num_grasps += 1
        reward, reason = self._reward(grasped_obj, before)
        if grasped_obj is not None:
            scene.remove_object(grasped_obj)
        self.robot.reset()
        t1 = time.perf_counter()
        settle = scene.settle(max_steps=SETTLE_AFTER_GRASP)
        scene.remove_fallen()
        self.sim.sleep(scene.bodies)
        t2 = time.perf_counter()
        self._observe()
        t3 = time.perf_counter()
        # wall-clock split of the step, for the speed benchmark only (never in info: info is reproducible)
        self.last_timings = {
            "grasp_s": t1 - t0,
            "settle_s": t2 - t1,
            "observe_s": t3 - t2,
            **self.last_observe_timings,
        }
        terminated = reason == "target"
        truncated = not terminated and (
            ep.num_grasps >= ep.max_grasps or not self._targets_present() or len(self._grasps) == 0
        )
        ep.done = terminated or truncated
        info = self._info(grasped_obj.name if grasped_obj else None, reason, int(outcome.physics_steps))
        info["settle_steps"] = settle.steps
        if ep.done:
            info["end_reason"] = self._end_reason(terminated)
        return self._observation(), float(reward), bool(terminated), bool(truncated), info

    def _end_reason(self, terminated: bool) -> str:
        """Why the episode ended, one of :data:`END_REASONS` (the first that holds, in that order)."""
        assert self._episode is not None
        if terminated:
            return "target grasped"
        if not self._targets_present():
            return "no target left on the table"
        if self._episode.num_grasps >= self._episode.max_grasps:
            return "grasp budget spent"
        return "no grasp proposed"

    def record_failed_attempt(self) -> tuple[bool, dict[str, Any]]:
        """Count one grasp that did not happen (a padded index, see ``PaddedActionAsFailure``).

        Nothing moves: the attempt only uses up the grasp budget. Returns ``truncated`` (the budget is
        spent) and the info of the unchanged scene; its reward is the failure reward, ``FAILURE_REWARD``.
        """
        self._require_open("record_failed_attempt()")
        ep = self._episode
        if ep is None or self.scene is None:
            raise ResetNeeded("no episode: call reset() before step() (a reset that raised starts none)")
        if ep.done:
            raise ResetNeeded("the episode has ended (terminated or truncated); call reset() before step()")
        ep.num_grasps += 1
        truncated = ep.num_grasps >= ep.max_grasps
        ep.done = truncated
        info = self._info(None, "failed")
        info["settle_steps"] = 0
        return truncated, info

    def _reward(
        self, grasped: SceneObject | None, before: dict[int, NDArray[np.float64]]
    ) -> tuple[float, str]:
        assert self._episode is not None
        ep = self._episode
        if grasped is None:
            return FAILURE_REWARD, "failed"
        if grasped.body in ep.target_bodies:
            return 2.0, "target"
        if ep.stage == 1:
            return -1.0, "other"
        targets = [before[b] for b in ep.target_bodies if b in before and b != grasped.body]
        if not targets:
            return -1.0, "other"
        dist = min(vector_norm(before[grasped.body] - t) for t in targets)
        return -dist / self.workspace.diagonal, "other"

    # -- rendering and closing ------------------------------------------------------------------------
    def render(self) -> NDArray[np.uint8] | None:
        self._require_open("render()")
        if self.render_mode != "rgb_array":
            return None
        if self.scene is None:
            return np.zeros((self.frame_camera.height, self.frame_camera.width, 3), dtype=np.uint8)
        frame = cam.render(self.frame_camera, self.sim).rgb.copy()
        text = self._episode.instruction if self._episode is not None else ""
        return write_caption(frame, text)

    def close(self) -> None:
        if not self.sim.closed:
            self.sim.close()
        self._forget_episode()
        super().close()

    @property
    def closed(self) -> bool:
        return self.sim.closed

    def _require_open(self, what: str) -> None:
        if self.sim.closed:
            raise ClosedEnvironmentError(
                f"{what} was called on a closed VLGraspClutterEnv; close() released its PyBullet world (and "
                "PyBullet may reuse its id for another env), so make a new env, e.g. gym.make(...)"
            )

    # -- helpers for scripted policies and benchmarks -------------------------------------------------
    @property
    def grasp_set(self) -> GraspSet:
        """The current K grasp candidates with widths and scores (the observation has the 7-vectors)."""
        self._require_open("grasp_set")
        return self._grasps

    @property
    def target_bodies(self) -> set[int]:
        self._require_open("target_bodies")
        return set(self._episode.target_bodies) if self._episode is not None else set()

    @property
    def point_cloud(self) -> PointCloud:
        """The fused, segmented cloud of the last observation: what the grasp proposer was given."""
        self._require_open("point_cloud")
        if self._cloud is None:
            raise ResetNeeded("no observation yet: call reset() before reading point_cloud")
        return self._cloud

    def grasp_owners(self) -> NDArray[np.int64]:
        """Body each grasp lies on (-1: none within 2 cm of its centre), the rule of the box-grasp map."""
        self._require_open("grasp_owners()")
        return self._owners.copy()

    def body_position(self, body: int) -> NDArray[np.float64]:
        """World position of a body (the oracle uses the targets' true positions)."""
        self._require_open("body_position()")
        return np.array(Pose.from_body(body, self.sim).position)

    @property
    def top_view(self) -> NDArray[np.uint8]:
        """RGB of the last top-down render, the image boxes and crops were cut from (figures, videos)."""
        self._require_open("top_view")
        if self._top_image is None:
            raise ResetNeeded("no observation yet: call reset() before reading top_view")
        rgb: NDArray[np.uint8] = self._top_image.rgb
        return rgb

    @property
    def box_pixels(self) -> NDArray[np.int64]:
        """(N, 4) pixel boxes x0, y0, x1, y1 of the observed boxes in :attr:`top_view`."""
        self._require_open("box_pixels")
        return self._detections.boxes if self._detections is not None else np.zeros((0, 4), np.int64)

    @property
    def instruction(self) -> str:
        """The current episode's instruction ("" before the first reset)."""
        return self._episode.instruction if self._episode is not None else ""

    @property
    def target_names(self) -> list[str]:
        """Names of the targets still on the table, sorted (what ``info["targets"]`` lists)."""
        self._require_open("target_names")
        if self.scene is None or self._episode is None:
            return []
        return sorted(obj.name for obj in self.scene.objects if obj.body in self._episode.target_bodies)

    @property
    def box_bodies(self) -> NDArray[np.int64]:
        """Body id behind each observed box (-1 for image/grid crops); for oracles and diagnostics."""
        self._require_open("box_bodies")
        return self._detections.body_ids.copy() if self._detections is not None else np.zeros(0, np.int64)


def action_index(action: Any) -> int | None:
    """The integer an action holds (a Python int of any size, a numpy integer, or a 0-d/1-element integer
    array), or None when it is not one (floats, bools, strings, other shapes)."""
    if isinstance(action, bool | np.bool_):
        return None
    if isinstance(action, int | np.integer):
        return int(action)
    arr = np.asarray(action)
    if arr.shape not in ((), (1,)):
        return None
    if arr.dtype == object:  # a Python int beyond int64 (e.g. 10**20) becomes an object array
        item = arr.reshape(()).item()
        return int(item) if isinstance(item, int) and not isinstance(item, bool) else None
    if arr.dtype == np.bool_ or not np.issubdtype(arr.dtype, np.integer):
        return None
    return int(arr.reshape(()))


def write_caption(frame: NDArray[np.uint8], text: str) -> NDArray[np.uint8]:
    """Write ``text`` on a dark band at the top of ``frame`` (in place) and return it."""
    h, w = frame.shape[:2]
    band = max(18, h // 12)
    frame[:band] = (frame[:band] * 0.35).astype(np.uint8)
    scale = 0.45 * w / 320
    lines = _wrap(text, max(10, int(w / (9 * scale))))
    for i, line in enumerate(lines[:2]):
        y = int(band * (0.7 if len(lines) == 1 else 0.45 + 0.45 * i))
        cv2.putText(frame, line, (6, y), cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), 1, cv2.LINE_AA)
    return frame


def _wrap(text: str, width: int) -> Sequence[str]:
    words, lines, line = text.split(), [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    if line:
        lines.append(line)
    return lines or [""]
