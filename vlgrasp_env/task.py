"""The task: what an episode asks and how it is scored, in one place.

Stages (objects dropped, layout, grasp budget, reward for another object), the reset options and their
checks, the instruction and target sampling of random scenes, free-text and test-case episodes, the
reward, and when and why an episode ends. The env (:mod:`vlgrasp_env.env`) asks the task what to build,
builds it in the world, and asks the task again what a grasp's outcome is worth; nothing here touches the
simulation, so the rules read (and test) on their own.

Stage I: 8 scattered objects, at most 5 grasps, +2 for a target and -1 for anything else. Stage II (and
the test arrangements): 15 cluttered objects, at most 8 grasps, +2 for a target, -dist/dist_max for
another object (its distance to the nearest target before the grasp, over the workspace's diagonal), -1
for a grasp that lifts nothing.
"""

from __future__ import annotations

import numbers
import re
import string
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vlgrasp_env.fixed_order import vector_norm
from vlgrasp_env.scene import SceneObject
from vlgrasp_env.testcases import MAX_OBJECTS
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace
from vlgrasp_env.world import Layout


@dataclass(frozen=True)
class Stage:
    """One curriculum stage: how many objects are dropped, how, how many grasps an episode allows, and
    whether lifting another object costs its distance to the targets (else a flat -1)."""

    objects: int
    max_grasps: int
    layout: Layout
    distance_penalty: bool = True


#: Stage I: 8 scattered objects, at most 5 grasps. Stage II (and the test arrangements): 15 cluttered
#: objects, at most 8 grasps.
STAGES: dict[int, Stage] = {
    1: Stage(8, 5, "scattered", distance_penalty=False),
    2: Stage(15, 8, "cluttered"),
}
#: The stage whose rules a test arrangement follows.
TEST_CASE_STAGE = 2

#: Characters an instruction may hold (the Text space's charset).
INSTRUCTION_CHARSET = string.ascii_letters + string.digits + " " + string.punctuation
INSTRUCTION_MAX_LENGTH = 128
#: Reward of a grasp that lifts a target, and of one that lifts nothing.
TARGET_REWARD = 2.0
FAILURE_REWARD = -1.0
#: ``info["end_reason"]`` on an episode's last step: a target was lifted; every target left the table
#: (pushed off, or lifted with another object); the grasp budget is used up; no grasp is proposed any more.
END_REASONS = ("target grasped", "no target left on the table", "grasp budget spent", "no grasp proposed")
RESET_OPTIONS = ("stage", "num_objects", "test_case", "instruction", "assets", "max_grasps")
#: Trailing characters an instruction may end with that the templates do not hold ("... banana!!").
_TRAILING = re.compile(r"[\s.!?,;:]+$")


def objects_per_layout() -> dict[str, int]:
    """Objects dropped per layout: ``{"scattered": 8, "cluttered": 15}``."""
    return {stage.layout: stage.objects for stage in STAGES.values()}


class UnwinnableResetError(ValueError):
    """A reset whose episode could not be won (no target on the table, or no grasp at all)."""


@dataclass
class Episode:
    """The running episode: its rules' stage, budget and instruction, the targets, and the count so far."""

    stage: int
    max_grasps: int
    instruction: str
    keyword: str | None
    keyword_type: str | None
    target_bodies: set[int]
    num_grasps: int = 0
    done: bool = False

    def targets_among(self, bodies: Sequence[int]) -> bool:
        """Whether a target is among ``bodies`` (the objects still on the table)."""
        return bool(self.target_bodies & set(bodies))


@dataclass(frozen=True)
class ResetRequest:
    """A reset's options, checked: a test case (with its instruction text and assets folder), or a random
    scene of ``stage`` with ``num_objects``; ``budget`` overrides the grasp budget."""

    test_case: Any
    instruction: Any
    assets: Any
    budget: int | None
    stage: int
    num_objects: int


def parse_reset_options(
    options: dict[str, Any], default_stage: int, default_num_objects: int | None
) -> ResetRequest:
    """Check a reset's options; every error names the option, its value and what is valid."""
    unknown = set(options) - set(RESET_OPTIONS)
    if unknown:
        raise ValueError(f"unknown reset options {sorted(unknown)}; valid: {', '.join(RESET_OPTIONS)}")
    budget = options.get("max_grasps")
    if budget is not None and (
        isinstance(budget, bool | np.bool_) or not isinstance(budget, numbers.Integral) or budget < 1
    ):
        raise ValueError(
            f"options['max_grasps'] = {budget!r}: the grasp budget of the episode must be an int >= 1 "
            "(leave it out for the stage's budget: 5 in stage I, 8 in stage II and test cases)"
        )
    budget = None if budget is None else int(budget)  # numpy ints become ints
    test_case = options.get("test_case")
    if test_case is not None:
        ignored = [key for key in ("stage", "num_objects") if key in options]
        if ignored:
            raise ValueError(
                f"reset options {ignored} cannot be combined with options['test_case']: a test case "
                "fixes its objects and uses the stage II rules; leave them out"
            )
        stage, n = TEST_CASE_STAGE, 0
    else:
        if "assets" in options:
            raise ValueError(
                "options['assets'] (a folder of the public VLG object set) only applies with "
                "options['test_case']"
            )
        stage = stage_option(options.get("stage", default_stage))
        given = options.get("num_objects", default_num_objects)
        n = STAGES[stage].objects if given is None else _num_objects_option(given)
    return ResetRequest(test_case, options.get("instruction"), options.get("assets"), budget, stage, n)


def stage_option(stage: Any, what: str = "options['stage']") -> int:
    valid = f"valid: {' or '.join(map(str, STAGES))} (an int), or leave the option out"
    if isinstance(stage, bool) or not isinstance(stage, int | np.integer):
        raise ValueError(f"{what} = {stage!r} is not an int; {valid}")
    if int(stage) not in STAGES:
        raise ValueError(f"{what} = {stage!r} is not a stage; {valid}")
    return int(stage)


def _num_objects_option(n: Any) -> int:
    valid = f"valid: an int in [1, {MAX_OBJECTS}], or None for the stage's default"
    if isinstance(n, bool) or not isinstance(n, int | np.integer):
        raise ValueError(f"options['num_objects'] = {n!r} is not an int; {valid}")
    if not 1 <= int(n) <= MAX_OBJECTS:
        raise ValueError(f"options['num_objects'] = {n!r} is outside the valid range; {valid}")
    return int(n)


def check_text(text: str) -> str:
    """An instruction the Text observation space holds (1..128 characters of its charset)."""
    bad = sorted(set(text) - set(INSTRUCTION_CHARSET))
    if not text.strip() or len(text) > INSTRUCTION_MAX_LENGTH or bad:
        detail = f"characters {bad} are not allowed" if bad else f"{len(text)} characters"
        raise ValueError(
            f"options['instruction'] = {text!r}: {detail}; an instruction needs 1 to "
            f"{INSTRUCTION_MAX_LENGTH} ASCII letters, digits, spaces or punctuation"
        )
    return text


class Task:
    """The rules over one catalog split: what a random scene holds, who the targets are, the reward."""

    def __init__(
        self,
        catalog: Any = None,
        sampler: Any = None,
        split: str = "seen",
        workspace: Workspace = DEFAULT_WORKSPACE,
        templates: str = "train",
        stage: int = 1,
    ) -> None:
        """``catalog`` defaults to the procedural one, ``sampler`` to its instructions of ``split`` with
        ``templates``; ``stage`` is the stage of resets that name none (checked here)."""
        if isinstance(stage, bool) or not isinstance(stage, int | np.integer) or stage not in STAGES:
            raise ValueError(f"stage {stage!r} is not one of {sorted(STAGES)} (an int)")
        if split not in ("seen", "unseen"):
            raise ValueError(f"split {split!r} is not one of 'seen', 'unseen'")
        if catalog is None:
            from vlgrasp_env.objects import ObjectCatalog

            catalog = ObjectCatalog.default()
        if sampler is None:
            from vlgrasp_env.language import InstructionSampler

            sampler = InstructionSampler(catalog, split=split, templates=templates)
        self.catalog, self.sampler, self.split, self.workspace = catalog, sampler, split, workspace

    # -- random scenes --------------------------------------------------------------------------------
    def random_scene(
        self, stage: int, n: int, rng: np.random.Generator, instruction: Any
    ) -> tuple[list[str], Any]:
        """The objects to drop (targets and distractors, shuffled) and the instruction of a random scene."""
        from vlgrasp_env.language import Instruction, satisfies

        if instruction is None:
            inst = self.sampler.sample(rng)
        elif isinstance(instruction, Instruction):
            inst = instruction
        elif isinstance(instruction, str):
            inst = self.instruction_from_text(check_text(instruction), rng)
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
        return [names[int(i)] for i in order], inst

    def random_episode(self, stage: int, inst: Any, objects: Sequence[SceneObject]) -> Episode:
        """The episode of a random scene: every dropped object the instruction's keyword picks is a target."""
        from vlgrasp_env.language import satisfies

        targets = {
            obj.body
            for obj in objects
            if obj.name in self.catalog and satisfies(self.catalog[obj.name], inst.keyword, inst.keyword_type)
        }
        return Episode(stage, STAGES[stage].max_grasps, inst.text, inst.keyword, inst.keyword_type, targets)

    def instruction_from_text(self, text: str, rng: np.random.Generator) -> Any:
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

    # -- test cases -----------------------------------------------------------------------------------
    def test_case(self, test_case: Any, instruction: Any, assets: Any = None) -> Any:
        """The :class:`~vlgrasp_env.testcases.TestCase` of a reset (a file is read, a case checked)."""
        from vlgrasp_env.testcases import TestCase, load_test_case

        if instruction is not None and not isinstance(instruction, str):
            raise ValueError(
                f"options['instruction'] = {instruction!r}: with a test case it must be a str (the text "
                "replaces the case's instruction; keyword and targets stay the case's)"
            )
        if instruction is not None:
            check_text(instruction)
        if isinstance(test_case, TestCase):
            test_case.check_poses(self.workspace)  # a file's poses were checked when it was read
            return test_case
        return load_test_case(test_case, self.catalog, assets=assets, workspace=self.workspace)

    def test_case_episode(
        self, case: Any, instruction: str | None, target_bodies: set[int], on_table: Sequence[int]
    ) -> Episode:
        """The episode of a placed test case: its targets, its keyword, ``instruction`` or its own text;
        unwinnable when no target is ``on_table`` after the drop."""
        if not target_bodies & set(on_table):
            raise UnwinnableResetError(
                f"test case {case.name or case.path or ''!r}: no target is on the table after the drop "
                "(every target fell off); move the targets' poses inside the workspace"
            )
        text = case.instruction if instruction is None else instruction
        keyword, keyword_type = case.keyword(self.catalog)
        stage = STAGES[TEST_CASE_STAGE]
        return Episode(TEST_CASE_STAGE, stage.max_grasps, text, keyword, keyword_type, set(target_bodies))

    # -- scoring --------------------------------------------------------------------------------------
    def reward(
        self, episode: Episode, grasped: SceneObject | None, before: dict[int, NDArray[np.float64]]
    ) -> tuple[float, str]:
        """A grasp's reward and its outcome ("target", "other", "failed"); ``before`` holds every object's
        position before the grasp."""
        if grasped is None:
            return FAILURE_REWARD, "failed"
        if grasped.body in episode.target_bodies:
            return TARGET_REWARD, "target"
        if not STAGES[episode.stage].distance_penalty:
            return -1.0, "other"
        targets = [before[b] for b in episode.target_bodies if b in before and b != grasped.body]
        if not targets:
            return -1.0, "other"
        dist = min(vector_norm(before[grasped.body] - t) for t in targets)
        return -dist / self.workspace.diagonal, "other"

    @staticmethod
    def info(
        episode: Episode,
        grasped: str | None,
        outcome: str,
        targets: list[str],
        action_mask: NDArray[np.bool_],
        counts: tuple[int, int, int],
        physics_steps: int = 0,
    ) -> dict[str, Any]:
        """The step's (or reset's) ``info``: the outcome, the episode's state, and the scene's counts of
        objects, boxes and grasp candidates."""
        return {
            "is_success": bool(grasped is not None and outcome == "target"),
            "grasped": grasped,
            "targets": targets,
            "num_grasps": episode.num_grasps,
            "max_grasps": episode.max_grasps,
            "stage": episode.stage,
            "keyword": episode.keyword,
            "keyword_type": episode.keyword_type,
            "instruction": episode.instruction,
            "action_mask": action_mask,
            "num_objects": counts[0],
            "num_boxes": counts[1],
            "num_candidates": counts[2],
            "outcome": outcome,
            "physics_steps": physics_steps,
        }

    @staticmethod
    def end(episode: Episode, outcome: str, targets_left: bool, grasps_left: int) -> tuple[bool, bool]:
        """(terminated, truncated) after a grasp: a target lifted ends it; so do a spent budget, no target
        left on the table and no grasp proposed."""
        terminated = outcome == "target"
        truncated = not terminated and (
            episode.num_grasps >= episode.max_grasps or not targets_left or grasps_left == 0
        )
        return terminated, truncated

    @staticmethod
    def end_reason(episode: Episode, terminated: bool, targets_left: bool) -> str:
        """Why the episode ended, one of :data:`END_REASONS` (the first that holds, in that order)."""
        if terminated:
            return "target grasped"
        if not targets_left:
            return "no target left on the table"
        if episode.num_grasps >= episode.max_grasps:
            return "grasp budget spent"
        return "no grasp proposed"
