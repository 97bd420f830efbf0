"""Table I runner: rows without a policy are reported as missing, the table renders, cached walls carry;
the jobs and trainings go through the chosen executor, and a missing Ray or a bad address fails at once."""

from __future__ import annotations

import socket
import sys
import types
from pathlib import Path
from typing import Any

import pytest
import torch

from benchmarks.table1 import (
    BY_KEY,
    cases_with_identical_runs,
    keep_measured_wall,
    main,
    render_markdown,
    row_policy,
)
from vlgrasp_agents.common.executors import Executor, LocalExecutor
from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS_SHA256, GROUNDING_WEIGHTS_SHA256
from vlgrasp_agents.evaluation import EpisodeResult, EvaluationReport


def split(rate: float, motions: float | None) -> dict[str, Any]:
    return {
        "success_rate": rate,
        "success_ci95": [rate - 0.1, rate + 0.1],
        "motion_number": motions,
        "episodes": 5,
    }


def test_a_row_without_its_file_is_missing_and_says_how_to_make_it(tmp_path: Path) -> None:
    spec, used, why = row_policy(BY_KEY["film"], tmp_path)
    assert spec is None and used is None and "film.pt" in why and "--train" in why
    spec, _, why = row_policy(BY_KEY["raw-image"], None)
    assert spec is None and "--train --rows raw-image" in why
    policy = tmp_path / "film.pt"
    policy.write_bytes(b"x")
    spec, _, why = row_policy(BY_KEY["film"], tmp_path)
    assert spec is None and "not a readable policy file" in why
    torch.save({"metadata": {"encoder_sha256": "0" * 64}}, policy)
    spec, _, why = row_policy(BY_KEY["film"], tmp_path)
    assert spec is None and "trained with encoder '000" in why and "--train --rows film" in why
    torch.save({"metadata": {"encoder_sha256": DEFAULT_WEIGHTS_SHA256}}, policy)
    spec, used, why = row_policy(BY_KEY["film"], tmp_path)
    assert spec is not None and dict(spec.options)["checkpoint"] == used and not why
    from benchmarks.table1 import acting_mode
    from vlgrasp_agents.sac.agent import ACTING_MODES

    assert ACTING_MODES[acting_mode()].items() <= dict(spec.options).items()  # acts as the shipped agent


def test_the_shipped_agent_stands_in_for_the_row_of_its_own_method_only(tmp_path: Path) -> None:
    from benchmarks.table1 import SHIPPED_ROWS, shipped_row
    from vlgrasp_agents.agents import default_agent_info

    mine = shipped_row()
    assert mine == SHIPPED_ROWS[default_agent_info()["config"]["method"]]
    spec, used, _ = row_policy(BY_KEY[mine], tmp_path)  # no file: the shipped agent
    assert spec is not None and spec.name == "vlg" and "shipped" in str(used)
    other = next(key for key in SHIPPED_ROWS.values() if key != mine)
    spec, used, why = row_policy(BY_KEY[other], tmp_path)  # the other method needs its own file
    assert spec is None and used is None and f"--train --rows {other}" in why


def test_the_table_lists_evaluated_rows_with_the_papers_numbers_and_the_missing_ones() -> None:
    row = {"name": "Ours", "splits": {"seen": split(0.8, 2.5), "unseen": split(0.6, None)}, "wall_s": 120.0}
    result = {
        "runs": 15,
        "workers": 2,
        "rows": {
            "ours": {**row, "episodes": 10},
            "raw-image": {"name": "Raw Image", "missing": "no policy file"},
        },
        "ours_over_clip_grounding": {"seen": 1.3, "unseen": 1.1},
    }
    text = render_markdown(result)
    assert (
        "| Ours | 80.0 (70.0-90.0) [74.3] | 60.0 (50.0-70.0) [78.7] | 2.50 [4.11] | - [3.98] | 2.0 | - |"
        in text
    )
    assert "**Raw Image**: no policy file" in text and "seen: 1.3" in text


def test_arrangements_that_replay_one_episode_in_every_run_are_counted_and_named() -> None:
    def episode(case: str, run: int, grasped: tuple[str | None, ...]) -> EpisodeResult:
        return EpisodeResult(case, run, grasped[-1] is not None, len(grasped), "x", ("cup",), grasped, 0.0)

    report = EvaluationReport(
        [
            episode("a", 0, (None, "cup")),
            episode("a", 1, (None, "cup")),
            episode("b", 0, ("cup",)),
            episode("b", 1, (None, "cup")),
            episode("c", 0, ("cup",)),  # a single run repeats nothing
        ]
    )
    assert cases_with_identical_runs(report) == 1
    row = {
        "name": "Grid",
        "splits": {"seen": split(0.8, 2.5), "unseen": split(0.6, None)},
        "wall_s": 60.0,
        "episodes": 10,
        "per_case": {"seen/a": {}, "seen/b": {}, "unseen/c": {}},
        "cases_with_identical_runs": {"seen": 1, "unseen": 1},
    }
    text = render_markdown({"runs": 2, "workers": 1, "rows": {"cliport-grasp": row}})
    assert "one and the same episode (Grid, 2 of 3)" in text
    quiet = {**row, "cases_with_identical_runs": {"seen": 0, "unseen": 0}}
    assert "same episode" not in render_markdown({"runs": 2, "workers": 1, "rows": {"cliport-grasp": quiet}})


def test_a_fully_cached_row_keeps_the_wall_time_of_the_run_that_computed_it() -> None:
    splits = {"seen": split(0.8, 2.5)}
    earlier = {"splits": splits, "wall_s": 300.0, "workers": 2, "episodes": 5, "episodes_from_cache": 0}
    cached = {"splits": splits, "wall_s": 1.0, "workers": 2, "episodes": 5, "episodes_from_cache": 5}
    assert keep_measured_wall(cached, earlier)["wall_s"] == 300.0
    partly = {**cached, "episodes_from_cache": 3}
    assert keep_measured_wall(partly, earlier)["wall_s"] == 1.0
    other = {**cached, "splits": {"seen": split(0.4, 2.5)}}
    assert keep_measured_wall(other, earlier)["wall_s"] == 1.0


def test_a_retrained_policy_gets_its_own_episode_cache(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import benchmarks.table1 as table1
    import vlgrasp_agents.encoders.embedded as embedded
    from benchmarks.table1 import policy_id

    first, second = tmp_path / "a.pt", tmp_path / "b.pt"
    first.write_bytes(b"one")
    second.write_bytes(b"two")
    row = BY_KEY["ours-prior"]
    assert policy_id(row, str(first)) != policy_id(row, str(second))
    monkeypatch.setattr(table1, "acting_mode", lambda: "sample")
    assert policy_id(row, str(first)).endswith("-sample")  # another acting mode, other episodes
    # CLIP Grounding reads the grounding encoder, so new grounding weights are a new policy
    assert policy_id(BY_KEY["clip-grounding"], None) == "encoder-" + GROUNDING_WEIGHTS_SHA256[:12]
    monkeypatch.setattr(embedded, "GROUNDING_WEIGHTS_SHA256", "f" * 64)
    assert policy_id(BY_KEY["clip-grounding"], None) == "encoder-" + "f" * 12
    assert policy_id(BY_KEY["random"], None) == "no-encoder"


def test_a_row_with_its_own_encoder_accepts_the_policy_of_that_encoder_only(tmp_path: Path) -> None:
    from vlgrasp_agents.encoders.text_tower import sha256_of

    weights = tmp_path / "classifier.pt"
    weights.write_bytes(b"an encoder")
    policy = tmp_path / "single_modal.pt"
    metadata = {"encoder_sha256": sha256_of(weights), "config": {"encoder": str(weights)}}
    torch.save({"metadata": metadata}, policy)
    spec, used, why = row_policy(BY_KEY["single-modal"], tmp_path)
    assert spec is not None and used == str(policy) and not why
    weights.write_bytes(b"another encoder")
    spec, _, why = row_policy(BY_KEY["single-modal"], tmp_path)
    assert spec is None and "--train --rows single-modal" in why


def test_the_row_without_pretraining_trains_its_encoder_and_wants_no_shipped_one(tmp_path: Path) -> None:
    from benchmarks.table1 import recipe_overrides
    from vlgrasp_agents.encoders.in_policy import IN_POLICY_ENCODER

    assert recipe_overrides(BY_KEY["no-pretrain"]) == {"method": "vlg", "train_encoder": True}
    policy = tmp_path / "no_pretrain.pt"
    torch.save({"metadata": {"encoder_sha256": DEFAULT_WEIGHTS_SHA256}}, policy)
    spec, _, why = row_policy(BY_KEY["no-pretrain"], tmp_path)  # trained beside the frozen encoder
    assert spec is None and "--train --rows no-pretrain" in why
    torch.save({"metadata": {"encoder_sha256": IN_POLICY_ENCODER}}, policy)
    spec, used, why = row_policy(BY_KEY["no-pretrain"], tmp_path)
    assert spec is not None and used == str(policy) and not why


def test_the_cliport_row_trains_from_its_preset_and_plays_on_its_own_action_grid(tmp_path: Path) -> None:
    from benchmarks.table1 import recipe_overrides
    from vlgrasp_agents.encoders.in_policy import IN_POLICY_ENCODER
    from vlgrasp_agents.training.config import env_options, load_config

    row = BY_KEY["cliport-grasp"]
    overrides = recipe_overrides(row)
    config = load_config("default", **overrides)  # what train_row builds: a valid config
    assert config.method == "cliport-grasp" and config.crop_source == "image"
    assert env_options(config.to_dict()) == row.env  # evaluated in the env it trained in
    torch.save({"metadata": {"encoder_sha256": IN_POLICY_ENCODER}}, tmp_path / "cliport_grasp.pt")
    spec, used, why = row_policy(row, tmp_path)
    assert spec is not None and used == str(tmp_path / "cliport_grasp.pt") and not why


def test_the_ray_executor_without_ray_fails_before_any_job_naming_the_extra(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` now raises ImportError
    with pytest.raises(SystemExit, match=r"pip install 'vlgrasp\[cluster\]'"):
        main(["--executor", "ray", "--rows", "random"])


def test_a_bad_address_fails_at_once_naming_it(monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    with pytest.raises(SystemExit):
        main(["--address", "head:6379", "--rows", "random"])
    assert "add --executor ray" in capsys.readouterr().err
    fake = types.ModuleType("ray")
    fake.is_initialized = lambda: False  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "ray", fake)
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        address = f"127.0.0.1:{probe.getsockname()[1]}"  # nothing listens there once released
    with pytest.raises(SystemExit, match="no Ray cluster reachable") as error:
        main(["--executor", "ray", "--address", address, "--rows", "random"])
    assert address in str(error.value) and "ray start --head" in str(error.value)


class InlineCluster(Executor):
    """Stands in for Ray: runs the jobs here and records what each one asked for."""

    name = "ray"
    slots = 4

    def run(
        self, fn: Any, items: Any, initializer: Any = None, initargs: Any = (), cpus_per_job: int = 1
    ) -> Any:
        self.cpus_per_job = cpus_per_job
        for index in reversed(range(len(items))):  # out of order, as parallel jobs finish
            yield index, fn(items[index])


def test_trainings_run_through_the_executor_and_land_in_the_checkpoints(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from benchmarks import table1

    def fake_train(row: Any, runs_dir: Path, seed: int = 0) -> tuple[str, bytes]:
        return str(runs_dir / row.key), row.key.encode() + (f" seed {seed}".encode() if seed else b"")

    monkeypatch.setattr(table1, "train_row", fake_train)
    rows = [BY_KEY["ours-prior"], BY_KEY["film"]]
    cluster = InlineCluster()
    run_dirs = table1.train_rows([(r, 0) for r in rows], tmp_path / "policies", tmp_path / "runs", cluster)
    assert run_dirs == [str(tmp_path / "runs" / r.key) for r in rows] and cluster.cpus_per_job == 2
    assert (tmp_path / "policies" / "ours_prior.pt").read_bytes() == b"ours-prior"
    assert (tmp_path / "policies" / "film.pt").read_bytes() == b"film"
    assert table1.train_rows([(rows[0], 0)], tmp_path / "local", tmp_path / "runs", LocalExecutor(2))
    assert (tmp_path / "local" / "ours_prior.pt").read_bytes() == b"ours-prior"
    table1.train_rows([(BY_KEY["ours"], 2)], tmp_path / "local", tmp_path / "runs", LocalExecutor(1))
    assert (tmp_path / "local" / "ours.seed2.pt").read_bytes() == b"ours seed 2"


def test_local_trainings_share_the_workers_two_cpus_each() -> None:
    from benchmarks import table1

    assert table1.local_trainer(LocalExecutor(1)).slots == 1
    assert table1.local_trainer(LocalExecutor(2)).slots == 1  # this machine: one after another
    assert table1.local_trainer(LocalExecutor(5)).slots == 2
    assert table1.local_trainer(LocalExecutor(16)).slots == 8


def test_a_pooled_training_can_start_its_own_child_processes() -> None:
    """Side-by-side local trainings run in pool workers, and each starts an acting process of its own."""
    from tests.benchmarks._pooled_training import job_with_a_training_child

    results = dict(LocalExecutor(2).run(job_with_a_training_child, [1, 2]))
    assert results == {0: 2, 1: 4}


@pytest.mark.cluster
def test_table1_on_ray_gives_the_local_rows_and_reads_its_cache(
    local_ray: Any, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from benchmarks import table1
    from vlgrasp_env.testcases import list_test_cases

    written: list[dict[str, Any]] = []
    monkeypatch.setattr(table1, "list_test_cases", lambda split: list_test_cases(split)[:1])
    monkeypatch.setattr(table1, "write_result", lambda name, result: written.append(result) or tmp_path)
    monkeypatch.setattr(table1, "RESULTS", tmp_path)
    monkeypatch.setattr(table1, "DOC", tmp_path / "table1.md")
    common = ["--rows", "random", "--runs", "1", "--no-novel", "--json", "--workers", "2"]
    assert main([*common, "--workers", "1", "--cache", str(tmp_path / "local")]) == 0
    assert main([*common, "--executor", "ray", "--cache", str(tmp_path / "ray")]) == 0
    assert main([*common, "--executor", "ray", "--cache", str(tmp_path / "ray")]) == 0
    local, ray, again = (result["rows"]["random"] for result in written)
    assert ray["splits"] == local["splits"] and ray["per_case"] == local["per_case"]
    assert ray["executor"] == "ray" and written[1]["executor"] == "ray" and written[1]["workers"] == 2
    assert ray["episodes_from_cache"] == 0 and again["episodes_from_cache"] == again["episodes"] == 2
    assert again["splits"] == local["splits"]


def test_the_heavy_clutter_table_lists_the_rows_and_the_oracle() -> None:
    heavy_split = {"heavy": split(0.4, 12.0)}
    result = {
        "runs": 15,
        "workers": 2,
        "rows": {},
        "heavy": {
            "runs": 3,
            "max_grasps": 50,
            "rows": {"ours": {"name": "Ours", "splits": heavy_split}},
            "oracle": {"success_rate": 0.9, "motions": 3.5, "episodes": 15},
        },
    }
    text = render_markdown(result)
    assert "## Heavy clutter" in text and "up to 50 grasps, 3 runs" in text
    assert "| Ours | 40.0 (30.0-50.0) | 12.00 | 5 |" in text
    assert "| oracle (knows the targets) | 90.0 | 3.50 | 15 |" in text


def test_the_arm_rows_are_checked_against_the_floating_grippers_interval() -> None:
    from benchmarks.table1 import arm_agreement

    floating = {"splits": {"seen": split(0.8, 3.0), "unseen": split(0.6, 3.0)}}  # intervals +- 0.1
    arm = {"splits": {"seen": split(0.75, 3.0), "unseen": split(0.4, 3.0)}}
    rows = {"ours": floating, "ours-ur5e": arm}
    assert arm_agreement(rows) == {"ours-ur5e": {"seen": True, "unseen": False}}
    other = {"ours": {**floating, "policy_id": "policy-a"}, "ours-ur5e": {**arm, "policy_id": "policy-b"}}
    assert arm_agreement(other) == {}  # two different policies are not compared


def test_the_arm_row_plays_the_policy_of_the_floating_row(tmp_path: Path) -> None:
    policy = tmp_path / "ours.pt"
    torch.save({"metadata": {"encoder_sha256": DEFAULT_WEIGHTS_SHA256}}, policy)
    spec, used, _ = row_policy(BY_KEY["ours-ur5e"], tmp_path)
    assert spec is not None and used == str(policy) and BY_KEY["ours-ur5e"].env == {"robot": "ur5e"}


def test_measured_rows_of_a_comparable_earlier_run_are_carried_never_stale(tmp_path: Path) -> None:
    from benchmarks.table1 import carry_earlier_rows, policy_id

    film = tmp_path / "film.pt"
    torch.save({"metadata": {"encoder_sha256": DEFAULT_WEIGHTS_SHA256}}, film)
    fingerprints = {"env_fingerprints": {"floating": "e", "ur5e": "u"}}
    counting = {**fingerprints, "encoder_sha256": "s", "acting_mode": "greedy", "runs": 15}
    measured = {"splits": {"seen": split(0.5, 3.0), "unseen": split(0.4, 3.0)}, "wall_s": 60.0}
    earlier = {
        **counting,
        "rows": {
            "raw-image": {"name": "Raw Image", "policy_id": "policy-gone", **measured},
            "film": {"name": "Ours, FiLM", "policy_id": "policy-old", **measured},
            "clip-grounding": {"name": "CLIP Grounding", "policy_id": "x", **measured},
        },
    }
    now = {**counting, "rows": {"clip-grounding": {"name": "CLIP Grounding", "policy_id": "y", **measured}}}
    rows = carry_earlier_rows(now, earlier, tmp_path)
    assert list(rows) == list(BY_KEY)  # every row, in the table's order
    assert (
        "missing" in rows["position-key"] and "--train --rows position-key" in rows["position-key"]["missing"]
    )
    assert rows["clip-grounding"]["policy_id"] == "y"  # evaluated now: never replaced
    assert rows["raw-image"]["carried"] and rows["raw-image"]["policy_id"] == "policy-gone"  # no file here
    assert "missing" in rows["film"] and "--rows film" in rows["film"]["missing"]  # its file changed
    same = {**earlier["rows"]["film"], "policy_id": policy_id(BY_KEY["film"], str(film))}
    rows = carry_earlier_rows(now, {**earlier, "rows": {"film": same}}, tmp_path)
    assert rows["film"]["carried"] == "not asked for; same policy"
    other = carry_earlier_rows(now, {**earlier, "runs": 3}, tmp_path)  # other counting: nothing carried
    assert not any(row.get("carried") for row in other.values()) and "missing" in other["raw-image"]
    arm_row = BY_KEY["clip-grounding-ur5e"]
    arm_id = policy_id(arm_row, row_policy(arm_row, tmp_path)[1])
    arm = {"name": arm_row.name, "policy_id": arm_id, **measured}
    both = {**earlier, "rows": {**earlier["rows"], "clip-grounding-ur5e": arm}}
    kept = carry_earlier_rows(now, both, tmp_path)
    assert kept["clip-grounding-ur5e"]["carried"] and kept["raw-image"]["carried"]
    moved_arm = {**now, "env_fingerprints": {"floating": "e", "ur5e": "changed"}}
    kept = carry_earlier_rows(moved_arm, both, tmp_path)  # only the arm's env changed: only its row goes
    assert "missing" in kept["clip-grounding-ur5e"] and kept["raw-image"]["carried"]
    text = render_markdown({"runs": 15, "workers": 2, "rows": {"film": {**rows["film"], "episodes": 5}}})
    assert "| Ours, FiLM † |" in text and "carried over from an earlier run" in text


def test_the_episode_cache_is_kept_apart_per_env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import benchmarks.table1 as table1

    ours, arm = table1.BY_KEY["ours"], table1.BY_KEY["ours-ur5e"]
    before = table1.cache_folder(tmp_path, ours, "shipped-abc", "train")
    assert table1.cache_folder(tmp_path, arm, "shipped-abc", "train").parents[1] != before.parents[1]
    monkeypatch.setattr(table1, "env_fingerprint", lambda robot: robot[0] * 64)
    monkeypatch.setattr(table1, "platform_fingerprint", lambda: "a" * 64)
    after = table1.cache_folder(tmp_path, ours, "shipped-abc", "train")
    env = tmp_path / "ours" / "shipped-abc" / ("env-" + "f" * 12)
    assert before != after and after == env / ("platform-" + "a" * 8) / "train"


def test_fig4_draws_the_rows_whose_logs_are_here_and_keeps_the_figure_otherwise(tmp_path: Path) -> None:
    from benchmarks.table1 import curve_runs, write_curves

    run = tmp_path / "raw-image-8e00e776"
    run.mkdir()
    episodes = [f"{i},{1 + i // 6},{i % 2},{i % 2},2" for i in range(12)]
    lines = ["episode,stage,reward,success,grasps", *episodes]
    (run / "episodes.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    measured = {"seen": split(0.5, 3.0), "unseen": split(0.4, 3.0)}
    rows = {
        "raw-image": {
            "name": "Raw Image",
            "training": {"run": str(run)},
            "policy_id": "p1",
            "splits": measured,
        },
        "raw-image-grids": {"name": "Raw Image Grids", "training": {"run": str(tmp_path / "gone")}},
        "clip-grounding": {"name": "CLIP Grounding", "training": None},
    }
    store = tmp_path / "store"
    assert curve_runs(rows, store) == [("Raw Image", store / "raw-image")]  # its log is kept
    out = write_curves(curve_runs(rows, store), tmp_path / "fig4.png")
    assert out is not None and out.stat().st_size > 5_000
    import shutil

    shutil.rmtree(run)  # the run folder is gone: the kept log of the same policy still draws it
    assert curve_runs(rows, store) == [("Raw Image", store / "raw-image")]
    retrained = {"raw-image": {**rows["raw-image"], "policy_id": "p2"}}
    assert curve_runs(retrained, store) == []  # another policy's log is never drawn for it
    lone = {"raw-image-grids": rows["raw-image-grids"]}
    assert write_curves(curve_runs(lone, store), tmp_path / "none.png") is None
    assert not (tmp_path / "none.png").exists()


def test_the_table_says_whether_ours_beats_the_raw_image_rows() -> None:
    rows = {
        "ours": {"name": "Ours", "splits": {"seen": split(0.8, 2.5), "unseen": split(0.6, 3.0)}},
        "raw-image": {"name": "Raw Image", "splits": {"seen": split(0.5, 4.0), "unseen": split(0.7, 3.0)}},
    }
    result = {
        "runs": 15,
        "workers": 2,
        "rows": {k: {**v, "episodes": 10, "wall_s": 60.0} for k, v in rows.items()},
        "ours_at_least": {"raw-image": {"seen": True, "unseen": False}},
        "curves": {"figure": "docs/table1_curves.png", "rows": ["Ours", "Raw Image"]},
    }
    text = render_markdown(result)
    assert "- Ours >= Raw Image in success: seen yes, unseen no" in text
    assert "![training curves of Ours, Raw Image](table1_curves.png)" in text


def test_further_seeds_are_their_own_files_and_never_the_shipped_agent(tmp_path: Path) -> None:
    from benchmarks.table1 import run_name, seed_file

    assert seed_file(BY_KEY["ours-prior"], 0) == "ours_prior.pt"
    assert seed_file(BY_KEY["ours-prior"], 2) == "ours_prior.seed2.pt"
    assert run_name(BY_KEY["ours"], 1) == run_name(BY_KEY["ours"]) + "-seed1"
    spec, _, why = row_policy(BY_KEY["ours"], tmp_path, seed=1)
    assert spec is None and "ours.seed1.pt" in why and "--train --rows ours --seeds 2" in why
    torch.save({"metadata": {"encoder_sha256": DEFAULT_WEIGHTS_SHA256}}, tmp_path / "ours.seed1.pt")
    spec, used, _ = row_policy(BY_KEY["ours"], tmp_path, seed=1)
    assert spec is not None and used == str(tmp_path / "ours.seed1.pt")


def test_a_run_without_seeds_keeps_the_seeds_of_the_same_policies_and_drops_changed_ones(
    tmp_path: Path,
) -> None:
    from benchmarks.table1 import policy_id, seeds_of_the_same_policy

    row = BY_KEY["ours"]
    further = tmp_path / "ours.seed1.pt"
    torch.save({"metadata": {"encoder_sha256": DEFAULT_WEIGHTS_SHA256}}, further)
    seed1 = policy_id(row, str(further))
    per_seed = [
        {"seed": 0, "policy_id": "policy-a"},
        {"seed": 1, "policy_id": seed1},
        {"seed": 2, "missing": "no policy file"},
    ]
    earlier = {"requested": 3, "per_seed": per_seed}
    assert seeds_of_the_same_policy(row, earlier, "policy-a", tmp_path) == earlier
    assert seeds_of_the_same_policy(row, earlier, "policy-b", tmp_path) is None  # seed 0 retrained
    torch.save({"metadata": {"encoder_sha256": DEFAULT_WEIGHTS_SHA256, "retrained": 1}}, further)
    assert seeds_of_the_same_policy(row, earlier, "policy-a", tmp_path) is None  # seed 1 retrained
    further.unlink()  # its file is not here: the figures stand for the file they name
    assert seeds_of_the_same_policy(row, earlier, "policy-a", tmp_path) == earlier
    assert seeds_of_the_same_policy(row, None, "policy-a", tmp_path) is None


def test_seeds_give_a_mean_and_spread_and_a_missing_seed_is_left_out_and_named() -> None:
    from benchmarks.table1 import seed_spread

    per_seed = [
        {"seed": 0, "splits": {"seen": split(0.8, 3.0), "unseen": split(0.4, None)}},
        {"seed": 1, "splits": {"seen": split(0.6, 4.0), "unseen": split(0.5, 5.0)}},
        {"seed": 2, "missing": "no policy file"},
    ]
    spread = seed_spread(per_seed)
    assert spread["evaluated"] == 2
    assert spread["success_rate_mean"]["seen"] == pytest.approx(0.7)
    assert spread["success_rate_std"]["seen"] == pytest.approx(0.1414, abs=1e-4)
    assert spread["motion_number_mean"]["unseen"] == 5.0 and spread["motion_number_std"]["unseen"] is None
    row = {"name": "Ours", "splits": {"seen": split(0.8, 3.0), "unseen": split(0.4, None)}, "wall_s": 60.0}
    seeds = {"requested": 3, "per_seed": per_seed, **spread}
    result = {"runs": 15, "workers": 2, "rows": {"ours": {**row, "episodes": 10, "seeds": seeds}}}
    text = render_markdown(result)
    assert "| Ours | 2 of 3 | 70.0 ± 14.1 | 45.0 ± 7.1 | 3.50 ± 0.71 | 5.00 |" in text


def test_pairs_out_of_the_papers_order_are_listed_with_both_gaps() -> None:
    from benchmarks.table1 import ordering_differences

    rows = {  # the paper: Ours 74.3 / 78.7, CLIP Grounding 59.3 / 64.0, Raw Image 48.1 / 45.3
        "ours": {"name": "Ours", "splits": {"seen": split(0.75, 3.0), "unseen": split(0.40, 3.0)}},
        "clip-grounding": {
            "name": "CLIP Grounding",
            "splits": {"seen": split(0.85, 3.0), "unseen": split(0.7, 3.0)},
        },
        "raw-image": {"name": "Raw Image", "splits": {"seen": split(0.30, 4.0), "unseen": split(0.40, 4.0)}},
        "random": {
            "name": "Random",
            "splits": {"seen": split(0.9, 4.0), "unseen": split(0.9, 4.0)},
        },  # no paper row
    }
    found = ordering_differences(rows)
    assert {(d["split"], d["paper_higher"], d["other"]) for d in found} == {
        ("seen", "ours", "clip-grounding"),
        ("unseen", "ours", "clip-grounding"),
        ("unseen", "ours", "raw-image"),
    }
    seen = next(d for d in found if d["split"] == "seen")
    assert seen["paper_gap_points"] == 15.0 and seen["gap_here_points"] == -10.0
    text = render_markdown({"runs": 15, "workers": 2, "rows": {}, "ordering_differences": []})
    assert "in the paper's order on both splits" in text


def test_a_policy_file_carries_its_training_record_beside_it(tmp_path: Path) -> None:
    import json

    from benchmarks.table1 import record_path, training_record
    from vlgrasp_agents.sac.agent import sha256_of

    policy = tmp_path / "film.pt"
    policy.write_bytes(b"weights")
    assert training_record(BY_KEY["film"], str(policy), tmp_path / "runs") is None
    ship_record = {"sha256": sha256_of(policy), "source_run": "ship-v9", "training": {"wall_s": 60.0}}
    record_path(policy).write_text(json.dumps(ship_record), encoding="utf-8")
    record = training_record(BY_KEY["film"], str(policy), tmp_path / "runs")
    assert record is not None and record["run"] == "ship-v9" and record["wall_s"] == 60.0
    policy.write_bytes(b"retrained")  # the record is another file's now
    assert training_record(BY_KEY["film"], str(policy), tmp_path / "runs") is None


def test_fig4_is_kept_rather_than_redrawn_with_fewer_curves(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from benchmarks import table1

    drawn: list[Any] = []
    monkeypatch.setattr(table1, "curve_runs", lambda rows: [("Ours", tmp_path)])
    monkeypatch.setattr(table1, "write_curves", lambda runs: drawn.append(runs) or table1.CURVES)
    rows = {
        "ours": {"name": "Ours", "splits": {}, "policy_id": "policy-a"},
        "raw-image": {"name": "Raw Image", "splits": {}, "policy_id": "policy-b"},
    }
    earlier = {
        "figure": "docs/table1_curves.png",
        "rows": ["Ours", "Raw Image"],
        "policies": {"Ours": "policy-a", "Raw Image": "policy-b"},
    }
    assert table1.fig4(rows, earlier) == earlier and not drawn  # Raw Image's log is not here
    fresh = table1.fig4(rows, {**earlier, "rows": ["Ours"]})
    assert fresh is not None and fresh["rows"] == ["Ours"] and fresh["without_log"] == ["Raw Image"]
    assert fresh["policies"] == {"Ours": "policy-a"} and len(drawn) == 1
    retrained = {**rows, "ours": {**rows["ours"], "policy_id": "policy-c"}}
    redrawn = table1.fig4(retrained, earlier)  # Ours was retrained: its old curve is not kept
    assert redrawn is not None and redrawn["rows"] == ["Ours"] and len(drawn) == 2


def test_a_policy_trained_on_another_env_version_is_marked() -> None:
    from benchmarks.table1 import trained_on_this_env
    from vlgrasp_env.fingerprint import env_fingerprint

    assert trained_on_this_env({"env_fingerprint": env_fingerprint()}) is True
    assert trained_on_this_env({"env_fingerprint": "0" * 64}) is False
    arm = env_fingerprint("ur5e")
    assert trained_on_this_env({"env_fingerprint": arm, "env_robot": "ur5e"}) is True
    assert trained_on_this_env({"env_fingerprint": arm}) is False  # a record that names no robot: floating
    assert trained_on_this_env({"wall_s": 60.0}) is None and trained_on_this_env(None) is None
    measured = {"splits": {"seen": split(0.5, 3.0), "unseen": split(0.4, 3.0)}, "wall_s": 60.0, "episodes": 5}
    rows = {
        "film": {"name": "Ours, FiLM", **measured, "trained_on_this_env": None},
        "ours": {"name": "Ours", **measured, "trained_on_this_env": True},
        "clip-grounding": {"name": "CLIP Grounding", **measured},
    }
    text = render_markdown({"runs": 15, "workers": 2, "rows": rows})
    assert "| Ours, FiLM ‡ |" in text and "| Ours |" in text and "| CLIP Grounding |" in text
    assert "trained on an earlier version of the env" in text
    clean = render_markdown({"runs": 15, "workers": 2, "rows": {"ours": rows["ours"]}})
    assert "‡" not in clean


def test_each_training_seed_is_listed_with_its_success_and_training_minutes() -> None:
    from benchmarks.table1 import per_seed_text

    splits = {"seen": {"success_rate": 0.8}, "unseen": {"success_rate": 0.5}}
    seeds = {
        "per_seed": [
            {"seed": 0, "splits": splits},
            {
                "seed": 1,
                "splits": splits,
                "training": {"wall_s": 600.0},
                "wall_s": 90.0,
                "episodes_from_cache": 0,
            },
            {"seed": 2, "missing": "no policy file"},
            {"seed": 3, "splits": splits, "wall_s": 0.5, "episodes": 5, "episodes_from_cache": 5},
        ]
    }
    assert per_seed_text(seeds) == (
        "seed 0 80.0 / 50.0; seed 1 80.0 / 50.0 (trained 10.0 min, evaluated 1.5 min); seed 2 missing; "
        "seed 3 80.0 / 50.0"
    )


def test_a_training_seed_read_from_the_cache_keeps_the_evaluation_time_of_the_run_that_computed_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import argparse

    import benchmarks.table1 as table1

    splits = {"seen": split(0.8, 2.5), "unseen": split(0.6, 3.0)}
    monkeypatch.setattr(table1, "row_policy", lambda row, folder, seed=0: ("spec", f"seed{seed}.pt", None))
    monkeypatch.setattr(table1, "policy_id", lambda row, used: f"id-{used}")
    monkeypatch.setattr(table1, "training_record", lambda *a, **k: None)
    cached = {"splits": splits, "wall_s": 0.3, "workers": 2, "episodes": 5, "episodes_from_cache": 5}
    monkeypatch.setattr(table1, "evaluate_row", lambda *a, **k: dict(cached))
    first = {
        "policy_id": "id-seed0.pt",
        "splits": splits,
        "wall_s": 400.0,
        "episodes": 5,
        "episodes_from_cache": 0,
    }
    earlier = {
        "per_seed": [
            {
                "seed": 1,
                "policy_id": "id-seed1.pt",
                "splits": splits,
                "wall_s": 350.0,
                "episodes_from_cache": 0,
            },
            {
                "seed": 2,
                "policy_id": "id-another.pt",
                "splits": splits,
                "wall_s": 360.0,
                "episodes_from_cache": 0,
            },
        ]
    }
    args = argparse.Namespace(
        seeds=3, checkpoints=Path("policies"), runs=1, cache=Path("cache"), train_dir=None
    )
    seeds = table1.seed_runs(table1.BY_KEY["ours"], first, args, LocalExecutor(1), earlier)
    walls = [(s["wall_s"], s.get("wall_from")) for s in seeds["per_seed"]]
    # seed 1's policy is the one timed before; seed 2's file changed since, so its cached read is no timing
    assert walls == [(400.0, None), (350.0, "the run that computed it"), (0.3, None)]


def test_episodes_from_the_cache_count_the_splits_evaluated_only(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from benchmarks import table1
    from vlgrasp_env.testcases import list_test_cases

    monkeypatch.setattr(table1, "list_test_cases", lambda split: list_test_cases(split)[:1])
    row, spec = BY_KEY["random"], table1.PolicySpec("random")
    executor = LocalExecutor(1)
    first = table1.evaluate_row(row, spec, 1, executor, tmp_path, identity="no-encoder")
    assert first["episodes"] == 2 and first["episodes_from_cache"] == 0
    heavy = table1.evaluate_row(row, spec, 1, executor, tmp_path, identity="no-encoder", heavy=True)
    assert heavy["episodes"] == 1 and heavy["episodes_from_cache"] == 0  # seen and unseen are not heavy's
    again = table1.evaluate_row(row, spec, 1, executor, tmp_path, identity="no-encoder")
    assert again["episodes_from_cache"] == 2 and again["splits"] == first["splits"]


def test_the_thinkgrasp_row_set_renders_beside_the_heavy_one_with_its_files_and_env() -> None:
    tg = {"thinkgrasp": split(0.5, 9.0)}
    per_case = {"thinkgrasp/case00-round": {"success_rate": 1 / 3, "motion_number": 4.0, "runs": 3}}
    row = {"name": "CLIP Grounding", "splits": tg, "per_case": per_case, "wall_s": 600.0, "episodes": 18}
    row |= {"episodes_from_cache": 0, "workers": 1, "load_average_start": 1.5, "load_average_end": 2.0}
    result = {
        "runs": 15,
        "workers": 2,
        "rows": {},
        "env_fingerprints": {"floating": "a" * 64},
        "heavy_thinkgrasp": {
            "runs": 3,
            "max_grasps": 50,
            "env_fingerprint": "b" * 64,
            "command": "python -m benchmarks.table1 --only-heavy thinkgrasp --heavy-runs 3 --workers 1",
            "rows": {"clip-grounding": row},
            "oracle": {
                "success_rate": 0.9,
                "motions": 3.5,
                "episodes": 18,
                "per_case": {"case00-round": {"success_rate": 2 / 3, "runs": 3}},
            },
        },
    }
    text = render_markdown(result)
    assert "## Heavy clutter" in text and "ThinkGrasp's six files of 30 objects" in text
    assert "| CLIP Grounding | 50.0 (40.0-60.0) | 9.00 | 5 |" in text
    assert "Made by `python -m benchmarks.table1 --only-heavy thinkgrasp" in text
    assert "later version of the env than the rows above (env fingerprint `bbbbbbbbbbbb`" in text
    assert "| `case00-round` | 33.3 | 66.7 |" in text
    assert "CLIP Grounding 10.0 min (1 worker, load 1.5-2.0)" in text


def test_a_thinkgrasp_row_plays_the_files_with_the_heavy_budget(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import json
    import shutil

    from benchmarks import table1

    folder = tmp_path / "files"
    folder.mkdir()
    shutil.copy(table1.THINKGRASP_CASES / "case02-container.txt", folder)
    monkeypatch.setattr(table1, "THINKGRASP_CASES", folder)
    monkeypatch.setattr(table1, "HEAVY_MAX_GRASPS", 2)  # the budget it passes on, kept short here
    row, spec = BY_KEY["random"], table1.PolicySpec("random")
    entry = table1.evaluate_row(
        row, spec, 1, LocalExecutor(1), tmp_path, identity="no-encoder", heavy="thinkgrasp"
    )
    assert list(entry["splits"]) == ["thinkgrasp"] and list(entry["per_case"]) == [
        "thinkgrasp/case02-container"
    ]
    assert entry["episodes"] == 1
    (episode,) = tmp_path.rglob("thinkgrasp/*-budget2.json")  # played with the budget it was given
    assert 1 <= json.loads(episode.read_text())["grasps"] <= 2


def test_only_one_heavy_row_set_is_played_when_the_table_has_the_same_policies(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import json

    from benchmarks import table1

    monkeypatch.setattr(table1, "RESULTS", tmp_path)
    with pytest.raises(SystemExit, match="run the whole table first"):
        main(["--only-heavy", "thinkgrasp", "--workers", "1"])
    rows = {key: {"name": key, "policy_id": "policy-another", "splits": {}} for key in table1.heavy_keys()}
    (tmp_path / "table1.json").write_text(json.dumps({"rows": rows}))
    with pytest.raises(SystemExit, match="evaluated with another policy"):
        main(["--only-heavy", "thinkgrasp", "--workers", "1"])
