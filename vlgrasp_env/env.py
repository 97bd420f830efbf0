"""``VLGraspClutterEnv``: language-conditioned target grasping in clutter, as a Gymnasium env.

Each step the agent picks one of K proposed grasps, the robot executes it and a lifted object leaves the
table. The env composes a task (:mod:`vlgrasp_env.task`: stages, instructions, targets, reward, ends), an
observer (:mod:`vlgrasp_env.observer`: what the agent is shown, and its space) and a world
(:mod:`vlgrasp_env.world`) into the Gymnasium contract. Actions are ``Discrete(K_max)`` (K_max = the
proposer's ``max_grasps``): indices >= K are padding, masked by :meth:`VLGraspClutterEnv.action_masks`,
and raise ``ValueError`` when stepped (``wrappers.PaddedActionAsFailure`` serves algorithms that cannot
mask). A reset that raises ends the current episode: stepping then raises ``ResetNeeded``. A closed env
raises ``ClosedEnvironmentError`` on every use: PyBullet gives a closed client's id to the next connection.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from numpy.typing import NDArray

from vlgrasp_env import camera as cam
from vlgrasp_env.actions import check_action
from vlgrasp_env.captions import write_caption
from vlgrasp_env.grasping.base import GraspProposer
from vlgrasp_env.inspection import EnvInspection
from vlgrasp_env.observer import Observation, Observer, observation_space
from vlgrasp_env.robots.base import GraspOutcome
from vlgrasp_env.scene import ObjectLoadError, Scene
from vlgrasp_env.task import STAGES, Episode, ResetRequest, Task, UnwinnableResetError, parse_reset_options
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace
from vlgrasp_env.world import World

#: Reset redraws a random scene (bounded) when no target survived the drop or nothing can be grasped.
MAX_DROP_TRIES = 4
SETTLE_AFTER_GRASP = 240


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


class VLGraspClutterEnv(EnvInspection, gym.Env[dict[str, Any], np.int64]):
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
        self.task = Task(catalog, sampler, split, workspace, templates=templates, stage=stage)
        self.observer = Observer(proposer, workspace, int(crop_size), crop_source, grid)
        self.render_mode, self.robot_kind, self.split = render_mode, robot, split
        self.crop_size, self.crop_source, self.grid = int(crop_size), crop_source, grid
        self.default_stage, self.default_num_objects, self.workspace = stage, num_objects, workspace
        self.catalog, self.sampler, self.proposer = (
            self.task.catalog,
            self.task.sampler,
            self.observer.proposer,
        )
        self.max_grasp_candidates = self.observer.max_grasps
        self.world = World(self.catalog, workspace, robot, render_mode == "human", top_view_size, cloud_views)
        self.observer.world = self.world
        self.sim = self.world.sim
        self.top_camera, self.cloud_cameras = self.world.top_camera, self.world.cloud_cameras
        self.frame_camera = self.world.frame_camera
        self.observation_space = observation_space(self.crop_size)
        self.action_space: GraspIndexSpace = GraspIndexSpace(self.max_grasp_candidates)
        self.scene: Scene | None = None
        self.robot: Any = None
        self._episode: Episode | None = None
        self._seen: Observation | None = None  # the last observation; None before the first reset
        self.last_observe_timings: dict[str, float] = {}
        self.last_timings: dict[str, float] = {}
        self.last_grasp_outcome: GraspOutcome | None = None
        #: Called with each grasp phase's name while a grasp runs (videos; see ``vlgrasp demo``).
        self.phase_hook: Callable[[str], None] | None = None

    # -- reset ----------------------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        self._require_open("reset()")
        # Whatever happens below, the previous episode is over: a failed reset must not leave it steppable.
        self._forget_episode()
        super().reset(seed=seed)
        request = parse_reset_options(dict(options or {}), self.default_stage, self.default_num_objects)
        try:
            if request.test_case is not None:
                self._reset_test_case(request)
            else:
                self._reset_random(request)
            return self._observation(), self._info(grasped=None, reward_reason="reset")
        except BaseException as exc:
            self._forget_episode()
            if isinstance(exc, ObjectLoadError):
                self.sim.reconnect()  # PyBullet keeps the broken file: a new client reads the repaired one
            raise

    def _reset_random(self, request: ResetRequest) -> None:
        stage, n = request.stage, request.num_objects
        for _ in range(MAX_DROP_TRIES):
            names, inst = self.task.random_scene(stage, n, self.np_random, request.instruction)
            self.scene = scene = self.world.dropped_scene(names, self.np_random, STAGES[stage].layout)
            self.robot = self.world.robot
            episode = self.task.random_episode(stage, inst, scene.objects)
            self._start(episode, request.budget)
            if episode.targets_among(scene.bodies) and len(self.grasp_set) > 0:
                return
        lacking = "no target stayed on the table" if not episode.targets_among(scene.bodies) else "no grasp"
        raise UnwinnableResetError(
            f"random scene for {episode.instruction!r} (stage {stage}, {n} objects): {lacking} "
            f"in {MAX_DROP_TRIES} drops; reset with another seed or more objects"
        )

    def _reset_test_case(self, request: ResetRequest) -> None:
        case = self.task.test_case(request.test_case, request.instruction, request.assets)
        self.scene, objs = self.world.placed_scene([(o.reference, o.pose) for o in case.objects])
        self.robot = self.world.robot
        targets = {objs[i].body for i in case.targets}
        episode = self.task.test_case_episode(case, request.instruction, targets, self.scene.bodies)
        self._start(episode, request.budget)

    def _start(self, episode: Episode, budget: int | None) -> None:
        """Begin ``episode`` (``budget``: another grasp budget than the stage's) and take its first look."""
        if budget is not None:
            episode.max_grasps = budget
        self._episode = episode
        self._observe()

    def _forget_episode(self) -> None:
        """No episode: step() raises ResetNeeded and render() draws an empty frame until a reset succeeds."""
        self._episode, self.scene, self.action_space.valid_count = None, None, None

    # -- observing ------------------------------------------------------------------------------------
    def _observe(self) -> None:
        assert self.scene is not None
        self._seen = self.observer.observe(self.scene.bodies, self.np_random)
        self.last_observe_timings = dict(self._seen.timings)
        self.action_space.valid_count = len(self._seen.grasps)

    def _observation(self) -> dict[str, Any]:
        assert self._seen is not None and self._episode is not None
        return self._seen.as_dict(self._episode.instruction)

    def action_masks(self) -> NDArray[np.bool_]:
        """(K_max,) bool: True for the grasps of the current observation (sb3-contrib's convention)."""
        self._require_open("action_masks()")
        mask = np.zeros(self.max_grasp_candidates, dtype=bool)
        mask[: len(self.grasp_set)] = True
        return mask

    def _info(self, grasped: str | None, reward_reason: str, physics_steps: int = 0) -> dict[str, Any]:
        assert self._episode is not None and self.scene is not None and self._seen is not None
        counts = (len(self.scene.objects), len(self._seen.detections), len(self._seen.grasps))
        ep, mask = self._episode, self.action_masks()
        return self.task.info(ep, grasped, reward_reason, self.target_names, mask, counts, physics_steps)

    # -- stepping -------------------------------------------------------------------------------------
    def _running(self, what: str) -> tuple[Episode, Scene]:
        self._require_open(what)
        if self._episode is None or self.scene is None:
            raise ResetNeeded("no episode: call reset() before step() (a reset that raised starts none)")
        if self._episode.done:
            raise ResetNeeded("the episode has ended (terminated or truncated); call reset() before step()")
        return self._episode, self.scene

    def step(self, action: Any) -> tuple[dict[str, Any], SupportsFloat, bool, bool, dict[str, Any]]:
        ep, scene = self._running("step()")
        index = check_action(action, len(self.grasp_set), self.max_grasp_candidates)
        t0 = time.perf_counter()
        g = self.grasp_set
        grasp = (g.positions[index], g.quaternions[index], float(g.widths[index]))
        outcome, grasped, before = self.world.execute_grasp(*grasp, self.phase_hook)
        self.last_grasp_outcome = outcome  # diagnostics: blocked descent, pads touched after closing
        ep.num_grasps += 1
        reward, reason = self.task.reward(ep, grasped, before)
        t1 = time.perf_counter()
        settle = self.world.settle_after_grasp(SETTLE_AFTER_GRASP)
        t2 = time.perf_counter()
        self._observe()
        # wall-clock split of the step, for the speed benchmark only (never in info: info is reproducible)
        split = {"grasp_s": t1 - t0, "settle_s": t2 - t1, "observe_s": time.perf_counter() - t2}
        self.last_timings = {**split, **self.last_observe_timings}
        left = ep.targets_among(scene.bodies)
        terminated, truncated = self.task.end(ep, reason, left, len(self.grasp_set))
        ep.done = terminated or truncated
        info = self._info(grasped.name if grasped else None, reason, int(outcome.physics_steps))
        info["settle_steps"] = settle.steps
        if ep.done:
            info["end_reason"] = self.task.end_reason(ep, terminated, left)
        return self._observation(), float(reward), bool(terminated), bool(truncated), info

    def record_failed_attempt(self) -> tuple[bool, dict[str, Any]]:
        """Count one grasp that did not happen (a padded index, see ``PaddedActionAsFailure``): nothing
        moves, the budget shrinks. Returns ``truncated`` (budget spent) and the unchanged scene's info."""
        ep, _ = self._running("record_failed_attempt()")
        ep.num_grasps += 1
        ep.done = truncated = ep.num_grasps >= ep.max_grasps
        info = self._info(None, "failed")
        info["settle_steps"] = 0
        return truncated, info

    # -- rendering and closing ------------------------------------------------------------------------
    def render(self) -> NDArray[np.uint8] | None:
        self._require_open("render()")
        if self.render_mode != "rgb_array":
            return None
        if self.scene is None:
            return np.zeros((self.frame_camera.height, self.frame_camera.width, 3), dtype=np.uint8)
        frame = cam.render(self.frame_camera, self.sim).rgb.copy()
        return write_caption(frame, self._episode.instruction if self._episode is not None else "")

    def close(self) -> None:
        if not self.sim.closed:
            self.sim.close()
        self._forget_episode()
        super().close()
