"""The paper's Table I, every row evaluated here the same way, in worker processes; missing rows say why.

    python -m benchmarks.table1                       # every row that has a policy, all CPU cores
    python -m benchmarks.table1 --rows ours,clip-grounding --workers 2
    python -m benchmarks.table1 --checkpoints DIR     # trained rows from DIR/<file> (see ROWS)
    python -m benchmarks.table1 --train               # train the rows that have a recipe and no file
    python -m benchmarks.table1 --train --rows ours --seeds 3   # Ours from 3 training seeds, mean +- std
    python -m benchmarks.table1 --executor ray --address HEAD:6379   # the same jobs on a Ray cluster
    python -m benchmarks.table1 --only-heavy thinkgrasp --workers 1   # one heavy-clutter row set alone

Counting is the paper's: 10 seen + 5 unseen arrangements x 15 runs (run r uses seed r), task success = a
target grasped within 8 grasps, motion number = the mean grasps of the successful runs, with 95% Wilson
intervals; the paper's own numbers stand beside ours. "Ours" is the shipped agent unless
``--checkpoints`` holds ``ours.pt``; the novel-template comparison (the paper's Fig. 5) re-runs Ours on the
seen arrangements with templates training never used.

Every episode is a job (row, case, run); jobs run in a process pool (``--workers``, default all cores),
or as Ray tasks with ``--executor ray`` (on the cluster at ``--address``, else on a Ray of ``--workers``
CPUs started here), and each finished one is cached under ``--cache`` at once, so a killed run resumes
without redoing any, and the results do not depend on the number of workers or the executor (every
episode resets the env and the policy with its own seed). The cache is keyed by the policy (its file's
hash and acting mode, or the encoder it reads) and by the row's robot's
:func:`~vlgrasp_env.fingerprint.env_fingerprint` (the env's declared behaviour version, which the
recorded-episode test keeps honest), so an env that plays differently replays every episode its robot
runs, and a refactor replays none. ``--train`` runs its trainings ``TRAIN_CPUS`` workers each, side by
side (one after another on 2 cores), or as parallel Ray tasks of ``TRAIN_CPUS`` CPUs each with
``--executor ray``. A row whose
policy file is missing is reported as missing, with the file it needs and how to make it, never
silently dropped. Results: ``benchmarks/results/table1.json`` (strict JSON) and ``docs/table1.md``
(generated).
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from benchmarks.common import RESULTS, seed_mean_std, write_result
from vlgrasp_agents.cliport import TopDownGraspGrid
from vlgrasp_agents.common.executors import (
    EXECUTORS,
    ConnectError,
    Executor,
    LocalExecutor,
    MissingExtraError,
    make_executor,
)
from vlgrasp_agents.evaluation import EvaluationReport, PolicySpec, evaluate, make_eval_env
from vlgrasp_agents.training.config import GRID_METHOD
from vlgrasp_env.atomic import atomic_path, write_json_atomic, write_text_atomic
from vlgrasp_env.fingerprint import env_fingerprint, env_fingerprints, platform_fingerprint
from vlgrasp_env.testcases import HEAVY_MAX_GRASPS, list_test_cases

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "table1.md"
SPLITS = ("seen", "unseen")
RATIO_BAR = 1.25
WALL_BAR_MIN = 10.0
#: CPUs a training occupies as a Ray task: the learner and the acting process (validation comes and goes).
TRAIN_CPUS = 2


@dataclass(frozen=True)
class Row:
    """One row: which registered policy, which trained file it needs (None: none), the paper's numbers."""

    key: str
    name: str
    policy: str
    file: str | None = None
    #: split -> (success %, motion number); None where the paper has no such row
    paper: dict[str, tuple[float, float | None]] | None = None
    #: ``vlgrasp train`` flags that train this row with the schedule of Ours (None: no recipe yet)
    recipe: tuple[str, ...] | None = None
    env: dict[str, Any] = field(default_factory=dict)
    note: str = ""
    #: "rl" (``vlgrasp train`` with ``recipe``) or "cloning" (behaviour cloning of the oracle)
    trainer: str = "rl"
    #: pretraining flags of the row's own encoder (None: the default encoder), made before training
    encoder_recipe: tuple[str, ...] | None = None


ROWS: tuple[Row, ...] = (
    Row(
        "cliport-grasp",
        "CLIPORT-Grasp",
        "vlg",
        "cliport_grasp.pt",
        {"seen": (0.0, None), "unseen": (0.0, None)},
        recipe=("--config", "cliport-grasp"),
        env={"crop_source": "image", "proposer": TopDownGraspGrid()},
        note="pixel-wise top-down affordance learned from scratch (vlgrasp_agents.cliport)",
    ),
    Row(
        "clip-grounding",
        "CLIP Grounding",
        "clip-grounding",
        None,
        {"seen": (59.3, 4.80), "unseen": (64.0, 4.15)},
    ),
    Row(
        "raw-image",
        "Raw Image",
        "vlg",
        "raw_image.pt",
        {"seen": (48.1, 4.35), "unseen": (45.3, 5.37)},
        recipe=("--crop-source", "image"),
        env={"crop_source": "image"},
    ),
    Row(
        "raw-image-grids",
        "Raw Image Grids",
        "vlg",
        "raw_image_grids.pt",
        {"seen": (60.7, 4.35), "unseen": (70.7, 3.49)},
        recipe=("--crop-source", "grid"),
        env={"crop_source": "grid"},
    ),
    Row(
        "ours",
        "Ours",
        "vlg",
        "ours.pt",
        {"seen": (74.3, 4.11), "unseen": (78.7, 3.98)},
        recipe=("--method", "vlg"),
    ),
    Row(
        "ours-prior",
        "Ours w/ CLIP-guided loss",
        "vlg",
        "ours_prior.pt",
        {"seen": (77.3, 3.74), "unseen": (74.7, 3.65)},
        recipe=("--method", "vlg-prior"),
    ),
    # the paper's ablations of the fusion (its appendix table of architecture ablations)
    Row(
        "position-key",
        "Ours, position as key",
        "vlg",
        "position_key.pt",
        {"seen": (57.3, 4.65), "unseen": (48.0, 4.23)},
        recipe=("--method", "position-key"),
    ),
    Row(
        "film",
        "Ours, FiLM",
        "vlg",
        "film.pt",
        {"seen": (58.7, 4.28), "unseen": (38.7, 4.67)},
        recipe=("--method", "film"),
    ),
    Row(
        "no-pretrain",
        "Ours w/o encoder pretraining",
        "vlg",
        "no_pretrain.pt",
        recipe=("--method", "vlg", "--train-encoder"),
    ),
    Row(
        "single-modal",
        "Ours w/ single-modal encoders",
        "vlg",
        "single_modal.pt",
        recipe=("--method", "vlg"),
        encoder_recipe=("--objective", "classifier"),
    ),
    Row(
        "supervised",
        "Supervised (behaviour cloning)",
        "vlg",
        "supervised.pt",
        recipe=("--method", "vlg"),
        trainer="cloning",
    ),
    Row("random", "Random valid grasp (beyond the paper)", "random"),
    # the paper's arm: the floating gripper used for speed should not change the table
    Row("ours-ur5e", "Ours, UR5e arm", "vlg", "ours.pt", env={"robot": "ur5e"}),
    Row("clip-grounding-ur5e", "CLIP Grounding, UR5e arm", "clip-grounding", env={"robot": "ur5e"}),
)
#: Rows that Ours must match or beat in success on both splits.
OURS_AT_LEAST = ("raw-image", "raw-image-grids")
#: Rows on the UR5e arm and the floating-gripper row each must agree with.
ARM_ROWS = {"ours-ur5e": "ours", "clip-grounding-ur5e": "clip-grounding"}
BY_KEY = {row.key: row for row in ROWS}
#: The row the shipped agent is, by the method it was trained with; it stands in for that row's file.
SHIPPED_ROWS = {"vlg": "ours", "vlg-prior": "ours-prior"}


def shipped_row() -> str:
    """The key of the row the shipped agent belongs to (Ours, or Ours w/ CLIP-guided loss)."""
    from vlgrasp_agents.agents import default_agent_info

    method = str(default_agent_info()["config"]["method"])
    if method not in SHIPPED_ROWS:
        raise ValueError(
            f"the shipped agent's method {method!r} has no Table I row ({', '.join(SHIPPED_ROWS)})"
        )
    return SHIPPED_ROWS[method]


def is_shipped(row: Row, used: str | None) -> bool:
    """Whether ``used`` (what :func:`row_policy` chose) is the shipped agent standing in for ``row``."""
    return used is not None and used.startswith("shipped") and row.file == BY_KEY[shipped_row()].file


def _load_average() -> float | None:
    try:
        return round(os.getloadavg()[0], 2)
    except OSError:
        return None


def policy_encoder(path: Path) -> tuple[str | None, str]:
    """The encoder SHA-256 a policy file records (None when it records none) and its weights path."""
    from vlgrasp_agents.common.torch_files import load_torch_file

    payload = load_torch_file(path, ValueError, "policy file")  # verified; only its metadata is read here
    metadata = payload.get("metadata", {}) if isinstance(payload, dict) else {}
    value = metadata.get("encoder_sha256")
    return (None if value is None else str(value)), str(metadata.get("config", {}).get("encoder") or "")


def row_robot(row: Row) -> str:
    """The robot kind a row's episodes are played with."""
    return str(row.env.get("robot", "floating"))


def cache_folder(cache: Path, row: Row, identity: str, templates: str) -> Path:
    """Where a row's episodes are cached: per policy, per env as its robot runs it now (see
    ``env_fingerprint``) and per platform (CPU architecture and numerical libraries,
    ``platform_fingerprint``), so episodes played by another policy, env or platform are never reused."""
    env = "env-" + env_fingerprint(row_robot(row))[:12]
    return cache / row.key / identity / env / ("platform-" + platform_fingerprint()[:8]) / templates


def acting_mode() -> str:
    """How every learned row acts: the shipped agent's recorded mode (chosen on held-out random scenes),
    so that the rows differ in their training only."""
    from vlgrasp_agents.agents import default_agent_info

    return str(default_agent_info()["acting"]["mode"])


def policy_id(row: Row, used: str | None) -> str:
    """Names what a row's results depend on (policy file and acting mode, or the encoder): the per-episode
    cache key.

    A retrained policy, another acting mode or new encoder weights get a new cache folder, never the
    old episodes. The rows without a policy file that read features (CLIP Grounding) read the grounding
    encoder, so it names them.
    """
    from vlgrasp_agents.encoders.embedded import GROUNDING_WEIGHTS_SHA256
    from vlgrasp_agents.sac.agent import sha256_of

    if used is not None and Path(used).is_file():
        return f"policy-{sha256_of(Path(used))[:12]}-{acting_mode()}"
    if is_shipped(row, used):  # named by its file's hash like any policy file: the same file, the same id
        from vlgrasp_agents.agents import default_agent_info

        return f"policy-{str(default_agent_info()['sha256'])[:12]}-{acting_mode()}"
    if row.policy == "random":
        return "no-encoder"  # the random policy reads no features: only the env decides its episodes
    return "encoder-" + GROUNDING_WEIGHTS_SHA256[:12]


def same_policy(a: str | None, b: str | None) -> bool:
    """Whether two policy ids name the same policy (older results files called the shipped
    agent's ``shipped-<hash>-<mode>``; it is ``policy-<hash>-<mode>`` like any file)."""

    def key(value: str | None) -> str | None:
        return None if value is None else value.replace("shipped-", "policy-", 1)

    return a is not None and key(a) == key(b)


def seed_file(row: Row, seed: int = 0) -> str:
    """The policy file of one training seed: the row's own file for seed 0, ``<stem>.seed<s>.pt`` after."""
    assert row.file is not None
    return row.file if seed == 0 else f"{Path(row.file).stem}.seed{seed}.pt"


def run_name(row: Row, seed: int = 0) -> str:
    """The run folder of one training seed, named after the row and the default encoder."""
    from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS_SHA256

    base = f"{row.key}-{DEFAULT_WEIGHTS_SHA256[:8]}"
    return base if seed == 0 else f"{base}-seed{seed}"


def row_policy(
    row: Row, checkpoints: Path | None, seed: int = 0
) -> tuple[PolicySpec | None, str | None, str]:
    """(spec, file used, why missing) for a row's training ``seed``: the shipped agent stands in for the
    missing file of its own row (:func:`shipped_row`; seed 0, further seeds are always trained here).

    A policy file trained beside another encoder than the default one is reported as missing (its
    features would mean something else), with the command that retrains it.
    """
    from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS_SHA256
    from vlgrasp_agents.encoders.text_tower import sha256_of

    if row.file is None:
        return PolicySpec(row.policy), None, ""
    file = seed_file(row, seed)
    command = f"python -m benchmarks.table1 --train --rows {row.key}"
    command += f" --seeds {seed + 1}" if seed else ""
    if checkpoints is not None and (checkpoints / file).is_file():
        path = checkpoints / file
        try:
            encoder, weights = policy_encoder(path)
        except ValueError as error:
            return (
                None,
                None,
                f"{error}; retrain it with `{command}`",
            )
        expected = DEFAULT_WEIGHTS_SHA256
        overrides = recipe_overrides(row)
        if overrides.get("train_encoder") or overrides.get("method") == GRID_METHOD:  # no frozen encoder
            from vlgrasp_agents.encoders.in_policy import IN_POLICY_ENCODER

            expected = IN_POLICY_ENCODER
        elif row.encoder_recipe is not None:  # its own encoder: the one the file names, unchanged
            expected = sha256_of(Path(weights)) if weights and Path(weights).is_file() else "its encoder file"
        if encoder != expected:
            return (
                None,
                None,
                (
                    f"{path} was trained with encoder {encoder!r}, not {expected[:16]}...; "
                    f"retrain it with `{command}`"
                ),
            )
        from vlgrasp_agents.sac.agent import ACTING_MODES

        options = (("checkpoint", str(path)), *sorted(ACTING_MODES[acting_mode()].items()))
        return PolicySpec(row.policy, options=options), str(path), ""
    if row.file == BY_KEY[shipped_row()].file and seed == 0:
        return PolicySpec("vlg"), "shipped agent (vlgrasp_agents/agents/vlg_default.pt)", ""
    where = f"{checkpoints}/{file}" if checkpoints is not None else f"--checkpoints DIR with {file}"
    how = f"train it with `{command}`" if row.recipe is not None else row.note
    return None, None, f"no policy file ({where}); {how}"


def evaluate_row(
    row: Row,
    spec: PolicySpec,
    runs: int,
    executor: Executor,
    cache: Path,
    templates: str = "train",
    identity: str = "",
    heavy: bool | str = False,
) -> dict[str, Any]:
    """Both splits of one row (or the seen split only with novel templates, or a heavy-clutter set of
    ``HEAVY_SETS``, True for the project's own, with the 50-grasp budget), timed, with the load.

    The caller owns ``executor`` (started once for every row: one Ray connection, not one per split)."""
    start, load_start = time.perf_counter(), _load_average()
    splits: dict[str, Any] = {}
    per_case: dict[str, Any] = {}
    identical: dict[str, int] = {}
    folder = cache_folder(cache, row, identity, templates)
    heavy_set = HEAVY_SETS["heavy" if heavy is True else str(heavy)] if heavy else None
    sets = (heavy_set.key,) if heavy_set else SPLITS if templates == "train" else ("seen",)
    from_cache = sum(len(list((folder / split).glob("*.json"))) for split in sets)  # these splits only
    for split in sets:
        cases = heavy_set.cases() if heavy_set else list_test_cases(split)
        objects = heavy_set.objects if heavy_set else "unseen" if split == "unseen" else "seen"
        factory = functools.partial(make_eval_env, split=objects, templates=templates, **row.env)
        report: EvaluationReport = evaluate(
            factory,
            spec,
            cases,
            runs=runs,
            executor=executor,
            desc=f"{row.key} {split}" + ("" if templates == "train" else " novel"),
            templates=templates,
            cache=folder / split,
            max_grasps=HEAVY_MAX_GRASPS if heavy_set else None,
        )
        summary = report.summary()
        per_case.update({f"{split}/{k}": v for k, v in summary.pop("per_case").items()})
        splits[split] = summary
        identical[split] = cases_with_identical_runs(report)
    return {
        "policy_id": identity,
        "splits": splits,
        "per_case": per_case,
        "cases_with_identical_runs": identical,
        "wall_s": round(time.perf_counter() - start, 1),
        "episodes": sum(s["episodes"] for s in splits.values()),
        "episodes_from_cache": from_cache,
        "workers": executor.slots,
        "executor": executor.name,
        "load_average_start": load_start,
        "load_average_end": _load_average(),
    }


def cases_with_identical_runs(report: EvaluationReport) -> int:
    """How many arrangements played every one of their (two or more) runs the same way: the same objects
    lifted in the same order. A deterministic policy on a deterministic grasp set (the CLIPORT-Grasp grid)
    repeats one episode per arrangement, so its Wilson interval, which counts runs as independent, is too
    narrow; the table says so."""
    runs: dict[str, list[tuple[Any, ...]]] = {}
    for episode in report.episodes:
        runs.setdefault(episode.case, []).append((episode.success, episode.grasps, episode.grasped))
    return sum(1 for played in runs.values() if len(played) > 1 and len(set(played)) == 1)


def recipe_overrides(row: Row) -> dict[str, Any]:
    """The config values a row's recipe sets, read by the ``vlgrasp train`` flag parser itself: a preset's
    (``--config NAME``), then the flags'."""
    from vlgrasp_agents.common.dataclass_cli import given_arguments
    from vlgrasp_agents.training.config import PRESETS, TrainConfig, add_config_arguments

    parser = argparse.ArgumentParser(prog=f"recipe of {row.key}", add_help=False)
    parser.add_argument("--config", choices=sorted(PRESETS), default="default")
    add_config_arguments(parser)
    args = parser.parse_args(list(row.recipe or ()))
    return {**PRESETS[args.config], **given_arguments(args, TrainConfig)}


def train_row(row: Row, runs_dir: Path, seed: int = 0) -> tuple[str, bytes]:
    """Train one row with its recipe and ``seed`` (resumable): its run folder and its chosen policy's bytes.

    The run folder is named after the row, the default encoder and the seed (:func:`run_name`), so a new
    encoder trains afresh. The policy comes back as bytes, not a path, so that a training on another Ray
    node lands here too.
    """
    from vlgrasp_agents.training import train
    from vlgrasp_agents.training.config import load_config

    assert row.recipe is not None and row.file is not None
    overrides = recipe_overrides(row)
    if row.encoder_recipe is not None:
        overrides["encoder"] = str(row_encoder(row, runs_dir))
    if seed:
        overrides["seed"] = seed
    config = load_config("default", **overrides)
    run_dir = runs_dir / run_name(row, seed)
    if row.trainer == "cloning":
        from vlgrasp_agents.training.cloning import clone

        if not (run_dir / "summary.json").is_file():
            clone(run_dir, config)
    elif not (run_dir / "summary.json").is_file():
        resume = (run_dir / "checkpoint.pt").is_file()
        train(None if resume else config, run_dir, resume=resume)
    return str(run_dir), (run_dir / "best_policy.pt").read_bytes()


def _train_job(job: tuple[Row, int], runs_dir: Path) -> tuple[str, bytes]:
    return train_row(job[0], runs_dir, job[1])


def local_trainer(executor: LocalExecutor) -> LocalExecutor:
    """As many trainings side by side as the workers hold ``TRAIN_CPUS`` each, at least one.

    A training alone keeps two cores busy (its learner and its acting process), so with 2 workers the
    trainings run one after another in this process, and 16 workers train 8 rows or seeds at once. Each
    training has its own seed and run folder, so what it learns does not depend on what runs beside it;
    only its wall time does.
    """
    return LocalExecutor(max(1, executor.slots // TRAIN_CPUS))


def train_rows(
    jobs: Sequence[tuple[Row, int]], checkpoints: Path, runs_dir: Path, executor: Executor
) -> list[str]:
    """Train each (row, seed) of ``jobs`` and put its chosen policy at ``checkpoints/seed_file(row, seed)``;
    their run folders.

    Locally they run :func:`local_trainer`'s way; on Ray they are parallel tasks of ``TRAIN_CPUS`` CPUs,
    and a run folder is written on the node that trains it.
    """
    trainer = local_trainer(executor) if isinstance(executor, LocalExecutor) else executor
    run_dirs = [""] * len(jobs)
    job = functools.partial(_train_job, runs_dir=runs_dir)
    for index, (run_dir, policy) in trainer.run(job, list(jobs), cpus_per_job=TRAIN_CPUS):
        row, seed = jobs[index]
        target = checkpoints / seed_file(row, seed)
        with atomic_path(target) as temp:
            temp.write_bytes(policy)
        summary = Path(run_dir) / "summary.json"
        if summary.is_file():  # the training travels with the file (another machine has no run folder)
            from vlgrasp_agents.sac.agent import sha256_of

            record = {"sha256": sha256_of(target), **_from_summary(summary)}
            write_json_atomic(record_path(target), record, indent=2)
        run_dirs[index] = run_dir
    return run_dirs


#: What a seed's entry keeps of its evaluation's timing (:func:`keep_measured_wall` reads the same keys).
SEED_TIMING = (
    "wall_s",
    "workers",
    "executor",
    "load_average_start",
    "load_average_end",
    "episodes",
    "episodes_from_cache",
    "wall_from",
)


def seeds_of_the_same_policy(
    row: Row, earlier: dict[str, Any] | None, identity: str, checkpoints: Path | None
) -> dict[str, Any] | None:
    """A row's seeds from an earlier run, when every seed's policy is the one here (seed 0 the policy
    evaluated now; a further seed's file unchanged, or not on this machine): what a run without
    ``--seeds`` keeps instead of dropping them. None when any seed's policy changed since."""
    if not earlier:
        return None
    for entry in earlier.get("per_seed", []):
        if "missing" in entry:
            continue
        if entry.get("seed") == 0:
            now: str | None = identity
        else:
            spec, used, _ = row_policy(row, checkpoints, int(entry["seed"]))
            if spec is None:
                continue  # its file is not here: the earlier figures stand for the file they name
            now = policy_id(row, used)
        if not same_policy(entry.get("policy_id"), now):
            return None
    return earlier


def seed_runs(
    row: Row,
    first: dict[str, Any],
    args: argparse.Namespace,
    executor: Executor,
    earlier: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Every training seed of a row evaluated like seed 0 (``first``), and their mean and spread.

    A seed without a policy is listed as missing and left out of the mean, never silently. Each seed keeps
    its evaluation's wall time and load; a seed read wholly from the cache keeps those of the run that
    computed it (``earlier``: the row's seeds in the previous results)."""

    def timing(evaluated: dict[str, Any], seed: int, identity: str) -> dict[str, Any]:
        before = next(
            (
                s
                for s in (earlier or {}).get("per_seed", [])
                if s.get("seed") == seed and s.get("policy_id") == identity
            ),
            None,
        )
        kept = keep_measured_wall(evaluated, before)
        return {k: kept[k] for k in SEED_TIMING if k in kept}

    per_seed: list[dict[str, Any]] = [
        {"seed": 0, "policy_id": first["policy_id"], "splits": first["splits"]}
        | {k: first[k] for k in SEED_TIMING if k in first}
    ]
    for seed in range(1, args.seeds):
        spec, used, missing = row_policy(row, args.checkpoints, seed)
        if spec is None:
            per_seed.append({"seed": seed, "missing": missing})
            continue
        identity = policy_id(row, used)
        evaluated = evaluate_row(row, spec, args.runs, executor, args.cache, identity=identity)
        training = training_record(row, used, args.train_dir, seed)
        per_seed.append(
            {"seed": seed, "policy_id": identity, "splits": evaluated["splits"], "training": training}
            | timing(evaluated, seed, identity)
        )
    return {"requested": args.seeds, "per_seed": per_seed, **seed_spread(per_seed)}


def seed_spread(per_seed: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Mean and sample standard deviation over the evaluated seeds, per split, of success and motions."""
    import statistics

    done = [s for s in per_seed if "splits" in s]
    out: dict[str, Any] = {"evaluated": len(done)}
    for measure in ("success_rate", "motion_number"):
        for split in SPLITS:
            values = [s["splits"][split][measure] for s in done if s["splits"][split][measure] is not None]
            std = statistics.stdev(values) if len(values) > 1 else None
            out.setdefault(f"{measure}_mean", {})[split] = statistics.fmean(values) if values else None
            out.setdefault(f"{measure}_std", {})[split] = std
    return out


def per_seed_text(seeds: dict[str, Any]) -> str:
    """Each seed's success (seen / unseen, %) and, where timed here, its training and evaluation minutes
    (an evaluation read partly or wholly from the cache, without the run that computed it, is no timing)."""
    parts = []
    for entry in seeds["per_seed"]:
        if "splits" not in entry:
            parts.append(f"seed {entry['seed']} missing")
            continue
        rates = " / ".join(f"{100 * entry['splits'][split]['success_rate']:.1f}" for split in SPLITS)
        times = []
        wall = (entry.get("training") or {}).get("wall_s")
        if wall is not None:
            times.append(f"trained {wall / 60:.1f} min")
        if entry.get("wall_s") is not None and (
            entry.get("episodes_from_cache") == 0 or entry.get("wall_from")
        ):
            times.append(f"evaluated {entry['wall_s'] / 60:.1f} min")
        parts.append(f"seed {entry['seed']} {rates}" + (f" ({', '.join(times)})" if times else ""))
    return "; ".join(parts)


def training_record(row: Row, used: str | None, train_dir: Path, seed: int = 0) -> dict[str, Any] | None:
    """How the row's policy was trained (wall time, episodes, load): from the shipped agent's record, the
    row's run summary, or the record beside the policy file (:func:`record_path`)."""
    if is_shipped(row, used):
        from vlgrasp_agents.agents import default_agent_info

        return _from_ship_record(default_agent_info())
    summary = train_dir / run_name(row, seed) / "summary.json"
    if used is not None and summary.is_file():
        return _from_summary(summary)
    beside = record_path(Path(used)) if used is not None else None
    if beside is None or not beside.is_file():
        return None
    data = json.loads(beside.read_text(encoding="utf-8"))
    from vlgrasp_agents.sac.agent import sha256_of

    if data.get("sha256") not in (None, sha256_of(Path(str(used)))):
        return None  # a record of another file
    return (
        _from_ship_record(data) if "training" in data else {k: data.get(k) for k in ("run", *TRAINING_KEYS)}
    )


def trained_on_this_env(training: dict[str, Any] | None) -> bool | None:
    """Whether the policy learnt on the env as it is now (its training record's env fingerprint, of the
    robot it trained with); None when the record does not say (runs made before records carried it)."""
    recorded = (training or {}).get("env_fingerprint")
    robot = str((training or {}).get("env_robot") or "floating")
    return None if recorded is None else recorded == env_fingerprint(robot)


def record_path(policy: Path) -> Path:
    """The training record kept beside a policy file (``ours.pt`` -> ``ours.json``): the run summary that
    ``--train`` copies there, or a shipped agent's record (``vlg_default.json``) beside its file."""
    return policy.with_suffix(".json")


def _from_summary(summary: Path) -> dict[str, Any]:
    data = json.loads(summary.read_text(encoding="utf-8"))
    return {"run": str(summary.parent), **{k: data.get(k) for k in TRAINING_KEYS}}


def _from_ship_record(info: dict[str, Any]) -> dict[str, Any]:
    training = info.get("training", {})
    return {"run": info.get("source_run"), **{k: training.get(k) for k in TRAINING_KEYS}}


TRAINING_KEYS = (
    "wall_s",
    "episodes",
    "load_average_start",
    "load_average_end",
    "env_fingerprint",
    "env_robot",
)


def row_encoder(row: Row, runs_dir: Path) -> Path:
    """The row's own encoder (pretrained with the shipped recipe and ``row.encoder_recipe``), made once."""
    from vlgrasp_agents.common.dataclass_cli import given_arguments
    from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS_SHA256
    from vlgrasp_agents.encoders.pretrain import Recipe, build_parser
    from vlgrasp_agents.encoders.pretrain import run as pretrain

    assert row.encoder_recipe is not None
    path = runs_dir / "encoders" / f"{row.key}-{DEFAULT_WEIGHTS_SHA256[:8]}.pt"
    if not path.is_file():
        args = build_parser().parse_args(["--out", str(path), *row.encoder_recipe])
        pretrain(Recipe(**given_arguments(args, Recipe)), path)
    return path


def keep_measured_wall(entry: dict[str, Any], earlier: dict[str, Any] | None) -> dict[str, Any]:
    """A row read wholly from the cache keeps the wall time of the run that computed it (same results)."""
    if entry["episodes_from_cache"] < entry["episodes"] or not earlier:
        return entry
    if earlier.get("episodes_from_cache", 1) != 0 or earlier.get("splits") != entry["splits"]:
        return entry
    keys = ("wall_s", "workers", "executor", "load_average_start", "load_average_end", "episodes_from_cache")
    return {**entry, **{k: earlier[k] for k in keys if k in earlier}, "wall_from": "the run that computed it"}


def ordering_differences(rows: dict[str, Any]) -> list[dict[str, Any]]:
    """Pairs of evaluated rows whose order in success differs from the paper's, per split.

    Each entry names the split, the row the paper puts higher, the other row, and both gaps in points
    (paper: positive; here: zero or negative), so the note can say by how much the order turned."""
    out = []
    papers = {k: BY_KEY[k].paper or {} for k, row in rows.items() if "splits" in row}
    ranked = [k for k, paper in papers.items() if paper]
    for split in SPLITS:
        for n, a in enumerate(ranked):
            for b in ranked[n + 1 :]:
                pa, pb = papers[a].get(split), papers[b].get(split)
                if pa is None or pb is None or pa[0] == pb[0]:
                    continue
                high, low = (a, b) if pa[0] > pb[0] else (b, a)
                paper_gap = abs(pa[0] - pb[0])
                here = 100 * (
                    rows[high]["splits"][split]["success_rate"] - rows[low]["splits"][split]["success_rate"]
                )
                if here <= 0:
                    out.append(
                        {
                            "split": split,
                            "paper_higher": high,
                            "other": low,
                            "paper_gap_points": round(paper_gap, 1),
                            "gap_here_points": round(here, 1),
                        }
                    )
    return out


def ratio(ours: float | None, theirs: float | None) -> float | None:
    return None if ours is None or not theirs else round(ours / theirs, 4)


def ordered(rows: dict[str, Any]) -> list[str]:
    """Row keys in the table's order (``ROWS``), whatever order a results file holds them in."""
    return [key for key in BY_KEY if key in rows]


def comparable(result: dict[str, Any], earlier: dict[str, Any], robot: str = "floating") -> bool:
    """Whether an earlier results file counted ``robot``'s episodes as this run does (same env for that
    robot, encoder, acting, runs)."""
    keys = ("encoder_sha256", "acting_mode", "runs")
    same_env = earlier.get("env_fingerprints", {}).get(robot) == result["env_fingerprints"][robot]
    return same_env and all(earlier.get(k) == result[k] for k in keys)


def carry_earlier_rows(
    result: dict[str, Any], earlier: dict[str, Any], checkpoints: Path | None
) -> dict[str, Any]:
    """``result['rows']`` in table order, with the rows of an earlier, comparable results file that this
    run did not evaluate carried over (marked ``carried``), so that no measured row is lost.

    A row is carried when its policy file is not here (the earlier figures stand for the file its
    ``policy_id`` names), or when it was not asked for and its policy is the same as then. A row whose
    policy changed since is listed as missing, with the command that re-evaluates it, never kept stale."""
    rows = dict(result["rows"])
    for key, old in earlier.get("rows", {}).items():
        if key not in BY_KEY or "splits" not in old or "splits" in rows.get(key, {}):
            continue
        if not comparable(result, earlier, row_robot(BY_KEY[key])):
            continue
        spec, used, _ = row_policy(BY_KEY[key], checkpoints)
        if spec is None:
            rows[key] = {**old, "carried": "its policy file is not here"}
        elif key not in rows and same_policy(policy_id(BY_KEY[key], used), old.get("policy_id")):
            rows[key] = {**old, "carried": "not asked for; same policy"}
        elif key not in rows:
            rows[key] = {
                "name": old["name"],
                "policy_file": used,
                "missing": (
                    "its policy changed since it was evaluated; run "
                    f"`python -m benchmarks.table1 --rows {key}`"
                ),
            }
    for key in [k for k in BY_KEY if k not in rows]:  # never measured: say why, never drop the row
        spec, used, missing = row_policy(BY_KEY[key], checkpoints)
        why = (
            missing if spec is None else f"not evaluated yet; run `python -m benchmarks.table1 --rows {key}`"
        )
        rows[key] = {"name": BY_KEY[key].name, "policy_file": used, "missing": why}
    return {key: rows[key] for key in ordered(rows)}


def arm_agreement(rows: dict[str, Any]) -> dict[str, dict[str, bool]]:
    """Per UR5e row and split: is its success inside the 95% interval of the floating-gripper row?"""
    out: dict[str, dict[str, bool]] = {}
    for arm, floating in ARM_ROWS.items():
        pair = rows.get(arm, {}), rows.get(floating, {})
        if all("splits" in row for row in pair) and (
            pair[0].get("policy_id") == pair[1].get("policy_id")
            or same_policy(pair[0].get("policy_id"), pair[1].get("policy_id"))
        ):
            out[arm] = {}
            for split in SPLITS:
                low, high = rows[floating]["splits"][split]["success_ci95"]
                out[arm][split] = bool(low <= rows[arm]["splits"][split]["success_rate"] <= high)
    return out


#: Rows whose training curves share one plot, as in the paper's Fig. 4.
CURVE_ROWS = ("ours", "ours-prior", "no-pretrain", "raw-image", "raw-image-grids")
CURVES = ROOT / "docs" / "table1_curves.png"


#: Where each curve row's episode log is kept (``<row>/episodes.csv``, ``validation.csv``, ``policy.json``),
#: so that Fig. 4 can be redrawn on a machine without the run folders.
CURVE_LOGS = RESULTS / "curves"
CURVE_FILES = ("episodes.csv", "validation.csv")


def keep_curve_log(key: str, folder: Path, identity: str, store: Path = CURVE_LOGS) -> Path:
    """Copy a run's episode and validation logs to ``store/key`` (atomically), tagged with the policy."""
    target = store / key
    target.mkdir(parents=True, exist_ok=True)
    for name in CURVE_FILES:
        if (folder / name).is_file():
            with atomic_path(target / name) as temp:
                temp.write_bytes((folder / name).read_bytes())
    write_json_atomic(target / "policy.json", {"policy_id": identity, "run": folder.name})
    return target


def curve_runs(rows: dict[str, Any], store: Path = CURVE_LOGS) -> list[tuple[str, Path]]:
    """(row name, folder with its ``episodes.csv``) of each evaluated ``CURVE_ROWS`` row.

    The row's training run folder when it is on this machine (its logs are then kept in ``store``),
    else the logs kept in ``store`` by an earlier run for the same policy. The shipped agent's record
    names its run folder under ``runs/``; a trained row's names its path."""
    out = []
    for key in CURVE_ROWS:
        row = rows.get(key, {})
        run = (row.get("training") or {}).get("run")
        kept = store / key / "policy.json"
        if run:
            folder = Path(run) if Path(run).is_absolute() else ROOT / "runs" / run
            if (folder / "episodes.csv").is_file():
                out.append((row["name"], keep_curve_log(key, folder, row.get("policy_id", ""), store)))
                continue
        if "splits" in row and kept.is_file():
            if same_policy(
                json.loads(kept.read_text(encoding="utf-8")).get("policy_id"), row.get("policy_id")
            ):
                out.append((row["name"], kept.parent))
    return out


def write_curves(runs: Sequence[tuple[str, Path]], out: Path = CURVES) -> Path | None:
    """Fig. 4 of ``runs`` (see :func:`curve_runs`); None (the committed figure kept) when there are none."""
    from vlgrasp_agents.training.curves import plot_runs

    if not runs:
        return None
    return plot_runs([folder for _, folder in runs], out, labels=[name for name, _ in runs])


def fig4(rows: dict[str, Any], earlier: dict[str, Any] | None) -> dict[str, Any] | None:
    """Draw Fig. 4 from the curve rows' logs and describe it; or keep the figure an earlier run drew (and
    its description) when it shows rows whose logs are not here, rather than draw fewer curves, but only
    while every curve it drew is still its row's policy (a retrained row's old curve is never kept)."""
    runs = curve_runs(rows)
    drawn = [name for name, _ in runs]
    policies = {row["name"]: row.get("policy_id") for row in rows.values() if row.get("name") in drawn}
    same = earlier is not None and all(
        same_policy((earlier.get("policies") or {}).get(name), policy) for name, policy in policies.items()
    )
    if earlier and same and not set(earlier.get("rows", [])) <= set(drawn):
        return earlier  # the committed figure is still the one it describes
    curves = write_curves(runs)
    if curves is None:
        return earlier if same else None
    return {
        "figure": str(curves.relative_to(ROOT)),
        "rows": drawn,
        "policies": policies,
        "without_log": [
            rows[k]["name"]
            for k in CURVE_ROWS
            if "splits" in rows.get(k, {}) and rows[k]["name"] not in drawn
        ],
    }


#: ThinkGrasp's six heavy-clutter files (its heavy_unseen/, kept verbatim as a test fixture).
THINKGRASP_CASES = ROOT / "tests" / "data" / "thinkgrasp_heavy_unseen"


@dataclass(frozen=True)
class HeavySet:
    """One heavy-clutter row set: its arrangements, their objects' split, and where its oracle comes from."""

    key: str
    #: The results file's key of the set's section (``heavy``, ``heavy_thinkgrasp``).
    section: str
    objects: str
    #: What ``python -m benchmarks.oracle --cases`` was given, and the results file it wrote.
    oracle_cases: str
    oracle_file: str
    description: str

    def cases(self) -> list[Path]:
        if self.key == "heavy":
            return list_test_cases("heavy")
        return sorted(THINKGRASP_CASES.glob("*.txt"))

    @property
    def oracle_key(self) -> str:
        """The oracle results' split key: the set's name, or the folder's name for a folder of files."""
        return Path(self.oracle_cases).name


HEAVY_SETS: dict[str, HeavySet] = {
    "heavy": HeavySet(
        "heavy",
        "heavy",
        "seen",
        "heavy",
        "oracle_heavy",
        "Five arrangements of 30 seen objects (`vlgrasp_env/testcases/heavy/`)",
    ),
    "thinkgrasp": HeavySet(
        "thinkgrasp",
        "heavy_thinkgrasp",
        "unseen",
        "tests/data/thinkgrasp_heavy_unseen",
        "oracle_thinkgrasp",
        "ThinkGrasp's six files of 30 objects (`tests/data/thinkgrasp_heavy_unseen/`, its `heavy_unseen/`; "
        "its objects are played by catalog objects, all unseen but the tennis ball: `docs/testcases.md`)",
    ),
}


def heavy_keys() -> tuple[str, ...]:
    """The rows played on the heavy-clutter arrangements: the shipped agent's and CLIP Grounding."""
    return (shipped_row(), "clip-grounding")


def heavy_rows(
    result: dict[str, Any],
    args: argparse.Namespace,
    executor: Executor,
    earlier: dict[str, Any],
    evaluated: set[str],
    name: str = "heavy",
) -> dict[str, Any]:
    """The shipped agent and CLIP Grounding on the heavy-clutter set ``name`` (when evaluated in this run
    and ``--heavy-runs`` is not 0), earlier rows of the same policies carried over, and the oracle from
    its own benchmark."""
    heavy = HEAVY_SETS[name]
    runs = args.heavy_runs or int(earlier.get("runs", 0))
    out: dict[str, Any] = {"runs": runs, "max_grasps": HEAVY_MAX_GRASPS, "rows": {}}
    before = earlier.get("rows", {}) if earlier.get("runs") == runs else {}
    played = heavy_keys()
    for key in [k for k in BY_KEY if k in played or k in before]:
        main_row = result["rows"].get(key, {})
        if "splits" not in main_row:
            continue
        if key in played and key in evaluated and args.heavy_runs > 0:
            row = BY_KEY[key]
            spec, _, _ = row_policy(row, args.checkpoints)
            assert spec is not None
            identity = main_row["policy_id"]
            entry = evaluate_row(row, spec, runs, executor, args.cache, identity=identity, heavy=name)
            out["rows"][key] = {"name": row.name, **keep_measured_wall(entry, before.get(key))}
        elif key in before and same_policy(before[key].get("policy_id"), main_row["policy_id"]):
            out["rows"][key] = before[key]
    oracle_path = RESULTS / f"{heavy.oracle_file}.json"
    if oracle_path.is_file():
        oracle = json.loads(oracle_path.read_text(encoding="utf-8"))
        out["oracle"] = {
            "from": f"benchmarks/results/{oracle_path.name} (python -m benchmarks.oracle --cases "
            f"{heavy.oracle_cases} --policies oracle --runs {oracle.get('runs')} --out {heavy.oracle_file})",
            **{k: oracle["oracle"][heavy.oracle_key].get(k) for k in ("episodes", "success_rate", "motions")},
            "per_case": {
                case.split("/", 1)[1]: {
                    "success_rate": sum(r["success"] for r in runs_) / len(runs_),
                    "runs": len(runs_),
                }
                for case, runs_ in oracle["oracle"].get("per_case", {}).items()
                if case.startswith(f"{heavy.oracle_key}/") and runs_
            },
        }
    return out


def run_heavy_only(args: argparse.Namespace, name: str, executor: Executor) -> int:
    """Play one heavy-clutter row set and put it into the results and the doc, leaving every other row
    as the earlier run measured it: the rows' policies must be those of the main table."""
    previous_file = RESULTS / "table1.json"
    if not previous_file.is_file():
        raise SystemExit(f"benchmarks.table1: --only-heavy needs {previous_file}; run the whole table first")
    previous = json.loads(previous_file.read_text(encoding="utf-8"))
    for key in heavy_keys():
        spec, used, missing = row_policy(BY_KEY[key], args.checkpoints)
        main_row = previous.get("rows", {}).get(key, {})
        if spec is None or not same_policy(main_row.get("policy_id"), policy_id(BY_KEY[key], used)):
            raise SystemExit(
                f"benchmarks.table1: --only-heavy {name}: the table's {key} row was evaluated with another "
                f"policy than the one here ({missing or 'its policy changed'}); run the whole table"
            )
    heavy = HEAVY_SETS[name]
    earlier = previous.get(heavy.section, {})
    if earlier.get("env_fingerprint") != env_fingerprint("floating"):
        earlier = {}  # played on another env: nothing of it is kept
    section = heavy_rows(previous, args, executor, earlier, set(heavy_keys()), name)
    section["env_fingerprint"] = env_fingerprint("floating")
    section["command"] = (
        f"python -m benchmarks.table1 --only-heavy {name} --heavy-runs {section['runs']} "
        f"--workers {executor.slots}"
    )
    previous[heavy.section] = section
    path = write_result("table1", previous)
    write_text_atomic(DOC, render_markdown(previous))
    print(render_heavy(previous, heavy))
    print(f"written to {path} and {DOC}")
    return 0


def render_heavy(result: dict[str, Any], heavy: HeavySet) -> str:
    """The Markdown of one heavy-clutter row set (empty when the results hold none)."""
    section = result.get(heavy.section)
    if not section or not (section.get("rows") or section.get("oracle")):
        return ""

    def pct(value: float | None) -> str:
        return "-" if value is None else f"{100 * value:.1f}"

    def num(value: float | None) -> str:
        return "-" if value is None else f"{value:.2f}"

    budget, runs = section["max_grasps"], section["runs"]
    lines = [f"{heavy.description}, up to {budget} grasps, {runs} runs each (the oracle: its own runs)."]
    if section.get("command"):
        lines.append(f"Made by `{section['command']}`.")
    main_env = (result.get("env_fingerprints") or {}).get("floating")
    if section.get("env_fingerprint") and section["env_fingerprint"] != main_env:
        lines.append(
            f"Played on a later version of the env than the rows above (env fingerprint "
            f"`{section['env_fingerprint'][:12]}`, theirs `{str(main_env)[:12]}`)."
        )
    lines += ["", "| method | success | motions | episodes |", "|---|---|---|---|"]
    rows = section.get("rows", {})
    for row in rows.values():
        h = row["splits"][heavy.key]
        low, high = h["success_ci95"]
        success = f"{pct(h['success_rate'])} ({pct(low)}-{pct(high)})"
        lines.append(f"| {row['name']} | {success} | {num(h['motion_number'])} | {h['episodes']} |")
    oracle = section.get("oracle")
    if oracle:
        success, motions = pct(oracle["success_rate"]), num(oracle["motions"])
        lines.append(f"| oracle (knows the targets) | {success} | {motions} | {oracle['episodes']} |")
    if oracle and oracle.get("from"):
        lines += ["", f"The oracle's row: {oracle['from']}."]
    timed = [
        f"{row['name']} {row['wall_s'] / 60:.1f} min ({row.get('workers')} worker"
        f"{'' if row.get('workers') == 1 else 's'}, load "
        f"{row.get('load_average_start')}-{row.get('load_average_end')})"
        for row in rows.values()
        if row.get("wall_s") is not None
        and (row.get("episodes_from_cache", 0) < row.get("episodes", 0) or "wall_from" in row)
    ]
    if timed:
        lines += ["", "Wall time of the run that evaluated each row: " + "; ".join(timed) + "."]
    if heavy.key != "heavy" and rows:
        cases = list(next(iter(rows.values()))["per_case"])
        names = [row["name"] for row in rows.values()]
        header = "| file | " + " | ".join(names) + (" | oracle |" if oracle else " |")
        lines += ["", "Success per file (%):", "", header, "|---" * (len(names) + 1 + bool(oracle)) + "|"]
        for case in cases:
            file = case.split("/", 1)[1]
            cells = [pct(row["per_case"].get(case, {}).get("success_rate")) for row in rows.values()]
            if oracle:
                cells.append(pct(oracle.get("per_case", {}).get(file, {}).get("success_rate")))
            lines.append(f"| `{file}` | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def render_markdown(result: dict[str, Any]) -> str:
    """``docs/table1.md``: the table, the missing rows and the counting, from the results file."""

    def pct(value: float | None) -> str:
        return "-" if value is None else f"{100 * value:.1f}"

    def num(value: float | None) -> str:
        return "-" if value is None else f"{value:.2f}"

    lines = [
        "# Table I, reproduced",
        "",
        "Generated by `python -m benchmarks.table1` from `benchmarks/results/table1.json`; do not edit.",
        f"{result['runs']} runs per arrangement (run r uses seed r), 10 seen and 5 unseen arrangements; task",
        "success = a target grasped within 8 grasps (95% Wilson interval), motions = mean grasps of the",
        "successful runs. The paper's numbers (its objects, grasp network and CLIP encoder) are in brackets.",
        "Wall: minutes of the run that evaluated the row; `cached`: read from the per-episode cache of an",
        "earlier run (`--cache`), whose wall time was not kept. Trained: wall minutes of the row's training",
        "run on this machine (2 shared cores; its load is in the JSON).",
        *(
            [f"Every learned row acts as the shipped agent does: `{result['acting_mode']}`."]
            if result.get("acting_mode")
            else []
        ),
        *(
            [
                "Learned rows with a frozen encoder read the default encoder weights (`embedded_default.pt`, "
                f"`{result['encoder_sha256'][:12]}`); CLIP Grounding reads the grounding weights "
                f"(`embedded_grounding.pt`, `{result['grounding_encoder_sha256'][:12]}`), the same image "
                "tower with its text side fitted again (`docs/encoder_corpus.md`)."
            ]
            if result.get("grounding_encoder_sha256")
            else []
        ),
        "",
        "| method | success seen | success unseen | motions seen | motions unseen | wall (min) "
        "| trained (min) |",
        "|---|---|---|---|---|---|---|",
    ]
    for key in ordered(result["rows"]):
        row = result["rows"][key]
        paper = BY_KEY[key].paper or {}
        if row.get("missing"):
            continue
        cells = []
        for split in SPLITS:
            s = row["splits"][split]
            low, high = s["success_ci95"]
            ref = paper.get(split)
            cells.append(
                f"{pct(s['success_rate'])} ({pct(low)}-{pct(high)})" + (f" [{ref[0]:.1f}]" if ref else "")
            )
        for split in SPLITS:
            ref = paper.get(split)
            ref_m = f" [{ref[1]:.2f}]" if ref and ref[1] is not None else ""
            cells.append(num(row["splits"][split]["motion_number"]) + ref_m)
        fresh = row.get("episodes_from_cache", 0) < row["episodes"] or "wall_from" in row
        wall = f"{row['wall_s'] / 60:.1f}" if fresh else "cached"
        trained = (row.get("training") or {}).get("wall_s")
        trained_min = "-" if trained is None else f"{trained / 60:.1f}"
        mark = (" †" if row.get("carried") else "") + (
            " ‡" if row.get("trained_on_this_env", True) is not True else ""
        )
        lines.append(f"| {row['name']}{mark} | " + " | ".join(cells) + f" | {wall} | {trained_min} |")
    if any(row.get("carried") for row in result["rows"].values()):
        lines += [
            "",
            "† carried over from an earlier run of this runner on the same env version, encoder,",
            "acting mode and run count: its policy file was not on the machine that wrote this table, or the",
            "row was not asked for and its policy is unchanged. The JSON names each carried row's policy.",
        ]
    repeating: dict[str, tuple[int, int]] = {}
    for key in ordered(result["rows"]):
        row = result["rows"][key]
        repeated = sum(row.get("cases_with_identical_runs", {}).values())
        if repeated:
            repeating[row["name"]] = (repeated, len(row["per_case"]))
    if repeating:
        listed = "; ".join(f"{name}, {n} of {total}" for name, (n, total) in repeating.items())
        lines += [
            "",
            f"Arrangements whose runs all played one and the same episode ({listed}): the Wilson interval",
            "counts every run as independent, so it is too narrow for such a row, whose evidence is one run",
            "per repeating arrangement.",
        ]
    if any(row.get("trained_on_this_env", True) is not True for row in result["rows"].values()):
        lines += [
            "",
            "‡ the policy was trained on an earlier version of the env (the env fingerprint of its training",
            "record differs, or predates the record keeping it) and evaluated on this one; `--train --rows",
            "KEY` retrains it here.",
        ]
    novel = result.get("novel_templates")
    if novel:
        seen = novel["splits"]["seen"]
        who = result["rows"].get(novel.get("row", "ours"), {}).get("name", "Ours")
        lines += [
            "",
            f"{who} (the shipped agent) on the seen arrangements with templates training never used (the "
            f"paper's Fig. 5): success {pct(seen['success_rate'])}%, motions {num(seen['motion_number'])}.",
        ]
    blocks = [text for heavy in HEAVY_SETS.values() if (text := render_heavy(result, heavy))]
    if blocks:
        lines += ["", "## Heavy clutter (beyond the paper)"]
        for text in blocks:
            lines += ["", text]
    seeded = [(row["name"], row["seeds"]) for row in result["rows"].values() if row.get("seeds")]
    if seeded:
        lines += [
            "",
            "## Training seeds",
            "",
            "Each seed trained with the row's recipe and evaluated like the row: mean ± standard deviation.",
            "",
            "| method | seeds evaluated | success seen | success unseen | motions seen | motions unseen |",
            "|---|---|---|---|---|---|",
        ]
        for name, seeds in seeded:
            cells = [seed_mean_std(seeds, "success_rate", split, 100, 1) for split in SPLITS]
            cells += [seed_mean_std(seeds, "motion_number", split, 1, 2) for split in SPLITS]
            count = f"{seeds['evaluated']} of {seeds['requested']}"
            lines.append(f"| {name} | {count} | " + " | ".join(cells) + " |")
        lines.append("")
        lines += [f"- {name}: {per_seed_text(seeds)}" for name, seeds in seeded]
    curves = result.get("curves")
    if curves:
        lines += [
            "",
            "## Training curves (the paper's Fig. 4)",
            "",
            f"![training curves of {', '.join(curves['rows'])}]({Path(curves['figure']).name})",
        ]
        if curves.get("without_log"):
            lines += [
                "",
                f"Not drawn (their training logs were not kept): {', '.join(curves['without_log'])}.",
            ]
    missing = [(r["name"], r["missing"]) for r in result["rows"].values() if r.get("missing")]
    if missing:
        lines += ["", "## Rows without a policy yet", ""]
        lines += [f"- **{name}**: {why}" for name, why in missing]
    turned = result.get("ordering_differences")
    if turned is not None:
        lines += ["", "## Where the order differs from the paper's", ""]
        if not turned:
            lines.append(
                "Every pair of evaluated rows with paper numbers is in the paper's order on both splits."
            )
        for d in turned:
            high, low = result["rows"][d["paper_higher"]]["name"], result["rows"][d["other"]]["name"]
            gap = d["gap_here_points"]
            here = "here they tie" if gap == 0 else f"here it is {-gap:.1f} points below"
            lines.append(
                f"- {d['split']}: the paper has {high} {d['paper_gap_points']:.1f} points above {low}; {here}"
            )
    lines += ["", "## Ratios and bars", ""]
    for split, value in result.get("ours_over_clip_grounding", {}).items():
        lines.append(f"- Ours / CLIP Grounding success, {split}: {value} (bar >= {RATIO_BAR})")
    shipped = result.get("shipped_row")
    if shipped and shipped != "ours":
        for split, value in result.get("shipped_over_clip_grounding", {}).items():
            name = result["rows"][shipped]["name"]
            lines.append(
                f"- {name} (shipped) / CLIP Grounding success, {split}: {value} (bar >= {RATIO_BAR})"
            )

    def per_split(splits: dict[str, bool]) -> str:
        return ", ".join(f"{split} {'yes' if ok else 'no'}" for split, ok in splits.items())

    for key, splits in result.get("ours_at_least", {}).items():
        lines.append(f"- Ours >= {result['rows'][key]['name']} in success: {per_split(splits)}")
    arms = result.get("ur5e_within_floating_ci95", {})
    for arm, splits in sorted(arms.items(), key=lambda item: list(ARM_ROWS).index(item[0])):
        lines.append(f"- {arm}: success inside the floating gripper's 95% interval: {per_split(splits)}")
    lines.append(
        f"- evaluation wall time per row (both splits, {result['workers']} workers): "
        f"bar <= {WALL_BAR_MIN} min"
    )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--rows", default=",".join(BY_KEY), help=f"comma-separated subset of {', '.join(BY_KEY)}"
    )
    parser.add_argument("--runs", type=int, default=15, help="runs per arrangement (paper: 15)")
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="worker processes (local), or the CPUs of the Ray started here (--executor ray, no --address)",
    )
    parser.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="local",
        help="where the jobs run (ray: pip install '.[cluster]')",
    )
    parser.add_argument(
        "--address", default=None, help="Ray cluster to connect to (HOST:PORT, ray://HOST:PORT or auto)"
    )
    parser.add_argument("--checkpoints", type=Path, default=None, help="folder of trained policy files")
    parser.add_argument(
        "--cache", type=Path, default=ROOT / "runs" / "table1-cache", help="per-episode cache"
    )
    parser.add_argument("--train", action="store_true", help="train rows that have a recipe and no file")
    parser.add_argument("--train-dir", type=Path, default=ROOT / "runs" / "table1-train")
    parser.add_argument("--no-novel", action="store_true", help="skip the novel-template run of Ours")
    parser.add_argument(
        "--seeds",
        type=int,
        default=1,
        help="training seeds of every trained row (seed 0 is the row's own policy; mean and std when > 1)",
    )
    parser.add_argument(
        "--heavy-runs",
        type=int,
        default=3,
        help=(
            "runs per heavy-clutter arrangement for the shipped agent and CLIP Grounding (0: play none, "
            "keep the earlier ones; 50-grasp episodes)"
        ),
    )
    parser.add_argument(
        "--only-heavy",
        choices=tuple(HEAVY_SETS),
        default=None,
        help="play only this heavy-clutter row set (the shipped agent and CLIP Grounding) and keep every "
        "other row of benchmarks/results/table1.json as it is",
    )
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    parser.add_argument("--render-only", action="store_true", help="rewrite docs/table1.md from the results")
    args = parser.parse_args(argv)
    if args.render_only:
        write_text_atomic(
            DOC, render_markdown(json.loads((RESULTS / "table1.json").read_text(encoding="utf-8")))
        )
        return 0
    keys = [k.strip() for k in args.rows.split(",") if k.strip()]
    unknown = [k for k in keys if k not in BY_KEY]
    if unknown:
        parser.error(f"--rows: unknown {unknown}; valid: {', '.join(BY_KEY)}")
    if args.runs < 1 or args.workers < 1 or args.seeds < 1:
        parser.error("--runs, --workers and --seeds must be >= 1")
    if args.heavy_runs < 0:
        parser.error(f"--heavy-runs must be >= 0 (0 skips heavy clutter), got {args.heavy_runs}")
    if args.address is not None and args.executor != "ray":
        parser.error(f"--address {args.address} is a Ray cluster's: add --executor ray")
    executor = make_executor(args.executor, args.workers, args.address)
    try:
        executor.start()  # a missing Ray or an unreachable cluster fails here, before any job
    except (MissingExtraError, ConnectError) as error:
        raise SystemExit(f"benchmarks.table1: {error}") from error
    with executor:
        if args.only_heavy is not None:
            if args.heavy_runs < 1:
                parser.error("--only-heavy plays its set: give --heavy-runs >= 1")
            return run_heavy_only(args, args.only_heavy, executor)
        return run_table(args, keys, executor)


def run_table(args: argparse.Namespace, keys: Sequence[str], executor: Executor) -> int:
    """Train what ``--train`` asks for, evaluate ``keys`` on ``executor``, write the results and the doc."""
    if args.train:
        checkpoints = args.checkpoints or args.train_dir / "policies"
        todo = [
            (row, seed)
            for row in map(BY_KEY.__getitem__, keys)
            for seed in range(args.seeds)
            if row.recipe is not None
            and row.file is not None
            and not (row.key == shipped_row() and seed == 0)  # the shipped agent
            and row_policy(row, checkpoints, seed)[0] is None  # no file, or one of another encoder
        ]
        train_rows(todo, checkpoints, args.train_dir, executor)
        args.checkpoints = checkpoints
    previous_file = RESULTS / "table1.json"
    previous = json.loads(previous_file.read_text(encoding="utf-8")) if previous_file.is_file() else {}
    from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS_SHA256, GROUNDING_WEIGHTS_SHA256

    result: dict[str, Any] = {
        "benchmark": "table1",
        "encoder_sha256": DEFAULT_WEIGHTS_SHA256,
        "grounding_encoder_sha256": GROUNDING_WEIGHTS_SHA256,
        "env_fingerprints": env_fingerprints(),
        "acting_mode": acting_mode(),
        "runs": args.runs,
        "workers": executor.slots,
        "executor": executor.name,
        "cpu_count": os.cpu_count(),
        "shipped_row": shipped_row(),
        "rows": {},
    }
    evaluated: set[str] = set()
    for key in keys:
        row = BY_KEY[key]
        spec, used, missing = row_policy(row, args.checkpoints)
        entry: dict[str, Any] = {"name": row.name, "policy_file": used}
        if spec is None:
            entry["missing"] = missing
            print(f"{row.name}: missing ({missing})", file=sys.stderr)
        else:
            identity = policy_id(row, used)
            entry["training"] = training_record(row, used, args.train_dir)
            earlier_row = previous.get("rows", {}).get(key, {})
            if entry["training"] is None and same_policy(earlier_row.get("policy_id"), identity):
                entry["training"] = earlier_row.get("training")  # the run that made this very file
            if entry["training"] is not None or row.recipe is not None or is_shipped(row, used):
                entry["trained_on_this_env"] = trained_on_this_env(entry["training"])
            entry.update(evaluate_row(row, spec, args.runs, executor, args.cache, identity=identity))
            entry = keep_measured_wall(entry, previous.get("rows", {}).get(key))
            earlier_seeds = earlier_row.get("seeds") if comparable(result, previous, row_robot(row)) else None
            if args.seeds > 1 and row.recipe is not None:
                entry["seeds"] = seed_runs(row, entry, args, executor, earlier_seeds)
            elif kept := seeds_of_the_same_policy(row, earlier_seeds, identity, args.checkpoints):
                entry["seeds"] = kept  # measured by an earlier run with --seeds: kept, never dropped
            evaluated.add(key)
        result["rows"][key] = entry
    result["rows"] = carry_earlier_rows(result, previous, args.checkpoints)
    clip = result["rows"].get("clip-grounding", {})
    for name, key in (("ours", "ours"), ("shipped", result["shipped_row"])):
        mine = result["rows"].get(key, {})
        if "splits" in mine and "splits" in clip:
            result[f"{name}_over_clip_grounding"] = {
                s: ratio(mine["splits"][s]["success_rate"], clip["splits"][s]["success_rate"]) for s in SPLITS
            }
    ours = result["rows"].get("ours", {})
    beaten = {
        key: {s: ours["splits"][s]["success_rate"] >= row["splits"][s]["success_rate"] for s in SPLITS}
        for key, row in result["rows"].items()
        if key in OURS_AT_LEAST and "splits" in ours and "splits" in row
    }
    if beaten:
        result["ours_at_least"] = beaten
    result["ordering_differences"] = ordering_differences(result["rows"])
    arms = arm_agreement(result["rows"])
    if arms:
        result["ur5e_within_floating_ci95"] = arms
    shipped = result["shipped_row"]
    earlier_novel = previous.get("novel_templates") if comparable(result, previous) else None
    if shipped in evaluated and not args.no_novel:
        spec, _, _ = row_policy(BY_KEY[shipped], args.checkpoints)
        assert spec is not None
        identity = result["rows"][shipped]["policy_id"]
        novel = evaluate_row(BY_KEY[shipped], spec, args.runs, executor, args.cache, "novel", identity)
        result["novel_templates"] = {"row": shipped, **keep_measured_wall(novel, earlier_novel)}
    elif earlier_novel and same_policy(
        earlier_novel.get("policy_id"), result["rows"].get(shipped, {}).get("policy_id")
    ):
        result["novel_templates"] = {"row": shipped, **earlier_novel}
    for name, heavy in HEAVY_SETS.items():
        earlier_heavy = previous.get(heavy.section, {}) if comparable(result, previous) else {}
        if args.heavy_runs > 0 or earlier_heavy:
            result[heavy.section] = heavy_rows(result, args, executor, earlier_heavy, evaluated, name)
            result[heavy.section]["env_fingerprint"] = result["env_fingerprints"]["floating"]
    result["curves"] = fig4(result["rows"], previous.get("curves"))
    if result["curves"] is None:
        del result["curves"]
    path = write_result("table1", result)
    write_text_atomic(DOC, render_markdown(result))
    if args.json:
        print(json.dumps(result, sort_keys=True))
    else:
        print(render_markdown(result))
        print(f"written to {path} and {DOC}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
