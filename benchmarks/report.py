"""Render the benchmark tables from the JSON files in benchmarks/results/.

    python -m benchmarks.report              # print every table (docs/benchmarks.md's block)
    python -m benchmarks.report --update     # rewrite the blocks of README.md, docs/benchmarks.md and
                                             # docs/grasping.md (the per-object table)

The README holds the headline tables (``HEADLINE``), docs/benchmarks.md every table; neither holds a
number that is not in a results file written by one of the benchmark scripts.

Size: one renderer with a block per table.
"""

from __future__ import annotations

import argparse
import json
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from benchmarks.common import seed_mean_std
from vlgrasp_env.atomic import write_text_atomic

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
README = ROOT / "README.md"
BENCHMARKS_DOC = ROOT / "docs" / "benchmarks.md"
GRASPING_DOC = ROOT / "docs" / "grasping.md"
START, END = "<!-- benchmarks:start -->", "<!-- benchmarks:end -->"
OBJECTS_START, OBJECTS_END = "<!-- objects:start -->", "<!-- objects:end -->"


def _get(data: dict[str, Any], dotted: str) -> Any:
    node: Any = data
    for key in dotted.split("."):
        if isinstance(node, list) and key.isdigit() and int(key) < len(node):
            node = node[int(key)]
        elif isinstance(node, dict) and key in node:
            node = node[key]
        else:
            return None
    return node


def pct(value: Any) -> str:
    return "n/a" if value is None else f"{100 * float(value):.1f}%"


def num(fmt: str) -> Callable[[Any], str]:
    return lambda value: "n/a" if value is None else format(float(value), fmt)


def ones(value: Any) -> str:
    """How many attempts a per-attempt digit string (``"0110"``) marks."""
    return "n/a" if value is None else str(str(value).count("1"))


def count(value: Any) -> str:
    """How many items a list holds."""
    return "n/a" if value is None else str(len(value))


def ms(value: Any) -> str:
    return "n/a" if value is None else f"{1000 * float(value):.0f} ms"


def success_ci(entry: Any) -> str:
    """An evaluation entry (``success_rate``, ``success_ci95``, ``motion_number``) on one line."""
    if not isinstance(entry, dict) or entry.get("success_rate") is None:
        return "n/a"
    low, high = entry["success_ci95"]
    motions = entry.get("motion_number")
    tail = "" if motions is None else f", {float(motions):.2f} motions"
    return f"{100 * entry['success_rate']:.1f}% ({100 * low:.1f}-{100 * high:.1f}){tail}"


def encoder_choice_rows(split: str) -> list[Row]:
    """``benchmarks.random_scenes`` on one split: the shipped recipe beside each encoder, CLIP Grounding with
    each (held-out random scenes: how the encoder was chosen, never the test arrangements)."""
    shipped, candidate = f"random_scenes_{split}_shipped", f"random_scenes_{split}_candidate"
    rows: list[Row] = [
        (f"{split}: CLIP Grounding, default encoder", shipped, "clip-grounding", success_ci, ""),
        (f"{split}: CLIP Grounding, second-stage encoder", candidate, "clip-grounding", success_ci, ""),
        (f"{split}: shipped agent (ship-v6), default encoder", shipped, "vlg[greedy-avoid]", success_ci, ""),
    ]
    for seed in (1, 2):
        label = f"{split}: its recipe beside the default encoder, seed {seed}"
        rows.append((label, f"{shipped}_seed{seed}", "vlg[greedy-avoid]", success_ci, ""))
    for seed, source in ((0, candidate), (1, f"{candidate}_seed1"), (2, f"{candidate}_seed2")):
        label = f"{split}: its recipe beside the second-stage encoder, seed {seed}"
        rows.append((label, source, "vlg[greedy-avoid]", success_ci, ""))
    joint = f"random_scenes_{split}_joint_refit"
    rows.append(
        (
            f"{split}: CLIP Grounding, second stage started from the joint stage",
            joint,
            "clip-grounding",
            success_ci,
            "",
        )
    )
    for seed, source in ((0, joint), (1, f"{joint}_seed1"), (2, f"{joint}_seed2")):
        label = f"{split}: the recipe beside that encoder, seed {seed}"
        rows.append((label, source, "vlg[greedy-avoid]", success_ci, ""))
    if split == "unseen":
        for seed, label in ((0, "vlg"), (1, "ours-seed1"), (2, "ours-seed2")):
            name = f"{split}: Ours (vlg, Table I's row), default encoder, seed {seed}"
            rows.append((name, f"random_scenes_{split}_ours_seeds", f"{label}[greedy-avoid]", success_ci, ""))
    return rows


def evaluation_seconds(row: Any) -> str:
    """A Table I row's evaluation wall time; a row read wholly from the episode cache was not timed."""
    if not isinstance(row, dict) or row.get("wall_s") is None:
        return "n/a"
    if row.get("episodes_from_cache", 0) >= row.get("episodes", 1) and "wall_from" not in row:
        return "n/a (read from the episode cache)"
    return f"{float(row['wall_s']):.0f}"


def seed_spread(measure: str, split: str, scale: float = 100.0, digits: int = 1) -> Callable[[Any], str]:
    """A Table I row's ``seeds`` block as "mean ± std (n of N seeds)"; n/a until two seeds are evaluated."""
    unit = "%" if scale == 100.0 else ""

    def fmt(seeds: Any) -> str:
        if not isinstance(seeds, dict) or (seeds.get("evaluated") or 0) < 2:
            return "n/a"
        if seeds[f"{measure}_std"][split] is None:
            return "n/a"
        count = f"{seeds['evaluated']} of {seeds['requested']} seeds"
        return f"{seed_mean_std(seeds, measure, split, scale, digits, unit)} ({count})"

    return fmt


# (measure, results file, dotted key, formatter, bar as written in the issue)
Row = tuple[str, str, str, Callable[[Any], str], str]


def held_out_rows(results: str, label: str, name: str) -> list[Row]:
    """A vlg policy's rows in a ``benchmarks.random_scenes`` file: greedy passing over failed grasps
    (success, motions), then greedy."""
    return [
        (
            f"{name}, greedy passing over failed grasps",
            results,
            f"{label}[greedy-avoid].success_rate",
            pct,
            "",
        ),
        (f"{name}, motions", results, f"{label}[greedy-avoid].motion_number", num(".2f"), ""),
        (f"{name}, greedy", results, f"{label}[greedy].success_rate", pct, ""),
    ]


#: ``benchmarks.arm_isolation``'s variants, in the order the README lists them.
ARM_VARIANT_LABELS = {
    "floating": "floating gripper",
    "ur5e": "UR5e as the env builds it (gripper loaded, then arm)",
    "ur5e-arm-first": "UR5e with the arm loaded before the gripper",
    "ur5e-exact-ik": "UR5e, IK corrected onto the commanded pose",
    "ur5e-kinematic": "UR5e, arm kinematic, gripper carried like the floating one",
    "ur5e-arm-still": "UR5e's gripper driven like the floating one, arm still",
    "floating-beside-ur5e": "floating gripper, UR5e idle in the same world",
    "floating-beside-bare-arm": "floating gripper, bare UR5e arm idle in the same world",
    "floating-beside-far-ur5e": "floating gripper, idle UR5e 7 m away",
    "floating-then-bare-arm": "floating gripper, bare arm loaded after it",
    "floating-shifted": "floating gripper alone, every pose shifted by 1 micrometre",
}

#: The variants the 150-iteration file is measured with.
ARM_VARIANTS_AT_150 = (
    "floating",
    "ur5e",
    "ur5e-arm-first",
    "ur5e-arm-still",
    "floating-beside-ur5e",
    "floating-beside-bare-arm",
)

#: The variants the file without the solver's early exit is measured with.
ARM_VARIANTS_NO_EARLY_EXIT = ("floating", "ur5e", "ur5e-arm-first", "floating-beside-bare-arm")


def _arm_rows(prefix: str, result: str, only: Sequence[str] | None = None) -> list[Row]:
    """One lift-rate row per variant (``only`` those, in the README's order) of an arm-isolation results
    file (missing variants print as such)."""
    return [
        (prefix + label, result, f"variants.{key}.lift_rate", pct, "")
        for key, label in ARM_VARIANT_LABELS.items()
        if only is None or key in only
    ]


def encoder_rows(source: str) -> list[Row]:
    """The zero-shot grounding rows of one ``benchmarks.encoder_zeroshot`` result file."""
    return [
        (
            "seen objects, training templates",
            source,
            "trained.seen_train_templates.top1",
            pct,
            ">= 90%",
        ),
        (
            "seen objects, novel templates",
            source,
            "trained.seen_novel_templates.top1",
            pct,
            "within 5 pts",
        ),
        (
            "unseen objects, all keywords",
            source,
            "trained.unseen_objects_unseen_keywords.top1",
            pct,
            ">= 60%",
        ),
        *[
            (
                f"unseen objects, {title} keywords",
                source,
                f"trained.unseen_objects_unseen_keywords.by_keyword_type.{kind}.top1",
                pct,
                ">= 50%",
            )
            for kind, title in (
                ("label", "label"),
                ("general_label", "general-label"),
                ("color_shape", "colour/shape"),
                ("function", "function"),
            )
        ],
        (
            "random-init encoder (chance floor), seen",
            source,
            "random_init.seen_train_templates.top1",
            pct,
            "",
        ),
        (
            "latency, 15 crops + cached text, 2 torch threads (ms)",
            source,
            "latency.median_ms",
            num(".1f"),
            "<= 15 ms",
        ),
        (
            "latency, same, 1 torch thread (ms)",
            source,
            "latency_one_thread.median_ms",
            num(".1f"),
            "<= 15 ms",
        ),
    ]


#: The headline section's title (README.md shows it).
TABLE1_TITLE = (
    "Table I (the paper's rows that have a policy here, played at env version 3; "
    "docs/table1.md has all of them)"
)
SECTIONS: dict[str, tuple[str, list[Row]]] = {
    "Environment speed": (
        "python -m benchmarks.env_speed --json",
        [
            ("floating robot: median reset (s)", "env_speed", "floating.reset_s", num(".2f"), "<= 1.0 s"),
            ("floating robot: median step (s)", "env_speed", "floating.step_s", num(".2f"), "<= 0.35 s"),
            *(
                (f"floating: median {label}", "env_speed", f"floating.step_split_s.{key}", ms, "")
                for label, key in (
                    ("grasp", "grasp_s"),
                    ("settle", "settle_s"),
                    ("observe", "observe_s"),
                    ("proposal in the observation", "propose_s"),
                    ("renders in the observation", "render_s"),
                )
            ),
            (
                "floating: physics steps per grasp",
                "env_speed",
                "floating.physics_steps_per_grasp",
                num(".0f"),
                "",
            ),
            ("UR5e: median step (s)", "env_speed", "ur5e.step_s", num(".2f"), "<= 1.0 s"),
            ("floating vs UR5e outcome agreement", "robot_agreement", "agreement", pct, ">= 90%"),
        ],
    ),
    TABLE1_TITLE: (
        "python -m benchmarks.table1",
        [
            (
                "Ours success, seen",
                "table1",
                "rows.ours.splits.seen.success_rate",
                pct,
                ">= 80% (paper 74.3%)",
            ),
            (
                "Ours success, unseen",
                "table1",
                "rows.ours.splits.unseen.success_rate",
                pct,
                ">= 60% (paper 78.7%)",
            ),
            (
                "Ours motions, seen",
                "table1",
                "rows.ours.splits.seen.motion_number",
                num(".2f"),
                "<= 4.0 (paper 4.11)",
            ),
            (
                "Ours motions, unseen",
                "table1",
                "rows.ours.splits.unseen.motion_number",
                num(".2f"),
                "paper 3.98",
            ),
            (
                "CLIP Grounding success, seen",
                "table1",
                "rows.clip-grounding.splits.seen.success_rate",
                pct,
                "paper 59.3%",
            ),
            (
                "CLIP Grounding success, unseen",
                "table1",
                "rows.clip-grounding.splits.unseen.success_rate",
                pct,
                "paper 64.0%",
            ),
            ("Ours / CLIP Grounding, seen", "table1", "ours_over_clip_grounding.seen", num(".2f"), ">= 1.25"),
            (
                "Ours / CLIP Grounding, unseen",
                "table1",
                "ours_over_clip_grounding.unseen",
                num(".2f"),
                ">= 1.25",
            ),
            (
                "Ours success over training seeds, seen",
                "table1",
                "rows.ours.seeds",
                seed_spread("success_rate", "seen"),
                "mean ± std",
            ),
            (
                "Ours success over training seeds, unseen",
                "table1",
                "rows.ours.seeds",
                seed_spread("success_rate", "unseen"),
                "mean ± std",
            ),
            (
                "Ours w/ CLIP-guided loss (the shipped agent) success, seen",
                "table1",
                "rows.ours-prior.splits.seen.success_rate",
                pct,
                ">= 80% (paper 77.3%)",
            ),
            (
                "Ours w/ CLIP-guided loss (the shipped agent) success, unseen",
                "table1",
                "rows.ours-prior.splits.unseen.success_rate",
                pct,
                ">= 60% (paper 74.7%)",
            ),
            (
                "Ours w/ CLIP-guided loss motions, seen",
                "table1",
                "rows.ours-prior.splits.seen.motion_number",
                num(".2f"),
                "<= 4.0 (paper 3.74)",
            ),
            (
                "Ours w/ CLIP-guided loss / CLIP Grounding, seen",
                "table1",
                "shipped_over_clip_grounding.seen",
                num(".2f"),
                ">= 1.25",
            ),
            (
                "Ours w/ CLIP-guided loss / CLIP Grounding, unseen",
                "table1",
                "shipped_over_clip_grounding.unseen",
                num(".2f"),
                ">= 1.25",
            ),
            (
                "Raw Image success, seen",
                "table1",
                "rows.raw-image.splits.seen.success_rate",
                pct,
                "<= Ours (paper 48.1%)",
            ),
            (
                "Raw Image success, unseen",
                "table1",
                "rows.raw-image.splits.unseen.success_rate",
                pct,
                "<= Ours (paper 45.3%)",
            ),
            (
                "Raw Image Grids success, seen",
                "table1",
                "rows.raw-image-grids.splits.seen.success_rate",
                pct,
                "<= Ours (paper 60.7%)",
            ),
            (
                "Raw Image Grids success, unseen",
                "table1",
                "rows.raw-image-grids.splits.unseen.success_rate",
                pct,
                "<= Ours (paper 70.7%)",
            ),
            (
                "Ours, position as key, seen",
                "table1",
                "rows.position-key.splits.seen.success_rate",
                pct,
                "paper 57.3%",
            ),
            (
                "Ours, position as key, unseen",
                "table1",
                "rows.position-key.splits.unseen.success_rate",
                pct,
                "paper 48.0%",
            ),
            ("Ours, FiLM, seen", "table1", "rows.film.splits.seen.success_rate", pct, "paper 58.7%"),
            ("Ours, FiLM, unseen", "table1", "rows.film.splits.unseen.success_rate", pct, "paper 38.7%"),
            (
                "Ours w/ single-modal encoders, seen",
                "table1",
                "rows.single-modal.splits.seen.success_rate",
                pct,
                "below Ours (paper: the worst ablation)",
            ),
            (
                "Ours w/ single-modal encoders, unseen",
                "table1",
                "rows.single-modal.splits.unseen.success_rate",
                pct,
                "below Ours (paper: the worst ablation)",
            ),
            (
                "behaviour cloning of the oracle, seen",
                "table1",
                "rows.supervised.splits.seen.success_rate",
                pct,
                "",
            ),
            (
                "behaviour cloning of the oracle, unseen",
                "table1",
                "rows.supervised.splits.unseen.success_rate",
                pct,
                "",
            ),
            (
                "the shipped agent, novel templates, seen",
                "table1",
                "novel_templates.splits.seen.success_rate",
                pct,
                "within 10 points",
            ),
            (
                "evaluation wall time of the shipped agent's row, 2 workers (s)",
                "table1",
                "rows.ours-prior",
                evaluation_seconds,
                "<= 600",
            ),
        ],
    ),
    "Policies on 30 held-out random stage-II scenes, before the grasp changes (the shipped method chosen)": (
        "python -m benchmarks.random_scenes --json --scenes 30 --policies clip-grounding random "
        "--vlg-modes greedy greedy-avoid --checkpoint vlg=runs/ship-v4/best_policy.pt "
        "--vlg-file ship-v3=runs/table1-train/policies/ours.pt",
        [
            (
                "CLIP Grounding success (default encoder)",
                "random_scenes",
                "clip-grounding.success_rate",
                pct,
                "",
            ),
            (
                "CLIP Grounding motions (default encoder)",
                "random_scenes",
                "clip-grounding.motion_number",
                num(".2f"),
                "",
            ),
            ("random valid grasp success", "random_scenes", "random.success_rate", pct, ""),
            *held_out_rows("random_scenes", "vlg", "vlg-prior (ship-v4)"),
            *held_out_rows("random_scenes", "ship-v3", "Ours (vlg, shipped before ship-v4)"),
        ],
    ),
    "The shipped agent retrained beside the current encoder, on 30 held-out random stage-II scenes": (
        "python -m benchmarks.random_scenes --json --scenes 30 --policies clip-grounding random "
        "--vlg-modes greedy greedy-avoid --checkpoint vlg=runs/ship-v6/best_policy.pt "
        "--vlg-file ours-v6=runs/table1-train/policies/ours.pt --out random_scenes_reship",
        [
            (
                "CLIP Grounding success (default encoder)",
                "random_scenes_reship",
                "clip-grounding.success_rate",
                pct,
                "",
            ),
            ("random valid grasp success", "random_scenes_reship", "random.success_rate", pct, ""),
            *held_out_rows("random_scenes_reship", "vlg", "vlg-prior (ship-v6, shipped)"),
            *held_out_rows("random_scenes_reship", "ours-v6", "Ours (vlg, trained beside it)"),
        ],
    ),
    "Training speed (2 CPU cores, 1 torch thread)": (
        "python -m benchmarks.train_speed --json --runs runs/ship-v5",
        [
            ("median env step, stage II (s)", "train_speed", "env.stage2.step_s", num(".2f"), ""),
            ("median reset, stage II (s)", "train_speed", "env.stage2.reset_s", num(".2f"), ""),
            ("median encode, stage II", "train_speed", "env.stage2.encode_s", ms, ""),
            ("SAC update, default preset (s)", "train_speed", "presets.default.update_s", num(".3f"), ""),
            ("SAC update, paper preset (s)", "train_speed", "presets.paper.update_s", num(".3f"), ""),
            (
                "default preset, extrapolated (min)",
                "train_speed",
                "presets.default.wall_min",
                num(".1f"),
                "<= 45",
            ),
            (
                "paper preset, extrapolated (min)",
                "train_speed",
                "presets.paper.wall_min",
                num(".1f"),
                "<= 90",
            ),
            (
                "shipped agent's run, measured (min)",
                "train_speed",
                "runs.0.wall_min",
                num(".1f"),
                "<= 45",
            ),
        ],
    ),
    "Floating gripper and UR5e arm on the test arrangements": (
        "python -m benchmarks.robot_agreement --json --cases seen unseen; "
        "python -m benchmarks.robot_agreement --json --cases seen unseen --episodes 3",
        [
            ("single grasps, a world per robot: agreement", "robot_agreement_cases", "agreement", pct, ""),
            ("single grasps: floating lifts", "robot_agreement_cases", "floating_success", pct, ""),
            ("single grasps: UR5e lifts", "robot_agreement_cases", "ur5e_success", pct, ""),
            *(
                (
                    f"CLIP Grounding episodes, first attempts that lift something: {robot}, {split}",
                    "robot_agreement_episodes",
                    f"{key}.by_split.{split}.first_attempt_lifts",
                    pct,
                    ">= 70%" if key == "floating" else "",
                )
                for split in ("seen", "unseen")
                for key, robot in (("floating", "floating"), ("ur5e", "UR5e"))
            ),
            *(
                (
                    f"CLIP Grounding episodes, later attempts that lift something: {robot}",
                    "robot_agreement_episodes",
                    f"{key}.later_attempt_lifts",
                    pct,
                    "",
                )
                for key, robot in (("floating", "floating"), ("ur5e", "UR5e"))
            ),
            (
                "first attempts, same choice and same contacts after closing",
                "robot_agreement_episodes",
                "first_attempt_pairs.same_contacts_after_close",
                num(".0f"),
                "",
            ),
            (
                "first attempts, same contacts: lifted by floating only",
                "robot_agreement_episodes",
                "first_attempt_pairs.lifted_with_same_contacts.floating only",
                num(".0f"),
                "",
            ),
            (
                "first attempts, same contacts: lifted by UR5e only",
                "robot_agreement_episodes",
                "first_attempt_pairs.lifted_with_same_contacts.ur5e only",
                num(".0f"),
                "",
            ),
            *(
                (
                    f"CLIP Grounding success: {robot}, {split}",
                    "robot_agreement_episodes",
                    f"{key}.by_split.{split}.success_rate",
                    pct,
                    "within 5 points of floating" if key == "ur5e" else "",
                )
                for split in ("seen", "unseen")
                for key, robot in (("floating", "floating"), ("ur5e", "UR5e"))
            ),
        ],
    ),
    "Where the UR5e loses grasps: the same first attempts, one piece of the arm at a time (env version 3)": (
        "python -m benchmarks.arm_isolation --json; "
        "python -m benchmarks.arm_isolation --json --solver-iterations 150 --out arm_isolation_iters150 "
        f"--variants {' '.join(ARM_VARIANTS_AT_150)}; "
        "python -m benchmarks.arm_isolation --json --solver-residual 0 --out arm_isolation_residual0 "
        f"--variants {' '.join(ARM_VARIANTS_NO_EARLY_EXIT)}",
        [
            *_arm_rows("first attempts lift: ", "arm_isolation"),
            *(
                (f"attempts where the arm touched an object: {label}", "arm_isolation", path, ones, "")
                for label, path in (
                    ("UR5e as the env builds it", "variants.ur5e.arm_touched_objects"),
                    ("UR5e, arm kinematic", "variants.ur5e-kinematic.arm_touched_objects"),
                )
            ),
            *_arm_rows("solver's early exit off: ", "arm_isolation_residual0", ARM_VARIANTS_NO_EARLY_EXIT),
            *_arm_rows("at 150 solver iterations: ", "arm_isolation_iters150", ARM_VARIANTS_AT_150),
        ],
    ),
    "Scripted oracle and random policy on the test arrangements, the oracle on dev arrangements": (
        "python -m benchmarks.oracle --cases seen,unseen --runs 3 --json; "
        "for s in 11 12 13 14 15 16; do python -m vlgrasp_env.testcases.generate "
        "--split seen --seed $s --out runs/dev-cases/s$s; done; python -m benchmarks.clutter_grasps --runs 0 "
        "--scenes 0 --dev runs/dev-cases --dev-runs 2 --name clutter_grasps_dev",
        [
            ("oracle success, seen", "oracle", "oracle.seen.success_rate", pct, ">= 97%"),
            ("oracle motions, seen", "oracle", "oracle.seen.motions", num(".2f"), "<= 1.6"),
            ("oracle success, unseen", "oracle", "oracle.unseen.success_rate", pct, ">= 97%"),
            ("oracle motions, unseen", "oracle", "oracle.unseen.motions", num(".2f"), "<= 1.6"),
            ("random policy success, seen", "oracle", "random.seen.success_rate", pct, ""),
            ("random policy success, unseen", "oracle", "random.unseen.success_rate", pct, ""),
            *(
                (
                    f"oracle {label}, 60 dev arrangements (env version 3)",
                    "clutter_grasps_dev",
                    f"summary.dev.{key}",
                    fmt,
                    "",
                )
                for label, key, fmt in (
                    ("success", "success_rate", pct),
                    ("motions", "motions", num(".2f")),
                    ("failed attempts", "failed_fraction", pct),
                )
            ),
        ],
    ),
    "Grasps in clutter (the oracle, which knows the targets)": (
        "python -m benchmarks.clutter_grasps --json",
        [
            (
                "failed attempts, seen arrangements",
                "clutter_grasps",
                "summary.seen.failed_fraction",
                pct,
                "<= 10%",
            ),
            (
                "failed attempts, unseen arrangements",
                "clutter_grasps",
                "summary.unseen.failed_fraction",
                pct,
                "<= 10%",
            ),
            ("failed attempts, 30 random piles", "clutter_grasps", "summary.random.failed_fraction", pct, ""),
            ("motions per success, seen", "clutter_grasps", "summary.seen.motions", num(".2f"), "<= 1.4"),
            ("motions per success, unseen", "clutter_grasps", "summary.unseen.motions", num(".2f"), "<= 1.4"),
            (
                "grasps on a target that lift it, seen",
                "clutter_grasps",
                "summary.seen.target_lift_rate",
                pct,
                ">= 90%",
            ),
            (
                "grasps on a target that lift it, unseen",
                "clutter_grasps",
                "summary.unseen.target_lift_rate",
                pct,
                ">= 90%",
            ),
            (
                "visible target whose box has a grasp, seen",
                "clutter_grasps",
                "summary.seen.visible_target_box_with_grasp_rate",
                pct,
                ">= 95%",
            ),
            (
                "visible target whose box has a grasp, unseen",
                "clutter_grasps",
                "summary.unseen.visible_target_box_with_grasp_rate",
                pct,
                ">= 95%",
            ),
        ],
    ),
    "Grasp proposals (antipodal, CPU)": (
        "python -m benchmarks.grasp_quality --json",
        [
            ("top-1 success, single objects", "grasp_quality", "top1_success", pct, ">= 95%"),
            ("top-10 mean success, single objects", "grasp_quality", "top10_mean_success", pct, ">= 90%"),
            (
                "objects whose own top-1 success is below 80%",
                "grasp_quality",
                "objects_below_top1_bar",
                count,
                "0",
            ),
            ("visible objects with a candidate, clutter", "grasp_quality", "clutter_coverage", pct, ">= 95%"),
            (
                "top-10 clutter grasps whose outcome holds when nudged 1 mm / 1 degree",
                "grasp_quality",
                "margin.same_when_nudged",
                pct,
                ">= 90%",
            ),
            (
                "top-10 clutter grasps whose outcome holds beside an idle UR5e",
                "grasp_quality",
                "margin.same_with_idle_robot",
                pct,
                "",
            ),
            (
                "median proposal time, all (ms)",
                "grasp_quality",
                "median_proposal_ms",
                num(".0f"),
                "<= 150 ms",
            ),
            (
                "median proposal time, 15-object piles (ms)",
                "grasp_quality",
                "median_proposal_ms_clutter",
                num(".0f"),
                "<= 150 ms",
            ),
            (
                "median proposal CPU time, 15-object piles (ms)",
                "grasp_quality",
                "median_proposal_cpu_ms_clutter",
                num(".0f"),
                "<= 150 ms",
            ),
        ],
    ),
    "Embedded grounding encoder (`embedded_grounding.pt`, read by CLIP Grounding), zero-shot grounding "
    "(top-1 box is a target)": (
        "python -m benchmarks.encoder_zeroshot --json",
        encoder_rows("encoder_zeroshot"),
    ),
    "The same, for the default encoder (`embedded_default.pt`, read by every policy: its first stage, "
    "without the text side fitted again)": (
        "python -m benchmarks.encoder_zeroshot --json --weights vlgrasp_agents/encoders/embedded_default.pt "
        "--out benchmarks/results/encoder_zeroshot_default_encoder.json",
        encoder_rows("encoder_zeroshot_default_encoder"),
    ),
    "Choosing the encoder that policies read: the shipped agent's recipe trained beside each encoder, on 50 "
    "held-out random stage-II scenes (greedy passing over failed grasps; success with its 95% interval)": (
        "python -m benchmarks.random_scenes --json --scenes 50 --split SPLIT --policies clip-grounding "
        "--vlg-modes greedy-avoid --out random_scenes_SPLIT_shipped (played when CLIP Grounding read the "
        "default encoder; its row today: --policies clip-grounding --encoder "
        "vlgrasp_agents/encoders/embedded_default.pt); the same with --encoder "
        "runs/encoder-v3/embedded.pt --checkpoint vlg=runs/ship-v7/best_policy.pt --out "
        "random_scenes_SPLIT_candidate, and with an empty --policies and --checkpoint "
        "vlg=runs/ship-v7-seedN/best_policy.pt --out random_scenes_SPLIT_candidate_seedN; Ours' seeds: "
        "--split unseen --policies --vlg-modes greedy-avoid --checkpoint "
        "vlg=runs/table1-train/policies/ours.pt --vlg-file "
        "ours-seedN=runs/table1-train/policies/ours.seedN.pt "
        "--out random_scenes_unseen_ours_seeds; the joint-start encoder: --encoder "
        "runs/encoder-v4/embedded.pt --checkpoint vlg=runs/ship-v8/best_policy.pt --out "
        "random_scenes_SPLIT_joint_refit (seed N: runs/ship-v8-seedN, --out "
        "random_scenes_SPLIT_joint_refit_seedN); the shipped recipe's seeds 1 and 2 beside the default "
        "encoder (vlgrasp train --seed N --run-dir runs/ship-v6-seedN): an empty --policies and "
        "--checkpoint vlg=runs/ship-v6-seedN/best_policy.pt --out random_scenes_SPLIT_shipped_seedN",
        [*encoder_choice_rows("unseen"), *encoder_choice_rows("seen")],
    ),
    "Discrete SAC on the synthetic grounding task (no simulator, 20k env steps)": (
        "python -m benchmarks.synthetic_grounding --json (update times: --timing-only, 1 torch thread)",
        [
            (
                "DiscreteSAC success (grasp-position encoding in the queries)",
                "synthetic_grounding",
                "algorithms.sac.success_rate",
                pct,
                ">= 95%",
            ),
            (
                "DiscreteSAC env steps to 95%",
                "synthetic_grounding",
                "algorithms.sac.steps_to_95pct_success",
                num(".0f"),
                "<= 20000",
            ),
            (
                "DiscreteSAC env steps to 95%, paper's query MLP (--no-query-pe)",
                "synthetic_grounding_paper_query",
                "algorithms.sac.steps_to_95pct_success",
                num(".0f"),
                "<= 20000",
            ),
            ("MaskablePPO success", "synthetic_grounding", "algorithms.ppo.success_rate", pct, ""),
            (
                "DQN success (no masks: invalid index = failed pick)",
                "synthetic_grounding",
                "algorithms.dqn.success_rate",
                pct,
                "",
            ),
            (
                "random valid policy success",
                "synthetic_grounding",
                "random_valid_policy.success_rate",
                pct,
                "",
            ),
            (
                "SAC update, batch 64, N 20, K 100, width 512 (s)",
                "synthetic_grounding_timing",
                "update_timing.0.median_update_s",
                num(".2f"),
                "",
            ),
            (
                "SAC update, same at width 256 (s)",
                "synthetic_grounding_timing",
                "update_timing.1.median_update_s",
                num(".2f"),
                "",
            ),
        ],
    ),
}


def _load(name: str) -> dict[str, Any] | None:
    path = RESULTS / f"{name}.json"
    if not path.exists():
        return None
    return json.loads(path.read_text())


#: The sections the README shows (the rest are in docs/benchmarks.md only).
HEADLINE = (TABLE1_TITLE,)


def render(sections: Sequence[str] | None = None) -> str:
    """The markdown of ``sections`` (titles of ``SECTIONS``; default all), in ``SECTIONS``' order."""
    unknown = set(sections or ()) - set(SECTIONS)
    if unknown:
        raise ValueError(f"no benchmark section titled {sorted(unknown)}; titles: {list(SECTIONS)}")
    out: list[str] = []
    for title, (command, rows) in SECTIONS.items():
        if sections is not None and title not in sections:
            continue
        out += [f"**{title}** — `{command}`", "", "| measure | result | bar |", "|---|---|---|"]
        for label, source, key, fmt, bar in rows:
            data = _load(source)
            value = None if data is None else _get(data, key)
            out.append(f"| {label} | {fmt(value)} | {bar} |")
        measured = ((_load(s) or {}).get("load_average_1min") for _, s, *_ in rows)
        loads = {float(x) for x in measured if x is not None}
        if loads:
            out += [
                "",
                f"Measured with a 1-minute load average of {', '.join(f'{x:.1f}' for x in sorted(loads))}.",
            ]
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def per_object_table() -> str:
    """Every catalog object's top-1 and top-10 success alone (``grasp_quality``'s ``per_object``), with
    the objects below the per-object top-1 bar marked."""
    data = _load("grasp_quality") or {}
    rows = data.get("per_object") or {}
    if not rows:
        return "No per-object results yet: run `python -m benchmarks.grasp_quality --json`.\n"
    bar = float(data.get("per_object_top1_bar", 0.8))
    out = [
        f"`python -m benchmarks.grasp_quality --json`: {data.get('poses_per_object')} random poses per "
        f"object, seed {data.get('seed')}; **bold** marks a top-1 success below {pct(bar)}.",
        "",
        "| object | split | top-1 | top-10 mean |",
        "|---|---|---|---|",
    ]
    for name, row in sorted(rows.items()):
        top1 = f"**{pct(row['top1'])}**" if row["top1"] < bar else pct(row["top1"])
        out.append(f"| {name} | {row['split']} | {top1} | {pct(row['top10'])} |")
    return "\n".join(out) + "\n"


def generated_block(path: Path, start: str = START, end: str = END) -> str:
    """The text between a file's ``start`` and ``end`` markers (stripped); a missing block is an error
    naming the file."""
    text = path.read_text(encoding="utf-8")
    if start not in text or end not in text:
        raise SystemExit(f"{path} has no {start} ... {end} block")
    return text.split(start, 1)[1].split(end, 1)[0].strip()


def update_block(path: Path, text: str, start: str = START, end: str = END) -> None:
    """Rewrite the block between ``path``'s markers with ``text`` (atomically)."""
    generated_block(path, start, end)  # the markers must be there
    current = path.read_text(encoding="utf-8")
    pattern = re.compile(re.escape(start) + r".*?" + re.escape(end), re.S)
    write_text_atomic(path, pattern.sub(lambda _: f"{start}\n{text}{end}", current))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--update", action="store_true", help="rewrite the blocks of README.md and docs/benchmarks.md"
    )
    args = parser.parse_args(argv)
    text = render()
    if args.update:
        update_block(README, render(HEADLINE))
        update_block(BENCHMARKS_DOC, text)
        update_block(GRASPING_DOC, per_object_table(), OBJECTS_START, OBJECTS_END)
    print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
