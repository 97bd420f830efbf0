"""Ship a trained run as the package's default agent, and (re)generate its model card.

    python -m vlgrasp_agents.agents.ship runs/NAME [--acting MODE] [--evaluation FILE]
    python -m vlgrasp_agents.agents.ship --card-only [--table1 benchmarks/results/table1.json]

Copies the run's ``best_policy.pt`` (chosen on the validation scenes, never on the test arrangements) to
``vlgrasp_agents/agents/vlg_default.pt``, records its SHA-256, config, training wall time, machine and load,
validation history and, when given, the evaluation JSON written by ``vlgrasp evaluate``
(``--out``) in ``vlg_default.json``, draws the run's curve to ``docs/training_curve.png`` and writes
``MODEL_CARD.md`` from the record. Every file is written atomically.
"""

from __future__ import annotations

import argparse
import csv
import json
import platform
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from vlgrasp_agents.agents import DEFAULT_AGENT, DEFAULT_AGENT_INFO, HERE
from vlgrasp_agents.common.dataclass_cli import flag_line
from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS_SHA256
from vlgrasp_agents.sac.agent import ACTING_MODES, sha256_of
from vlgrasp_agents.training.config import PRESETS, load_config
from vlgrasp_env.atomic import atomic_path, write_json_atomic, write_text_atomic

CARD = HERE / "MODEL_CARD.md"
ROOT = HERE.parent.parent
CURVE = ROOT / "docs" / "training_curve.png"
MAX_BYTES = 20 * 1024 * 1024


def reproducing_command(config: dict[str, Any], run_name: str) -> str:
    """``vlgrasp train`` with a flag for every value that differs from the default preset."""
    flags = flag_line(config, load_config("default").to_dict())
    return " ".join(["vlgrasp train --run-dir", f"runs/{run_name}", *flags])


def differences_from_paper(config: dict[str, Any]) -> list[dict[str, Any]]:
    """Config keys whose value differs from the ``paper`` preset."""
    paper = load_config("paper").to_dict()
    skip = {"checkpoint_every", "validation_every", "validation_scenes"}
    return [
        {"key": key, "paper": paper[key], "shipped": value}
        for key, value in config.items()
        if key not in skip and paper.get(key) != value
    ]


def _validation(run: Path) -> list[dict[str, str]]:
    path = run / "validation.csv"
    if not path.is_file():
        return []
    with path.open(newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


#: Where the owner-attention option's effect was measured (synthetic grounding task, same budget each).
OWNER_ATTENTION_RESULTS = {
    "with": "benchmarks/results/synthetic_grounding_owner.json",
    "without": "benchmarks/results/synthetic_grounding_paper_query_short.json",
}


def owner_attention_effect() -> dict[str, Any] | None:
    """First-pick success along the synthetic grounding curves with and without the owner mask."""
    curves = {}
    for key, name in OWNER_ATTENTION_RESULTS.items():
        path = ROOT / name
        if not path.is_file():
            return None
        sac = json.loads(path.read_text(encoding="utf-8"))["algorithms"]["sac"]
        curves[key] = [(p["steps"], p["first_pick_success_rate"]) for p in sac["curve"]]
    return {"files": OWNER_ATTENTION_RESULTS, "first_pick_success": curves}


#: The paper's Table I row of each method (name, split -> (success, motions)): for reference only; its
#: objects, grasp network and CLIP encoder differ from this package's.
PAPER_ROWS = {
    "vlg": ("Ours", {"seen": ("74.3%", "4.11"), "unseen": ("78.7%", "3.98")}),
    "vlg-prior": ("Ours w/ CLIP-guided loss", {"seen": ("77.3%", "3.74"), "unseen": ("74.7%", "3.65")}),
}


def held_out_results(path: Path) -> list[dict[str, Any]]:
    """Every policy of a ``benchmarks.random_scenes`` results file (label, success, motions, episodes)."""
    data = json.loads(path.read_text(encoding="utf-8"))
    keys = ("success_rate", "success_ci95", "motion_number", "episodes")
    return [
        {"label": label, **{k: entry.get(k) for k in keys}}
        for label, entry in sorted(data.items())
        if isinstance(entry, dict) and "success_rate" in entry
    ]


def successful_episodes(run: Path) -> int:
    """Successful training episodes in the run's episode log (behaviour cloning matches this count)."""
    with (run / "episodes.csv").open(newline="", encoding="utf-8") as handle:
        return sum(row.get("success") in ("1", "True", "true") for row in csv.DictReader(handle))


def ship(run: Path, evaluation: Path | None) -> dict[str, Any]:
    best = run / "best_policy.pt"
    summary_path = run / "summary.json"
    if not best.is_file() or not summary_path.is_file():
        raise SystemExit(f"{run} is not a finished training run (needs best_policy.pt and summary.json)")
    if best.stat().st_size > MAX_BYTES:
        raise SystemExit(
            f"{best} is {best.stat().st_size / 2**20:.1f} MB, over the 20 MB limit of a shipped agent"
        )
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    if summary.get("encoder_sha256") != DEFAULT_WEIGHTS_SHA256:
        raise SystemExit(
            f"{run} was trained with encoder {summary.get('encoder_sha256')!r}, not this package's default "
            f"encoder {DEFAULT_WEIGHTS_SHA256!r}: a shipped agent must match the default encoder; retrain it"
        )
    with atomic_path(DEFAULT_AGENT, suffix=".pt") as temp:  # only once the run is known to fit
        shutil.copyfile(best, temp)
    from vlgrasp_agents.training.curves import plot_runs

    plot_runs([run], CURVE)
    record = {
        "sha256": sha256_of(DEFAULT_AGENT),
        "bytes": DEFAULT_AGENT.stat().st_size,
        "encoder_sha256": summary["encoder_sha256"],
        "source_run": run.name,
        "reproduce": reproducing_command(summary["config"], run.name),
        "config": summary["config"],
        "differences_from_paper": differences_from_paper(summary["config"]),
        "owner_attention_effect": owner_attention_effect(),
        "training": {
            "episodes": summary["episodes"],
            "successful_episodes": successful_episodes(run),
            "timesteps": summary["timesteps"],
            "wall_s": summary["wall_s"],
            "timings": summary["timings"],
            "load_average_start": summary.get("load_average_start"),
            "load_average_end": summary.get("load_average_end"),
            "cpu_count": summary.get("cpu_count"),
            "torch_threads": summary.get("torch_threads"),
            "env_fingerprint": summary.get("env_fingerprint"),
            "env_robot": summary.get("env_robot", summary["config"].get("robot")),
            "machine": platform.machine(),
            "python": platform.python_version(),
        },
        "selected": summary.get("best_validation"),
        "validation": _validation(run),
    }
    if evaluation is not None:
        record["evaluation"] = _evaluation(evaluation)
    write_json_atomic(DEFAULT_AGENT_INFO, record)
    return record


def _evaluation(path: Path) -> dict[str, Any]:
    from vlgrasp_agents.evaluation import brief_result

    return {"file": path.name, **brief_result(json.loads(path.read_text(encoding="utf-8")))}


def _from_table1(path: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The card's evaluation and novel-template rows from ``benchmarks.table1``'s results file: the row the
    shipped agent is (``shipped_row``; Ours in files that do not name it)."""
    data = json.loads(path.read_text(encoding="utf-8"))
    key = data.get("shipped_row", "ours")
    ours = data["rows"].get(key, {})
    if "splits" not in ours:
        raise SystemExit(f"{path} has no evaluated {key!r} row: run python -m benchmarks.table1 first")
    sha = (
        json.loads(DEFAULT_AGENT_INFO.read_text(encoding="utf-8"))["sha256"]
        if DEFAULT_AGENT_INFO.is_file()
        else ""
    )
    played_by = str(ours.get("policy_id", "")).replace("shipped-", "policy-", 1)  # older files: shipped-
    if not played_by.startswith(f"policy-{sha[:12]}-"):
        raise SystemExit(
            f"{path}: its {key!r} row was played by {ours.get('policy_id')!r}, not the shipped agent "
            f"({sha[:12]}); run python -m benchmarks.table1 --rows {key},clip-grounding first"
        )
    keys = ("success_rate", "success_ci95", "motion_number", "episodes")
    evaluation: dict[str, Any] = {
        "file": path.name,
        "policy": "vlg",
        "templates": "train",
        "runs_per_case": data["runs"],
        "splits": {split: {k: row[k] for k in keys} for split, row in ours["splits"].items()},
    }
    clip = data["rows"].get("clip-grounding", {})
    if "splits" in clip:
        evaluation["compare"] = {
            "clip-grounding": {
                "splits": {
                    split: {k: row[k] for k in ("success_rate", "motion_number")}
                    for split, row in clip["splits"].items()
                },
                "success_ratio": data.get(
                    "shipped_over_clip_grounding", data.get("ours_over_clip_grounding", {})
                ),
            }
        }
    novel = data.get("novel_templates", {}).get("splits", {})
    extra = [
        {"label": f"{split}, novel templates", **{k: row[k] for k in ("success_rate", "motion_number")}}
        for split, row in novel.items()
    ]
    return evaluation, extra


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.1f}%"


def _num(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def render_card(record: dict[str, Any]) -> str:
    """The model card (Markdown) from the record; a test checks the shipped card equals this."""
    cfg = record["config"]
    tr = record["training"]
    lines = [
        "# Shipped VLG agent (`load_default_agent()`)",
        "",
        "Generated by `python -m vlgrasp_agents.agents.ship` from `vlg_default.json`; do not edit by hand.",
        "",
        f"- file: `vlg_default.pt`, {record['bytes'] / 2**20:.2f} MB, "
        f"SHA-256 `{record['sha256']}` (checked at load)",
        f"- method: `{cfg['method']}`, fusion width {cfg['width']}, {cfg['heads']} heads, "
        f"{cfg['layers']} layer(s); embedded encoder (frozen); floating Robotiq 2F-85; seen split, "
        "training templates",
        f"- reproduce: `{record['reproduce']}`, then `python -m vlgrasp_agents.agents.ship "
        f"runs/{record['source_run']} --acting MODE` (MODE chosen with `benchmarks.random_scenes`), "
        "`python -m benchmarks.table1` and `python -m vlgrasp_agents.agents.ship --card-only --table1 "
        "benchmarks/results/table1.json`",
        f"- trained: {tr['episodes']} episodes ({cfg['stage1_episodes']} stage I + "
        f"{cfg['stage2_episodes']} stage II), {tr['timesteps']} grasps, {tr['wall_s'] / 60:.1f} min wall "
        "time "
        f"on {tr['cpu_count']} CPU cores ({tr['torch_threads']} torch thread), 1-minute load average "
        f"{_num(tr['load_average_start'])} at the start, {_num(tr['load_average_end'])} at the end",
    ]
    acting = record.get("acting")
    if acting:
        lines.append(
            f"- acting: `{acting['mode']}` (deterministic={acting['deterministic']}, "
            f"avoid_failed={acting['avoid_failed']}, grasp queries "
            f"{acting.get('max_grasps') or cfg.get('eval_grasps', 'all')}), "
            "chosen on held-out random scenes "
            f"(`{acting.get('chosen_from') or 'benchmarks.random_scenes'}`)"
        )
    sel = record.get("selected")
    if sel:
        lines.append(
            f"- selected: the policy after episode {sel['episode']}, best on {cfg['validation_scenes']} "
            "random stage-II validation scenes (seeds disjoint from training; never the test "
            f"arrangements): success {_pct(sel['success_rate'])}, motions {_num(sel['motion_number'])}"
        )
    lines += [
        "",
        "![training curve](../../docs/training_curve.png)",
        "",
        "## Differences from the `paper` preset",
        "",
    ]
    lines += ["| setting | paper | shipped |", "|---|---|---|"]
    for diff in record["differences_from_paper"]:
        lines.append(f"| {diff['key']} | {diff['paper']} | {diff['shipped']} |")
    lines += [
        "",
        "Their measured effect on speed is in `benchmarks/results/train_speed.json`",
        "(`python -m benchmarks.train_speed`): the update at width 512 with 100 grasp queries is the cost",
        "that the smaller width, grasp count and episode count remove. Their effect on the final success",
        "rate was not measured separately (one training run each would be needed), except the method's:",
        "see below.",
        "",
    ]
    held_out = record.get("held_out")
    if held_out:
        source = (record.get("acting") or {}).get("chosen_from") or "benchmarks.random_scenes"
        lines += [
            f"## Held-out random scenes (`{source}`)",
            "",
            "Random stage-II scenes of seen objects that neither training, its validation nor the test",
            "arrangements use. The method and the acting mode were chosen on such scenes, never on the",
            "test arrangements (the method against `vlg` in `benchmarks/results/random_scenes.json`);",
            "`vlg[...]` is the shipped file, other labels are the files run beside it (each one's file",
            "is in that results file's `options`).",
            "",
            "| policy [acting] | success (95% CI) | motions | episodes |",
            "|---|---|---|---|",
        ]
        for entry in held_out:
            low, high = entry["success_ci95"] or (None, None)
            lines.append(
                f"| {entry['label']} | {_pct(entry['success_rate'])} ({_pct(low)}-{_pct(high)}) | "
                f"{_num(entry['motion_number'])} | {entry['episodes']} |"
            )
        lines.append("")
    effect = record.get("owner_attention_effect")
    if effect and record["config"].get("owner_attention"):
        pairs = zip(
            effect["first_pick_success"]["with"], effect["first_pick_success"]["without"], strict=False
        )
        steps = ", ".join(f"{_pct(a)} vs {_pct(b)} after {n:,} env steps" for (n, a), (_, b) in pairs)
        lines += [
            "`owner_attention` (beyond the paper: each grasp attends only to the box of the object it lies",
            "on) was measured on the synthetic grounding task (`python -m benchmarks.synthetic_grounding",
            "--algos sac --steps 2500 --eval-every 1250 --eval-episodes 100 --no-query-pe",
            "[--owner-attention]`):",
            f"first pick right {steps}, with the mask vs without (`{effect['files']['with']}`,",
            f"`{effect['files']['without']}`).",
            "",
        ]
    ev = record.get("evaluation")
    if ev:
        lines += [
            f"## Evaluation on the shipped test arrangements ({ev['runs_per_case']} runs per case, seed 0)",
            "",
            "| split | success (95% CI) | motions | CLIP Grounding success | CLIP Grounding motions "
            "| ratio |",
            "|---|---|---|---|---|---|",
        ]
        clip = ev.get("compare", {}).get("clip-grounding", {})
        for split, row in ev["splits"].items():
            low, high = row["success_ci95"]
            other = clip.get("splits", {}).get(split, {})
            ratio = clip.get("success_ratio", {}).get(split)
            lines.append(
                f"| {split} | {_pct(row['success_rate'])} ({_pct(low)}-{_pct(high)}) | "
                f"{_num(row['motion_number'])} | {_pct(other.get('success_rate'))} | "
                f"{_num(other.get('motion_number'))} | {_num(ratio)} |"
            )
        paper_name, paper_row = PAPER_ROWS.get(cfg["method"], PAPER_ROWS["vlg"])
        for split, (success, motions) in paper_row.items():
            lines.append(f"| paper's {paper_name}, {split} (Table I) | {success} | {motions} | | | |")
        for extra in record.get("evaluation_extra", []):
            lines.append(
                f"| {extra['label']} | {_pct(extra['success_rate'])} | {_num(extra['motion_number'])} | | | |"
            )
        lines.append("")
    lines.append(f"Presets available: {', '.join(sorted(PRESETS))}.")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("run", nargs="?", help="finished run folder to ship")
    parser.add_argument("--evaluation", type=Path, default=None, help="JSON of `vlgrasp evaluate ... --out`")
    parser.add_argument(
        "--novel", type=Path, default=None, help="JSON of the same evaluation with --templates novel"
    )
    parser.add_argument(
        "--table1", type=Path, default=None, help="benchmarks/results/table1.json: evaluation and novel rows"
    )
    parser.add_argument("--card-only", action="store_true", help="regenerate the card from the record")
    parser.add_argument(
        "--acting",
        choices=sorted(ACTING_MODES),
        default=None,
        help="acting mode to record (chosen with benchmarks.random_scenes --vlg-modes, never on test cases)",
    )
    parser.add_argument("--acting-source", default=None, help="results file the acting mode was chosen from")
    parser.add_argument("--acting-max-grasps", type=int, default=None, help="grasp queries when acting")
    args = parser.parse_args(argv)
    if args.card_only:
        record = json.loads(DEFAULT_AGENT_INFO.read_text(encoding="utf-8"))
        if args.evaluation is not None:
            record["evaluation"] = _evaluation(args.evaluation)
    elif args.run:
        record = ship(Path(args.run), args.evaluation)
    else:
        parser.error("give a run folder or --card-only")
    if args.acting is not None:
        record["acting"] = {
            "mode": args.acting,
            **ACTING_MODES[args.acting],
            "max_grasps": args.acting_max_grasps,
            "chosen_from": args.acting_source,
        }
        source = ROOT / str(args.acting_source or "")
        if args.acting_source and source.is_file():
            record["held_out"] = held_out_results(source)
    if args.novel is not None:
        novel = _evaluation(args.novel)
        record["evaluation_extra"] = [
            {"label": f"{split}, novel templates", **{k: row[k] for k in ("success_rate", "motion_number")}}
            for split, row in novel["splits"].items()
        ]
    if args.table1 is not None:
        record["evaluation"], record["evaluation_extra"] = _from_table1(args.table1)
    write_json_atomic(DEFAULT_AGENT_INFO, record)
    write_text_atomic(CARD, render_card(record))
    written = (
        [DEFAULT_AGENT_INFO.name, CARD.name]
        if args.card_only
        else [str(DEFAULT_AGENT), DEFAULT_AGENT_INFO.name, CARD.name]
    )
    print(f"wrote {', '.join(written)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
