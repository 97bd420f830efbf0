"""Evaluation on test arrangements, the way the paper's Table I counts.

Each arrangement is run ``runs`` times. A run succeeds when a target is grasped within the episode's grasp
budget (8 for test cases). The motion number is the mean number of grasps over the successful runs only.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from vlgrasp_agents.baselines.base import NativePolicy
from vlgrasp_agents.common.executors import Executor, LocalExecutor, make_executor
from vlgrasp_env.atomic import write_json_atomic
from vlgrasp_env.rollout import Transition, rollout

FrameSink = Callable[[np.ndarray], None]
StepHook = Callable[[int, dict[str, Any]], None]


@dataclass(frozen=True)
class EpisodeResult:
    case: str
    run: int
    success: bool
    grasps: int
    instruction: str
    targets: tuple[str, ...]
    grasped: tuple[str | None, ...]
    total_reward: float
    #: Why it ended (``vlgrasp_env.task.END_REASONS``); "" in records written before it was kept.
    end_reason: str = ""


@dataclass
class EvaluationReport:
    episodes: list[EpisodeResult] = field(default_factory=list)

    @property
    def successes(self) -> int:
        return sum(e.success for e in self.episodes)

    @property
    def success_rate(self) -> float:
        return float(np.mean([e.success for e in self.episodes])) if self.episodes else float("nan")

    @property
    def motion_number(self) -> float:
        """Mean grasps over successful runs (NaN when none succeeded)."""
        counts = [e.grasps for e in self.episodes if e.success]
        return float(np.mean(counts)) if counts else float("nan")

    def per_case(self) -> dict[str, dict[str, float]]:
        cases: dict[str, EvaluationReport] = {}
        for episode in self.episodes:
            cases.setdefault(episode.case, EvaluationReport()).episodes.append(episode)
        return {
            name: {"success_rate": r.success_rate, "motion_number": r.motion_number, "runs": len(r.episodes)}
            for name, r in cases.items()
        }

    def summary(self) -> dict[str, Any]:
        """Strict-JSON summary: a rate or motion number that does not exist (no runs, no success) is None."""
        low, high = wilson_interval(self.successes, len(self.episodes))
        return {
            "success_rate": finite_or_none(self.success_rate),
            "success_ci95": [finite_or_none(low), finite_or_none(high)],
            "motion_number": finite_or_none(self.motion_number),
            "episodes": len(self.episodes),
            "per_case": {
                name: {k: finite_or_none(v) if isinstance(v, float) else v for k, v in row.items()}
                for name, row in self.per_case().items()
            },
        }

    def to_json(self) -> dict[str, Any]:
        return {**self.summary(), "runs": [asdict(e) for e in self.episodes]}


def finite_or_none(value: float) -> float | None:
    """``value``, or None where it is NaN or infinite (strict JSON has no NaN)."""
    return float(value) if np.isfinite(value) else None


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval of a success rate (scipy's; NaN, NaN without runs)."""
    if n <= 0:
        return float("nan"), float("nan")
    from scipy.stats import binomtest

    interval = binomtest(int(successes), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(interval.low), float(interval.high)


def run_episode(
    env: Any,
    policy: NativePolicy,
    seed: int,
    options: dict[str, Any] | None = None,
    case_name: str = "",
    run: int = 0,
    frame_sink: FrameSink | None = None,
    on_step: StepHook | None = None,
) -> EpisodeResult:
    """One episode of ``policy`` in a native-observation env: the one episode loop of the project.

    Frames go to ``frame_sink`` if given; ``on_step(action, info)`` is called after every step (benchmarks
    record per-attempt diagnostics with it). An observation without any grasp ends the episode.
    """
    targets: tuple[str, ...] = ()
    grasped: list[str | None] = []

    def started(observation: Any, info: dict[str, Any]) -> None:
        nonlocal targets
        targets = tuple(info.get("targets", ()))  # the env lists targets still in the scene: keep the reset's
        policy.reset(seed)
        if frame_sink is not None:
            frame_sink(env.render())

    def stepped(step: Transition) -> None:
        grasped.append(step.info.get("grasped"))
        if on_step is not None:
            on_step(step.action, step.info)
        if frame_sink is not None:
            frame_sink(env.render())

    played = rollout(env, policy.act, seed=seed, options=options, on_reset=started, on_step=stepped)
    info, observation = played.last_info, played.final_observation
    return EpisodeResult(
        case=case_name,
        run=run,
        success=played.success,
        grasps=int(info.get("num_grasps", len(grasped))),
        instruction=str(observation.get("instruction", info.get("instruction", ""))),
        targets=targets,
        grasped=tuple(grasped),
        total_reward=played.total_reward,
        end_reason=played.end_reason,
    )


def novel_instruction(
    case: str | os.PathLike[str], catalog: Any, run: int = 0, assets: str | os.PathLike[str] | None = None
) -> str:
    """The arrangement's keyword in the ``run``-th novel template that fits its keyword type."""
    from vlgrasp_env.language import NOVEL_TEMPLATES
    from vlgrasp_env.testcases import load_test_case

    keyword, keyword_type = load_test_case(case, catalog, assets=assets).keyword(catalog)
    if keyword is None or keyword_type is None:
        raise ValueError(f"{case}: the instruction fits no known template, so it cannot be rephrased")
    fitting = [t for t in NOVEL_TEMPLATES if keyword_type in t.keyword_types]
    return fitting[run % len(fitting)].format(keyword)


@dataclass(frozen=True)
class PolicySpec:
    """A policy by registry name (:mod:`vlgrasp_agents.registry`): what a worker process builds its own
    copy from. ``options`` are the factory's keyword options as (name, value) pairs; ``modules`` are
    imported first (those that register users' policies, ``vlgrasp evaluate --policy-module``).

    A policy registered by the script that runs the evaluation (its ``__main__``) does not exist in a
    worker, which imports the script without running its ``if __name__ == "__main__"`` block:
    :meth:`for_workers` carries such a factory along by reference, or refuses one that cannot travel."""

    name: str
    seed: int = 0
    options: tuple[tuple[str, Any], ...] = ()
    modules: tuple[str, ...] = ()
    factory: Any = None

    def build(self) -> NativePolicy:
        import importlib

        from vlgrasp_agents.registry import make_policy, register_policy

        for module in self.modules:
            importlib.import_module(module)
        if self.factory is not None:
            register_policy(self.name, self.factory, overwrite=True)
        return make_policy(self.name, self.seed, **dict(self.options))

    def for_workers(self) -> PolicySpec:
        """This spec, with its factory attached when the running script registered it (see above)."""
        import pickle

        from vlgrasp_agents.registry import registered_factory

        for module in self.modules:
            __import__(module)
        factory = registered_factory(self.name)
        if getattr(factory, "__module__", None) != "__main__":
            return self
        try:
            pickle.dumps(factory)
        except (pickle.PicklingError, AttributeError, TypeError) as error:
            raise TypeError(
                f"policy {self.name!r} is registered by the running script with a factory that cannot be "
                f"sent to worker processes ({error}); define the factory at the top level of a module (then "
                "--policy-module MODULE), or evaluate with workers=1"
            ) from error
        return dataclasses.replace(self, factory=factory)


def make_eval_env(**kwargs: Any) -> Any:
    """``gym.make("VLGraspClutter-v0", **kwargs)``, importable by name (a worker process's env factory)."""
    import gymnasium as gym

    import vlgrasp_env  # noqa: F401  (registers the envs)

    return gym.make("VLGraspClutter-v0", **kwargs)


#: One evaluation episode: (case, run, seed, templates, assets, grasp budget or None for the stage's).
Job = tuple[str, int, int, str, "str | None", "int | None"]


def _run_job(environment: Any, policy: NativePolicy, job: Job) -> EpisodeResult:
    case, run, seed, templates, assets, max_grasps = job
    options: dict[str, Any] = {"test_case": case}
    if assets is not None:
        options["assets"] = assets
    if max_grasps is not None:
        options["max_grasps"] = max_grasps
    if templates == "novel":
        options["instruction"] = novel_instruction(case, environment.unwrapped.catalog, run, assets)
    return run_episode(environment, policy, seed, options, case_name=Path(case).stem, run=run)


_WORKER: dict[str, Any] = {}


def _init_worker(env_factory: Callable[[], Any], spec: PolicySpec) -> None:
    """Build this worker's env and policy (a Ray worker may switch to another row's: the old env closes)."""
    import torch as th

    th.set_num_threads(1)
    previous = _WORKER.pop("env", None)
    if previous is not None:
        previous.close()
    _WORKER["env"] = env_factory()
    _WORKER["policy"] = spec.build()


def _worker_job(job: Job) -> EpisodeResult:
    return _run_job(_WORKER["env"], _WORKER["policy"], job)


def evaluate(
    env: Any,
    policy: NativePolicy | PolicySpec,
    cases: Sequence[str | os.PathLike[str]],
    runs: int = 15,
    seed: int = 0,
    progress: bool = True,
    desc: str = "evaluate",
    templates: str = "train",
    assets: str | os.PathLike[str] | None = None,
    workers: int = 1,
    cache: str | os.PathLike[str] | None = None,
    executor: str | Executor = "local",
    address: str | None = None,
    max_grasps: int | None = None,
) -> EvaluationReport:
    """Run every case ``runs`` times; run r of every case uses seed ``seed + r``.

    ``env`` is an env or a zero-argument factory of one (built here and closed at the end). With
    ``workers`` > 1 the episodes run in that many processes, each building its own env from ``env`` (then a
    picklable factory, e.g. ``functools.partial(make_eval_env, split="seen")``) and its own policy from a
    :class:`PolicySpec`. The report is the same for any number of workers: every episode resets the env
    (a fresh world) and the policy with its own seed, so its outcome depends on (policy, case, seed) only;
    results are kept in job order. ``cache``: a folder (one per policy and env setting) where each finished
    episode is written at once, so a killed evaluation resumes without redoing them. ``templates="novel"``
    rephrases each arrangement's instruction with a template training never used (same keyword; run r takes
    the r-th fitting novel template), the paper's language-generalisation test. ``assets`` is the folder of
    the public VLG object set, for arrangement files that name its URDFs (docs/testcases.md).

    ``executor``: where the episodes run (:mod:`vlgrasp_agents.common.executors`): ``"local"`` (this process,
    or a pool of ``workers`` processes), ``"ray"`` (Ray tasks: on the cluster at ``address``, or on a Ray of
    ``workers`` CPUs started here), or an :class:`~vlgrasp_agents.common.executors.Executor` the caller
    owns (then ``workers`` and ``address`` are unused). Every executor runs the same jobs with the same
    seeds, so the report does not depend on it; the cache and the progress bar stay in this process.
    ``max_grasps``: the grasp budget of every episode instead of the test cases' 8 (heavy clutter: 50).
    """
    if templates not in ("train", "novel"):
        raise ValueError(f"templates {templates!r} is not one of 'train', 'novel'")
    pool = executor if isinstance(executor, Executor) else make_executor(executor, workers, address)
    inline = isinstance(pool, LocalExecutor) and pool.workers == 1
    where = f"evaluate(executor={pool.name!r}" + (", workers > 1)" if pool.name == "local" else ")")
    if not inline and not isinstance(policy, PolicySpec):
        raise TypeError(f"{where} builds the policy in each worker: pass a PolicySpec")
    if not inline and (hasattr(env, "step") or not callable(env)):
        raise TypeError(f"{where} needs an env factory each worker can call, not an env")
    folder = None if assets is None else str(assets)
    jobs: list[Job] = [
        (str(c), r, seed + r, templates, folder, max_grasps) for c in cases for r in range(runs)
    ]
    store = None if cache is None else Path(cache)
    results: dict[int, EpisodeResult] = {}
    bar = tqdm(total=len(jobs), desc=desc, disable=not progress, unit="run")

    def finished(index: int, result: EpisodeResult) -> None:
        results[index] = result
        if store is not None:
            write_json_atomic(store / _job_file(jobs[index]), asdict(result))
        bar.update(1)

    try:
        todo = []
        for index, job in enumerate(jobs):
            cached = None if store is None else _cached_result(store / _job_file(job))
            if cached is None:
                todo.append(index)
            else:
                results[index] = cached
                bar.update(1)
        if todo and inline:
            owned = not hasattr(env, "step") and callable(env)
            environment = env() if owned else env
            native = policy.build() if isinstance(policy, PolicySpec) else policy
            try:
                for index in todo:
                    finished(index, _run_job(environment, native, jobs[index]))
            finally:
                if owned:
                    environment.close()
        elif todo:
            assert isinstance(policy, PolicySpec)
            spec = policy.for_workers()
            with contextlib.nullcontext() if pool is executor else pool:  # one made here is closed here
                for position, result in pool.run(
                    _worker_job, [jobs[i] for i in todo], _init_worker, (env, spec)
                ):
                    finished(todo[position], result)
    finally:
        bar.close()
    keys = case_keys([job[0] for job in jobs])
    return EvaluationReport(
        [dataclasses.replace(results[i], case=keys[jobs[i][0]]) for i in range(len(jobs))]
    )


def case_keys(cases: Sequence[str]) -> dict[str, str]:
    """The name each case file is reported under: its stem (``00_round_a``), unless two different files
    share one; then those files are named by their path relative to their common folder (``a/h00``), so
    that no two files' runs merge under one key."""
    unique = list(dict.fromkeys(cases))
    stems = [Path(case).stem for case in unique]
    keys = {}
    for case, stem in zip(unique, stems, strict=True):
        if stems.count(stem) == 1:
            keys[case] = stem
            continue
        twins = {Path(c).resolve() for c, s in zip(unique, stems, strict=True) if s == stem}
        if len(twins) == 1:  # one file given by two spellings of its path
            keys[case] = stem
            continue
        common = Path(os.path.commonpath(twins))
        keys[case] = Path(case).resolve().relative_to(common).with_suffix("").as_posix()
    return keys


def _job_file(job: Job) -> str:
    case, run, seed, templates, _, max_grasps = job
    budget = "" if max_grasps is None else f"-budget{max_grasps}"
    return f"{Path(case).parent.name}-{Path(case).stem}-run{run}-seed{seed}-{templates}{budget}.json"


def _cached_result(path: Path) -> EpisodeResult | None:
    """A finished episode written by an earlier (killed) evaluation; None if absent or unreadable."""
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        data["targets"], data["grasped"] = tuple(data["targets"]), tuple(data["grasped"])
        return EpisodeResult(**data)
    except (ValueError, TypeError, KeyError):
        return None  # half-written files cannot exist (atomic writes); anything else is redone


def brief_result(result: dict[str, Any]) -> dict[str, Any]:
    """The headline of a ``vlgrasp evaluate`` result: per split success (95% CI), motions and episodes,
    and for each compared policy its success, motions and the success ratio."""
    out: dict[str, Any] = {k: result.get(k) for k in ("policy", "templates", "runs_per_case")}
    out["splits"] = {
        split: {m: row[m] for m in ("success_rate", "success_ci95", "motion_number", "episodes")}
        for split, row in result["splits"].items()
    }
    for other, comp in result.get("compare", {}).items():
        out.setdefault("compare", {})[other] = {
            "splits": {
                split: {m: row[m] for m in ("success_rate", "motion_number")}
                for split, row in comp["splits"].items()
            },
            "success_ratio": comp["success_ratio"],
        }
    return out
