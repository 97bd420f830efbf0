"""Training curves in the form of the paper's Fig. 4: reward and success rate against episodes.

Each run folder's ``episodes.csv`` gives one line per run (moving average over ``window`` episodes); the
stage change is marked with a dashed line, and validation success (``validation.csv``) is drawn as dots.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vlgrasp_agents.training.logs import read_log
from vlgrasp_env.atomic import atomic_path


def read_episodes(run_dir: str | os.PathLike[str]) -> dict[str, NDArray[np.float64]]:
    """Columns of a run's ``episodes.csv`` as arrays (episode, stage, reward, success, grasps); a row that
    is not whole (a run killed mid-write) is left out with a warning."""
    keys = ("episode", "stage", "reward", "success", "grasps")
    path = Path(run_dir) / "episodes.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir} has no episodes.csv: not a training run folder (vlgrasp train)")
    rows = _whole_rows(path, ("episode", *keys[1:]), keys)
    return {k: np.array([float(r[k]) for r in rows], dtype=np.float64) for k in keys}


def read_validation(run_dir: str | os.PathLike[str]) -> list[dict[str, Any]]:
    path = Path(run_dir) / "validation.csv"
    if not path.is_file():
        return []
    return list(_whole_rows(path, ("episode", "success_rate"), ("episode", "success_rate")))


def _whole_rows(path: Path, columns: tuple[str, ...], numeric: tuple[str, ...]) -> list[dict[str, str]]:
    log = read_log(path, columns, numeric)
    if log.broken_lines:
        warnings.warn(
            f"{path}: left out line(s) {log.broken_lines[:5]}, which are not whole rows (cut by a crash?)",
            stacklevel=3,
        )
    return [row for row in log.rows if all(row[k] != "" for k in numeric)]


def moving_average(values: NDArray[np.float64], window: int) -> NDArray[np.float64]:
    """Trailing mean over up to ``window`` values (the first points average what exists so far)."""
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    if values.size == 0:
        return values
    cumsum = np.cumsum(np.insert(values, 0, 0.0))
    idx = np.arange(1, values.size + 1)
    lo = np.maximum(0, idx - window)
    return (cumsum[idx] - cumsum[lo]) / (idx - lo)


def _label(run_dir: Path) -> str:
    config = run_dir / "config.json"
    if config.is_file():
        method = json.loads(config.read_text(encoding="utf-8")).get("method")
        return f"{run_dir.name} ({method})" if method and method not in run_dir.name else run_dir.name
    return run_dir.name


def plot_runs(
    runs: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    window: int = 50,
    labels: Sequence[str] | None = None,
) -> Path:
    """Draw reward and success rate of every run; writes ``out`` atomically and returns its path.

    ``labels`` names the lines (default: each run folder's name and method)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not runs:
        raise ValueError("give at least one run folder")
    if labels is not None and len(labels) != len(runs):
        raise ValueError(f"{len(labels)} labels for {len(runs)} runs: give one label per run")
    fig, (ax_reward, ax_success) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    stage_changes: set[float] = set()
    for n, run in enumerate(runs):
        run_dir = Path(run)
        data = read_episodes(run_dir)
        if data["episode"].size == 0:
            continue
        episodes = data["episode"] + 1
        label = _label(run_dir) if labels is None else labels[n]
        (line,) = ax_reward.plot(episodes, moving_average(data["reward"], window), label=label)
        ax_success.plot(
            episodes, moving_average(data["success"], window), color=line.get_color(), label=label
        )
        change = np.flatnonzero(np.diff(data["stage"]) > 0)
        stage_changes.update(float(episodes[i]) + 0.5 for i in change)
        validation = read_validation(run_dir)
        if validation:
            ax_success.plot(
                [float(v["episode"]) for v in validation],
                [float(v["success_rate"]) for v in validation],
                "o",
                color=line.get_color(),
                markersize=4,
                alpha=0.8,
            )
    for ax, name in ((ax_reward, "episode reward"), (ax_success, "success rate")):
        for x in sorted(stage_changes):
            ax.axvline(x, color="grey", linestyle="--", linewidth=1)
        ax.set_xlabel("episode")
        ax.set_ylabel(f"{name} (moving average, {window} episodes)")
        ax.grid(alpha=0.3)
    ax_success.set_ylim(-0.02, 1.02)
    ax_success.legend(loc="lower right", fontsize=8)
    ax_reward.set_title("reward (dashed: stage I -> II)")
    ax_success.set_title("success (dots: validation scenes)")
    target = Path(out)
    with atomic_path(target, suffix=target.suffix or ".png") as temp:
        fig.savefig(temp, dpi=120, format=(target.suffix.lstrip(".") or "png"))
    plt.close(fig)
    return target
